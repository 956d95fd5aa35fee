//! One lane: plain f32, the reference instance of the generic physics.

use glam::Vec3;

use super::{Real, V3};

impl Real for f32 {
    const WIDTH: usize = 1;
    type Mask = bool;
    type Index = usize;

    #[inline(always)]
    fn splat(a: f32) -> Self {
        a
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f32) -> Self {
        f(0)
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        f32::max(self, b)
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        // Not `f32::mul_add`: without FMA in the target that is a library call.
        self * b + c
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn recip(self) -> Self {
        1.0 / self
    }
    #[inline(always)]
    fn sqrt_and_inverse(self, floor: f32) -> (Self, Self) {
        let r = f32::sqrt(self);
        (r, 1.0 / r.max(floor))
    }
    #[inline(always)]
    fn gt(self, b: Self) -> bool {
        self > b
    }
    #[inline(always)]
    fn lt(self, b: Self) -> bool {
        self < b
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn and(self, m: bool) -> Self {
        if m { self } else { 0.0 }
    }
    #[inline(always)]
    fn sum(self) -> f32 {
        self
    }
    #[inline(always)]
    fn store(self, out: &mut [f32]) {
        out[0] = self;
    }
    #[inline(always)]
    fn load(s: &[f32]) -> Self {
        s[0]
    }
    #[inline(always)]
    fn indices(j: &[u32], n: usize) -> (usize, bool) {
        let j = j[0] as usize;
        assert!(j < n, "neighbour index out of range");
        (j, true)
    }
    #[inline(always)]
    fn gather(p: &[f32], j: usize) -> Self {
        p[j]
    }
    #[inline(always)]
    fn gather3(p: &[Vec3], j: usize) -> V3<Self> {
        let v = p[j];
        V3 {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
    #[inline(always)]
    fn gather3_from(p: &[Vec3], j: usize, from: u32) -> V3<Self> {
        match j.checked_sub(from as usize) {
            Some(k) => Self::gather3(p, k),
            None => V3::zero(),
        }
    }
}
