//! `N` lanes as a plain array, lane by lane: the lane type of targets without
//! SSE or AVX-512, and a second implementation for the tests, which run the
//! generic physics at sixteen lanes on any CPU with it.

use std::ops::{Add, Div, Mul, Sub};

use glam::Vec3;

use super::{Real, V3};

#[derive(Debug, Clone, Copy)]
pub struct Portable<const N: usize>(pub [f32; N]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $tr for Portable<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: Self) -> Self {
                Portable(std::array::from_fn(|t| self.0[t] $op b.0[t]))
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl<const N: usize> Portable<N> {
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Self {
        Portable(self.0.map(f))
    }
}

impl<const N: usize> Real for Portable<N> {
    const WIDTH: usize = N;
    type Mask = [bool; N];
    type Index = ([u32; N], usize);

    #[inline(always)]
    fn splat(a: f32) -> Self {
        Portable([a; N])
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f32) -> Self {
        Portable(std::array::from_fn(f))
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        Portable(std::array::from_fn(|t| self.0[t].max(b.0[t])))
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        self * b + c
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f32::sqrt)
    }
    #[inline(always)]
    fn recip(self) -> Self {
        self.map(|a| 1.0 / a)
    }
    #[inline(always)]
    fn sqrt_and_inverse(self, floor: f32) -> (Self, Self) {
        let r = self.sqrt();
        (r, r.map(|r| 1.0 / r.max(floor)))
    }
    #[inline(always)]
    fn gt(self, b: Self) -> [bool; N] {
        std::array::from_fn(|t| self.0[t] > b.0[t])
    }
    #[inline(always)]
    fn lt(self, b: Self) -> [bool; N] {
        std::array::from_fn(|t| self.0[t] < b.0[t])
    }
    #[inline(always)]
    fn any(m: [bool; N]) -> bool {
        m.iter().any(|&b| b)
    }
    #[inline(always)]
    fn and(self, m: [bool; N]) -> Self {
        Portable(std::array::from_fn(|t| if m[t] { self.0[t] } else { 0.0 }))
    }
    #[inline(always)]
    fn sum(self) -> f32 {
        self.0.iter().sum()
    }
    #[inline(always)]
    fn store(self, out: &mut [f32]) {
        out[..N].copy_from_slice(&self.0);
    }
    #[inline(always)]
    fn load(s: &[f32]) -> Self {
        Portable(s[..N].try_into().unwrap())
    }
    #[inline(always)]
    fn indices(j: &[u32], n: usize) -> (Self::Index, [bool; N]) {
        assert!(
            !j.is_empty() && j.len() <= N && j.iter().all(|&k| (k as usize) < n),
            "neighbour index out of range"
        );
        let idx = std::array::from_fn(|t| j.get(t).copied().unwrap_or(j[0]));
        ((idx, n), std::array::from_fn(|t| t < j.len()))
    }
    #[inline(always)]
    fn gather(p: &[f32], (j, _): Self::Index) -> Self {
        Portable(j.map(|k| p[k as usize]))
    }
    #[inline(always)]
    fn gather3(p: &[Vec3], (j, _): Self::Index) -> V3<Self> {
        V3 {
            x: Portable(j.map(|k| p[k as usize].x)),
            y: Portable(j.map(|k| p[k as usize].y)),
            z: Portable(j.map(|k| p[k as usize].z)),
        }
    }
    #[inline(always)]
    fn gather3_from(p: &[Vec3], (j, _): Self::Index, from: u32) -> V3<Self> {
        let at = |k: u32| k.checked_sub(from).map_or(Vec3::ZERO, |k| p[k as usize]);
        V3 {
            x: Portable(j.map(|k| at(k).x)),
            y: Portable(j.map(|k| at(k).y)),
            z: Portable(j.map(|k| at(k).z)),
        }
    }
}
