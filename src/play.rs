//! `wcsph play DIR`: a finished run's export folder, in a window at real time
//! or headless into PNG frames and a video; and the video a run makes of
//! itself when it has finished (`wcsph run --video FILE`).

use std::path::Path;
use std::process::{Command, ExitCode};

use crate::cli::PlayArgs;
use crate::roles::{EXIT_BAD_INPUT, EXIT_INTERRUPTED, stop_on_ctrl_c, views_of};

/// The size of the images `wcsph play` draws when --size is not given.
pub const PLAY_SIZE: (u32, u32) = (1280, 720);
/// The size and highest frame rate of the video a run makes of itself.
pub const RUN_VIDEO_SIZE: (u32, u32) = (640, 360);
pub const RUN_VIDEO_MAX_FPS: f64 = 30.0;

pub fn play(args: PlayArgs) -> ExitCode {
    let views = views_of(&args.view);
    let headless = args.headless || args.video.is_some() || args.view.out.is_some();
    if !headless && !crate::supervise::display_exists() {
        eprintln!(
            "error: no display to open a window on (DISPLAY and WAYLAND_DISPLAY are unset): \
             draw headless instead, e.g. `wcsph play {} --headless --video out.gif` (or --out FRAMES)",
            args.dir.display()
        );
        return ExitCode::from(EXIT_BAD_INPUT);
    }
    for (v, what) in [
        (args.from, "--from"),
        (args.to, "--to"),
        (args.fps, "--fps"),
    ] {
        if v.is_some_and(|v| !v.is_finite()) {
            eprintln!("error: {what}: not a number");
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    }
    if !(args.speed.is_finite() && args.speed > 0.0) {
        eprintln!("error: --speed {}: must be a positive number", args.speed);
        return ExitCode::from(EXIT_BAD_INPUT);
    }
    let stop = stop_on_ctrl_c();
    let size = args.view.size.unwrap_or(PLAY_SIZE);
    if !headless {
        let opts = renderer::window::WindowOptions {
            size,
            frames: args.view.frames,
            view: views.first().copied().unwrap_or_default(),
            connect_timeout: std::time::Duration::ZERO,
        };
        return match renderer::window::play_window(
            &args.dir,
            &opts,
            args.looping,
            args.speed,
            &stop,
        ) {
            Ok(n) => {
                println!("play: window closed after {n} frames");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        };
    }
    let opts = renderer::play::PlayOptions {
        dir: args.dir.clone(),
        out: args.view.out.clone(),
        video: args.video.clone(),
        size,
        from: args.from,
        to: args.to,
        fps: args.fps,
        views,
    };
    match renderer::play::play_headless(&opts, &stop) {
        Ok(r) => {
            let into = [
                opts.out
                    .as_ref()
                    .map(|o| format!("PNG frames in {}", o.display())),
                r.video
                    .as_ref()
                    .map(|v| format!("the video {}", v.display())),
            ]
            .into_iter()
            .flatten()
            .collect::<Vec<_>>()
            .join(" and ");
            println!(
                "play: {} images of {}x{} at {} frames/s into {into} ({:.1} ms per image on {})",
                r.drawn,
                size.0,
                size.1,
                r.fps,
                r.mean_frame.as_secs_f64() * 1e3,
                r.adapter
            );
            if r.skipped.is_empty() {
                ExitCode::SUCCESS
            } else {
                eprintln!(
                    "error: {} frames could not be read and were skipped (the others are drawn):\n  {}",
                    r.skipped.len(),
                    r.skipped.join("\n  ")
                );
                ExitCode::FAILURE
            }
        }
        Err(e) if stop.load(std::sync::atomic::Ordering::Relaxed) => {
            eprintln!("{e}");
            ExitCode::from(EXIT_INTERRUPTED)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// After a run: plays its export `dir` into `video` (and the same images into
/// the PNG folder `frames`, when given) in a process of its own (a renderer
/// that fails cannot take the run's result with it). Returns whether the video
/// was written.
pub fn video_of_run(
    dir: &Path,
    video: &Path,
    frames: Option<&Path>,
    size: Option<(u32, u32)>,
    scene_fps: f64,
    quiet: bool,
) -> bool {
    let (w, h) = size.unwrap_or(RUN_VIDEO_SIZE);
    let fps = scene_fps.min(RUN_VIDEO_MAX_FPS);
    if !quiet {
        eprintln!("making the video {} of the run ...", video.display());
    }
    let status = std::env::current_exe().and_then(|exe| {
        let mut c = Command::new(exe);
        c.arg("play")
            .arg(dir)
            .arg("--headless")
            .arg("--video")
            .arg(video)
            .args(["--size", &format!("{w}x{h}"), "--fps", &format!("{fps}")]);
        if let Some(f) = frames {
            c.arg("--out").arg(f);
        }
        if quiet {
            c.stdout(std::process::Stdio::null());
        }
        c.status()
    });
    match status {
        Ok(s) if s.success() => {
            if let Some(f) = frames {
                println!("frames of the run: {}", f.display());
            }
            println!("video of the run: {}", video.display());
            true
        }
        Ok(s) => {
            eprintln!(
                "warning: the video {} could not be made ({s}); the run's frames are in {}: \
                 `wcsph play {}` shows them",
                video.display(),
                dir.display(),
                dir.display()
            );
            false
        }
        Err(e) => {
            eprintln!("warning: cannot start the video's renderer: {e}");
            false
        }
    }
}
