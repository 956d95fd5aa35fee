//! Closed triangle meshes from OBJ files: surface sampling and inside test.

use std::path::Path;

use glam::DVec3;

use super::shapes::Sample;

pub struct TriangleMesh {
    pub triangles: Vec<[DVec3; 3]>,
    min: DVec3,
    max: DVec3,
}

impl TriangleMesh {
    /// Loads every object of an OBJ file, triangulated, scaled then translated.
    pub fn load_obj(path: &Path, scale: f64, translate: DVec3) -> Result<Self, String> {
        let triangles = common::scene::files::read_obj(path)?
            .into_iter()
            .map(|t| t.map(|v| DVec3::from(v) * scale + translate))
            .collect();
        Ok(Self::from_triangles(triangles))
    }

    pub fn from_triangles(triangles: Vec<[DVec3; 3]>) -> Self {
        let mut min = DVec3::splat(f64::INFINITY);
        let mut max = DVec3::splat(f64::NEG_INFINITY);
        for t in &triangles {
            for v in t {
                min = min.min(*v);
                max = max.max(*v);
            }
        }
        Self {
            triangles,
            min,
            max,
        }
    }

    /// Samples every triangle on a barycentric lattice no coarser than `spacing`,
    /// with the triangle's normal (treated as two-sided by the collision step).
    pub fn sample(&self, out: &mut Vec<Sample>, spacing: f64) {
        for [a, b, c] in &self.triangles {
            let normal = (*b - *a).cross(*c - *a).normalize_or_zero();
            let longest = (*b - *a)
                .length()
                .max((*c - *b).length())
                .max((*a - *c).length());
            let n = (longest / spacing).ceil().max(1.0) as usize;
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (s, t) = (i as f64 / n as f64, j as f64 / n as f64);
                    out.push(Sample {
                        x: *a + (*b - *a) * s + (*c - *a) * t,
                        n: normal,
                    });
                }
            }
        }
    }

    /// Whether `p` is inside the closed mesh (parity of crossings of a ray).
    pub fn contains(&self, p: DVec3) -> bool {
        if p.cmplt(self.min).any() || p.cmpgt(self.max).any() {
            return false;
        }
        // A direction unlikely to graze edges of axis-aligned meshes.
        let dir = DVec3::new(0.577_2, 0.311_9, 0.759_8).normalize();
        let mut crossings = 0;
        for [a, b, c] in &self.triangles {
            // Moller-Trumbore ray-triangle intersection.
            let (e1, e2) = (*b - *a, *c - *a);
            let pv = dir.cross(e2);
            let det = e1.dot(pv);
            if det.abs() < 1e-14 {
                continue;
            }
            let inv = 1.0 / det;
            let tv = p - *a;
            let u = tv.dot(pv) * inv;
            if !(0.0..=1.0).contains(&u) {
                continue;
            }
            let qv = tv.cross(e1);
            let v = dir.dot(qv) * inv;
            if v < 0.0 || u + v > 1.0 {
                continue;
            }
            if e2.dot(qv) * inv > 0.0 {
                crossings += 1;
            }
        }
        crossings % 2 == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_cube() -> TriangleMesh {
        let v = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
        let quads = [
            [v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.), v(0., 1., 0.)],
            [v(0., 0., 1.), v(1., 0., 1.), v(1., 1., 1.), v(0., 1., 1.)],
            [v(0., 0., 0.), v(1., 0., 0.), v(1., 0., 1.), v(0., 0., 1.)],
            [v(0., 1., 0.), v(1., 1., 0.), v(1., 1., 1.), v(0., 1., 1.)],
            [v(0., 0., 0.), v(0., 1., 0.), v(0., 1., 1.), v(0., 0., 1.)],
            [v(1., 0., 0.), v(1., 1., 0.), v(1., 1., 1.), v(1., 0., 1.)],
        ];
        TriangleMesh::from_triangles(
            quads
                .iter()
                .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
                .collect(),
        )
    }

    #[test]
    fn obj_files_load_scaled_and_translated() {
        let path = std::env::temp_dir().join(format!("wcsph-mesh-{}.obj", std::process::id()));
        // A tetrahedron with a quad-free face list.
        std::fs::write(
            &path,
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
        )
        .unwrap();
        let m = TriangleMesh::load_obj(&path, 2.0, DVec3::new(1.0, 0.0, 0.0)).unwrap();
        assert_eq!(m.triangles.len(), 4);
        assert!(m.contains(DVec3::new(1.3, 0.3, 0.3)));
        assert!(!m.contains(DVec3::new(0.9, 0.3, 0.3)));
        std::fs::write(&path, "# nothing here\n").unwrap();
        assert!(TriangleMesh::load_obj(&path, 1.0, DVec3::ZERO).is_err());
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn inside_test_of_a_cube() {
        let m = unit_cube();
        assert!(m.contains(DVec3::splat(0.5)));
        assert!(m.contains(DVec3::new(0.1, 0.9, 0.2)));
        assert!(!m.contains(DVec3::new(1.5, 0.5, 0.5)));
        assert!(!m.contains(DVec3::new(0.5, -0.1, 0.5)));
    }

    #[test]
    fn samples_cover_the_surface() {
        let m = unit_cube();
        let mut pts = Vec::new();
        m.sample(&mut pts, 0.25);
        let pts: Vec<DVec3> = pts.iter().map(|s| s.x).collect();
        // Every point of a face lattice at spacing 0.25/2 has a sample within the spacing.
        for i in 0..=8 {
            for j in 0..=8 {
                let p = DVec3::new(i as f64 / 8.0, j as f64 / 8.0, 0.0);
                let d = pts
                    .iter()
                    .map(|q| (*q - p).length())
                    .fold(f64::INFINITY, f64::min);
                assert!(d <= 0.25, "gap of {d} at {p}");
            }
        }
    }
}
