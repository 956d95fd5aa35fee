//! The renderer with real processes: a headless renderer attached to a running
//! simulation writes its frames; one started late, and restarted, catches up; a
//! renderer command gets the run's prefix; a renderer that hangs does not hold
//! the simulation up.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use wcsph_tests::{VirtualDisplay, have_gpu, read_png, root, temp_dir, wcsph_bin};

/// A small dam break: 20 x 20 x 5 particles, 0.4 s at 30 frames per second.
const SCENE: &str = r#"
name = "render test"
spacing = 0.02
[domain]
min = [-0.04, -0.04, -0.04]
max = [0.84, 1.0, 0.14]
[[fluid]]
shape = "box"
min = [0.0, 0.0, 0.0]
max = [0.4, 0.4, 0.1]
[[boundary]]
shape = "tank"
min = [0.0, 0.0, 0.0]
max = [0.8, 0.56, 0.1]
[output]
duration = 0.4
fps = 30
"#;

fn scene_file(dir: &Path) -> PathBuf {
    let path = dir.join("scene.toml");
    std::fs::write(&path, SCENE).unwrap();
    path
}

fn wcsph(args: &[&str]) -> Command {
    let mut c = Command::new(wcsph_bin());
    c.current_dir(root()).args(args);
    c
}

/// Runs `scene` quietly with `--renderer COMMAND` and `extra` arguments; whether it succeeded.
fn run_with_renderer(scene: &Path, command: &str, extra: &[&str]) -> bool {
    let mut args = vec![
        "run",
        scene.to_str().unwrap(),
        "--quiet",
        "--renderer",
        command,
    ];
    args.extend_from_slice(extra);
    wcsph(&args)
        .stdout(Stdio::null())
        .status()
        .unwrap()
        .success()
}

/// The PNG frames in `dir`, sorted, with their sizes.
fn frames(dir: &Path) -> Vec<(PathBuf, (u32, u32), Vec<u8>)> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    paths.retain(|p| p.extension().is_some_and(|e| e == "png"));
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let (size, pixels) = read_png(&p);
            (p, size, pixels)
        })
        .collect()
}

#[test]
fn a_headless_renderer_attached_to_a_run_writes_n_frames() {
    if !have_gpu() {
        return;
    }
    let dir = temp_dir("render_headless");
    let scene = scene_file(&dir);
    let out = dir.join("frames");
    let status = wcsph(&[
        "run",
        scene.to_str().unwrap(),
        "--quiet",
        "--renderer",
        "headless",
        "--out",
        out.to_str().unwrap(),
        "--size",
        "320x180",
        "--frames",
        "4",
    ])
    .status()
    .unwrap();
    assert!(status.success());
    let frames = frames(&out);
    assert_eq!(
        frames.len(),
        4,
        "{frames:?}",
        frames = frames.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for (path, size, _) in &frames {
        assert_eq!(*size, (320, 180), "{}", path.display());
        assert!(
            path.file_name()
                .unwrap()
                .to_str()
                .unwrap()
                .starts_with("frame_")
        );
    }
    // The water moves between the first and the last frame written.
    assert_ne!(frames[0].2, frames[3].2, "the frames do not change");
}

#[test]
fn a_renderer_started_late_and_restarted_catches_up_with_the_run() {
    if !have_gpu() {
        return;
    }
    let dir = temp_dir("render_late");
    let scene = scene_file(&dir);
    let id = format!("late-{}", std::process::id());
    let export = dir.join("export");
    let mut run = wcsph(&[
        "run",
        scene.to_str().unwrap(),
        "--quiet",
        "--renderer",
        "none",
        "--run-id",
        &id,
        "--export",
        export.to_str().unwrap(),
        "--set",
        "output.duration=3.0",
    ])
    .stdout(Stdio::null())
    .spawn()
    .unwrap();
    let prefix = format!("wcsph/{id}");
    // Attach twice, one after the other, each for two frames.
    for attempt in ["first", "second"] {
        let out = dir.join(attempt);
        let status = wcsph(&[
            "render",
            "--headless",
            "--prefix",
            &prefix,
            "--out",
            out.to_str().unwrap(),
            "--size",
            "160x96",
            "--frames",
            "2",
            "--wait",
            "20",
        ])
        .status()
        .unwrap();
        assert!(status.success(), "{attempt} renderer failed");
        assert_eq!(frames(&out).len(), 2, "{attempt} renderer");
    }
    assert!(run.wait().unwrap().success(), "the run failed");
    // Every frame of the run was exported, whoever watched.
    let csv = std::fs::read_to_string(export.join("frames.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 91);
}

#[test]
fn a_renderer_command_gets_the_run_prefix() {
    let dir = temp_dir("render_command");
    let scene = scene_file(&dir);
    let file = dir.join("prefix.txt");
    let command = format!("echo \"$WCSPH_SERVICE_PREFIX\" > '{}'", file.display());
    assert!(run_with_renderer(
        &scene,
        &command,
        &["--set", "output.duration=0.05"]
    ));
    let prefix = std::fs::read_to_string(&file).unwrap();
    assert!(prefix.trim().starts_with("wcsph/run-"), "{prefix}");
}

#[test]
fn a_renderer_that_fails_is_reported_in_the_summary_and_the_run_goes_on() {
    let dir = temp_dir("render_fails");
    let scene = scene_file(&dir);
    let out = wcsph(&[
        "run",
        scene.to_str().unwrap(),
        "--quiet",
        "--renderer",
        "exit 3",
        "--set",
        "output.duration=0.05",
    ])
    .output()
    .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr
            .lines()
            .any(|l| l.starts_with("renderer ") && l.contains("exited with code 3")),
        "no summary line for the renderer:\n{stderr}"
    );
}

#[test]
fn a_renderer_that_hangs_does_not_hold_the_simulation_up() {
    let dir = temp_dir("render_stall");
    let scene = scene_file(&dir);
    let export = dir.join("export");
    let stall = format!("'{}' render --stall", wcsph_bin().display());
    let start = Instant::now();
    assert!(run_with_renderer(
        &scene,
        &stall,
        &["--export", export.to_str().unwrap()]
    ));
    // Every frame was published and exported although the renderer took none,
    // and the hanging renderer let the run end (a generous bound against a hang).
    let csv = std::fs::read_to_string(export.join("frames.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 13);
    assert!(start.elapsed() < Duration::from_secs(120));
}

/// Kills the X server when the test ends, however it ends.
#[test]
fn a_window_presents_frames_under_a_virtual_display() {
    if !have_gpu() {
        return;
    }
    let Some(x) = VirtualDisplay::start() else {
        return;
    };
    let dir = temp_dir("render_window");
    let scene = scene_file(&dir);
    let out = wcsph(&[
        "run",
        scene.to_str().unwrap(),
        "--quiet",
        "--renderer",
        "window",
        "--size",
        "320x240",
        "--frames",
        "5",
    ])
    .env("DISPLAY", x.display())
    .output()
    .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("window closed after 5 frames"), "{stdout}");
}

/// The appended arrays of a .vtp file written by wcsph-vtk-live: each block's
/// byte count and its bytes.
fn appended_blocks(bytes: &[u8]) -> Vec<&[u8]> {
    let marker = b"<AppendedData encoding=\"raw\">\n_";
    let start = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .expect("appended data")
        + marker.len();
    let mut at = start;
    let mut blocks = Vec::new();
    while !bytes[at..].starts_with(b"\n</AppendedData>") {
        let n = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        blocks.push(&bytes[at + 4..at + 4 + n]);
        at += 4 + n;
    }
    blocks
}

#[test]
fn the_vtk_consumer_writes_a_series_paraview_opens() {
    let dir = temp_dir("render_vtk");
    let scene = scene_file(&dir);
    let out = dir.join("vtk");
    let consumer = wcsph_bin().with_file_name("wcsph-vtk-live");
    assert!(
        consumer.is_file(),
        "{} missing: cargo build --release builds it",
        consumer.display()
    );
    let command = format!("'{}' --out '{}'", consumer.display(), out.display());
    assert!(run_with_renderer(
        &scene,
        &command,
        &["--set", "output.duration=0.2"]
    ));
    let pvd = std::fs::read_to_string(out.join("fluid.pvd")).unwrap();
    let files: Vec<&str> = pvd
        .lines()
        .filter_map(|l| l.split("file=\"").nth(1))
        .map(|f| f.trim_end_matches("\"/>"))
        .collect();
    assert!(!files.is_empty(), "{pvd}");
    // It took what it could of 7 frames; the last one is always there.
    assert!(files.contains(&"fluid_00006.vtp"), "{pvd}");
    for f in files {
        let bytes = std::fs::read(out.join(f)).unwrap();
        let head = String::from_utf8_lossy(&bytes[..600]);
        assert!(head.contains("NumberOfPoints=\"2000\""), "{f}: {head}");
        let blocks = appended_blocks(&bytes);
        let sizes: Vec<usize> = blocks.iter().map(|b| b.len()).collect();
        assert_eq!(sizes, [24000, 24000, 8000, 8000, 8000, 8000], "{f}");
        // Points lie in the domain, densities near water's.
        for p in blocks[0].chunks_exact(12) {
            let y = f32::from_le_bytes(p[4..8].try_into().unwrap());
            assert!((-0.04..1.0).contains(&y), "{f}: y = {y}");
        }
        // Densities as the solver publishes them: positive, near water's on
        // average (the free surface's summation density is lower).
        let rho: Vec<f32> = blocks[2]
            .chunks_exact(4)
            .map(|r| f32::from_le_bytes(r.try_into().unwrap()))
            .collect();
        assert!(rho.iter().all(|&r| r > 0.0), "{f}");
        let mean = rho.iter().sum::<f32>() / rho.len() as f32;
        assert!((950.0..1050.0).contains(&mean), "{f}: mean rho = {mean}");
    }
}
