//! The boundary samples' extrapolated pressure (the Shepard sum of
//! `Simulation::extrapolate_boundary_pressure`, after Adami et al. 2012, eq. 27)
//! sixteen fluid candidates at a time in AVX-512 lanes, where the sixteen-lane
//! search runs. Samples come sorted by cell, so each cell's fluid candidates
//! are gathered once ([`CellCandidates`]) with their p / rho^2 and rho.

use std::arch::x86_64::*;

use glam::Vec3;

use crate::grid::Grid;
use crate::kernel::Kernel;
use crate::search_avx512::{CellCandidates, reduce16};

/// What the extrapolation reads of the fluid.
pub(crate) struct FluidState<'a> {
    pub x: &'a [Vec3],
    /// p / rho^2 per particle (eq. 6), and rho.
    pub dp: &'a [f32],
    pub rho: &'a [f32],
    pub grid: &'a Grid,
    pub kernel: &'a Kernel,
    pub gravity: Vec3,
    pub inv_rho02: f32,
}

/// Writes p_b / rho0^2 of the samples `xb` to `out`:
/// p_b = max(0, sum_f (p_f + rho_f g . (x_b - x_f)) W_bf / sum_f W_bf).
#[target_feature(enable = "avx512f")]
pub(crate) fn extrapolate16(
    xb: &[Vec3],
    fluid: &FluidState<'_>,
    out: &mut [f32],
    cells: &mut CellCandidates,
) {
    let h2 = _mm512_set1_ps(fluid.kernel.support_radius2());
    let mut cell = [i32::MIN; 3];
    let mut runs = [(0u32, 0u32); 9];
    for (xb, dp_b) in xb.iter().zip(out.iter_mut()) {
        let c = fluid.grid.coords(*xb);
        if c != cell {
            cell = c;
            let n = fluid.grid.neighbour_ranges(c, &mut runs);
            cells.fill(fluid.x, &runs[..n], &[fluid.dp, fluid.rho]);
        }
        let (cx, cy, cz) = (
            _mm512_set1_ps(xb.x),
            _mm512_set1_ps(xb.y),
            _mm512_set1_ps(xb.z),
        );
        let zero = _mm512_setzero_ps();
        let (mut sw, mut sp, mut srx, mut sry, mut srz) = (zero, zero, zero, zero, zero);
        let mut k = 0;
        while k < cells.len {
            let [px, py, pz, dp, rho] = cells.load(k);
            k += 16;
            let (rx, ry, rz) = (
                _mm512_sub_ps(cx, px),
                _mm512_sub_ps(cy, py),
                _mm512_sub_ps(cz, pz),
            );
            let r2 = _mm512_fmadd_ps(rx, rx, _mm512_fmadd_ps(ry, ry, _mm512_mul_ps(rz, rz)));
            if _mm512_cmp_ps_mask::<_CMP_LT_OQ>(r2, h2) == 0 {
                continue;
            }
            // W vanishes beyond the support (and on the padding, far away).
            let w = fluid.kernel.w_sq16(r2);
            let rho_w = _mm512_mul_ps(rho, w);
            sw = _mm512_add_ps(sw, w);
            // p_f W = (p_f / rho_f^2) rho_f (rho_f W).
            sp = _mm512_fmadd_ps(_mm512_mul_ps(dp, rho), rho_w, sp);
            srx = _mm512_fmadd_ps(rx, rho_w, srx);
            sry = _mm512_fmadd_ps(ry, rho_w, sry);
            srz = _mm512_fmadd_ps(rz, rho_w, srz);
        }
        let sw = reduce16(sw);
        let sr = Vec3::new(reduce16(srx), reduce16(sry), reduce16(srz));
        *dp_b = if sw > 0.0 {
            ((reduce16(sp) + fluid.gravity.dot(sr)) / sw).max(0.0) * fluid.inv_rho02
        } else {
            0.0
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::permute;
    use common::scene::KernelKind;

    /// Points in [lo, hi)^3 from a small LCG (repeatable).
    fn points(n: usize, mut seed: u64) -> Vec<Vec3> {
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 40) as f32 / (1u64 << 24) as f32) - 0.5
        };
        (0..n).map(|_| Vec3::new(next(), next(), next())).collect()
    }

    #[test]
    fn sixteen_lanes_match_the_sum_over_every_pair() {
        if !crate::search_avx512::lanes_for_test("the sixteen-lane extrapolation") {
            return;
        }
        let h = 0.08;
        let mut grid = Grid::new(Vec3::splat(-0.5), Vec3::splat(0.5), h);
        let mut x = points(3000, 3);
        let n = x.len();
        let (mut cell, mut perm) = (vec![0; n], vec![0; n]);
        grid.sort(&x, &mut cell, &mut perm);
        permute(&mut x, &mut vec![Vec3::ZERO; n], &perm);
        let rho: Vec<f32> = (0..n).map(|i| 990.0 + (i % 23) as f32).collect();
        let dp: Vec<f32> = (0..n).map(|i| (i % 17) as f32 * 1e-4 - 3e-4).collect();
        // Samples sorted as the boundary's are (runs of the same cell), a few outside.
        let mut xb = points(700, 9);
        xb.iter_mut().take(50).for_each(|p| *p *= 1.3);
        xb.sort_by_key(|p| grid.coords(*p));
        let kernel = Kernel::new(KernelKind::CubicSpline, h);
        let fluid = FluidState {
            x: &x,
            dp: &dp,
            rho: &rho,
            grid: &grid,
            kernel: &kernel,
            gravity: Vec3::new(0.0, -9.81, 0.0),
            inv_rho02: 1e-6,
        };
        let mut out = vec![f32::NAN; xb.len()];
        // SAFETY: the CPU has AVX-512F (checked above).
        unsafe { extrapolate16(&xb, &fluid, &mut out, &mut CellCandidates::default()) };
        let mut nonzero = 0;
        for (k, p) in xb.iter().enumerate() {
            let (mut sw, mut sp, mut sr) = (0.0f64, 0.0f64, Vec3::ZERO.as_dvec3());
            for f in 0..n {
                let r = *p - x[f];
                if r.length_squared() < h * h {
                    let w = kernel.w(r.length()) as f64;
                    sw += w;
                    sp += (dp[f] * rho[f] * rho[f]) as f64 * w;
                    sr += r.as_dvec3() * (rho[f] as f64 * w);
                }
            }
            let want = if sw > 0.0 {
                ((sp + fluid.gravity.as_dvec3().dot(sr)) / sw).max(0.0) * 1e-6
            } else {
                0.0
            };
            nonzero += (want > 0.0) as usize;
            assert!(
                (out[k] as f64 - want).abs() <= 1e-4 * want.abs() + 1e-9,
                "sample {k} at {p}: {} against {want}",
                out[k]
            );
        }
        assert!(nonzero > 100, "only {nonzero} samples with a pressure");
    }
}
