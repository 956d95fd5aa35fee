//! Checkpoints: a run that writes a checkpoint every K steps, killed
//! with SIGKILL mid-run (every process of it), continues with `wcsph resume DIR`
//! and writes exactly the frames of the uninterrupted run, byte for byte; a
//! changed scene or a missing checkpoint is refused with a clear error.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use wcsph_tests::{root, temp_dir, wcsph_bin};

const SET: [&str; 6] = [
    "--set",
    "spacing=0.01",
    "--set",
    "output.duration=0.4",
    "--set",
    "output.fps=20",
];

fn run(scene: &Path, export: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(wcsph_bin());
    c.arg("run")
        .arg(scene)
        .args(["--renderer", "none", "--quiet", "--threads", "2"])
        .args(SET)
        .arg("--export")
        .arg(export)
        .args(extra);
    c
}

/// The frames, their index and the bodies' poses, by name.
fn frames(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            let name = p.file_name()?.to_str()?.to_string();
            (name.starts_with("fluid_") || name == "frames.csv" || name == "bodies.csv")
                .then(|| (name, std::fs::read(&p).unwrap()))
        })
        .collect();
    out.sort();
    out
}

/// Runs `scene` whole, then again with a checkpoint every `every` steps, killed
/// with SIGKILL (every process of the run) once a checkpoint after frame 2 is on
/// disk, then resumed; asserts that the resumed folder holds the uninterrupted
/// run's files byte for byte. Returns the resumed folder.
fn kill_and_resume(scene: &Path, name: &str, extra: &[&str], every: u64, files: usize) -> PathBuf {
    let dir = temp_dir(name);
    let (whole, parts) = (dir.join("whole"), dir.join("resumed"));
    let status = run(scene, &whole, extra).status().unwrap();
    assert!(status.success(), "the uninterrupted run failed: {status}");
    let expected = frames(&whole);
    assert_eq!(
        expected.len(),
        files,
        "{:?}",
        expected.iter().map(|f| &f.0).collect::<Vec<_>>()
    );

    // The same run with checkpoints, in its own process group so that the kill
    // reaches every process of it (launcher, fluid and rigid processes).
    let every = every.to_string();
    let mut child = run(scene, &parts, extra)
        .args(["--checkpoint-every", &every])
        .process_group(0)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    // Killed once a checkpoint after frame 2 is on disk, so that resuming also
    // keeps the frames written before it.
    while solver::checkpoint::State::read(&parts).map_or(true, |s| s.frame < 2) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no checkpoint appeared"
        );
        if let Some(s) = child.try_wait().unwrap() {
            panic!("the run ended ({s}) before a checkpoint after frame 2");
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    // SAFETY: kill(2) on the process group this test started.
    unsafe {
        libc::kill(-(child.id() as libc::pid_t), libc::SIGKILL);
    }
    let _ = child.wait();
    let checkpoint = solver::checkpoint::State::read(&parts).unwrap();
    println!(
        "killed after the checkpoint of step {} (t = {:.4} s, frame {})",
        checkpoint.step, checkpoint.t, checkpoint.frame
    );
    assert!(
        (2..8).contains(&checkpoint.frame),
        "the run was killed mid-way"
    );

    let out = Command::new(wcsph_bin())
        .args(["resume", "--quiet", "--threads", "1"])
        .arg(&parts)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "resume failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let resumed = frames(&parts);
    assert_eq!(
        resumed.iter().map(|f| &f.0).collect::<Vec<_>>(),
        expected.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((name, a), (_, b)) in expected.iter().zip(&resumed) {
        assert!(a == b, "{name} differs from the uninterrupted run's");
    }
    parts
}

#[test]
fn a_killed_run_resumes_to_the_frames_of_an_uninterrupted_one() {
    let scene = root().join("scenes/dam_break.toml");
    // Frames 0..8 and frames.csv.
    kill_and_resume(&scene, "checkpoint", &[], 200, 1 + 9);
}

/// With bodies the rigid process writes its world (contacts and warm starts
/// included) beside each checkpoint, and restores it on resume: the fluid frames
/// and the bodies' poses repeat the uninterrupted run's bit for bit.
#[test]
fn a_killed_run_with_floating_bodies_resumes_to_the_same_frames_and_poses() {
    let scene = root().join("scenes/floating_boxes.toml");
    let set = ["--set", "spacing=0.02"];
    // Frames 0..8, frames.csv and bodies.csv.
    let parts = kill_and_resume(&scene, "checkpoint-bodies", &set, 150, 2 + 9);
    // Only the last checkpoint's rigid snapshot is left (the resumed run's
    // checkpoints removed the older ones, and any a kill left behind).
    let last = solver::checkpoint::State::read(&parts).unwrap().step;
    let snapshots: Vec<_> = std::fs::read_dir(&parts)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with("rigid_"))
        .collect();
    assert_eq!(snapshots, [format!("rigid_{last:012}.bin")]);

    // Without its rigid snapshot a checkpoint cannot be resumed: refused before
    // any process starts, naming the file.
    std::fs::remove_file(parts.join(&snapshots[0])).unwrap();
    let out = Command::new(wcsph_bin())
        .args(["resume", "--quiet"])
        .arg(&parts)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&snapshots[0]) && err.contains("rigid world's snapshot"),
        "{err}"
    );
}

#[test]
fn resuming_refuses_a_changed_scene_and_a_folder_without_checkpoint() {
    let dir = temp_dir("checkpoint-errors");
    let out = Command::new(wcsph_bin())
        .arg("resume")
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("checkpoint.toml") && err.contains("--checkpoint-every"),
        "{err}"
    );

    // A checkpointed run of a copy of the scene, whose text then changes.
    let scene = dir.join("dam.toml");
    std::fs::copy(root().join("scenes/dam_break.toml"), &scene).unwrap();
    let export = dir.join("out");
    let status = run(&scene, &export, &["--checkpoint-every", "100000"])
        .args(["--set", "output.duration=0.05"])
        .status()
        .unwrap();
    assert!(status.success());
    std::fs::write(
        &scene,
        std::fs::read_to_string(&scene).unwrap() + "\n# edited\n",
    )
    .unwrap();
    let out = Command::new(wcsph_bin())
        .arg("resume")
        .arg(&export)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("changed since the checkpoint"), "{err}");

    // Checkpoints without an export folder have nowhere to go.
    let out = Command::new(wcsph_bin())
        .arg("run")
        .arg(&scene)
        .args(["--renderer", "none", "--quiet", "--checkpoint-every", "10"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("add --export DIR"), "{err}");
}
