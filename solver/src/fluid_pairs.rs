//! The fluid-fluid sums of the pressure pass (eq. 7, with the Laplacian viscosity
//! of eq. 9 fused in), four neighbours at a time in SSE lanes on x86_64; the
//! rest, and other targets, one at a time with the same formulas.

use glam::Vec3;

use crate::kernel::Kernel;
use crate::neighbours::Hits;

/// What particle i's fluid neighbours sum to.
#[derive(Debug, Default, Clone, Copy)]
pub struct PairSums {
    /// -sum_j m (p_i / rho_i^2 + p_j / rho_j^2) grad W_ij (eq. 7).
    pub acc: Vec3,
    /// sum_j m (v_ij . x_ij) / (rho_j (r^2 + eps h^2)) grad W_ij (eq. 9, before its
    /// factor); with `VISCOSITY` only.
    pub lap: Vec3,
    /// sum_j W_ij / rho_j and sum_j v_j W_ij / rho_j (the Shepard mean of the
    /// velocity around i); with `shepard` only.
    pub sw: f32,
    pub sv: Vec3,
}

/// The fields the sums read.
pub struct PairInputs<'a> {
    pub x: &'a [Vec3],
    pub v: &'a [Vec3],
    pub rho: &'a [f32],
    /// p / rho^2 per particle.
    pub dp: &'a [f32],
    pub mass: f32,
    pub kernel: &'a Kernel,
    /// eps h^2 of eq. 9's denominator.
    pub eps_h2: f32,
    /// Sum sixteen neighbours at a time (AVX-512F, with gathers); only where
    /// the CPU has it ([`crate::neighbours::NeighbourLists::wide`]).
    pub wide: bool,
}

/// Neighbours decoded from the lists per batch of the four-lane sums.
pub const BATCH: usize = 128;

/// The sums over `neighbours` of particle `i` (itself not among them);
/// `batch` is scratch (kept by the caller across particles: zeroing it per
/// particle cost more than the decoding).
#[inline(always)]
pub fn pair_sums<const VISCOSITY: bool>(
    f: &PairInputs<'_>,
    i: usize,
    neighbours: Hits<'_>,
    shepard: bool,
    batch: &mut [u32; BATCH],
) -> PairSums {
    let mut out = PairSums::default();
    // The lists hand out indices by stretches of candidates; the lanes take them in batches.
    let mut n = 0;
    neighbours.words(|c, mut w| {
        // Room for the 56 candidates of a stretch: sum the full fours first.
        if n > BATCH - 56 {
            let full = n / 4 * 4;
            sums_of::<VISCOSITY>(f, i, &batch[..full], shepard, &mut out);
            batch.copy_within(full..n, 0);
            n -= full;
        }
        while w != 0 {
            batch[n] = c + w.trailing_zeros();
            n += 1;
            w &= w - 1;
        }
    });
    sums_of::<VISCOSITY>(f, i, &batch[..n], shepard, &mut out);
    out
}

/// Adds the sums over `neighbours` to `out`.
#[inline(always)]
fn sums_of<const VISCOSITY: bool>(
    f: &PairInputs<'_>,
    i: usize,
    neighbours: &[u32],
    shepard: bool,
    out: &mut PairSums,
) {
    #[cfg(target_arch = "x86_64")]
    if f.wide {
        // SAFETY: `wide` is set only where the CPU has AVX-512F.
        unsafe {
            if shepard {
                crate::fluid_pairs_avx512::sums16::<VISCOSITY, true>(f, i, neighbours, out);
            } else {
                crate::fluid_pairs_avx512::sums16::<VISCOSITY, false>(f, i, neighbours, out);
            }
        }
        return;
    }
    #[cfg(target_arch = "x86_64")]
    let rest = {
        let split = neighbours.len() / 4 * 4;
        if shepard {
            sums4::<VISCOSITY, true>(f, i, &neighbours[..split], out);
        } else {
            sums4::<VISCOSITY, false>(f, i, &neighbours[..split], out);
        }
        &neighbours[split..]
    };
    #[cfg(not(target_arch = "x86_64"))]
    let rest = neighbours;
    let (xi, vi, dpi, m) = (f.x[i], f.v[i], f.dp[i], f.mass);
    for &j in rest {
        let j = j as usize;
        let x_ij = xi - f.x[j];
        let r2 = x_ij.length_squared();
        let r = r2.sqrt();
        let grad = f.kernel.grad_w(x_ij, r);
        out.acc -= grad * (m * (dpi + f.dp[j]));
        if shepard {
            let w = f.kernel.w(r) / f.rho[j];
            out.sw += w;
            out.sv += f.v[j] * w;
        }
        if VISCOSITY {
            out.lap += grad * (m * (vi - f.v[j]).dot(x_ij) / (f.rho[j] * (r2 + f.eps_h2)));
        }
    }
}

/// Four lanes of an expression in `t`, lane t for t = 0..4.
#[cfg(target_arch = "x86_64")]
macro_rules! lanes {
    (|$t:ident| $e:expr) => {{
        let lane = |$t: usize| $e;
        std::arch::x86_64::_mm_set_ps(lane(3), lane(2), lane(1), lane(0))
    }};
}

/// The sums over `neighbours` (a multiple of four), four at a time.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn sums4<const VISCOSITY: bool, const SHEPARD: bool>(
    f: &PairInputs<'_>,
    i: usize,
    neighbours: &[u32],
    out: &mut PairSums,
) {
    use std::arch::x86_64::*;
    if neighbours.is_empty() {
        return;
    }
    let (xi, vi) = (f.x[i], f.v[i]);
    // SAFETY: SSE and SSE2 intrinsics on values only; every field is read
    // through a bounds-checked index.
    unsafe {
        let set1 = |a: f32| _mm_set1_ps(a);
        let (xix, xiy, xiz) = (set1(xi.x), set1(xi.y), set1(xi.z));
        let (vix, viy, viz) = (set1(vi.x), set1(vi.y), set1(vi.z));
        let m = set1(f.mass);
        let dpi = set1(f.dp[i]);
        let eps = set1(f.eps_h2);
        let zero = _mm_setzero_ps();
        let (mut ax, mut ay, mut az) = (zero, zero, zero);
        let (mut lx, mut ly, mut lz) = (zero, zero, zero);
        let (mut sw, mut svx, mut svy, mut svz) = (zero, zero, zero, zero);
        for c in neighbours.chunks_exact(4) {
            let j = [c[0] as usize, c[1] as usize, c[2] as usize, c[3] as usize];
            let xj = [f.x[j[0]], f.x[j[1]], f.x[j[2]], f.x[j[3]]];
            // x_ij = x_i - x_j
            let dx = _mm_sub_ps(xix, lanes!(|t| xj[t].x));
            let dy = _mm_sub_ps(xiy, lanes!(|t| xj[t].y));
            let dz = _mm_sub_ps(xiz, lanes!(|t| xj[t].z));
            let r2 = _mm_add_ps(
                _mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)),
                _mm_mul_ps(dz, dz),
            );
            // grad W_ij = x_ij * g
            let g = f.kernel.grad_factor_sq4(r2);
            let dpj = lanes!(|t| f.dp[j[t]]);
            let s = _mm_mul_ps(g, _mm_mul_ps(m, _mm_add_ps(dpi, dpj)));
            ax = _mm_sub_ps(ax, _mm_mul_ps(dx, s));
            ay = _mm_sub_ps(ay, _mm_mul_ps(dy, s));
            az = _mm_sub_ps(az, _mm_mul_ps(dz, s));
            if VISCOSITY || SHEPARD {
                let vj = [f.v[j[0]], f.v[j[1]], f.v[j[2]], f.v[j[3]]];
                let (vjx, vjy, vjz) = (
                    lanes!(|t| vj[t].x),
                    lanes!(|t| vj[t].y),
                    lanes!(|t| vj[t].z),
                );
                let rho_j = lanes!(|t| f.rho[j[t]]);
                if SHEPARD {
                    let w = _mm_div_ps(f.kernel.w_sq4(r2), rho_j);
                    sw = _mm_add_ps(sw, w);
                    svx = _mm_add_ps(svx, _mm_mul_ps(vjx, w));
                    svy = _mm_add_ps(svy, _mm_mul_ps(vjy, w));
                    svz = _mm_add_ps(svz, _mm_mul_ps(vjz, w));
                }
                if VISCOSITY {
                    let dot = _mm_add_ps(
                        _mm_add_ps(
                            _mm_mul_ps(_mm_sub_ps(vix, vjx), dx),
                            _mm_mul_ps(_mm_sub_ps(viy, vjy), dy),
                        ),
                        _mm_mul_ps(_mm_sub_ps(viz, vjz), dz),
                    );
                    let t = _mm_div_ps(
                        _mm_mul_ps(_mm_mul_ps(g, m), dot),
                        _mm_mul_ps(rho_j, _mm_add_ps(r2, eps)),
                    );
                    lx = _mm_add_ps(lx, _mm_mul_ps(dx, t));
                    ly = _mm_add_ps(ly, _mm_mul_ps(dy, t));
                    lz = _mm_add_ps(lz, _mm_mul_ps(dz, t));
                }
            }
        }
        let sum = |v: __m128| {
            let mut l = [0.0f32; 4];
            _mm_storeu_ps(l.as_mut_ptr(), v);
            (l[0] + l[1]) + (l[2] + l[3])
        };
        out.acc += Vec3::new(sum(ax), sum(ay), sum(az));
        if VISCOSITY {
            out.lap += Vec3::new(sum(lx), sum(ly), sum(lz));
        }
        if SHEPARD {
            out.sw += sum(sw);
            out.sv += Vec3::new(sum(svx), sum(svy), sum(svz));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Grid, permute};
    use crate::neighbours::NeighbourLists;
    use crate::simulation::Simulation;

    /// The lanes (four, and sixteen where the CPU has AVX-512F) sum what the
    /// one-at-a-time loop sums, on a dam break in motion.
    #[test]
    fn lane_sums_match_the_scalar_loop() {
        let scene = crate::bench::dam_break_scene(3000);
        let mut sim = Simulation::new(&scene).unwrap();
        for _ in 0..40 {
            sim.step(f64::INFINITY).unwrap();
        }
        let f = &sim.fluid;
        let inputs = PairInputs {
            x: &f.x,
            v: &f.v,
            rho: &f.rho,
            dp: &f.p_over_rho2,
            mass: f.mass,
            kernel: &sim.kernel,
            eps_h2: 0.01 * sim.kernel.support_radius2(),
            wide: false,
        };
        assert_both_widths_match_loop(inputs, &sim.neighbours);
    }

    /// Also where a particle has more neighbours than a batch holds (a cluster
    /// with some 14 times the neighbours of water at rest), so that batches
    /// are flushed mid-list.
    #[test]
    fn sums_match_across_batches() {
        let h = 0.1f32;
        let n = 3000;
        // Points spread evenly over a cube of edge 3 h.
        let mut x: Vec<Vec3> = (0..n)
            .map(|k| {
                let f = k as f32;
                let u = Vec3::new(
                    (f * 0.618).fract(),
                    (f * 0.414).fract(),
                    (f * 0.732).fract(),
                );
                (u - Vec3::splat(0.5)) * (3.0 * h)
            })
            .collect();
        let (lo, hi) = (Vec3::splat(-2.0 * h), Vec3::splat(2.0 * h));
        let mut grid = Grid::new(lo, hi, h);
        let mut cell = vec![0; n];
        let mut perm = vec![0; n];
        grid.sort(&x, &mut cell, &mut perm);
        permute(&mut x, &mut vec![Vec3::ZERO; n], &perm);
        let bgrid = Grid::new(lo, hi, h);
        let mut lists = NeighbourLists::default();
        lists.build(&x, &grid, &[], &bgrid, None, h, None);
        let most = (0..n).map(|i| lists.fluid(i).count()).max().unwrap();
        assert!(
            most > 2 * BATCH,
            "{most} neighbours at most: no batch would be flushed"
        );
        let v: Vec<Vec3> = x.iter().map(|p| Vec3::new(p.y, -p.x, 0.5 * p.z)).collect();
        let rho: Vec<f32> = (0..n).map(|k| 1000.0 + (k % 13) as f32).collect();
        let dp: Vec<f32> = (0..n).map(|k| 1e-3 * (k % 7) as f32).collect();
        let kernel = Kernel::new(common::scene::KernelKind::CubicSpline, h);
        let inputs = PairInputs {
            x: &x,
            v: &v,
            rho: &rho,
            dp: &dp,
            mass: 0.01,
            kernel: &kernel,
            eps_h2: 0.01 * h * h,
            wide: false,
        };
        assert_both_widths_match_loop(inputs, &lists);
    }

    /// [`assert_lanes_match_loop`] with four lanes, then with sixteen where the
    /// CPU has AVX-512F.
    fn assert_both_widths_match_loop(inputs: PairInputs<'_>, lists: &NeighbourLists) {
        assert_lanes_match_loop(&inputs, lists);
        if crate::search_avx512::lanes_for_test("the sixteen-lane sums") {
            assert_lanes_match_loop(
                &PairInputs {
                    wide: true,
                    ..inputs
                },
                lists,
            );
        }
    }

    /// Every particle's sums by `pair_sums` against a scalar loop over its listed
    /// neighbours, within single-precision rounding (1e-5 of the largest sum).
    fn assert_lanes_match_loop(f: &PairInputs<'_>, lists: &NeighbourLists) {
        let (mut worst, mut scale) = ([0.0f32; 4], [0.0f32; 4]);
        let kernel = f.kernel;
        for i in 0..f.x.len() {
            let nb: Vec<u32> = lists.fluid(i).to_vec();
            let got = pair_sums::<true>(f, i, lists.fluid(i), true, &mut [0; BATCH]);
            let mut want = PairSums::default();
            for &j in &nb {
                let j = j as usize;
                let x_ij = f.x[i] - f.x[j];
                let r2 = x_ij.length_squared();
                let grad = kernel.grad_w(x_ij, r2.sqrt());
                want.acc -= grad * (f.mass * (f.dp[i] + f.dp[j]));
                want.lap +=
                    grad * (f.mass * (f.v[i] - f.v[j]).dot(x_ij) / (f.rho[j] * (r2 + f.eps_h2)));
                let w = kernel.w(r2.sqrt()) / f.rho[j];
                want.sw += w;
                want.sv += f.v[j] * w;
            }
            for (k, (a, b)) in [
                (got.acc, want.acc),
                (got.lap, want.lap),
                (Vec3::splat(got.sw), Vec3::splat(want.sw)),
                (got.sv, want.sv),
            ]
            .into_iter()
            .enumerate()
            {
                worst[k] = worst[k].max((a - b).length());
                scale[k] = scale[k].max(b.length());
            }
        }
        for k in 0..4 {
            assert!(
                scale[k] > 0.0,
                "sum {k} vanished: the comparison would be empty"
            );
            assert!(
                worst[k] <= 1e-5 * scale[k],
                "sum {k}: lanes and loop differ by {} (scale {})",
                worst[k],
                scale[k]
            );
        }
    }
}
