//! The pressure pass's fluid-boundary terms of one particle: Akinci 2012's
//! boundary pressure force (eq. 10), the boundary viscosity (eq. 9 against the
//! samples), the damping of the extrapolated pressure along the wall normals, and
//! the reaction of each term summed per boundary object (Newton's third law, for
//! the coupling). One neighbour at a time here; sixteen at a time in
//! `boundary_pairs_avx512.rs` where the CPU has AVX-512F.

use glam::{DVec3, Vec3};

use crate::boundary::BoundarySet;
use crate::fluid_pairs::BATCH;
use crate::kernel::Kernel;
use crate::neighbours::Hits;

/// What the boundary terms read besides the particle.
pub struct BoundaryInputs<'a> {
    pub b: &'a BoundarySet,
    /// p_b / rho0^2 per sample when the boundary pressure is extrapolated; empty
    /// when the sample takes the particle's pressure (mirroring).
    pub dp: &'a [f32],
    pub kernel: &'a Kernel,
    /// The fluid particles' mass m.
    pub mass: f32,
    /// The boundary viscosity's coefficient (eq. 9); used with `VISCOSITY` only.
    pub viscosity: f32,
    /// eps h^2 of eq. 9's denominator.
    pub eps_h2: f32,
    /// The normal damping's viscosity nu = alpha c0 dx 2 (d + 2); 0: none.
    pub damping: f32,
    /// eps of the damping's denominator, m^2.
    pub eps_d: f32,
    /// Sixteen samples at a time (AVX-512F); only where the CPU has it.
    pub wide: bool,
}

/// The particle the terms act on.
pub struct Particle {
    pub x: Vec3,
    pub v: Vec3,
    pub rho: f32,
    /// p_i / rho_i^2.
    pub dp: f32,
    /// The Shepard mean of the fluid's velocity around the particle (with damping only).
    pub v_mean: Vec3,
}

/// Returns the particle's acceleration from its boundary neighbours `hits` and
/// adds each term's reaction to `reaction[object]` (force, and its moment about
/// the origin). `indices` and `objects` are scratch for the sixteen-lane path.
#[inline(always)]
pub fn boundary_acceleration<const VISCOSITY: bool>(
    f: &BoundaryInputs<'_>,
    p: &Particle,
    hits: Hits<'_>,
    reaction: &mut [[DVec3; 2]],
    indices: &mut [u32; BATCH],
    objects: &mut [u32; BATCH],
) -> Vec3 {
    #[cfg(target_arch = "x86_64")]
    if f.wide {
        return wide::<VISCOSITY>(f, p, hits, reaction, indices, objects);
    }
    let _ = (indices, objects);
    let mut acc = Vec3::ZERO;
    hits.each(|kb| acc -= term::<VISCOSITY>(f, p, kb as usize, reaction));
    acc
}

/// Decodes the hits in batches and sums them sixteen at a time.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn wide<const VISCOSITY: bool>(
    f: &BoundaryInputs<'_>,
    p: &Particle,
    hits: Hits<'_>,
    reaction: &mut [[DVec3; 2]],
    indices: &mut [u32; BATCH],
    objects: &mut [u32; BATCH],
) -> Vec3 {
    use crate::boundary_pairs_avx512::sums16;
    let object = &f.b.object;
    let mut acc = Vec3::ZERO;
    let mut n = 0;
    hits.words(|c, mut w| {
        // Room for the 56 candidates of a stretch: sum the full sixteens first.
        if n > BATCH - 56 {
            let full = n / 16 * 16;
            // SAFETY: `wide` is set only where the CPU has AVX-512F.
            acc +=
                unsafe { sums16::<VISCOSITY>(f, p, &indices[..full], &objects[..full], reaction) };
            indices.copy_within(full..n, 0);
            objects.copy_within(full..n, 0);
            n -= full;
        }
        while w != 0 {
            let kb = c + w.trailing_zeros();
            indices[n] = kb;
            objects[n] = object[kb as usize] as u32;
            n += 1;
            w &= w - 1;
        }
    });
    if n > 0 {
        // SAFETY: as above.
        acc += unsafe { sums16::<VISCOSITY>(f, p, &indices[..n], &objects[..n], reaction) };
    }
    acc
}

/// The acceleration a_ib of one pair (subtracted from the particle's), its
/// reaction m a_ib added to the sample's object.
#[inline(always)]
fn term<const VISCOSITY: bool>(
    f: &BoundaryInputs<'_>,
    p: &Particle,
    kb: usize,
    reaction: &mut [[DVec3; 2]],
) -> Vec3 {
    let b = f.b;
    let x_ib = p.x - b.x[kb];
    let r2 = x_ib.length_squared();
    let grad = f.kernel.grad_w(x_ib, r2.sqrt());
    // Akinci 2012, eq. 10, with the sample's extrapolated pressure where there is one.
    let dp_ib = if f.dp.is_empty() {
        p.dp
    } else {
        p.dp + f.dp[kb]
    };
    let mut a_ib = grad * (b.psi[kb] * dp_ib);
    if VISCOSITY && f.viscosity != 0.0 {
        // Relative to the sample's velocity (zero for static walls).
        let v_ib = p.v - b.velocity(kb);
        // Free-slip boundaries take no tangential drag.
        let psi = b.psi[kb] * b.viscous_weight(kb);
        let t = grad * (psi * v_ib.dot(x_ib) / (r2 + f.eps_h2));
        a_ib -= t * (f.viscosity / p.rho);
    }
    if f.damping > 0.0 {
        // The normal parts only, of i's velocity relative to the fluid around it
        // (zero in a rigid motion, small in a flow smooth at the wall's scale; a
        // wave still loses 10-16 % at 8 spacings' depth) and of x_ib: a pure
        // damping of i's motion along the normal.
        let n = b.n[kb];
        let vx = (p.v - p.v_mean).dot(n) * n.dot(x_ib);
        let t = n * (n.dot(grad) * b.psi[kb] * vx / (r2 + f.eps_d));
        a_ib -= t * (f.damping / p.rho);
    }
    let f_b = (a_ib * f.mass).as_dvec3();
    let r = &mut reaction[b.object[kb] as usize];
    r[0] += f_b;
    r[1] += b.x[kb].as_dvec3().cross(f_b);
    a_ib
}
