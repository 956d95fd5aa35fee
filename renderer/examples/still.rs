//! Renders a scene's initial fluid blocks (on their lattice, at rest) to a PNG:
//! `cargo run --release -p wcsph-renderer --example still -- SCENE OUT.png [VIEW]`.

use std::path::Path;

use common::messages::{BodyState, FluidParticle};
use common::scene::{FluidBlock, load_scene};
use wcsph_renderer::{DebugView, FrameInput, Gpu, Offscreen, Renderer};

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let scene = load_scene(Path::new(&args[1]), &[]).map_err(|e| e.to_string())?;
    let desc = common::view::describe(&scene)?;
    let h = scene.spacing;
    let mut particles = Vec::new();
    for b in &scene.fluid {
        let (lo, hi) = b.bounds();
        let n = |a: usize| ((hi[a] - lo[a]) / h).round() as usize;
        for i in 0..n(0) {
            for j in 0..n(1) {
                for k in 0..n(2) {
                    let x = [
                        lo[0] + (i as f64 + 0.5) * h,
                        lo[1] + (j as f64 + 0.5) * h,
                        lo[2] + (k as f64 + 0.5) * h,
                    ];
                    if let FluidBlock::Sphere { center, radius, .. } = b {
                        let d2: f64 = (0..3).map(|a| (x[a] - center[a]).powi(2)).sum();
                        if d2 > radius * radius {
                            continue;
                        }
                    }
                    particles.push(FluidParticle {
                        x: x.map(|c| c as f32),
                        ..Default::default()
                    });
                }
            }
        }
    }
    let bodies: Vec<BodyState> = scene
        .body
        .iter()
        .map(|b| {
            let r = b.rotation.map(|d| (d as f32).to_radians());
            let q = glam::Quat::from_euler(glam::EulerRot::ZYX, r[2], r[1], r[0]);
            BodyState {
                position: b.position.map(|c| c as f32),
                rotation: q.to_array(),
                ..Default::default()
            }
        })
        .collect();
    let gpu = Gpu::headless().map_err(|e| e.to_string())?;
    eprintln!("adapter: {}", gpu.describe());
    let size = (1280, 720);
    let mut r = Renderer::new(&gpu, desc, Offscreen::FORMAT, size);
    if let Some(v) = args.get(3) {
        r.debug = DebugView::parse(v)?;
    }
    r.update(
        &gpu,
        &FrameInput {
            particles: &particles,
            bodies: &bodies,
            t: 0.0,
        },
    );
    let off = Offscreen::new(&gpu, size);
    let t = std::time::Instant::now();
    let img = off.capture(&gpu, &r)?;
    eprintln!("{} particles, frame {:?}", particles.len(), t.elapsed());
    let times = r.render_timed(&gpu, off.view());
    for (p, d) in times {
        eprintln!("  {:16} {:?}", p.name(), d);
    }
    img.write_png(Path::new(&args[2]))
}
