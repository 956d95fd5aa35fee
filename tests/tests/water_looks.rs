//! How the water looks, asserted on the normals view of a simulated state
//! (lavapipe in CI): still water renders flat, seen from high and at a grazing
//! angle (where rows of particles used to read as ridges). Spray and foam: the
//! solver's density tells a lone particle from the water's surface at the
//! renderer's threshold.

use glam::{Mat3, Mat4, Vec3, Vec4Swizzles};

use common::messages::FluidParticle;
use common::view::SceneDescription;
use renderer::{DIFFUSE_DENSITY, DebugView, FrameInput, Gpu, Image, Offscreen, Renderer};
use solver::simulation::Simulation;
use wcsph_tests::{run_frames, scene};

const SIZE: (u32, u32) = (960, 540);

fn gpu() -> Option<Gpu> {
    match Gpu::headless() {
        Ok(g) => Some(g),
        Err(e) if std::env::var("CI").as_deref() != Ok("true") => {
            eprintln!("skipped: {e}");
            None
        }
        Err(e) => panic!("CI needs a GPU adapter: {e}"),
    }
}

fn particles(sim: &Simulation) -> Vec<FluidParticle> {
    let mut out = Vec::new();
    sim.write_particles(&mut out);
    out
}

/// The normals view of a frame, decoded.
struct Normals {
    img: Image,
    view: Mat4,
    view_proj: Mat4,
}

impl Normals {
    fn render(
        gpu: &Gpu,
        mut desc: SceneDescription,
        eye: Vec3,
        target: Vec3,
        particles: &[FluidParticle],
        name: &str,
    ) -> Self {
        desc.camera.eye = eye.to_array();
        desc.camera.target = target.to_array();
        let mut renderer = Renderer::new(gpu, desc, Offscreen::FORMAT, SIZE);
        renderer.debug = DebugView::Normals;
        renderer.update(
            gpu,
            &FrameInput {
                particles,
                bodies: &[],
                t: 0.0,
            },
        );
        let img = Offscreen::new(gpu, SIZE).capture(gpu, &renderer).unwrap();
        if let Ok(dir) = std::env::var("WCSPH_TEST_IMAGES") {
            img.write_png(&std::path::Path::new(&dir).join(format!("{name}.png")))
                .unwrap();
        }
        let c = &renderer.camera;
        Self {
            img,
            view: c.view(),
            view_proj: c.proj(SIZE.0 as f32 / SIZE.1 as f32) * c.view(),
        }
    }

    /// The world-space normal drawn at a pixel, or None where no water is drawn
    /// (the view writes black there; the view encodes n_eye * 0.5 + 0.5, sRGB).
    fn world_normal(&self, x: u32, y: u32) -> Option<Vec3> {
        let p = self.img.pixel(x, y);
        if p[0] == 0 && p[1] == 0 && p[2] == 0 {
            return None;
        }
        let lin = |c: u8| {
            let c = c as f32 / 255.0;
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        let n_eye = Vec3::new(lin(p[0]), lin(p[1]), lin(p[2])) * 2.0 - 1.0;
        Some((Mat3::from_mat4(self.view).transpose() * n_eye).normalize_or_zero())
    }

    /// The pixel a world point projects to.
    fn project(&self, p: Vec3) -> (f32, f32) {
        let clip = self.view_proj * p.extend(1.0);
        let ndc = clip.xyz() / clip.w;
        (
            (ndc.x * 0.5 + 0.5) * SIZE.0 as f32,
            (0.5 - ndc.y * 0.5) * SIZE.1 as f32,
        )
    }
}

/// Whether pixel centre `q` lies inside the convex polygon `poly` (either winding).
fn inside(poly: &[(f32, f32)], q: (f32, f32)) -> bool {
    let mut sign = 0.0f32;
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        let cross = (b.0 - a.0) * (q.1 - a.1) - (b.1 - a.1) * (q.0 - a.0);
        if cross * sign < 0.0 {
            return false;
        }
        if cross != 0.0 {
            sign = cross.signum();
        }
    }
    true
}

/// Tank footprint edge, m (scenes/hydrostatic.toml: the tank spans 0 to 0.2 in x and z).
const TANK: f32 = 0.2;

/// Still water within this of vertical...
const FLAT_DEGREES: f32 = 5.0;
/// ...on at least this share of the surface's pixels.
const FLAT_SHARE: f64 = 0.95;

/// The surface's pixels are those inside the tank's footprint at the surface's
/// height, less a margin along its outline: the tank's near walls are not
/// drawn, so the surface meets the water's own sides there, an edge that a
/// screen-space filter rounds over its radius in pixels (3 particle radii at
/// the surface's depth, however foreshortened the surface is). The margin is
/// one spacing on the surface plus that radius on the screen.
fn surface_pixels(view: &Normals, surface: f32, dx: f32, filter_px: f32) -> Vec<(u32, u32)> {
    let (lo, hi) = (dx, TANK - dx);
    let poly: Vec<(f32, f32)> = [(lo, lo), (hi, lo), (hi, hi), (lo, hi)]
        .iter()
        .map(|&(x, z)| view.project(Vec3::new(x, surface, z)))
        .collect();
    let mut out = Vec::new();
    for y in 0..SIZE.1 {
        for x in 0..SIZE.0 {
            let q = (x as f32 + 0.5, y as f32 + 0.5);
            if inside(&poly, q) && distance_to_outline(&poly, q) >= filter_px {
                out.push((x, y));
            }
        }
    }
    out
}

fn distance_to_outline(poly: &[(f32, f32)], q: (f32, f32)) -> f32 {
    (0..poly.len())
        .map(|k| {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            let (ab, aq) = ((b.0 - a.0, b.1 - a.1), (q.0 - a.0, q.1 - a.1));
            let t = ((aq.0 * ab.0 + aq.1 * ab.1) / (ab.0 * ab.0 + ab.1 * ab.1)).clamp(0.0, 1.0);
            let (px, py) = (a.0 + t * ab.0 - q.0, a.1 + t * ab.1 - q.1);
            (px * px + py * py).sqrt()
        })
        .fold(f32::MAX, f32::min)
}

#[test]
fn a_settled_tank_renders_flat_from_20_and_60_degrees() {
    let Some(gpu) = gpu() else { return };
    // The shipped hydrostatic tank (0.2 m of still liquid at spacing 0.01),
    // settled for a second.
    let scene = scene("hydrostatic", &["output.duration=1.0"]);
    let mut sim = Simulation::new(&scene).unwrap();
    run_frames(&mut sim, 10.0, scene.output.duration, |_| {});
    let frame = particles(&sim);
    let dx = scene.spacing as f32;
    let top = frame.iter().map(|p| p.x[1]).fold(f32::MIN, f32::max);
    let surface = top + common::view::DRAW_RADIUS * dx;
    let desc = common::view::describe(&scene).unwrap();
    let target = Vec3::new(0.5 * TANK, surface, 0.5 * TANK);
    let mut shares = Vec::new();
    for elevation in [20.0f32, 60.0] {
        let e = elevation.to_radians();
        let distance = 0.55;
        let eye = target + distance * Vec3::new(0.6 * e.cos(), e.sin(), 0.8 * e.cos());
        let name = format!("settled_tank_{elevation:.0}deg");
        let view = Normals::render(&gpu, desc.clone(), eye, target, &frame, &name);
        // The smoothing radius in pixels at the surface's centre (shaders/smooth.wgsl).
        let px_per_m = SIZE.1 as f32 * 0.5 / (0.5 * desc.camera.fov.to_radians()).tan() / distance;
        let filter_px = desc.water.smoothing * desc.particle_radius * px_per_m;
        let (mut flat, mut water, mut worst) = (0usize, 0usize, 0.0f32);
        for (x, y) in surface_pixels(&view, surface, dx, filter_px) {
            let Some(n) = view.world_normal(x, y) else {
                continue;
            };
            water += 1;
            let angle = n.y.clamp(-1.0, 1.0).acos().to_degrees();
            worst = worst.max(angle);
            if angle <= FLAT_DEGREES {
                flat += 1;
            }
        }
        let share = flat as f64 / water.max(1) as f64;
        println!(
            "{elevation} degrees above the surface: {water} surface pixels, {:.2} % within \
             {FLAT_DEGREES} degrees of vertical, the worst {worst:.1} degrees",
            100.0 * share
        );
        shares.push((elevation, water, share));
    }
    for (elevation, water, share) in shares {
        assert!(
            water > 2_000,
            "{elevation} degrees: only {water} water pixels on the surface"
        );
        assert!(
            share >= FLAT_SHARE,
            "{elevation} degrees: {:.2} % of the surface's pixels within {FLAT_DEGREES} degrees \
             of vertical, under {:.0} %",
            100.0 * share,
            100.0 * FLAT_SHARE
        );
    }
}

#[test]
fn the_solvers_density_tells_a_lone_particle_from_the_surface() {
    // The renderer draws a particle as spray or foam where its density is below
    // DIFFUSE_DENSITY rho0. At rest, the whole top layer of a tank (the
    // water's surface) must read above it, a particle alone in the air below it.
    let scene = scene("hydrostatic", &["spacing=0.02", "output.duration=0.2"]);
    let mut sim = Simulation::new(&scene).unwrap();
    run_frames(&mut sim, 10.0, scene.output.duration, |_| {});
    let rho0 = scene.physics.rest_density as f32;
    let frame = particles(&sim);
    let top = frame.iter().map(|p| p.x[1]).fold(f32::MIN, f32::max);
    let dx = scene.spacing as f32;
    let surface: Vec<f32> = frame
        .iter()
        .filter(|p| p.x[1] > top - 0.5 * dx)
        .map(|p| p.rho / rho0)
        .collect();
    let lowest = surface.iter().copied().fold(f32::MAX, f32::min);
    println!(
        "top layer: {} particles, lowest density {lowest:.3} rho0",
        surface.len()
    );
    assert!(surface.len() >= 50, "{} in the top layer", surface.len());
    assert!(
        lowest > DIFFUSE_DENSITY,
        "a particle of the still surface reads {lowest:.3} rho0, under the spray threshold \
         {DIFFUSE_DENSITY}"
    );

    // One particle of the top layer lifted into the air above the tank's middle,
    // more than a support radius from the water and the walls; its density is
    // summed at the next step.
    let i = (0..sim.fluid.len())
        .max_by(|&a, &b| sim.fluid.x[a].y.total_cmp(&sim.fluid.x[b].y))
        .unwrap();
    sim.fluid.x[i] = Vec3::new(0.1, 0.27, 0.1);
    sim.fluid.v[i] = Vec3::ZERO;
    sim.step(1e-5).unwrap();
    // The solver may reorder its particles: the lone one is the highest.
    let alone = particles(&sim)
        .iter()
        .max_by(|a, b| a.x[1].total_cmp(&b.x[1]))
        .unwrap()
        .rho
        / rho0;
    println!("a lone particle: {alone:.3} rho0");
    assert!(
        alone < DIFFUSE_DENSITY,
        "a lone particle reads {alone:.3} rho0, over the spray threshold {DIFFUSE_DENSITY}"
    );
}
