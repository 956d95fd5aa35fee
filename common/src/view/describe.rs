//! Builds a [`SceneDescription`] from a validated scene: the `[render]` section,
//! a ground plane, and every boundary and body as a triangle mesh.

use glam::Vec3;

use super::meshes::{add_box, add_oriented_quad, add_oriented_triangle};
use super::{
    Camera, DESCRIPTION_VERSION, Light, Mesh, SceneDescription, Sky, Water, box_mesh, capsule_mesh,
    cylinder_mesh, sphere_mesh,
};
use crate::scene::{Body, BodyShape, Boundary, Scene, files};

const WALL: [f32; 3] = [0.78, 0.78, 0.76];
const FLOOR: [f32; 3] = [0.62, 0.6, 0.56];
const OBSTACLE: [f32; 3] = [0.55, 0.42, 0.3];
const TERRAIN: [f32; 3] = [0.45, 0.5, 0.35];
const BODY_COLOURS: [[f32; 3]; 4] = [
    [0.85, 0.35, 0.15],
    [0.9, 0.75, 0.2],
    [0.3, 0.65, 0.3],
    [0.6, 0.3, 0.7],
];
/// Largest number of lattice points along one side of a drawn heightfield.
const TERRAIN_POINTS: f64 = 256.0;

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32)
}

fn f3(a: [f64; 3]) -> [f32; 3] {
    a.map(|c| c as f32)
}

/// The description of `scene` (already validated: files exist and parse).
pub fn describe(scene: &Scene) -> Result<SceneDescription, String> {
    let lo = v3(scene.domain.min);
    let hi = v3(scene.domain.max);
    let size = hi - lo;
    let extent = size.max_element();
    let r = &scene.render;

    let target = r.camera_target.map(v3).unwrap_or(0.5 * (lo + hi));
    // By default the camera looks at the domain from its +z side, from above and
    // a little from the low-x end, far enough for the whole domain to fit.
    let eye = r.camera_eye.map(v3).unwrap_or_else(|| {
        let fit = 0.5 * size.length() / (0.5 * (r.fov as f32).to_radians()).tan();
        target + Vec3::new(-0.25, 0.55, 1.0).normalize() * fit * 0.95
    });

    let checker = checker_size(extent);
    let mut statics = Vec::new();
    // The ground: a square under the domain, three domain sizes wide.
    let mut ground = Mesh::new("ground", FLOOR);
    ground.checker = checker;
    let c = 0.5 * (lo + hi);
    let w = 1.5 * extent.max(size.x).max(size.z);
    let y = lo.y;
    add_oriented_quad(
        &mut ground,
        [
            [c.x - w, y, c.z - w],
            [c.x + w, y, c.z - w],
            [c.x + w, y, c.z + w],
            [c.x - w, y, c.z + w],
        ],
        Vec3::Y,
    );
    statics.push(ground);

    let mut moving = Vec::new();
    for (i, b) in scene.boundary.iter().enumerate() {
        let mesh = boundary_mesh(scene, i, b, checker)?;
        match b.motion() {
            Some(motion) => moving.push(super::MovingMesh {
                mesh,
                motion: motion.clone(),
            }),
            None => statics.push(mesh),
        }
    }
    let bodies = scene
        .body
        .iter()
        .enumerate()
        .map(|(i, b)| body_mesh(scene, i, b))
        .collect::<Result<Vec<_>, _>>()?;

    let l = v3(r.light_direction).normalize();
    Ok(SceneDescription {
        version: DESCRIPTION_VERSION,
        name: scene.name.clone(),
        domain_min: lo.to_array(),
        domain_max: hi.to_array(),
        spacing: scene.spacing as f32,
        fps: scene.output.fps,
        duration: scene.output.duration,
        frames: scene.output.frame_count(),
        particle_radius: super::DRAW_RADIUS * scene.spacing as f32,
        rest_density: scene.physics.rest_density as f32,
        camera: Camera {
            eye: eye.to_array(),
            target: target.to_array(),
            fov: r.fov as f32,
        },
        light: Light {
            direction: l.to_array(),
            colour: [1.0, 0.98, 0.94],
            ambient: 0.3,
        },
        water: Water {
            colour: f3(r.water_colour),
            absorption: f3(r.absorption),
            f0: 0.02,
            shininess: 120.0,
            smoothing: r.smoothing as f32,
            thickness: r.thickness,
        },
        sky: Sky {
            zenith: f3(r.sky_colour),
            horizon: f3(r.horizon_colour),
        },
        shadows: r.shadows,
        shadow_softness: r.shadow_softness as f32,
        statics,
        moving,
        bodies,
    })
}

/// A round checker square: about a tenth of the scene, 1, 2 or 5 times a power of ten.
fn checker_size(extent: f32) -> f32 {
    let raw = (extent / 10.0).max(1e-6);
    let decade = 10f32.powf(raw.log10().floor());
    let m = raw / decade;
    decade
        * if m < 1.5 {
            1.0
        } else if m < 3.5 {
            2.0
        } else {
            5.0
        }
}

fn boundary_mesh(scene: &Scene, i: usize, b: &Boundary, checker: f32) -> Result<Mesh, String> {
    let name = format!("boundary[{i}]");
    Ok(match b {
        Boundary::Tank { min, max, .. } => {
            // The inside of an open box: floor and four walls facing in, so that
            // back-face culling hides the walls between the camera and the water.
            let mut m = Mesh::new(&name, WALL);
            m.checker = checker;
            let (lo, hi) = (v3(*min), v3(*max));
            let mut inner = Mesh::new(&name, WALL);
            add_box(&mut inner, lo, hi, true);
            // Drop the lid (the face whose inward normal points down).
            for q in 0..6 {
                if inner.normals[q * 4][1] < -0.5 {
                    continue;
                }
                let c: [[f32; 3]; 4] = std::array::from_fn(|k| inner.positions[q * 4 + k]);
                m.quad(c, inner.normals[q * 4]);
            }
            m
        }
        Boundary::Box { min, max, .. } => {
            let mut m = Mesh::new(&name, OBSTACLE);
            add_box(&mut m, v3(*min), v3(*max), false);
            m
        }
        Boundary::Plane {
            point,
            normal,
            size,
            ..
        } => {
            let n = v3(*normal).normalize();
            let (u, v) = crate::scene::plane_axes(*normal);
            let (u, v) = (u.as_vec3(), v.as_vec3());
            let (a, b) = (0.5 * size[0] as f32, 0.5 * size[1] as f32);
            let p = v3(*point);
            let mut m = Mesh::new(&name, WALL);
            m.checker = checker;
            add_oriented_quad(
                &mut m,
                [
                    (p - a * u - b * v).to_array(),
                    (p + a * u - b * v).to_array(),
                    (p + a * u + b * v).to_array(),
                    (p - a * u + b * v).to_array(),
                ],
                n,
            );
            m.make_two_sided();
            m
        }
        Boundary::Heightfield {
            min,
            max,
            image,
            height,
            formula,
            ..
        } => {
            let image = image.as_ref().map(|p| scene.base_dir.join(p));
            let f =
                files::terrain_height(*min, *max, image.as_deref(), *height, formula.as_deref())?;
            let step = scene
                .spacing
                .max((max[0] - min[0]).max(max[1] - min[1]) / TERRAIN_POINTS);
            let (nx, nz, h) = files::terrain_lattice(*min, *max, step, &f)?;
            let at = |i: usize, k: usize| {
                Vec3::new(
                    (min[0] + (max[0] - min[0]) * i as f64 / (nx - 1) as f64) as f32,
                    h[k * nx + i] as f32,
                    (min[1] + (max[1] - min[1]) * k as f64 / (nz - 1) as f64) as f32,
                )
            };
            let mut m = Mesh::new(&name, TERRAIN);
            m.checker = checker;
            for k in 0..nz {
                for i in 0..nx {
                    // Central differences of the height give the normal.
                    let dx = at((i + 1).min(nx - 1), k) - at(i.saturating_sub(1), k);
                    let dz = at(i, (k + 1).min(nz - 1)) - at(i, k.saturating_sub(1));
                    m.positions.push(at(i, k).to_array());
                    m.normals
                        .push(dz.cross(dx).normalize_or(Vec3::Y).to_array());
                }
            }
            for k in 0..nz - 1 {
                for i in 0..nx - 1 {
                    let a = (k * nx + i) as u32;
                    let (b, c, d) = (a + 1, a + nx as u32 + 1, a + nx as u32);
                    // Counter-clockwise seen from above (+y): a, d, c and a, c, b.
                    m.indices.extend_from_slice(&[a, d, c, a, c, b]);
                }
            }
            m
        }
        Boundary::Mesh {
            path,
            scale,
            translate,
            ..
        } => {
            let tris = files::read_obj(&scene.base_dir.join(path))?;
            let t = v3(*translate);
            let mut m = Mesh::new(&name, OBSTACLE);
            for tri in tris {
                m.triangle(tri.map(|p| (v3(p) * *scale as f32 + t).to_array()));
            }
            // An OBJ's winding is not always consistent: show both sides.
            m.make_two_sided();
            m
        }
    })
}

fn body_mesh(scene: &Scene, i: usize, b: &Body) -> Result<Mesh, String> {
    let name = b.label(i);
    let colour = BODY_COLOURS[i % BODY_COLOURS.len()];
    let r = b.radius.unwrap_or(0.0) as f32;
    let len = b.length.unwrap_or(0.0) as f32;
    Ok(match b.shape {
        BodyShape::Box => box_mesh(&name, colour, f3(b.size.ok_or("a box body needs `size`")?)),
        BodyShape::Sphere => sphere_mesh(&name, colour, r),
        BodyShape::Capsule => capsule_mesh(&name, colour, r, len),
        BodyShape::Cylinder => cylinder_mesh(&name, colour, r, len),
        BodyShape::Mesh => {
            let path = b.path.as_ref().ok_or("a mesh body needs `path`")?;
            let tris = files::read_obj(&scene.base_dir.join(path))?;
            let mut m = Mesh::new(&name, colour);
            for tri in tris {
                let t = tri.map(|p| (v3(p) * b.scale as f32).to_array());
                let n = (Vec3::from(t[1]) - Vec3::from(t[0]))
                    .cross(Vec3::from(t[2]) - Vec3::from(t[0]));
                add_oriented_triangle(&mut m, t, n);
            }
            m.make_two_sided();
            m
        }
    })
}
