//! Headless front end: renders each new frame of a run into `DIR/frame_NNNNN.png`
//! (numbered by the solver's output frame, so skipped frames show as gaps) until
//! N frames are written, the run ends, or it is stopped.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use common::services::ServicePrefix;

use crate::feed::Live;
use crate::globals::DebugView;
use crate::gpu::Gpu;
use crate::image::Offscreen;
use crate::renderer::{FrameInput, Renderer};

pub struct HeadlessOptions {
    pub out: PathBuf,
    pub size: (u32, u32),
    /// Stop after this many frames (default: all the run sends).
    pub frames: Option<u64>,
    /// Views drawn of each frame: `frame_N.png` for the first, `frame_N_<view>.png`
    /// for the others.
    pub views: Vec<DebugView>,
    /// How long to wait for the run to start.
    pub connect_timeout: Duration,
}

/// What a headless renderer did.
#[derive(Debug)]
pub struct HeadlessReport {
    pub written: u64,
    pub mean_frame: Duration,
    pub adapter: String,
}

pub fn run_headless(
    prefix: &ServicePrefix,
    opts: &HeadlessOptions,
    stop: &AtomicBool,
) -> Result<HeadlessReport, String> {
    // An unwritable folder is reported before any frame is drawn.
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| format!("cannot create the frame folder {}: {e}", opts.out.display()))?;
    let gpu = Gpu::headless().map_err(|e| e.to_string())?;
    let mut feed = Live::connect(prefix, opts.connect_timeout, stop)?;
    let mut renderer = Renderer::new(&gpu, feed.description.clone(), Offscreen::FORMAT, opts.size);
    let views = if opts.views.is_empty() {
        vec![DebugView::Final]
    } else {
        opts.views.clone()
    };
    let target = Offscreen::new(&gpu, opts.size);
    let mut written = 0u64;
    let mut last = None;
    let mut busy = Duration::ZERO;
    loop {
        if opts.frames.is_some_and(|n| written >= n) || stop.load(Ordering::Relaxed) {
            break;
        }
        if !feed.poll()? {
            if feed.run_ended() {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
            continue;
        }
        let start = Instant::now();
        renderer.update(
            &gpu,
            &FrameInput {
                particles: &feed.particles,
                bodies: &feed.bodies,
                t: feed.frame.map(|h| h.t).unwrap_or(0.0),
            },
        );
        let frame = feed.frame.map(|h| h.frame).unwrap_or(written);
        for (k, view) in views.iter().enumerate() {
            renderer.debug = *view;
            let image = target.capture(&gpu, &renderer)?;
            let name = if k == 0 {
                format!("frame_{frame:05}.png")
            } else {
                format!("frame_{frame:05}_{}.png", view.name())
            };
            image.write_png(&opts.out.join(name))?;
        }
        busy += start.elapsed();
        // The poses of a frame may come after it: it is drawn again, not counted again.
        if last != Some(frame) {
            written += 1;
            last = Some(frame);
        }
    }
    Ok(HeadlessReport {
        written,
        mean_frame: busy / written.max(1) as u32,
        adapter: gpu.describe(),
    })
}
