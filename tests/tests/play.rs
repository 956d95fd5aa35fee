//! `wcsph play`: an export folder drawn headless gives the live renderer's
//! pictures, draws each exported frame once at the export's frame rate, names
//! and skips damaged frames, and a run makes a video of itself.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use wcsph_tests::{VirtualDisplay, have_gpu, read_png, root, temp_dir, wcsph_bin};

/// A small dam break with one floating box: 9 frames after the first, at 30
/// frames per second (0.3 s).
const SCENE: &str = r#"
name = "play test"
spacing = 0.02
[domain]
min = [-0.04, -0.04, -0.04]
max = [0.84, 1.0, 0.24]
[[fluid]]
shape = "box"
min = [0.0, 0.0, 0.0]
max = [0.3, 0.3, 0.2]
[[boundary]]
shape = "tank"
min = [0.0, 0.0, 0.0]
max = [0.8, 0.56, 0.2]
[[body]]
shape = "box"
size = [0.08, 0.06, 0.08]
density = 500.0
position = [0.5, 0.031, 0.1]
[output]
duration = 0.3
fps = 30
"#;

fn wcsph(args: &[&str]) -> Command {
    let mut c = Command::new(wcsph_bin());
    c.current_dir(root()).args(args);
    c
}

fn output(c: &mut Command) -> (Output, String) {
    let out = c.stdin(Stdio::null()).output().unwrap();
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out, text)
}

/// Runs SCENE into `dir/export` with `extra` arguments; returns the export folder.
fn export(dir: &Path, extra: &[&str]) -> PathBuf {
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let export = dir.join("export");
    let mut args = vec![
        "run",
        scene.to_str().unwrap(),
        "--quiet",
        "--export",
        export.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let (out, text) = output(&mut wcsph(&args));
    assert!(out.status.success(), "the run failed:\n{text}");
    export
}

fn play(export: &Path, out: &Path, extra: &[&str]) -> (Output, String) {
    let mut args = vec![
        "play",
        export.to_str().unwrap(),
        "--headless",
        "--out",
        out.to_str().unwrap(),
        "--size",
        "320x180",
    ];
    args.extend_from_slice(extra);
    output(&mut wcsph(&args))
}

/// (image, frame) rows of a replay's played.csv.
fn played(out: &Path) -> Vec<(u64, u64)> {
    let text = std::fs::read_to_string(out.join("played.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("image,frame,t"));
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[0].parse().unwrap(), c[1].parse().unwrap())
        })
        .collect()
}

#[test]
fn a_replayed_frame_is_the_live_renderers_picture() {
    if !have_gpu() {
        return;
    }
    let dir = temp_dir("play_same_image");
    let live = dir.join("live");
    let export = export(
        &dir,
        &[
            "--renderer",
            "headless",
            "--out",
            live.to_str().unwrap(),
            "--size",
            "320x180",
        ],
    );
    let replayed = dir.join("replayed");
    let (out, text) = play(&export, &replayed, &[]);
    assert!(out.status.success(), "{text}");
    // The live renderer draws the newest frame and may skip some: compare each it drew.
    let mut compared = 0;
    for entry in std::fs::read_dir(&live).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_str().unwrap().to_string();
        if !name.starts_with("frame_") || !name.ends_with(".png") {
            continue;
        }
        let (a, b) = (read_png(&path).1, read_png(&replayed.join(&name)).1);
        assert_eq!(a.len(), b.len(), "{name}");
        // The same particles, poses and time through the same renderer. A few
        // pixels may differ (measured: under ten, by up to 42 levels, in one
        // frame with a body in view); more than 0.1 % of them is another picture.
        let pixels = a.len() / 4;
        let differing = a
            .chunks(4)
            .zip(b.chunks(4))
            .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > 2))
            .count();
        let mean = a
            .iter()
            .zip(&b)
            .map(|(x, y)| x.abs_diff(*y) as f64)
            .sum::<f64>()
            / a.len() as f64;
        assert!(
            differing * 1000 <= pixels && mean < 0.1,
            "{name}: {differing} of {pixels} pixels differ, mean difference {mean:.3}"
        );
        compared += 1;
    }
    assert!(compared >= 3, "only {compared} live frames to compare");
}

#[test]
fn every_frame_of_an_export_is_drawn_once_at_its_frame_rate() {
    if !have_gpu() {
        return;
    }
    let dir = temp_dir("play_every_frame");
    let export = export(&dir, &["--renderer", "none"]);
    let out = dir.join("frames");
    let (status, text) = play(&export, &out, &[]);
    assert!(status.status.success(), "{text}");
    assert!(text.contains("at 30 frames/s"), "{text}");
    let rows = played(&out);
    assert_eq!(
        rows,
        (0..10).map(|k| (k, k)).collect::<Vec<_>>(),
        "image k shows frame k, once each"
    );
    for k in 0..10 {
        assert!(out.join(format!("frame_{k:05}.png")).is_file(), "image {k}");
    }
    // Half the rate over a span: every other frame, from the span's start.
    let half = dir.join("half");
    let (status, text) = play(
        &export,
        &half,
        &["--fps", "15", "--from", "0.1", "--to", "0.3"],
    );
    assert!(status.status.success(), "{text}");
    assert_eq!(played(&half), vec![(0, 3), (1, 5), (2, 7), (3, 9)]);
    // Spans and rates that draw nothing are named before anything is drawn.
    for (args, says) in [
        (&["--from", "0.3", "--to", "0.1"][..], "not a time span"),
        (
            &["--from", "5", "--to", "6"][..],
            "lies outside the export's",
        ),
        (&["--fps", "0"][..], "must be a positive number"),
    ] {
        let (status, text) = play(&export, &dir.join("bad"), args);
        assert!(!status.status.success(), "{args:?}: {text}");
        assert!(text.contains(says), "{args:?}: {text}");
    }
    // An export cut short (a run stopped early) plays, with a note saying so.
    assert!(!text.contains("stopped early"), "{text}");
    let index = export.join("frames.csv");
    let rows = std::fs::read_to_string(&index).unwrap();
    let kept: Vec<&str> = rows.lines().take(10).collect();
    std::fs::write(&index, kept.join("\n") + "\n").unwrap();
    let (status, text) = play(&export, &dir.join("short"), &[]);
    assert!(status.status.success(), "{text}");
    assert!(text.contains("lists 9 of the run's 10 frames"), "{text}");
}

#[test]
fn damaged_frames_are_named_and_the_others_drawn() {
    if !have_gpu() {
        return;
    }
    let dir = temp_dir("play_damaged");
    let export = export(&dir, &["--renderer", "none"]);
    // Frame 3 cut short; body 0's pose at frame 5 gone.
    let ply = export.join("fluid_00003.ply");
    let bytes = std::fs::read(&ply).unwrap();
    std::fs::write(&ply, &bytes[..bytes.len() - 100]).unwrap();
    let csv = export.join("bodies.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let kept: Vec<&str> = text.lines().filter(|l| !l.starts_with("5,")).collect();
    assert_eq!(kept.len(), text.lines().count() - 1);
    std::fs::write(&csv, kept.join("\n") + "\n").unwrap();
    let out = dir.join("frames");
    let video = dir.join("v.gif");
    let (status, text) = play(&export, &out, &["--video", video.to_str().unwrap()]);
    assert!(
        !status.status.success(),
        "damage must not pass silently:\n{text}"
    );
    assert!(
        text.contains("frame 3 (") && text.contains("fluid_00003.ply") && text.contains("damaged"),
        "{text}"
    );
    assert!(text.contains("no pose of body 0 at frame 5"), "{text}");
    assert!(text.contains("2 frames could not be read"), "{text}");
    let drawn: Vec<u64> = played(&out).into_iter().map(|(_, f)| f).collect();
    assert_eq!(drawn, vec![0, 1, 2, 4, 6, 7, 8, 9]);
    // The video keeps its timing: the picture before a skipped frame stands in.
    assert_eq!(gif_frames(&video), 10);
}

fn gif_frames(path: &Path) -> usize {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut d = opts
        .read_info(std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
        .unwrap();
    let mut n = 0;
    while d.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    n
}

#[test]
fn a_run_makes_a_video_of_itself() {
    if !have_gpu() {
        return;
    }
    let dir = temp_dir("play_run_video");
    let video = dir.join("run.gif");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let export = dir.join("export");
    let (out, text) = output(&mut wcsph(&[
        "run",
        scene.to_str().unwrap(),
        "--renderer",
        "none",
        "--export",
        export.to_str().unwrap(),
        "--video",
        video.to_str().unwrap(),
        "--size",
        "160x90",
    ]));
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains(&format!("video of the run: {}", video.display())),
        "{text}"
    );
    // 30 frames/s as exported (at most 30): all ten frames.
    assert_eq!(gif_frames(&video), 10);
    assert!(export.join("description.toml").is_file());
}

#[test]
fn an_export_plays_in_a_window_under_a_virtual_display() {
    if !have_gpu() {
        return;
    }
    let Some(x) = VirtualDisplay::start() else {
        return;
    };
    let dir = temp_dir("play_window");
    let export = export(&dir, &["--renderer", "none"]);
    let (out, text) = output(
        wcsph(&[
            "play",
            export.to_str().unwrap(),
            "--size",
            "320x240",
            "--frames",
            "5",
            "--loop",
        ])
        .env("DISPLAY", x.display()),
    );
    assert!(out.status.success(), "{text}");
    assert!(text.contains("window closed after 5 frames"), "{text}");
}

#[test]
fn play_names_what_is_missing() {
    let dir = temp_dir("play_errors");
    // No display and no output: the fix is named.
    let (out, text) = output(
        wcsph(&["play", dir.to_str().unwrap()])
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY"),
    );
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(text.contains("--headless"), "{text}");
    // Not an export folder.
    let (out, text) = output(&mut wcsph(&[
        "play",
        dir.join("nothing").to_str().unwrap(),
        "--headless",
        "--out",
        dir.join("f").to_str().unwrap(),
    ]));
    assert!(!out.status.success());
    assert!(text.contains("is not a folder"), "{text}");
    // An export folder without its description (written before it existed).
    let (out, text) = output(&mut wcsph(&[
        "play",
        dir.to_str().unwrap(),
        "--headless",
        "--out",
        dir.join("f").to_str().unwrap(),
    ]));
    assert!(!out.status.success());
    assert!(
        text.contains("description.toml") && text.contains("--export"),
        "{text}"
    );
    // A video format that needs a program that is not there, or none at all.
    let (out, text) = output(&mut wcsph(&[
        "play",
        dir.to_str().unwrap(),
        "--video",
        dir.join("v.avi").to_str().unwrap(),
    ]));
    assert!(!out.status.success());
    assert!(text.contains("unknown video format"), "{text}");
    // A run's video is played from its export: without one, the fix is named
    // before the run starts.
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let (out, text) = output(&mut wcsph(&[
        "run",
        scene.to_str().unwrap(),
        "--video",
        dir.join("v.gif").to_str().unwrap(),
    ]));
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(text.contains("add --export DIR"), "{text}");
}
