//! Frame-time benchmark: one frame of given particles drawn repeatedly, each
//! pass submitted and waited for on its own, so that the time of each pass is
//! its execution time (on lavapipe, CPU time).

use std::time::Duration;

use common::messages::FluidParticle;
use common::view::SceneDescription;

use crate::gpu::Gpu;
use crate::image::Offscreen;
use crate::renderer::{FrameInput, Pass, Renderer};

pub struct FrameTimes {
    pub adapter: String,
    /// Median time of each pass over the repeats.
    pub passes: Vec<(Pass, Duration)>,
    /// Median time of a whole frame (all passes in one submission).
    pub total: Duration,
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

pub fn frame_times(
    desc: SceneDescription,
    particles: &[FluidParticle],
    size: (u32, u32),
    repeats: usize,
) -> Result<FrameTimes, String> {
    let gpu = Gpu::headless().map_err(|e| e.to_string())?;
    let renderer = {
        let mut r = Renderer::new(&gpu, desc, Offscreen::FORMAT, size);
        r.update(
            &gpu,
            &FrameInput {
                particles,
                bodies: &[],
                t: 0.0,
            },
        );
        r
    };
    let target = Offscreen::new(&gpu, size);
    // Warm-up: pipelines are compiled on first use.
    renderer.render(&gpu, target.view());
    gpu.wait();
    let repeats = repeats.max(1);
    let mut per_pass: Vec<Vec<Duration>> = vec![Vec::new(); renderer.passes().len()];
    let mut totals = Vec::new();
    for _ in 0..repeats {
        for (k, (_, d)) in renderer
            .render_timed(&gpu, target.view())
            .into_iter()
            .enumerate()
        {
            per_pass[k].push(d);
        }
        let start = std::time::Instant::now();
        renderer.render(&gpu, target.view());
        gpu.wait();
        totals.push(start.elapsed());
    }
    Ok(FrameTimes {
        adapter: gpu.describe(),
        passes: renderer
            .passes()
            .into_iter()
            .zip(per_pass)
            .map(|(p, d)| (p, median(d)))
            .collect(),
        total: median(totals),
    })
}
