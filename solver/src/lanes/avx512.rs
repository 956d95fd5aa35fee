//! Sixteen AVX-512F lanes. Gathers are hardware gathers of indices checked
//! once per group; 1 / x and 1 / sqrt x are the 14-bit estimates refined by
//! one Newton step, because the division and the square root are not
//! pipelined (one per 10-12 cycles each).
//!
//! Every operation is `#[inline(always)]` and is only ever run inside
//! `lanes::run_avx512`, a function compiled for AVX-512F, which
//! `Width::dispatch` enters only where the CPU has it: that is what makes the
//! `unsafe` blocks below sound, and the type is not constructed elsewhere
//! (outside the tests of this crate, which check the CPU first).

use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Sub};

use glam::Vec3;

use super::{Real, V3, first};

#[derive(Clone, Copy)]
pub struct F32x16(pub __m512);

/// Sixteen indices and the array length they were checked against.
#[derive(Clone, Copy)]
pub struct Index16 {
    j: __m512i,
    n: usize,
}

// SAFETY (every `unsafe` block of this file without its own comment):
// AVX-512F intrinsics, run only where the CPU has it (see the module's
// comment), on values or on memory read through a checked slice.
macro_rules! binary {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for F32x16 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: Self) -> Self {
                F32x16(unsafe { $intr(self.0, b.0) })
            }
        }
    };
}
binary!(Add, add, _mm512_add_ps);
binary!(Sub, sub, _mm512_sub_ps);
binary!(Mul, mul, _mm512_mul_ps);
binary!(Div, div, _mm512_div_ps);

impl Real for F32x16 {
    const WIDTH: usize = 16;
    const AVX512: bool = true;
    type Mask = __mmask16;
    type Index = Index16;

    #[inline(always)]
    fn splat(a: f32) -> Self {
        F32x16(unsafe { _mm512_set1_ps(a) })
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f32) -> Self {
        let a: [f32; 16] = std::array::from_fn(f);
        Self::load(&a)
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        F32x16(unsafe { _mm512_max_ps(self.0, b.0) })
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        F32x16(unsafe { _mm512_fmadd_ps(self.0, b.0, c.0) })
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F32x16(unsafe { _mm512_sqrt_ps(self.0) })
    }
    /// y (2 - d y) from the 14-bit estimate y.
    #[inline(always)]
    fn recip(self) -> Self {
        unsafe {
            let y = _mm512_rcp14_ps(self.0);
            F32x16(_mm512_mul_ps(
                y,
                _mm512_fnmadd_ps(self.0, y, _mm512_set1_ps(2.0)),
            ))
        }
    }
    /// y (3/2 - d2 y^2 / 2) from the 14-bit estimate y of 1 / sqrt(max(d2,
    /// floor^2)), and r = d2 y refined alike: r is sqrt(d2) where that is at
    /// least `floor`, and below `floor` where it is not.
    #[inline(always)]
    fn sqrt_and_inverse(self, floor: f32) -> (Self, Self) {
        unsafe {
            let y0 = _mm512_rsqrt14_ps(_mm512_max_ps(self.0, _mm512_set1_ps(floor * floor)));
            let r0 = _mm512_mul_ps(self.0, y0);
            let k = _mm512_fnmadd_ps(
                _mm512_mul_ps(r0, y0),
                _mm512_set1_ps(0.5),
                _mm512_set1_ps(1.5),
            );
            (F32x16(_mm512_mul_ps(r0, k)), F32x16(_mm512_mul_ps(y0, k)))
        }
    }
    #[inline(always)]
    fn gt(self, b: Self) -> __mmask16 {
        unsafe { _mm512_cmp_ps_mask::<_CMP_GT_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn lt(self, b: Self) -> __mmask16 {
        unsafe { _mm512_cmp_ps_mask::<_CMP_LT_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn any(m: __mmask16) -> bool {
        m != 0
    }
    #[inline(always)]
    fn and(self, m: __mmask16) -> Self {
        F32x16(unsafe { _mm512_maskz_mov_ps(m, self.0) })
    }
    #[inline(always)]
    fn sum(self) -> f32 {
        unsafe { _mm512_reduce_add_ps(self.0) }
    }
    #[inline(always)]
    fn store(self, out: &mut [f32]) {
        let out = &mut out[..16];
        unsafe { _mm512_storeu_ps(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn load(s: &[f32]) -> Self {
        let s = &s[..16];
        F32x16(unsafe { _mm512_loadu_ps(s.as_ptr()) })
    }
    #[inline(always)]
    fn indices(j: &[u32], n: usize) -> (Index16, __mmask16) {
        assert!(
            (1..=16).contains(&j.len()) && n <= i32::MAX as usize / 3,
            "neighbour index out of range: {} indices, {n} points",
            j.len()
        );
        let valid = first(j.len());
        unsafe {
            // SAFETY: reads only the unmasked lanes, the j.len() indices of `j`.
            let idx = _mm512_mask_loadu_epi32(
                _mm512_set1_epi32(j[0] as i32),
                valid,
                j.as_ptr() as *const i32,
            );
            assert_eq!(
                _mm512_cmpge_epu32_mask(idx, _mm512_set1_epi32(n as i32)),
                0,
                "neighbour index out of range"
            );
            (Index16 { j: idx, n }, valid)
        }
    }
    #[inline(always)]
    fn gather(p: &[f32], j: Index16) -> Self {
        assert!(
            p.len() >= j.n,
            "gathered array shorter than its indices' range"
        );
        // SAFETY: every lane's index is below j.n <= p.len() (checked in `indices`).
        F32x16(unsafe { _mm512_i32gather_ps::<4>(j.j, p.as_ptr()) })
    }
    #[inline(always)]
    fn gather3(p: &[Vec3], j: Index16) -> V3<Self> {
        assert!(
            p.len() >= j.n,
            "gathered array shorter than its indices' range"
        );
        let f = p.as_ptr() as *const f32;
        // SAFETY: `Vec3` is three packed f32, so point k's coordinates are
        // floats 3 k, 3 k + 1, 3 k + 2 from `f`, with k < j.n <= p.len(); 3 k + 2
        // fits in an i32 (j.n <= i32::MAX / 3, checked in `indices`).
        unsafe {
            let j3 = _mm512_add_epi32(j.j, _mm512_add_epi32(j.j, j.j));
            V3 {
                x: F32x16(_mm512_i32gather_ps::<4>(j3, f)),
                y: F32x16(_mm512_i32gather_ps::<4>(j3, f.wrapping_add(1))),
                z: F32x16(_mm512_i32gather_ps::<4>(j3, f.wrapping_add(2))),
            }
        }
    }
    #[inline(always)]
    fn gather3_from(p: &[Vec3], j: Index16, from: u32) -> V3<Self> {
        assert!(
            p.len() + from as usize >= j.n,
            "gathered array shorter than its indices' range"
        );
        let f = p.as_ptr() as *const f32;
        // SAFETY: the lanes with from <= k < j.n read floats 3 (k - from) + 0, 1,
        // 2 of the 3 p.len() floats at `f`; the other lanes are masked and read
        // nothing.
        unsafe {
            let zero = _mm512_setzero_ps();
            let moving = _mm512_cmpge_epu32_mask(j.j, _mm512_set1_epi32(from as i32));
            if moving == 0 {
                return V3::zero();
            }
            let k = _mm512_sub_epi32(j.j, _mm512_set1_epi32(from as i32));
            let k3 = _mm512_add_epi32(k, _mm512_add_epi32(k, k));
            // (No closure here: it would not be compiled for AVX-512F.)
            V3 {
                x: F32x16(_mm512_mask_i32gather_ps::<4>(zero, moving, k3, f)),
                y: F32x16(_mm512_mask_i32gather_ps::<4>(
                    zero,
                    moving,
                    k3,
                    f.wrapping_add(1),
                )),
                z: F32x16(_mm512_mask_i32gather_ps::<4>(
                    zero,
                    moving,
                    k3,
                    f.wrapping_add(2),
                )),
            }
        }
    }
}
