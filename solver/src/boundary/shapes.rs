//! Boundary shapes and their sampling into boundary particles.
//!
//! Every sampler places samples no further apart than the particle spacing
//! along the surface, so that the Akinci et al. 2012 boundary leaves no gap a
//! fluid particle could pass through. Each sample carries the surface normal
//! on the fluid's side (or either side, for two-sided surfaces), used by the
//! collision step. Duplicate samples (shared edges) are removed; the Akinci
//! volume psi_b compensates any remaining non-uniformity.

use glam::DVec3;

/// A surface sample: position and unit normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub x: DVec3,
    pub n: DVec3,
}

/// Samples the parallelogram `origin + s * u + t * w`, s, t in [0, 1], edges included,
/// with normal `n`.
pub fn sample_rect(
    out: &mut Vec<Sample>,
    origin: DVec3,
    u: DVec3,
    w: DVec3,
    n: DVec3,
    spacing: f64,
) {
    let nu = (u.length() / spacing).ceil().max(1.0) as usize;
    let nw = (w.length() / spacing).ceil().max(1.0) as usize;
    for i in 0..=nu {
        for j in 0..=nw {
            out.push(Sample {
                x: origin + u * (i as f64 / nu as f64) + w * (j as f64 / nw as f64),
                n,
            });
        }
    }
}

/// Floor and four walls of the box [min, max]; normals point inwards (`sign` = 1)
/// or outwards (`sign` = -1).
fn sample_walls(out: &mut Vec<Sample>, min: DVec3, max: DVec3, sign: f64, spacing: f64) {
    let d = max - min;
    let (ex, ey, ez) = (DVec3::X * d.x, DVec3::Y * d.y, DVec3::Z * d.z);
    sample_rect(out, min, ex, ez, DVec3::Y * sign, spacing); // floor
    sample_rect(out, min, ey, ez, DVec3::X * sign, spacing); // x = min.x
    sample_rect(out, min + ex, ey, ez, -DVec3::X * sign, spacing); // x = max.x
    sample_rect(out, min, ex, ey, DVec3::Z * sign, spacing); // z = min.z
    sample_rect(out, min + ez, ex, ey, -DVec3::Z * sign, spacing); // z = max.z
}

/// An open-top tank: floor and four walls of the box [min, max], normals inwards.
pub fn sample_tank(out: &mut Vec<Sample>, min: DVec3, max: DVec3, spacing: f64) {
    sample_walls(out, min, max, 1.0, spacing);
}

/// All six faces of the box [min, max], normals outwards.
pub fn sample_box(out: &mut Vec<Sample>, min: DVec3, max: DVec3, spacing: f64) {
    sample_walls(out, min, max, -1.0, spacing);
    let d = max - min;
    sample_rect(
        out,
        min + DVec3::Y * d.y,
        DVec3::X * d.x,
        DVec3::Z * d.z,
        DVec3::Y,
        spacing,
    ); // lid
}

/// A rectangle through `point` with `normal` and edge lengths `size` (two-sided).
pub fn sample_plane(
    out: &mut Vec<Sample>,
    point: DVec3,
    normal: DVec3,
    size: [f64; 2],
    spacing: f64,
) {
    let n = normal.normalize();
    let (u, w) = common::scene::plane_axes(normal.to_array());
    let (u, w) = (u * size[0], w * size[1]);
    sample_rect(out, point - 0.5 * (u + w), u, w, n, spacing);
}

/// Removes samples closer than a thousandth of a spacing to an earlier one.
pub fn dedupe(samples: &mut Vec<Sample>, spacing: f64) {
    let q = 1e3 / spacing;
    let mut seen = std::collections::HashSet::with_capacity(samples.len());
    samples.retain(|s| {
        seen.insert([
            (s.x.x * q).round() as i64,
            (s.x.y * q).round() as i64,
            (s.x.z * q).round() as i64,
        ])
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rect_samples_are_no_further_apart_than_the_spacing() {
        let mut pts = Vec::new();
        sample_rect(
            &mut pts,
            DVec3::ZERO,
            DVec3::X * 1.05,
            DVec3::Z * 0.3,
            DVec3::Y,
            0.1,
        );
        let pts: Vec<DVec3> = pts.iter().map(|s| s.x).collect();
        // 12 x 4 points with gaps 1.05/11 and 0.1.
        assert_eq!(pts.len(), 12 * 4);
        for p in &pts {
            let nearest = pts
                .iter()
                .filter(|q| *q != p)
                .map(|q| (*q - *p).length())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest <= 0.1 + 1e-12);
        }
    }

    #[test]
    fn tank_edges_are_not_duplicated_after_dedupe() {
        let mut pts = Vec::new();
        sample_tank(&mut pts, DVec3::ZERO, DVec3::new(1.0, 1.0, 1.0), 0.5);
        dedupe(&mut pts, 0.5);
        // 3x3x3 lattice minus the top layer's 5 interior-or-open points: 27 - 1 (centre) - 1 (lid centre) = 25.
        assert_eq!(pts.len(), 25);
    }
}
