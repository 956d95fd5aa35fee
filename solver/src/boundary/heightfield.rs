//! Heightfield terrain y = f(x, z) from a grayscale PNG or a formula, sampled
//! at the particle spacing, with vertical walls filling steps so that
//! non-smooth terrain leaves no gap.

use std::path::Path;

use glam::DVec3;

use super::shapes::Sample;

/// Heights on a regular (x, z) lattice, bilinear in between.
pub struct Heightfield {
    min: [f64; 2],
    max: [f64; 2],
    nx: usize,
    nz: usize,
    heights: Vec<f64>,
}

impl Heightfield {
    /// Evaluates `f` on a lattice of at most `spacing` over [min, max].
    pub fn from_fn(
        min: [f64; 2],
        max: [f64; 2],
        spacing: f64,
        f: impl Fn(f64, f64) -> Result<f64, String>,
    ) -> Result<Self, String> {
        let (nx, nz, heights) = common::scene::files::terrain_lattice(min, max, spacing, f)?;
        Ok(Self {
            min,
            max,
            nx,
            nz,
            heights,
        })
    }

    /// Reads a grayscale (or RGB, by luminance) PNG: black = `height[0]`, white = `height[1]`.
    /// Image column u maps to x, row v to z.
    pub fn from_png(
        path: &Path,
        min: [f64; 2],
        max: [f64; 2],
        height: [f64; 2],
        spacing: f64,
    ) -> Result<Self, String> {
        let f = common::scene::files::terrain_height(min, max, Some(path), Some(height), None)?;
        Self::from_fn(min, max, spacing, f)
    }

    /// Height at (x, z), bilinear, clamped to the rectangle.
    pub fn height_at(&self, x: f64, z: f64) -> f64 {
        let u = ((x - self.min[0]) / (self.max[0] - self.min[0]) * (self.nx - 1) as f64)
            .clamp(0.0, (self.nx - 1) as f64);
        let v = ((z - self.min[1]) / (self.max[1] - self.min[1]) * (self.nz - 1) as f64)
            .clamp(0.0, (self.nz - 1) as f64);
        let (i, k) = (
            (u as usize).min(self.nx.saturating_sub(2)),
            (v as usize).min(self.nz.saturating_sub(2)),
        );
        let (fu, fv) = (u - i as f64, v - k as f64);
        let at = |i: usize, k: usize| self.heights[k * self.nx + i];
        let h0 = at(i, k) * (1.0 - fu) + at(i + 1, k) * fu;
        let h1 = at(i, k + 1) * (1.0 - fu) + at(i + 1, k + 1) * fu;
        h0 * (1.0 - fv) + h1 * fv
    }

    /// Whether `p` lies over the rectangle and below the surface.
    pub fn below(&self, p: DVec3) -> bool {
        p.x >= self.min[0]
            && p.x <= self.max[0]
            && p.z >= self.min[1]
            && p.z <= self.max[1]
            && p.y < self.height_at(p.x, p.z)
    }

    /// Samples the surface: one sample per lattice node (normal from the height
    /// gradient), plus vertical columns wherever neighbouring nodes differ by more
    /// than `spacing` (normal facing the lower side).
    pub fn sample(&self, out: &mut Vec<Sample>, spacing: f64) {
        let (cx, cz) = (
            (self.max[0] - self.min[0]) / (self.nx - 1) as f64,
            (self.max[1] - self.min[1]) / (self.nz - 1) as f64,
        );
        let h =
            |i: usize, k: usize| self.heights[k.min(self.nz - 1) * self.nx + i.min(self.nx - 1)];
        let pos = |i: usize, k: usize| {
            DVec3::new(
                self.min[0] + (self.max[0] - self.min[0]) * i as f64 / (self.nx - 1) as f64,
                self.heights[k * self.nx + i],
                self.min[1] + (self.max[1] - self.min[1]) * k as f64 / (self.nz - 1) as f64,
            )
        };
        for k in 0..self.nz {
            for i in 0..self.nx {
                let p = pos(i, k);
                let dhdx = (h(i + 1, k) - h(i.saturating_sub(1), k))
                    / (cx * ((i + 1).min(self.nx - 1) - i.saturating_sub(1)) as f64);
                let dhdz = (h(i, k + 1) - h(i, k.saturating_sub(1)))
                    / (cz * ((k + 1).min(self.nz - 1) - k.saturating_sub(1)) as f64);
                // A step's node has a steep difference quotient; clamp its normal to a sane slope.
                let n = DVec3::new(-dhdx.clamp(-3.0, 3.0), 1.0, -dhdz.clamp(-3.0, 3.0)).normalize();
                out.push(Sample { x: p, n });
                for (ni, nk) in [(i + 1, k), (i, k + 1)] {
                    if ni >= self.nx || nk >= self.nz {
                        continue;
                    }
                    let q = pos(ni, nk);
                    let dy = q.y - p.y;
                    if dy.abs() > spacing {
                        // Fill the step on the higher node's column, down to the lower height.
                        let (top, low, towards_low) = if dy > 0.0 {
                            (q, p.y, p - q)
                        } else {
                            (p, q.y, q - p)
                        };
                        let normal = DVec3::new(towards_low.x, 0.0, towards_low.z).normalize();
                        let n = ((top.y - low) / spacing).ceil() as usize;
                        for s in 1..n {
                            out.push(Sample {
                                x: DVec3::new(
                                    top.x,
                                    top.y - (top.y - low) * s as f64 / n as f64,
                                    top.z,
                                ),
                                n: normal,
                            });
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_heightfields_map_black_and_white_to_the_height_range() {
        // A 3 x 2 grayscale image: columns black, gray, white.
        let path = std::env::temp_dir().join(format!("wcsph-hf-{}.png", std::process::id()));
        {
            let file = std::fs::File::create(&path).unwrap();
            let mut enc = png::Encoder::new(std::io::BufWriter::new(file), 3, 2);
            enc.set_color(png::ColorType::Grayscale);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().unwrap();
            w.write_image_data(&[0, 128, 255, 0, 128, 255]).unwrap();
        }
        let hf = Heightfield::from_png(&path, [0.0, 0.0], [1.0, 0.5], [0.1, 0.3], 0.05).unwrap();
        assert!((hf.height_at(0.0, 0.2) - 0.1).abs() < 1e-9);
        assert!((hf.height_at(1.0, 0.2) - 0.3).abs() < 1e-9);
        assert!((hf.height_at(0.5, 0.2) - (0.1 + 0.2 * 128.0 / 255.0)).abs() < 1e-6);
        let _ = std::fs::remove_file(&path);
        // A file that is not a PNG is an error, not a panic.
        let bad = std::env::temp_dir().join(format!("wcsph-hf-bad-{}.png", std::process::id()));
        std::fs::write(&bad, b"not a png").unwrap();
        let err = Heightfield::from_png(&bad, [0.0, 0.0], [1.0, 1.0], [0.0, 1.0], 0.1)
            .err()
            .unwrap();
        assert!(err.contains("not a readable PNG"), "{err}");
        let _ = std::fs::remove_file(&bad);
    }

    #[test]
    fn steps_are_filled_with_vertical_samples() {
        let step = |x: f64, _z: f64| Ok(if x < 0.5 { 0.0 } else { 0.5 });
        let hf = Heightfield::from_fn([0.0, 0.0], [1.0, 0.1], 0.1, step).unwrap();
        let mut pts = Vec::new();
        hf.sample(&mut pts, 0.1);
        // On every z row, the step at x = 0.5 has samples all the way up at spacing <= 0.1.
        let mut ys: Vec<f64> = pts
            .iter()
            .map(|s| s.x)
            .filter(|p| (p.x - 0.5).abs() < 1e-9 && p.z == 0.0)
            .map(|p| p.y)
            .collect();
        ys.sort_by(f64::total_cmp);
        assert!(ys.len() >= 5, "{ys:?}");
        assert!(ys.windows(2).all(|w| w[1] - w[0] <= 0.1 + 1e-9));
        assert!(hf.below(DVec3::new(0.7, 0.4, 0.05)));
        assert!(!hf.below(DVec3::new(0.3, 0.1, 0.05)));
    }
}
