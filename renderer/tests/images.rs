//! The renderer's effects, asserted on rendered images (lavapipe in CI): coverage,
//! Beer-Lambert transmission, soft shadows, Fresnel reflection, and passes that a
//! scene switches off are not run.

use glam::{Vec3, Vec4Swizzles};

use common::messages::FluidParticle;
use common::view::{Camera, DRAW_RADIUS, Light, Mesh, SceneDescription, Sky, Water};
use wcsph_renderer::{FrameInput, Gpu, Image, Offscreen, Pass, RenderOptions, Renderer};

/// The device, or None (with the package to install) outside CI.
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

fn another_gpu() -> Gpu {
    Gpu::headless().expect("a second device where the first opened")
}

const SPACING: f32 = 0.02;

/// A scene of half-width `w` m: a ground square at y = 0, the sky, a camera.
fn description(eye: [f32; 3], target: [f32; 3], w: f32) -> SceneDescription {
    let mut ground = Mesh::new("ground", [0.8, 0.8, 0.8]);
    let s = 3.0 * w;
    ground.quad(
        [[-s, 0.0, -s], [-s, 0.0, s], [s, 0.0, s], [s, 0.0, -s]],
        [0.0, 1.0, 0.0],
    );
    SceneDescription {
        version: common::view::DESCRIPTION_VERSION,
        name: "test".into(),
        domain_min: [-w, 0.0, -w],
        domain_max: [w, 2.0 * w, w],
        spacing: SPACING,
        fps: 30.0,
        duration: 1.0,
        frames: 31,
        particle_radius: DRAW_RADIUS * SPACING,
        rest_density: 1000.0,
        camera: Camera {
            eye,
            target,
            fov: 40.0,
        },
        light: Light {
            direction: [0.0, -1.0, 0.0],
            colour: [1.0; 3],
            ambient: 0.3,
        },
        water: Water {
            colour: [0.02, 0.18, 0.35],
            absorption: [6.0, 2.2, 1.2],
            f0: 0.02,
            shininess: 120.0,
            smoothing: 3.0,
            thickness: true,
        },
        sky: Sky {
            zenith: [0.3, 0.5, 0.85],
            horizon: [0.85, 0.9, 0.95],
        },
        shadows: false,
        shadow_softness: 2.5,
        statics: vec![ground],
        moving: Vec::new(),
        bodies: Vec::new(),
    }
}

/// Particles on the spacing's lattice filling [lo, hi].
fn block(lo: [f32; 3], hi: [f32; 3]) -> Vec<FluidParticle> {
    let n = |a: usize| ((hi[a] - lo[a]) / SPACING).round() as usize;
    let mut out = Vec::new();
    for i in 0..n(0) {
        for j in 0..n(1) {
            for k in 0..n(2) {
                let at = |a: usize, c: usize| lo[a] + (c as f32 + 0.5) * SPACING;
                out.push(FluidParticle {
                    x: [at(0, i), at(1, j), at(2, k)],
                    rho: 1000.0,
                    ..Default::default()
                });
            }
        }
    }
    out
}

struct Shot {
    gpu: Gpu,
    renderer: Renderer,
    target: Offscreen,
}

impl Shot {
    fn new(gpu: Gpu, desc: SceneDescription, size: (u32, u32)) -> Self {
        let renderer = Renderer::new(&gpu, desc, Offscreen::FORMAT, size);
        let target = Offscreen::new(&gpu, size);
        Self {
            gpu,
            renderer,
            target,
        }
    }

    fn render(&mut self, particles: &[FluidParticle]) -> Image {
        self.renderer.update(
            &self.gpu,
            &FrameInput {
                particles,
                bodies: &[],
                t: 0.0,
            },
        );
        let img = self.target.capture(&self.gpu, &self.renderer).unwrap();
        if let Ok(dir) = std::env::var("WCSPH_TEST_IMAGES") {
            let n = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap()
                .as_nanos();
            img.write_png(&std::path::Path::new(&dir).join(format!("{n}.png")))
                .unwrap();
        }
        img
    }

    /// The pixel a world point projects to, if on screen.
    fn project(&self, p: Vec3) -> Option<(u32, u32)> {
        let (w, h) = self.renderer.size();
        let c = &self.renderer.camera;
        let clip = c.proj(w as f32 / h as f32) * c.view() * p.extend(1.0);
        let ndc = clip.xyz() / clip.w;
        let x = ((ndc.x * 0.5 + 0.5) * w as f32) as i64;
        let y = ((0.5 - ndc.y * 0.5) * h as f32) as i64;
        (x >= 0 && y >= 0 && x < w as i64 && y < h as i64).then_some((x as u32, y as u32))
    }
}

fn diff(a: &Image, b: &Image, x: u32, y: u32) -> u32 {
    let (p, q) = (a.pixel(x, y), b.pixel(x, y));
    (0..3)
        .map(|c| (p[c] as i32 - q[c] as i32).unsigned_abs())
        .sum()
}

/// Mean of the sRGB channels over a square of pixels around a point.
fn mean_rgb(img: &Image, (x, y): (u32, u32), r: u32) -> [f32; 3] {
    let mut sum = [0.0; 3];
    let mut n = 0.0;
    for yy in y - r..=y + r {
        for xx in x - r..=x + r {
            let p = img.pixel(xx, yy);
            for c in 0..3 {
                sum[c] += p[c] as f32;
            }
            n += 1.0;
        }
    }
    sum.map(|s| s / n)
}

#[test]
fn water_covers_the_pixels_particles_project_to_and_nothing_else() {
    let Some(gpu) = gpu() else { return };
    let desc = description([0.3, 0.5, 1.2], [0.0, 0.15, 0.0], 0.4);
    let mut shot = Shot::new(gpu, desc, (320, 180));
    let empty = shot.render(&[]);
    let particles = block([-0.1, 0.1, -0.1], [0.1, 0.2, 0.1]);
    // Every particle's centre pixel shows water: in the normals view, which
    // is black where none is drawn (in the final image a mirror-flat top can
    // reflect a sky as bright as the ground behind it).
    shot.renderer.debug = wcsph_renderer::DebugView::Normals;
    let normals = shot.render(&particles);
    shot.renderer.debug = wcsph_renderer::DebugView::Final;
    for p in &particles {
        let (x, y) = shot.project(Vec3::from(p.x)).expect("on screen");
        let n = normals.pixel(x, y);
        assert!(
            n[0] > 0 || n[1] > 0 || n[2] > 0,
            "no water drawn at pixel ({x}, {y})"
        );
    }
    let water = shot.render(&particles);
    // Beyond the block's projected bounds (grown by the drawn radius, and two
    // pixels for rounding), the image is the background (shadows are off).
    let mut lo = (u32::MAX, u32::MAX);
    let mut hi = (0, 0);
    for corner in 0..8 {
        let pick = |bit: u32, a: f32, b: f32| if corner & bit == 0 { a } else { b };
        let c = Vec3::new(
            pick(1, -0.115, 0.115),
            pick(2, 0.085, 0.215),
            pick(4, -0.115, 0.115),
        );
        let (x, y) = shot.project(c).unwrap();
        lo = (lo.0.min(x), lo.1.min(y));
        hi = (hi.0.max(x), hi.1.max(y));
    }
    let (w, h) = shot.renderer.size();
    let mut changed_outside = 0;
    for y in 0..h {
        for x in 0..w {
            let inside = x + 2 >= lo.0 && x <= hi.0 + 2 && y + 2 >= lo.1 && y <= hi.1 + 2;
            if !inside && diff(&water, &empty, x, y) > 3 {
                changed_outside += 1;
            }
        }
    }
    assert_eq!(
        changed_outside, 0,
        "pixels away from every particle changed"
    );
}

#[test]
fn thicker_water_transmits_less_of_the_background() {
    let Some(gpu) = gpu() else { return };
    // Looking along -z at two slabs, 2 and 12 particles deep, in front of a white wall.
    let mut desc = description([0.0, 0.2, 1.0], [0.0, 0.2, 0.0], 0.4);
    let mut wall = Mesh::new("wall", [1.0, 1.0, 1.0]);
    wall.quad(
        [
            [-1.0, 0.0, -0.4],
            [1.0, 0.0, -0.4],
            [1.0, 1.0, -0.4],
            [-1.0, 1.0, -0.4],
        ],
        [0.0, 0.0, 1.0],
    );
    desc.statics.push(wall);
    let mut shot = Shot::new(gpu, desc, (320, 180));
    let empty = shot.render(&[]);
    let mut particles = block([-0.2, 0.1, -0.02], [-0.04, 0.3, 0.02]);
    particles.extend(block([0.04, 0.1, -0.12], [0.2, 0.3, 0.12]));
    let water = shot.render(&particles);
    let thin_px = shot.project(Vec3::new(-0.12, 0.2, 0.02)).unwrap();
    let thick_px = shot.project(Vec3::new(0.12, 0.2, 0.12)).unwrap();
    let background = mean_rgb(&empty, thin_px, 3);
    let thin = mean_rgb(&water, thin_px, 3);
    let thick = mean_rgb(&water, thick_px, 3);
    // Red is absorbed most (6/m against 1.2/m for blue): the thicker slab keeps
    // less of the white wall's red, and keeps less red than blue.
    assert!(
        thin[0] < background[0] - 5.0,
        "thin {thin:?} against {background:?}"
    );
    assert!(
        thick[0] < thin[0] - 10.0,
        "thick {thick:?} against thin {thin:?}"
    );
    assert!(
        thick[0] < thick[2],
        "red not absorbed more than blue: {thick:?}"
    );
}

/// Floor luminance under a floating slab, on the lit floor, and sampled every
/// 0.5 mm across the shadow's edge.
fn shadow_profile(gpu: Gpu, softness: f32) -> (f32, f32, Vec<f32>) {
    let mut desc = description([0.0, 0.25, 0.8], [0.0, 0.0, 0.0], 0.3);
    desc.shadows = true;
    desc.shadow_softness = softness;
    let mut shot = Shot::new(gpu, desc, (640, 360));
    // A slab floating 0.2 m over the floor, lit from straight above.
    let img = shot.render(&block([-0.1, 0.2, -0.1], [0.1, 0.24, 0.1]));
    let lum = |p: Vec3| {
        let (x, y) = shot.project(p).unwrap();
        img.luminance(x, y)
    };
    let under = lum(Vec3::new(0.0, 0.0, 0.0));
    let lit = lum(Vec3::new(0.2, 0.0, 0.0));
    let mut profile = Vec::new();
    let mut last = None;
    for i in 0..80 {
        let px = shot
            .project(Vec3::new(0.08 + 0.0005 * i as f32, 0.0, 0.0))
            .unwrap();
        if last != Some(px) {
            profile.push(img.luminance(px.0, px.1));
            last = Some(px);
        }
    }
    (under, lit, profile)
}

#[test]
fn the_floor_under_water_is_shadowed_with_a_soft_edge() {
    let Some(gpu) = gpu() else { return };
    let (under, lit, soft) = shadow_profile(gpu, 8.0);
    assert!(
        under < 0.7 * lit,
        "floor under the water {under} against lit floor {lit}"
    );
    let (_, _, hard) = shadow_profile(another_gpu(), 0.0);
    let intermediate = |p: &[f32]| {
        let band = 0.15 * (lit - under);
        p.iter()
            .filter(|&&l| l > under + band && l < lit - band)
            .count()
    };
    assert!(
        intermediate(&soft) >= 3,
        "the soft shadow's edge has {} intermediate pixels: {soft:?}",
        intermediate(&soft)
    );
    assert!(
        intermediate(&soft) > intermediate(&hard),
        "filtering does not soften the edge: soft {soft:?}, hard {hard:?}"
    );
}

/// Mean brightness where the camera sees a flat pool: black floor and black,
/// opaque water under a white sky, lit from below (no specular towards the
/// camera), so the surface shows only the sky weighted by the Fresnel term.
fn pool_reflection(gpu: Gpu, eye: [f32; 3], target: [f32; 3]) -> f32 {
    let mut desc = description(eye, target, 0.5);
    desc.statics[0].colour = [0.0; 3];
    desc.water.colour = [0.0; 3];
    desc.water.absorption = [1000.0; 3];
    desc.sky = Sky {
        zenith: [1.0; 3],
        horizon: [1.0; 3],
    };
    desc.light.direction = [0.0, 1.0, 0.0];
    let mut shot = Shot::new(gpu, desc, (320, 180));
    let img = shot.render(&block([-0.4, 0.0, -0.4], [0.4, 0.04, 0.4]));
    let px = shot.project(Vec3::new(0.0, 0.04, 0.0)).unwrap();
    let rgb = mean_rgb(&img, px, 4);
    (rgb[0] + rgb[1] + rgb[2]) / (3.0 * 255.0)
}

#[test]
fn a_grazing_view_reflects_more_than_a_head_on_view() {
    let Some(gpu) = gpu() else { return };
    let head_on = pool_reflection(gpu, [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]);
    let grazing = pool_reflection(another_gpu(), [0.0, 0.12, 1.1], [0.0, 0.04, 0.0]);
    // Schlick with F0 = 0.02: about 0.02 head-on, about 0.4 at 80 degrees
    // (sRGB-encoded: about 0.15 and 0.65).
    assert!(head_on < 0.3, "head-on reflection {head_on}");
    assert!(
        grazing > 2.0 * head_on,
        "grazing {grazing} against head-on {head_on}"
    );
}

#[test]
fn passes_a_scene_switches_off_are_not_run() {
    let Some(gpu) = gpu() else { return };
    let mut desc = description([0.0, 0.5, 1.0], [0.0, 0.0, 0.0], 0.4);
    desc.shadows = true;
    let all = Renderer::new(&gpu, desc.clone(), Offscreen::FORMAT, (64, 64)).passes();
    // One splat pass writes the water's depth and thickness.
    let expected: Vec<Pass> = [Pass::Shadow, Pass::Opaque, Pass::Water]
        .into_iter()
        .chain([
            Pass::SmoothDepth,
            Pass::Surface,
            Pass::Composite,
            Pass::Diffuse,
        ])
        .collect();
    assert_eq!(all, expected);
    desc.shadows = false;
    desc.water.thickness = false;
    desc.water.smoothing = 0.0;
    let mut shot = Shot::new(gpu, desc, (64, 64));
    assert_eq!(
        shot.renderer.passes(),
        [
            Pass::Opaque,
            Pass::Water,
            Pass::Surface,
            Pass::Composite,
            Pass::Diffuse
        ]
    );
    // The reduced frame still draws the water.
    let empty = shot.render(&[]);
    let water = shot.render(&block([-0.1, 0.0, -0.1], [0.1, 0.1, 0.1]));
    let px = shot.project(Vec3::new(0.0, 0.05, 0.1)).unwrap();
    assert!(diff(&water, &empty, px.0, px.1) > 15);
}

#[test]
fn the_splat_passes_draw_what_rasterised_spheres_draw() {
    let Some(gpu) = gpu() else { return };
    let mut desc = description([0.3, 0.5, 1.2], [0.0, 0.15, 0.0], 0.4);
    // A light from the side: the block's shadow falls on the floor in view.
    desc.shadows = true;
    desc.light.direction = [0.7, -1.0, 0.4];
    let size = (320, 180);
    let particles = block([-0.1, 0.1, -0.1], [0.1, 0.2, 0.1]);
    let draw = |options: RenderOptions| {
        let mut renderer =
            Renderer::with_options(&gpu, desc.clone(), Offscreen::FORMAT, size, options);
        renderer.update(
            &gpu,
            &FrameInput {
                particles: &particles,
                bodies: &[],
                t: 0.0,
            },
        );
        let passes = renderer.passes();
        let img = Offscreen::new(&gpu, size).capture(&gpu, &renderer).unwrap();
        (passes, img)
    };
    let (two_passes, separate) = draw(RenderOptions {
        rasterise_particles: true,
    });
    assert!(two_passes.contains(&Pass::Thickness) && two_passes.contains(&Pass::FluidDepth));
    let (passes, default) = draw(RenderOptions::default());
    assert!(passes.contains(&Pass::Water) && !passes.contains(&Pass::FluidDepth));
    // The nearest sphere by atomicMax on 1/d, or by a depth buffer, and the
    // same chords added up (in fixed point, or in half floats by blending): the
    // same picture but for rounding (at most 0.1 % of the pixels off by more
    // than two levels).
    let differing = (0..size.1)
        .flat_map(|y| (0..size.0).map(move |x| (x, y)))
        .filter(|&(x, y)| diff(&default, &separate, x, y) > 2)
        .count();
    assert!(
        differing * 1000 <= (size.0 * size.1) as usize,
        "{differing} pixels differ"
    );
}
