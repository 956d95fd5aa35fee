//! Smoothing kernels W(r, h) with compact support radius h, and their gradients.

use common::scene::KernelKind;
use glam::Vec3;
use std::f32::consts::PI;

/// A kernel with its support radius baked in.
#[derive(Debug, Clone, Copy)]
pub struct Kernel {
    kind: KernelKind,
    /// Support radius h: W(r) = 0 for r >= h.
    pub support_radius: f32,
    h2: f32,
    inv_h: f32,
    sigma: f32,
}

impl Kernel {
    pub fn new(kind: KernelKind, support_radius: f32) -> Self {
        let h = support_radius;
        let sigma = match kind {
            // Monaghan 1992, written with q = r / h on [0, 1] (as in SPlisHSPlasH).
            KernelKind::CubicSpline => 8.0 / (PI * h * h * h),
            // Wendland 1995, C2 in 3D: 21 / (2 pi h^3) (1 - q)^4 (1 + 4 q).
            KernelKind::WendlandC2 => 21.0 / (2.0 * PI * h * h * h),
        };
        Self {
            kind,
            support_radius: h,
            h2: h * h,
            inv_h: 1.0 / h,
            sigma,
        }
    }

    pub fn kind(&self) -> KernelKind {
        self.kind
    }

    /// W(r) for a distance r.
    #[inline(always)]
    pub fn w(&self, r: f32) -> f32 {
        let q = r * self.inv_h;
        if q >= 1.0 {
            return 0.0;
        }
        match self.kind {
            // Branch-free: 6 (q^3 - q^2) + 1 on [0, 1/2] and 2 (1 - q)^3 on [1/2, 1] are
            // 2 (1 - q)^3 - 8 (1/2 - q)_+^3.
            KernelKind::CubicSpline => {
                let t = 1.0 - q;
                let u = (0.5 - q).max(0.0);
                self.sigma * (2.0 * t * t * t - 8.0 * u * u * u)
            }
            KernelKind::WendlandC2 => {
                let t = 1.0 - q;
                let t2 = t * t;
                self.sigma * t2 * t2 * (1.0 + 4.0 * q)
            }
        }
    }

    /// dW/dr at r (negative inside the support).
    #[inline(always)]
    pub fn dw_dr(&self, r: f32) -> f32 {
        let q = r * self.inv_h;
        if q >= 1.0 {
            return 0.0;
        }
        let s = self.sigma * self.inv_h;
        match self.kind {
            KernelKind::CubicSpline => {
                let t = 1.0 - q;
                let u = (0.5 - q).max(0.0);
                s * (24.0 * u * u - 6.0 * t * t)
            }
            KernelKind::WendlandC2 => {
                let t = 1.0 - q;
                s * -20.0 * q * t * t * t
            }
        }
    }

    /// grad_i W(x_i - x_j) for x_ij = x_i - x_j at distance r = |x_ij| (r > 0).
    #[inline(always)]
    pub fn grad_w(&self, x_ij: Vec3, r: f32) -> Vec3 {
        if r <= 1e-12 * self.support_radius {
            return Vec3::ZERO;
        }
        x_ij * (self.dw_dr(r) / r)
    }

    /// W at four squared distances at once (SSE2, part of every x86_64 target):
    /// the branch-free forms of [`Kernel::w`] with q clamped to the support, so a
    /// lane at or beyond the support radius gives 0 and a lane at 0 gives W(0).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub fn w_sq4(&self, d2: std::arch::x86_64::__m128) -> std::arch::x86_64::__m128 {
        use std::arch::x86_64::*;
        // SAFETY: SSE and SSE2 intrinsics on values only (no pointers).
        unsafe {
            let q = _mm_mul_ps(_mm_sqrt_ps(d2), _mm_set1_ps(self.inv_h));
            let t = _mm_max_ps(_mm_sub_ps(_mm_set1_ps(1.0), q), _mm_setzero_ps());
            let t2 = _mm_mul_ps(t, t);
            let w = match self.kind {
                KernelKind::CubicSpline => {
                    let u = _mm_max_ps(_mm_sub_ps(_mm_set1_ps(0.5), q), _mm_setzero_ps());
                    let u3 = _mm_mul_ps(_mm_mul_ps(u, u), u);
                    _mm_sub_ps(
                        _mm_mul_ps(_mm_set1_ps(2.0), _mm_mul_ps(t2, t)),
                        _mm_mul_ps(_mm_set1_ps(8.0), u3),
                    )
                }
                KernelKind::WendlandC2 => _mm_mul_ps(
                    _mm_mul_ps(t2, t2),
                    _mm_add_ps(_mm_set1_ps(1.0), _mm_mul_ps(_mm_set1_ps(4.0), q)),
                ),
            };
            _mm_mul_ps(w, _mm_set1_ps(self.sigma))
        }
    }

    /// r = sqrt(d2) and 1 / r at sixteen squared distances (AVX-512F), without
    /// a square root and a division, which are not pipelined (one per 10-12
    /// cycles each): the 14-bit reciprocal square root refined by one Newton step,
    /// y (3/2 - d2 y^2 / 2), within a few float roundings of the exact values.
    /// d2 is floored at (1e-12 h)^2 for the reciprocal, so d2 = 0 gives r = 0.
    /// (For W alone, which needs r only, the square root measured as fast.)
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    #[inline]
    fn r_and_inverse16(
        &self,
        d2: std::arch::x86_64::__m512,
    ) -> (std::arch::x86_64::__m512, std::arch::x86_64::__m512) {
        use std::arch::x86_64::*;
        let set1 = |a: f32| _mm512_set1_ps(a);
        let tiny = 1e-12 * self.support_radius;
        let y0 = _mm512_rsqrt14_ps(_mm512_max_ps(d2, set1(tiny * tiny)));
        let r0 = _mm512_mul_ps(d2, y0);
        // 3/2 - d2 y0^2 / 2, with d2 y0 = r0.
        let k = _mm512_fnmadd_ps(_mm512_mul_ps(r0, y0), set1(0.5), set1(1.5));
        (_mm512_mul_ps(r0, k), _mm512_mul_ps(y0, k))
    }

    /// W at sixteen squared distances at once (AVX-512F), as [`Kernel::w_sq4`].
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    #[inline]
    pub(crate) fn w_sq16(&self, d2: std::arch::x86_64::__m512) -> std::arch::x86_64::__m512 {
        use std::arch::x86_64::*;
        let set1 = |a: f32| _mm512_set1_ps(a);
        let q = _mm512_mul_ps(_mm512_sqrt_ps(d2), set1(self.inv_h));
        let t = _mm512_max_ps(_mm512_sub_ps(set1(1.0), q), _mm512_setzero_ps());
        let t2 = _mm512_mul_ps(t, t);
        let w = match self.kind {
            KernelKind::CubicSpline => {
                let u = _mm512_max_ps(_mm512_sub_ps(set1(0.5), q), _mm512_setzero_ps());
                let u3 = _mm512_mul_ps(_mm512_mul_ps(u, u), u);
                _mm512_sub_ps(
                    _mm512_mul_ps(set1(2.0), _mm512_mul_ps(t2, t)),
                    _mm512_mul_ps(set1(8.0), u3),
                )
            }
            KernelKind::WendlandC2 => _mm512_mul_ps(
                _mm512_mul_ps(t2, t2),
                _mm512_add_ps(set1(1.0), _mm512_mul_ps(set1(4.0), q)),
            ),
        };
        _mm512_mul_ps(w, set1(self.sigma))
    }

    /// dW/dr / r at sixteen squared distances at once (AVX-512F), as
    /// [`Kernel::grad_factor_sq4`].
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    #[inline]
    pub(crate) fn grad_factor_sq16(
        &self,
        d2: std::arch::x86_64::__m512,
    ) -> std::arch::x86_64::__m512 {
        use std::arch::x86_64::*;
        let set1 = |a: f32| _mm512_set1_ps(a);
        let tiny = 1e-12 * self.support_radius;
        let (r, inv_r) = self.r_and_inverse16(d2);
        let q = _mm512_mul_ps(r, set1(self.inv_h));
        let t = _mm512_max_ps(_mm512_sub_ps(set1(1.0), q), _mm512_setzero_ps());
        let dw = match self.kind {
            KernelKind::CubicSpline => {
                let u = _mm512_max_ps(_mm512_sub_ps(set1(0.5), q), _mm512_setzero_ps());
                _mm512_sub_ps(
                    _mm512_mul_ps(set1(24.0), _mm512_mul_ps(u, u)),
                    _mm512_mul_ps(set1(6.0), _mm512_mul_ps(t, t)),
                )
            }
            KernelKind::WendlandC2 => _mm512_mul_ps(
                _mm512_mul_ps(set1(-20.0), q),
                _mm512_mul_ps(_mm512_mul_ps(t, t), t),
            ),
        };
        let f = _mm512_mul_ps(_mm512_mul_ps(dw, set1(self.sigma * self.inv_h)), inv_r);
        _mm512_maskz_mov_ps(_mm512_cmp_ps_mask::<_CMP_GT_OQ>(r, set1(tiny)), f)
    }

    /// dW/dr / r at four squared distances at once, the factor of x_ij in
    /// grad W_ij ([`Kernel::grad_w`]): 0 at and beyond the support radius, and 0 for
    /// coincident points (as `grad_w`).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub fn grad_factor_sq4(&self, d2: std::arch::x86_64::__m128) -> std::arch::x86_64::__m128 {
        use std::arch::x86_64::*;
        let tiny = 1e-12 * self.support_radius;
        // SAFETY: SSE and SSE2 intrinsics on values only (no pointers).
        unsafe {
            let r = _mm_sqrt_ps(d2);
            let q = _mm_mul_ps(r, _mm_set1_ps(self.inv_h));
            let t = _mm_max_ps(_mm_sub_ps(_mm_set1_ps(1.0), q), _mm_setzero_ps());
            let dw = match self.kind {
                KernelKind::CubicSpline => {
                    let u = _mm_max_ps(_mm_sub_ps(_mm_set1_ps(0.5), q), _mm_setzero_ps());
                    _mm_sub_ps(
                        _mm_mul_ps(_mm_set1_ps(24.0), _mm_mul_ps(u, u)),
                        _mm_mul_ps(_mm_set1_ps(6.0), _mm_mul_ps(t, t)),
                    )
                }
                KernelKind::WendlandC2 => _mm_mul_ps(
                    _mm_mul_ps(_mm_set1_ps(-20.0), q),
                    _mm_mul_ps(_mm_mul_ps(t, t), t),
                ),
            };
            let f = _mm_div_ps(_mm_mul_ps(dw, _mm_set1_ps(self.sigma * self.inv_h)), r);
            _mm_and_ps(f, _mm_cmpgt_ps(r, _mm_set1_ps(tiny)))
        }
    }

    /// Squared support radius, for neighbour tests.
    #[inline(always)]
    pub fn support_radius2(&self) -> f32 {
        self.h2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KINDS: [KernelKind; 2] = [KernelKind::CubicSpline, KernelKind::WendlandC2];

    /// Midpoint-rule integral of W over a cube lattice covering the support.
    fn integral(k: &Kernel, n: i32) -> f64 {
        let h = k.support_radius as f64;
        let d = 2.0 * h / n as f64;
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                for l in 0..n {
                    let p = [i, j, l].map(|c| -h + (c as f64 + 0.5) * d);
                    let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                    sum += k.w(r as f32) as f64;
                }
            }
        }
        sum * d * d * d
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn four_lane_kernels_match_the_scalar_ones() {
        use std::arch::x86_64::*;
        let lanes = |v| {
            let mut l = [0.0f32; 4];
            // SAFETY: stores four floats into an array of four.
            unsafe { _mm_storeu_ps(l.as_mut_ptr(), v) };
            l
        };
        for kind in KINDS {
            let h = 0.04;
            let k = Kernel::new(kind, h);
            // 0, inside both branches of the cubic, at and beyond the support.
            for r in [
                [0.0, 0.1, 0.3, 0.49],
                [0.5, 0.7, 0.99, 1.0],
                [1.2, 0.05, 0.6, 2.0],
            ] {
                let r = r.map(|q| q * h);
                let d2 = r.map(|r| r * r);
                // SAFETY: loads four floats from an array of four.
                let v = unsafe { _mm_loadu_ps(d2.as_ptr()) };
                let (w, f) = (lanes(k.w_sq4(v)), lanes(k.grad_factor_sq4(v)));
                for t in 0..4 {
                    let g = k.grad_w(Vec3::new(r[t], 0.0, 0.0), r[t]).x;
                    let scale = k.w(0.0);
                    assert!(
                        (w[t] - k.w(r[t])).abs() <= 1e-6 * scale,
                        "{kind:?} W at {}",
                        r[t]
                    );
                    assert!(
                        (f[t] * r[t] - g).abs() <= 1e-5 * k.dw_dr(0.5 * h).abs(),
                        "{kind:?} grad at {}: {} against {g}",
                        r[t],
                        f[t] * r[t]
                    );
                }
            }
        }
    }

    /// The sixteen-lane forms (square root by a refined reciprocal estimate)
    /// against the scalar ones, over the support and beyond it, at 0 (the
    /// particle's own W(0)) and at the search's padding distance (1e30 m^2).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn sixteen_lane_kernels_match_the_scalar_ones() {
        use std::arch::x86_64::*;
        if !crate::search_avx512::lanes_for_test("the sixteen-lane kernels") {
            return;
        }
        #[target_feature(enable = "avx512f")]
        fn lanes(k: &Kernel, d2: &[f32; 16]) -> ([f32; 16], [f32; 16]) {
            let (mut w, mut f) = ([0.0f32; 16], [0.0f32; 16]);
            // SAFETY: 16 floats from and to arrays of 16.
            unsafe {
                let v = _mm512_loadu_ps(d2.as_ptr());
                _mm512_storeu_ps(w.as_mut_ptr(), k.w_sq16(v));
                _mm512_storeu_ps(f.as_mut_ptr(), k.grad_factor_sq16(v));
            }
            (w, f)
        }
        for kind in KINDS {
            let h = 0.04;
            let k = Kernel::new(kind, h);
            let mut r: Vec<f32> = (0..=300).map(|t| t as f32 / 250.0 * h).collect();
            r.extend([1e-9 * h, 1e-3 * h, 0.5 * h, h, 3e15]);
            r.resize(r.len().div_ceil(16) * 16, 0.0);
            for chunk in r.chunks(16) {
                let d2: [f32; 16] = std::array::from_fn(|t| chunk[t] * chunk[t]);
                // SAFETY: this CPU has AVX-512F (checked above).
                let (w, f) = unsafe { lanes(&k, &d2) };
                for t in 0..16 {
                    let (r, wr) = (chunk[t], k.w(chunk[t]));
                    assert!(
                        (w[t] - wr).abs() <= 1e-6 * k.w(0.0),
                        "{kind:?} W at {r}: {} against {wr}",
                        w[t]
                    );
                    let g = k.grad_w(Vec3::new(r, 0.0, 0.0), r).x;
                    assert!(
                        (f[t] * r - g).abs() <= 1e-5 * k.dw_dr(0.5 * h).abs(),
                        "{kind:?} grad at {r}: {} against {g}",
                        f[t] * r
                    );
                }
            }
        }
    }

    #[test]
    fn kernels_integrate_to_one() {
        for kind in KINDS {
            for h in [0.02, 1.0] {
                let k = Kernel::new(kind, h);
                let i = integral(&k, 120);
                assert!((i - 1.0).abs() < 2e-3, "{kind:?} h={h}: integral {i}");
            }
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        for kind in KINDS {
            let h = 0.1;
            let k = Kernel::new(kind, h);
            let eps = 1e-4 * h;
            for &(x, y, z) in &[
                (0.01, 0.02, 0.03),
                (0.04, -0.03, 0.01),
                (-0.06, 0.05, 0.02),
                (0.0, 0.0, 0.09),
            ] {
                let p = Vec3::new(x, y, z);
                let g = k.grad_w(p, p.length());
                for axis in 0..3 {
                    let mut e = Vec3::ZERO;
                    e[axis] = eps;
                    let fd = (k.w((p + e).length()) - k.w((p - e).length())) / (2.0 * eps);
                    let scale = k.dw_dr(0.5 * h).abs();
                    assert!(
                        (fd - g[axis]).abs() < 2e-3 * scale,
                        "{kind:?} at {p} axis {axis}: fd {fd} vs {}",
                        g[axis]
                    );
                }
            }
            // Vanishes at and beyond the support radius.
            assert_eq!(k.w(h), 0.0);
            assert_eq!(k.grad_w(Vec3::new(h, 0.0, 0.0), h), Vec3::ZERO);
        }
    }
}
