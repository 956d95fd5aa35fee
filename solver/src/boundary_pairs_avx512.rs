//! The fluid-boundary terms of `boundary_pairs.rs` sixteen samples at a time in
//! AVX-512 lanes, with gathers: the same formulas, the reactions summed in the
//! lanes while the samples belong to one object.

use std::arch::x86_64::*;

use glam::{DVec3, Vec3};

use crate::boundary_pairs::{BoundaryInputs, Particle};
use crate::search_avx512::first;

/// The reaction lanes of one object: force and moment about the origin.
struct Reaction {
    object: u32,
    lanes: [__m512; 6],
    any: bool,
}

/// Returns the acceleration from the samples `kb` (of objects `objects`) and adds
/// their reactions to `reaction`.
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn sums16<const VISCOSITY: bool>(
    f: &BoundaryInputs<'_>,
    p: &Particle,
    kb: &[u32],
    objects: &[u32],
    reaction: &mut [[DVec3; 2]],
) -> Vec3 {
    let b = f.b;
    let n = b.x.len();
    let n_static = b.n_static;
    assert!(
        b.psi.len() == n
            && b.n.len() == n
            && (f.dp.is_empty() || f.dp.len() == n)
            && b.v.len() == n - n_static
            && n < i32::MAX as usize / 3
            && objects.len() == kb.len(),
        "one value of every field per sample"
    );
    let set1 = |a: f32| _mm512_set1_ps(a);
    let zero = _mm512_setzero_ps();
    let (xix, xiy, xiz) = (set1(p.x.x), set1(p.x.y), set1(p.x.z));
    let dpi = set1(p.dp);
    let viscous = VISCOSITY && f.viscosity != 0.0;
    let damped = f.damping > 0.0;
    let visc = set1(f.viscosity / p.rho);
    let damp = set1(f.damping / p.rho);
    let (eps, eps_d) = (set1(f.eps_h2), set1(f.eps_d));
    let (vix, viy, viz) = (set1(p.v.x), set1(p.v.y), set1(p.v.z));
    let u = p.v - p.v_mean;
    let (ux, uy, uz) = (set1(u.x), set1(u.y), set1(u.z));
    let m = set1(f.mass);
    let (mut ax, mut ay, mut az) = (zero, zero, zero);
    let mut r = Reaction {
        object: objects.first().copied().unwrap_or(0),
        lanes: [zero; 6],
        any: false,
    };
    let xp = b.x.as_ptr() as *const f32;
    let np = b.n.as_ptr() as *const f32;
    let vp = b.v.as_ptr() as *const f32;
    let len = _mm512_set1_epi32(n as i32);
    let first_moving = _mm512_set1_epi32(n_static as i32);
    for (chunk, obj) in kb.chunks(16).zip(objects.chunks(16)) {
        let valid = first(chunk.len());
        // SAFETY: reads the chunk's lanes only (at most 16 u32 of each slice).
        let (k, o) = unsafe {
            (
                _mm512_maskz_loadu_epi32(valid, chunk.as_ptr() as *const i32),
                _mm512_maskz_loadu_epi32(valid, obj.as_ptr() as *const i32),
            )
        };
        // Every gather below reads index k (or 3 k + 0, 1, 2) of an array of n
        // (or 3 n floats), or k - n_static of the bodies' velocities: checked here.
        assert_eq!(
            _mm512_mask_cmpge_epu32_mask(valid, k, len),
            0,
            "boundary neighbour index out of range"
        );
        let k3 = _mm512_add_epi32(k, _mm512_add_epi32(k, k));
        // SAFETY: the unmasked lanes' indices are < n (checked above), so each
        // gather reads inside its array; masked lanes read nothing.
        let gather = |mask: __mmask16, idx: __m512i, p: *const f32| unsafe {
            _mm512_mask_i32gather_ps::<4>(zero, mask, idx, p)
        };
        let bx = gather(valid, k3, xp);
        let by = gather(valid, k3, xp.wrapping_add(1));
        let bz = gather(valid, k3, xp.wrapping_add(2));
        let (dx, dy, dz) = (
            _mm512_sub_ps(xix, bx),
            _mm512_sub_ps(xiy, by),
            _mm512_sub_ps(xiz, bz),
        );
        let r2 = _mm512_fmadd_ps(dx, dx, _mm512_fmadd_ps(dy, dy, _mm512_mul_ps(dz, dz)));
        // grad W_ib = x_ib g; 0 in the lanes past the samples.
        let g = _mm512_maskz_mov_ps(valid, f.kernel.grad_factor_sq16(r2));
        let psi = gather(valid, k, b.psi.as_ptr());
        // Akinci 2012, eq. 10: a_ib = x_ib s.
        let dp_ib = if f.dp.is_empty() {
            dpi
        } else {
            _mm512_add_ps(dpi, gather(valid, k, f.dp.as_ptr()))
        };
        let mut s = _mm512_mul_ps(g, _mm512_mul_ps(psi, dp_ib));
        if viscous {
            // Relative to the sample's velocity: only the samples from n_static on
            // (moving walls and bodies) move.
            let moving = _mm512_mask_cmpge_epu32_mask(valid, k, first_moving);
            let (mut vx, mut vy, mut vz) = (vix, viy, viz);
            if moving != 0 {
                let km = _mm512_sub_epi32(k3, _mm512_set1_epi32(3 * n_static as i32));
                // SAFETY: moving lanes have n_static <= k < n, so 3 (k - n_static)
                // + 2 < 3 (n - n_static), the length of the velocities in floats.
                vx = _mm512_sub_ps(vx, gather(moving, km, vp));
                vy = _mm512_sub_ps(vy, gather(moving, km, vp.wrapping_add(1)));
                vz = _mm512_sub_ps(vz, gather(moving, km, vp.wrapping_add(2)));
            }
            // Free-slip boundaries take no tangential drag.
            let no_slip = if b.free_slip.is_empty() {
                valid
            } else {
                let mut ids = [0u32; 16];
                // SAFETY: 16 u32 to a 16-u32 array.
                unsafe { _mm512_storeu_epi32(ids.as_mut_ptr() as *mut i32, o) };
                (0..chunk.len()).fold(0u16, |mask, l| {
                    let w = b.viscous_weight_of(ids[l] as u16);
                    if w != 0.0 { mask | (1 << l) } else { mask }
                })
            };
            let dot = _mm512_fmadd_ps(vx, dx, _mm512_fmadd_ps(vy, dy, _mm512_mul_ps(vz, dz)));
            let t = _mm512_maskz_div_ps(
                no_slip,
                _mm512_mul_ps(_mm512_mul_ps(g, psi), dot),
                _mm512_add_ps(r2, eps),
            );
            s = _mm512_fnmadd_ps(t, visc, s);
        }
        let (mut fx, mut fy, mut fz) = (
            _mm512_mul_ps(dx, s),
            _mm512_mul_ps(dy, s),
            _mm512_mul_ps(dz, s),
        );
        if damped {
            let nx = gather(valid, k3, np);
            let ny = gather(valid, k3, np.wrapping_add(1));
            let nz = gather(valid, k3, np.wrapping_add(2));
            let n_x = _mm512_fmadd_ps(nx, dx, _mm512_fmadd_ps(ny, dy, _mm512_mul_ps(nz, dz)));
            let n_u = _mm512_fmadd_ps(nx, ux, _mm512_fmadd_ps(ny, uy, _mm512_mul_ps(nz, uz)));
            // n (n . grad) psi (u . n)(n . x_ib) / (r^2 + eps), n . grad = g n . x_ib.
            let t = _mm512_div_ps(
                _mm512_mul_ps(
                    _mm512_mul_ps(_mm512_mul_ps(n_x, n_x), _mm512_mul_ps(g, psi)),
                    n_u,
                ),
                _mm512_add_ps(r2, eps_d),
            );
            let t = _mm512_mul_ps(t, damp);
            fx = _mm512_fnmadd_ps(nx, t, fx);
            fy = _mm512_fnmadd_ps(ny, t, fy);
            fz = _mm512_fnmadd_ps(nz, t, fz);
        }
        // (fx, fy, fz) is a_ib now.
        ax = _mm512_sub_ps(ax, fx);
        ay = _mm512_sub_ps(ay, fy);
        az = _mm512_sub_ps(az, fz);
        let (fx, fy, fz) = (
            _mm512_mul_ps(fx, m),
            _mm512_mul_ps(fy, m),
            _mm512_mul_ps(fz, m),
        );
        // Moment about the origin: x_b x f_b.
        let mx = _mm512_fmsub_ps(by, fz, _mm512_mul_ps(bz, fy));
        let my = _mm512_fmsub_ps(bz, fx, _mm512_mul_ps(bx, fz));
        let mz = _mm512_fmsub_ps(bx, fy, _mm512_mul_ps(by, fx));
        let lanes = [fx, fy, fz, mx, my, mz];
        let o0 = obj[0];
        if _mm512_mask_cmpneq_epi32_mask(valid, o, _mm512_set1_epi32(o0 as i32)) == 0 {
            // One object in the whole sixteen: summed in the lanes.
            if o0 != r.object {
                flush(&mut r, reaction);
                r.object = o0;
            }
            for (acc, l) in r.lanes.iter_mut().zip(lanes) {
                *acc = _mm512_add_ps(*acc, l);
            }
            r.any = true;
        } else {
            // Several objects: lane by lane.
            let mut v = [[0f32; 16]; 6];
            for (out, l) in v.iter_mut().zip(lanes) {
                // SAFETY: 16 f32 to a 16-f32 array.
                unsafe { _mm512_storeu_ps(out.as_mut_ptr(), l) };
            }
            for (lane, &id) in obj.iter().enumerate() {
                let e = &mut reaction[id as usize];
                e[0] += DVec3::new(v[0][lane] as f64, v[1][lane] as f64, v[2][lane] as f64);
                e[1] += DVec3::new(v[3][lane] as f64, v[4][lane] as f64, v[5][lane] as f64);
            }
        }
    }
    flush(&mut r, reaction);
    let sum = |v: __m512| _mm512_reduce_add_ps(v);
    Vec3::new(sum(ax), sum(ay), sum(az))
}

/// Adds the summed lanes of `r` to its object's reaction and clears them.
#[target_feature(enable = "avx512f")]
#[inline]
fn flush(r: &mut Reaction, reaction: &mut [[DVec3; 2]]) {
    if !r.any {
        return;
    }
    let s: [f64; 6] = std::array::from_fn(|c| _mm512_reduce_add_ps(r.lanes[c]) as f64);
    let e = &mut reaction[r.object as usize];
    e[0] += DVec3::new(s[0], s[1], s[2]);
    e[1] += DVec3::new(s[3], s[4], s[5]);
    r.lanes = [_mm512_setzero_ps(); 6];
    r.any = false;
}
