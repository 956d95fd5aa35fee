//! Triangle meshes of the body shapes, in the body's own frame (centred on its
//! origin; capsules and cylinders along y), as `common::scene::BodyShape` defines them.

use glam::Vec3;

use super::Mesh;

/// Segments around a round shape.
const AROUND: usize = 32;
/// Rings from pole to pole of a sphere (or per hemisphere of a capsule: half).
const RINGS: usize = 16;

/// A box of full edge lengths `size`.
pub fn box_mesh(name: &str, colour: [f32; 3], size: [f32; 3]) -> Mesh {
    let h = Vec3::from(size) * 0.5;
    let mut m = Mesh::new(name, colour);
    add_box(&mut m, -h, h, false);
    m
}

/// The six faces of the box [lo, hi], facing out (or in, for `inward`).
pub(crate) fn add_box(m: &mut Mesh, lo: Vec3, hi: Vec3, inward: bool) {
    for axis in 0..3 {
        for side in [-1.0f32, 1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = side;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let at = |a: f32, b: f32| {
                let mut p = Vec3::ZERO;
                p[axis] = if side > 0.0 { hi[axis] } else { lo[axis] };
                p[u] = a;
                p[v] = b;
                p.to_array()
            };
            let corners = [
                at(lo[u], lo[v]),
                at(hi[u], lo[v]),
                at(hi[u], hi[v]),
                at(lo[u], hi[v]),
            ];
            let n = if inward { -n } else { n };
            add_oriented_quad(m, corners, n);
        }
    }
}

/// Appends a quad wound counter-clockwise as seen from where `normal` points.
pub(crate) fn add_oriented_quad(m: &mut Mesh, c: [[f32; 3]; 4], normal: Vec3) {
    let face = (Vec3::from(c[1]) - Vec3::from(c[0])).cross(Vec3::from(c[2]) - Vec3::from(c[0]));
    if face.dot(normal) >= 0.0 {
        m.quad(c, normal.to_array());
    } else {
        m.quad([c[0], c[3], c[2], c[1]], normal.to_array());
    }
}

/// A sphere of `radius`.
pub fn sphere_mesh(name: &str, colour: [f32; 3], radius: f32) -> Mesh {
    capsule_mesh(name, colour, radius, 0.0)
}

/// A capsule: a cylinder of `length` along y capped by hemispheres of `radius`.
pub fn capsule_mesh(name: &str, colour: [f32; 3], radius: f32, length: f32) -> Mesh {
    // Profile from the bottom pole to the top pole: (distance from the axis, y, normal).
    let mut profile = Vec::new();
    for i in 0..=RINGS {
        let lat = std::f32::consts::PI * (i as f32 / RINGS as f32 - 0.5);
        let (s, c) = lat.sin_cos();
        let shift = if i * 2 <= RINGS { -0.5 } else { 0.5 } * length;
        profile.push((radius * c, radius * s + shift, Vec3::new(c, s, 0.0)));
        if i * 2 == RINGS && length > 0.0 {
            profile.push((radius, 0.5 * length, Vec3::X));
        }
    }
    let mut m = Mesh::new(name, colour);
    lathe(&mut m, &profile);
    m
}

/// A closed cylinder of `radius` and `length` along y.
pub fn cylinder_mesh(name: &str, colour: [f32; 3], radius: f32, length: f32) -> Mesh {
    let y = 0.5 * length;
    let mut m = Mesh::new(name, colour);
    lathe(&mut m, &[(radius, -y, Vec3::X), (radius, y, Vec3::X)]);
    for (cap_y, n) in [(-y, -Vec3::Y), (y, Vec3::Y)] {
        for j in 0..AROUND {
            let a = |k: usize| {
                let phi = std::f32::consts::TAU * k as f32 / AROUND as f32;
                [radius * phi.cos(), cap_y, radius * phi.sin()]
            };
            add_oriented_triangle(&mut m, [[0.0, cap_y, 0.0], a(j), a(j + 1)], n);
        }
    }
    m
}

/// Sweeps a profile (distance from the y axis, y, normal in the x-y plane) around y.
fn lathe(m: &mut Mesh, profile: &[(f32, f32, Vec3)]) {
    let base = m.positions.len() as u32;
    for &(r, y, n) in profile {
        for j in 0..=AROUND {
            let phi = std::f32::consts::TAU * j as f32 / AROUND as f32;
            let (s, c) = phi.sin_cos();
            m.positions.push([r * c, y, r * s]);
            m.normals.push([n.x * c, n.y, n.x * s]);
        }
    }
    let row = (AROUND + 1) as u32;
    for i in 0..profile.len() as u32 - 1 {
        for j in 0..AROUND as u32 {
            let a = base + i * row + j;
            let quad = [a, a + 1, a + row + 1, a + row];
            for tri in [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]] {
                push_indexed(m, tri);
            }
        }
    }
}

/// Appends an indexed triangle wound to agree with its vertex normals; drops
/// degenerate ones (at the poles).
fn push_indexed(m: &mut Mesh, t: [u32; 3]) {
    let p = t.map(|i| Vec3::from(m.positions[i as usize]));
    let face = (p[1] - p[0]).cross(p[2] - p[0]);
    if face.length_squared() < 1e-20 {
        return;
    }
    let n: Vec3 = t.iter().map(|&i| Vec3::from(m.normals[i as usize])).sum();
    if face.dot(n) >= 0.0 {
        m.indices.extend_from_slice(&t);
    } else {
        m.indices.extend_from_slice(&[t[0], t[2], t[1]]);
    }
}

/// Appends a triangle wound counter-clockwise as seen from where `normal` points.
pub(crate) fn add_oriented_triangle(m: &mut Mesh, t: [[f32; 3]; 3], normal: Vec3) {
    let face = (Vec3::from(t[1]) - Vec3::from(t[0])).cross(Vec3::from(t[2]) - Vec3::from(t[0]));
    if face.dot(normal) >= 0.0 {
        m.triangle(t);
    } else {
        m.triangle([t[0], t[2], t[1]]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle faces the way its vertex normals point, and the mesh is closed:
    /// the divergence theorem gives its volume from the outward faces.
    fn check_closed(m: &Mesh, volume: f32) {
        m.check().unwrap();
        let mut v = 0.0;
        for t in m.indices.chunks_exact(3) {
            let p = [0, 1, 2].map(|k| Vec3::from(m.positions[t[k] as usize]));
            let face = (p[1] - p[0]).cross(p[2] - p[0]);
            let n: Vec3 = t.iter().map(|&i| Vec3::from(m.normals[i as usize])).sum();
            assert!(face.dot(n) > 0.0, "{}: a triangle faces inwards", m.name);
            v += p[0].dot(p[1].cross(p[2])) / 6.0;
        }
        assert!(
            (v - volume).abs() < 0.03 * volume,
            "{}: volume {v} against {volume}",
            m.name
        );
    }

    #[test]
    fn body_meshes_are_closed_outward_and_of_the_shapes_volume() {
        use std::f32::consts::PI;
        check_closed(&box_mesh("box", [1.0; 3], [1.0, 2.0, 3.0]), 6.0);
        check_closed(
            &sphere_mesh("sphere", [1.0; 3], 0.5),
            4.0 / 3.0 * PI * 0.125,
        );
        check_closed(
            &capsule_mesh("capsule", [1.0; 3], 0.5, 1.0),
            4.0 / 3.0 * PI * 0.125 + PI * 0.25,
        );
        check_closed(&cylinder_mesh("cylinder", [1.0; 3], 0.5, 2.0), PI * 0.5);
    }
}
