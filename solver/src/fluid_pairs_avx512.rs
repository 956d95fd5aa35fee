//! The pressure pass's fluid-fluid sums (eq. 7, viscosity eq. 9, the Shepard
//! sums of the boundary damping) sixteen neighbours at a time in AVX-512 lanes,
//! with gathers, with the search's sixteen lanes; the same formulas as
//! `fluid_pairs::sums4`, with a masked last group instead of a scalar rest.

use std::arch::x86_64::*;

use glam::Vec3;

use crate::fluid_pairs::{PairInputs, PairSums};
use crate::search_avx512::first;

/// Adds the sums over `neighbours` of particle `i` to `out`.
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn sums16<const VISCOSITY: bool, const SHEPARD: bool>(
    f: &PairInputs<'_>,
    i: usize,
    neighbours: &[u32],
    out: &mut PairSums,
) {
    let n = f.x.len();
    assert!(
        f.v.len() == n && f.rho.len() == n && f.dp.len() == n && n < i32::MAX as usize / 3,
        "one value of every field per particle"
    );
    let (xi, vi) = (f.x[i], f.v[i]);
    let set1 = |a: f32| _mm512_set1_ps(a);
    let (xix, xiy, xiz) = (set1(xi.x), set1(xi.y), set1(xi.z));
    let (vix, viy, viz) = (set1(vi.x), set1(vi.y), set1(vi.z));
    let m = set1(f.mass);
    let dpi = set1(f.dp[i]);
    let eps = set1(f.eps_h2);
    let zero = _mm512_setzero_ps();
    let (mut ax, mut ay, mut az) = (zero, zero, zero);
    let (mut lx, mut ly, mut lz) = (zero, zero, zero);
    let (mut sw, mut svx, mut svy, mut svz) = (zero, zero, zero, zero);
    let xp = f.x.as_ptr() as *const f32;
    let vp = f.v.as_ptr() as *const f32;
    let len = _mm512_set1_epi32(n as i32);
    for chunk in neighbours.chunks(16) {
        let valid = first(chunk.len());
        // SAFETY: reads the chunk's lanes only (at most 16 u32 of the slice).
        let j = unsafe { _mm512_maskz_loadu_epi32(valid, chunk.as_ptr() as *const i32) };
        // Every gather below reads index j (or 3 j + 0, 1, 2) of an array of n
        // (or 3 n floats): checked here, once per group.
        assert_eq!(
            _mm512_mask_cmpge_epu32_mask(valid, j, len),
            0,
            "neighbour index out of range"
        );
        let j3 = _mm512_add_epi32(j, _mm512_add_epi32(j, j));
        // SAFETY: the unmasked lanes' indices are < n (checked above), so each
        // gather reads inside its array; masked lanes read nothing.
        let gather = |src: __m512, idx: __m512i, p: *const f32| unsafe {
            _mm512_mask_i32gather_ps::<4>(src, valid, idx, p)
        };
        let dx = _mm512_sub_ps(xix, gather(zero, j3, xp));
        let dy = _mm512_sub_ps(xiy, gather(zero, j3, xp.wrapping_add(1)));
        let dz = _mm512_sub_ps(xiz, gather(zero, j3, xp.wrapping_add(2)));
        let r2 = _mm512_fmadd_ps(dx, dx, _mm512_fmadd_ps(dy, dy, _mm512_mul_ps(dz, dz)));
        // grad W_ij = x_ij * g; 0 in the lanes past the neighbours.
        let g = _mm512_maskz_mov_ps(valid, f.kernel.grad_factor_sq16(r2));
        let dpj = gather(zero, j, f.dp.as_ptr());
        let s = _mm512_mul_ps(g, _mm512_mul_ps(m, _mm512_add_ps(dpi, dpj)));
        ax = _mm512_fnmadd_ps(dx, s, ax);
        ay = _mm512_fnmadd_ps(dy, s, ay);
        az = _mm512_fnmadd_ps(dz, s, az);
        if VISCOSITY || SHEPARD {
            let vjx = gather(zero, j3, vp);
            let vjy = gather(zero, j3, vp.wrapping_add(1));
            let vjz = gather(zero, j3, vp.wrapping_add(2));
            // 1 in the lanes past the neighbours, which are divided by.
            let rho_j = gather(set1(1.0), j, f.rho.as_ptr());
            if SHEPARD {
                let w = _mm512_maskz_div_ps(valid, f.kernel.w_sq16(r2), rho_j);
                sw = _mm512_add_ps(sw, w);
                svx = _mm512_fmadd_ps(vjx, w, svx);
                svy = _mm512_fmadd_ps(vjy, w, svy);
                svz = _mm512_fmadd_ps(vjz, w, svz);
            }
            if VISCOSITY {
                let dot = _mm512_fmadd_ps(
                    _mm512_sub_ps(vix, vjx),
                    dx,
                    _mm512_fmadd_ps(
                        _mm512_sub_ps(viy, vjy),
                        dy,
                        _mm512_mul_ps(_mm512_sub_ps(viz, vjz), dz),
                    ),
                );
                let t = _mm512_mul_ps(
                    _mm512_mul_ps(_mm512_mul_ps(g, m), dot),
                    reciprocal16(_mm512_mul_ps(rho_j, _mm512_add_ps(r2, eps))),
                );
                lx = _mm512_fmadd_ps(dx, t, lx);
                ly = _mm512_fmadd_ps(dy, t, ly);
                lz = _mm512_fmadd_ps(dz, t, lz);
            }
        }
    }
    let sum = |v: __m512| _mm512_reduce_add_ps(v);
    out.acc += Vec3::new(sum(ax), sum(ay), sum(az));
    if VISCOSITY {
        out.lap += Vec3::new(sum(lx), sum(ly), sum(lz));
    }
    if SHEPARD {
        out.sw += sum(sw);
        out.sv += Vec3::new(sum(svx), sum(svy), sum(svz));
    }
}

/// 1 / d at sixteen positive values (AVX-512F) without the division, which is
/// not pipelined (one per 10 cycles): the 14-bit reciprocal refined by one
/// Newton step, y (2 - d y), within a few float roundings of 1 / d.
#[target_feature(enable = "avx512f")]
#[inline]
fn reciprocal16(d: __m512) -> __m512 {
    let y = _mm512_rcp14_ps(d);
    _mm512_mul_ps(y, _mm512_fnmadd_ps(d, y, _mm512_set1_ps(2.0)))
}
