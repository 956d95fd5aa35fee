//! `wcsph play DIR --headless`: draws an export folder into PNG frames and/or a
//! video, at a chosen frame rate over a chosen time span. Image k shows the
//! last exported frame at or before `from + k / fps`; `FRAMES/played.csv`
//! (`image,frame,t`) says which. A frame that cannot be read is named and
//! skipped (its image is missing; the video repeats the previous picture, so
//! its timing holds); the others are drawn.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::feed::Replay;
use crate::globals::DebugView;
use crate::gpu::Gpu;
use crate::image::{Image, Offscreen};
use crate::renderer::{FrameInput, Renderer};
use crate::video::Video;

pub struct PlayOptions {
    pub dir: PathBuf,
    /// Folder for `frame_NNNNN.png` (numbered by image) and `played.csv`.
    pub out: Option<PathBuf>,
    /// Video file (.gif, or .mp4/.webm/.mkv with ffmpeg) of the first view.
    pub video: Option<PathBuf>,
    pub size: (u32, u32),
    /// Simulated time span (default: the whole export).
    pub from: Option<f64>,
    pub to: Option<f64>,
    /// Images per simulated second (default: the export's frame rate).
    pub fps: Option<f64>,
    /// Views of each frame: `frame_N.png` for the first, `frame_N_<view>.png` for the others.
    pub views: Vec<DebugView>,
}

#[derive(Debug)]
pub struct PlayReport {
    /// Images drawn.
    pub drawn: u64,
    /// The frames that could not be read, each named once.
    pub skipped: Vec<String>,
    pub video: Option<PathBuf>,
    pub fps: f64,
    pub mean_frame: Duration,
    pub adapter: String,
}

/// The index file of a headless replay.
pub const PLAYED_FILE: &str = "played.csv";

pub fn play_headless(opts: &PlayOptions, stop: &AtomicBool) -> Result<PlayReport, String> {
    if opts.out.is_none() && opts.video.is_none() {
        return Err("nothing to write: give --out FRAMES (PNG frames) or --video FILE".into());
    }
    if let Some(v) = &opts.video {
        crate::video::check(v)?;
    }
    let replay = Replay::open(&opts.dir)?;
    for p in replay.problems() {
        eprintln!("warning: {p}; that row is ignored");
    }
    if let Some(note) = replay.incomplete() {
        eprintln!("note: {note}");
    }
    let fps = opts.fps.unwrap_or_else(|| replay.fps());
    if !(fps.is_finite() && fps > 0.0) {
        return Err(format!(
            "--fps {fps}: must be a positive number of images per second"
        ));
    }
    let first = replay.index[0].t;
    let last = replay.index[replay.len() - 1].t;
    let from = opts.from.unwrap_or(first);
    let to = opts.to.unwrap_or(last);
    if !(from.is_finite() && to.is_finite()) || to < from {
        return Err(format!(
            "--from {from} --to {to}: not a time span; the export holds t = {first} to {last} s"
        ));
    }
    if to < first || from > last {
        return Err(format!(
            "--from {from} --to {to} lies outside the export's t = {first} to {last} s"
        ));
    }
    if let Some(v) = &opts.video
        && crate::video::extension_is_gif(v)
        && fps > crate::video::GIF_MAX_FPS
    {
        eprintln!(
            "warning: GIF players show at most {} frames/s; {fps} frames/s may play slowly (try --fps 30)",
            crate::video::GIF_MAX_FPS
        );
    }
    if let Some(out) = &opts.out {
        std::fs::create_dir_all(out)
            .map_err(|e| format!("cannot create the frame folder {}: {e}", out.display()))?;
    }
    let gpu = Gpu::headless().map_err(|e| e.to_string())?;
    let mut renderer = Renderer::new(
        &gpu,
        replay.description.clone(),
        Offscreen::FORMAT,
        opts.size,
    );
    let target = Offscreen::new(&gpu, opts.size);
    let mut video = opts
        .video
        .as_deref()
        .map(|p| Video::create(p, opts.size, fps))
        .transpose()?;
    let views = if opts.views.is_empty() {
        vec![DebugView::Final]
    } else {
        opts.views.clone()
    };
    // Images at from + k / fps for every k that stays within the span (to rounding).
    let images = ((to - from) * fps + 1e-6).floor() as u64 + 1;
    let mut played = String::from("image,frame,t\n");
    let mut skipped: Vec<String> = Vec::new();
    let mut previous: Option<Image> = None;
    let (mut drawn, mut busy) = (0u64, Duration::ZERO);
    for k in 0..images {
        if stop.load(Ordering::Relaxed) {
            return Err("stopped (Ctrl-C); the frames drawn so far are complete".into());
        }
        let i = replay.at_time(from + k as f64 / fps);
        let (particles, bodies) = match replay.frame(i) {
            Ok(f) => f,
            Err(e) => {
                if !skipped.contains(&e) {
                    eprintln!("warning: {e}; skipped");
                    skipped.push(e);
                }
                if let (Some(v), Some(img)) = (video.as_mut(), previous.as_ref()) {
                    v.push(img)?;
                }
                continue;
            }
        };
        let start = Instant::now();
        let row = replay.index[i];
        renderer.update(
            &gpu,
            &FrameInput {
                particles: &particles,
                bodies: &bodies,
                t: row.t,
            },
        );
        for (n, view) in views.iter().enumerate() {
            renderer.debug = *view;
            let image = target.capture(&gpu, &renderer)?;
            if let Some(out) = &opts.out {
                let name = if n == 0 {
                    format!("frame_{k:05}.png")
                } else {
                    format!("frame_{k:05}_{}.png", view.name())
                };
                image.write_png(&out.join(name))?;
            }
            if n == 0 {
                if let Some(v) = video.as_mut() {
                    v.push(&image)?;
                }
                previous = Some(image);
            }
        }
        let _ = writeln!(played, "{k},{},{:.9}", row.frame, row.t);
        busy += start.elapsed();
        drawn += 1;
    }
    if let Some(out) = &opts.out {
        let path = out.join(PLAYED_FILE);
        let tmp = path.with_extension("csv.tmp");
        std::fs::write(&tmp, &played)
            .and_then(|()| std::fs::rename(&tmp, &path))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    let video = video.map(Video::finish).transpose()?;
    Ok(PlayReport {
        drawn,
        skipped,
        video,
        fps,
        mean_frame: busy / drawn.max(1) as u32,
        adapter: gpu.describe(),
    })
}
