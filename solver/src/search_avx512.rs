//! The neighbour search's candidate test sixteen candidates at a time in
//! AVX-512 lanes on CPUs that have AVX-512F (detected at run time; the SSE2
//! path of `neighbours.rs`, four at a time, runs otherwise or with
//! `WCSPH_LANES=4`). The same test and the same density summation (eq. 5), only
//! wider: a run of 24 candidates is two masked groups instead of six groups and
//! a scalar rest.

use std::arch::x86_64::*;

use glam::Vec3;

use crate::kernel::Kernel;
use crate::neighbours::BitWriter;

/// Lane mask of the first `n` (at most 16) lanes.
#[inline(always)]
pub(crate) fn first(n: usize) -> u16 {
    if n >= 16 { u16::MAX } else { (1u16 << n) - 1 }
}

/// Up to 16 consecutive points as x, y and z lanes (lanes past `c.len()` are
/// 0): three masked loads of the 3 n floats, and two two-source permutes per
/// coordinate.
#[target_feature(enable = "avx512f")]
#[inline]
fn load16(c: &[Vec3]) -> (__m512, __m512, __m512) {
    let floats = 3 * c.len().min(16);
    let p = c.as_ptr() as *const f32;
    // Float k of the 48 is lane k % 16 of a, b or d; point t's x is float 3 t.
    const X1: [i32; 16] = [0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 30, 0, 0, 0, 0, 0];
    const X2: [i32; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 17, 20, 23, 26, 29];
    const Y1: [i32; 16] = [1, 4, 7, 10, 13, 16, 19, 22, 25, 28, 31, 0, 0, 0, 0, 0];
    const Y2: [i32; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 18, 21, 24, 27, 30];
    const Z1: [i32; 16] = [2, 5, 8, 11, 14, 17, 20, 23, 26, 29, 0, 0, 0, 0, 0, 0];
    const Z2: [i32; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 16, 19, 22, 25, 28, 31];
    // SAFETY: `Vec3` is three packed f32 (`repr(C)`), so the points are `floats`
    // consecutive floats from `p`; each masked load reads only its unmasked
    // lanes, which lie among them (masked-off lanes are neither read nor
    // faulted on), and the offsets use wrapping arithmetic.
    unsafe {
        let a = _mm512_maskz_loadu_ps(first(floats), p);
        let b = _mm512_maskz_loadu_ps(first(floats.saturating_sub(16)), p.wrapping_add(16));
        let d = _mm512_maskz_loadu_ps(first(floats.saturating_sub(32)), p.wrapping_add(32));
        let idx = |t: &[i32; 16]| _mm512_loadu_si512(t.as_ptr() as *const _);
        let x = _mm512_permutex2var_ps(_mm512_permutex2var_ps(a, idx(&X1), b), idx(&X2), d);
        let y = _mm512_permutex2var_ps(_mm512_permutex2var_ps(a, idx(&Y1), b), idx(&Y2), d);
        let z = _mm512_permutex2var_ps(_mm512_permutex2var_ps(a, idx(&Z1), b), idx(&Z2), d);
        (x, y, z)
    }
}

/// The 16-lane form of `neighbours::collect_within`: appends to `bits` one bit
/// per candidate in `s..e` of `x`, set for those closer than sqrt(h2) to `xi`
/// (with `SKIP`, except `skip`), and with `DENSITY` adds their W (times
/// `weight`) to the lanes of `sum`.
#[allow(clippy::too_many_arguments)]
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn collect_within16<const DENSITY: bool, const SKIP: bool>(
    xi: Vec3,
    h2: f32,
    x: &[Vec3],
    s: u32,
    e: u32,
    skip: u32,
    bits: &mut BitWriter<'_>,
    kernel: Option<&Kernel>,
    weight: Option<&[f32]>,
    sum: &mut __m512,
) {
    let run = &x[s as usize..e as usize];
    let (cx, cy, cz) = (
        _mm512_set1_ps(xi.x),
        _mm512_set1_ps(xi.y),
        _mm512_set1_ps(xi.z),
    );
    let reach = _mm512_set1_ps(h2);
    let mut base = s;
    // Groups of sixteen, the last one masked. (Splitting off the whole groups
    // for unmasked loads measured slower, in the next pass as well.)
    for chunk in run.chunks(16) {
        let n = chunk.len();
        let valid = first(n);
        let (px, py, pz) = load16(chunk);
        let dx = _mm512_sub_ps(px, cx);
        let dy = _mm512_sub_ps(py, cy);
        let dz = _mm512_sub_ps(pz, cz);
        let d2 = _mm512_fmadd_ps(dx, dx, _mm512_fmadd_ps(dy, dy, _mm512_mul_ps(dz, dz)));
        let mut mask = _mm512_mask_cmp_ps_mask::<_CMP_LT_OQ>(valid, d2, reach) as u32;
        if DENSITY
            && mask != 0
            && let Some(kernel) = kernel
        {
            let w = kernel.w_sq16(d2);
            let w = match weight {
                Some(wt) => {
                    let g = &wt[base as usize..base as usize + n];
                    // SAFETY: reads the n unmasked lanes, the n floats of `g`.
                    _mm512_mul_ps(w, unsafe { _mm512_maskz_loadu_ps(valid, g.as_ptr()) })
                }
                None => w,
            };
            // Only the candidates' lanes: the others hold points at the origin.
            *sum = _mm512_mask_add_ps(*sum, valid, *sum, w);
        }
        if SKIP && skip.wrapping_sub(base) < 16 {
            mask &= !(1 << (skip - base));
        }
        bits.push(mask as u64, n as u32);
        base += n as u32;
    }
}

/// The sum of the 16 lanes.
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn reduce16(v: __m512) -> f32 {
    _mm512_reduce_add_ps(v)
}

/// Whether this CPU has AVX-512F, which the 16-lane search needs.
pub(crate) fn available() -> bool {
    static HAS: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *HAS.get_or_init(|| std::arch::is_x86_feature_detected!("avx512f"))
}

/// Whether the sixteen lanes are wanted: yes unless `WCSPH_LANES=4` asks for
/// the four SSE2 lanes (a benchmarking switch; README, Benchmark). Any other
/// value is reported once and means sixteen.
pub(crate) fn requested() -> bool {
    static ASKED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ASKED.get_or_init(|| match std::env::var("WCSPH_LANES") {
        Err(_) => true,
        Ok(v) => match v.trim() {
            "16" => true,
            "4" => false,
            other => {
                eprintln!(
                    "warning: WCSPH_LANES={other:?} is neither 4 nor 16; using sixteen lanes \
                     (set WCSPH_LANES=4 for the SSE2 path)"
                );
                true
            }
        },
    })
}
