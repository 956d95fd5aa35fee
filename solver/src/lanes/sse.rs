//! Four SSE lanes (SSE and SSE2, part of every x86_64 target, so no run-time
//! check). Gathers are four scalar loads; the division and square root are
//! exact (SSE's 12-bit estimates would need a Newton step that costs what
//! they save at this width).

use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Sub};

use glam::Vec3;

use super::{Real, V3};

#[derive(Clone, Copy)]
pub struct F32x4(pub __m128);

// SAFETY (every `unsafe` block of this file): SSE and SSE2 intrinsics, which
// every x86_64 target has, on values, or on memory read through a checked slice.
macro_rules! binary {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for F32x4 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: Self) -> Self {
                F32x4(unsafe { $intr(self.0, b.0) })
            }
        }
    };
}
binary!(Add, add, _mm_add_ps);
binary!(Sub, sub, _mm_sub_ps);
binary!(Mul, mul, _mm_mul_ps);
binary!(Div, div, _mm_div_ps);

/// Four lanes `f(0), .., f(3)`.
#[inline(always)]
fn set(mut f: impl FnMut(usize) -> f32) -> F32x4 {
    let (a, b, c, d) = (f(0), f(1), f(2), f(3));
    F32x4(unsafe { _mm_set_ps(d, c, b, a) })
}

impl Real for F32x4 {
    const WIDTH: usize = 4;
    /// All bits set in the lanes that pass.
    type Mask = __m128;
    type Index = [u32; 4];

    #[inline(always)]
    fn splat(a: f32) -> Self {
        F32x4(unsafe { _mm_set1_ps(a) })
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f32) -> Self {
        set(f)
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        F32x4(unsafe { _mm_max_ps(self.0, b.0) })
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        self * b + c
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F32x4(unsafe { _mm_sqrt_ps(self.0) })
    }
    #[inline(always)]
    fn recip(self) -> Self {
        Self::splat(1.0) / self
    }
    #[inline(always)]
    fn sqrt_and_inverse(self, floor: f32) -> (Self, Self) {
        let r = self.sqrt();
        (r, r.max(Self::splat(floor)).recip())
    }
    #[inline(always)]
    fn gt(self, b: Self) -> __m128 {
        unsafe { _mm_cmpgt_ps(self.0, b.0) }
    }
    #[inline(always)]
    fn lt(self, b: Self) -> __m128 {
        unsafe { _mm_cmplt_ps(self.0, b.0) }
    }
    #[inline(always)]
    fn any(m: __m128) -> bool {
        unsafe { _mm_movemask_ps(m) != 0 }
    }
    #[inline(always)]
    fn and(self, m: __m128) -> Self {
        F32x4(unsafe { _mm_and_ps(self.0, m) })
    }
    #[inline(always)]
    fn sum(self) -> f32 {
        let mut l = [0.0f32; 4];
        self.store(&mut l);
        (l[0] + l[1]) + (l[2] + l[3])
    }
    #[inline(always)]
    fn store(self, out: &mut [f32]) {
        let out = &mut out[..4];
        unsafe { _mm_storeu_ps(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn load(s: &[f32]) -> Self {
        let s = &s[..4];
        F32x4(unsafe { _mm_loadu_ps(s.as_ptr()) })
    }
    #[inline(always)]
    fn indices(j: &[u32], n: usize) -> ([u32; 4], __m128) {
        let len = j.len();
        assert!(
            (1..=4).contains(&len) && j.iter().all(|&k| (k as usize) < n),
            "neighbour index out of range"
        );
        let idx = std::array::from_fn(|t| if t < len { j[t] } else { j[0] });
        let on = f32::from_bits(u32::MAX);
        (idx, set(|t| if t < len { on } else { 0.0 }).0)
    }
    #[inline(always)]
    fn gather(p: &[f32], j: [u32; 4]) -> Self {
        set(|t| p[j[t] as usize])
    }
    #[inline(always)]
    fn gather3(p: &[Vec3], j: [u32; 4]) -> V3<Self> {
        let v = j.map(|k| p[k as usize]);
        V3 {
            x: set(|t| v[t].x),
            y: set(|t| v[t].y),
            z: set(|t| v[t].z),
        }
    }
    #[inline(always)]
    fn gather3_from(p: &[Vec3], j: [u32; 4], from: u32) -> V3<Self> {
        let v = j.map(|k| k.checked_sub(from).map_or(Vec3::ZERO, |k| p[k as usize]));
        V3 {
            x: set(|t| v[t].x),
            y: set(|t| v[t].y),
            z: set(|t| v[t].z),
        }
    }
}
