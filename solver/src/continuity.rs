//! The continuity equation, the alternative to summation density (eq. 5) that
//! `physics.density = "continuity"` selects (Monaghan 1992, "Smoothed particle
//! hydrodynamics", eq. 3.8, with Akinci 2012's boundary samples as the boundary
//! particles of mass psi_b):
//!   drho_i/dt = sum_j m_j (v_i - v_j) . grad W_ij + sum_b psi_b (v_i - v_b) . grad W_ib
//!             + D_i (density diffusion, when the scene switches it on).
//! The density starts at rho0. The rate is evaluated at the start of step n+1, with
//! the positions and velocities the previous step ended with, and advances the
//! density over that step: rho^{n+1} = rho^n + dt^n drho/dt(x^{n+1}, v^{n+1}). With
//! v^{n+1} from the pressures of rho^n this is symplectic Euler for the pair
//! (rho, v), as summation density is implicitly; a rate from the old velocities
//! makes it forward Euler, which grows every acoustic mode (measured: a still tank
//! blew up within 0.2 s at cfl 0.4).

use rayon::prelude::*;

use crate::boundary::BoundarySet;
use crate::effects::density_diffusion::DensityDiffusion;
use crate::fluid::FluidSet;
use crate::kernel::Kernel;
use crate::neighbours::{BLOCK, NeighbourLists};
use crate::simulation::Params;

/// Fills `fluid.drho` with drho_i/dt at the current state, advances the density by
/// `dt` (the step that led here; 0 at the start) and sets `fluid.p_over_rho2` from it
/// (eq. 6). Returns the mean and max compression, as the summation pass does.
pub fn advance_density(
    dt: f32,
    fluid: &mut FluidSet,
    boundary: &BoundarySet,
    neighbours: &NeighbourLists,
    kernel: &Kernel,
    params: &Params,
    diffusion: Option<&DensityDiffusion>,
) -> (f32, f32) {
    match diffusion {
        Some(d) => rate::<true>(fluid, boundary, neighbours, kernel, d),
        None => {
            let off = DensityDiffusion::new(0.0, 1.0, 1.0, 1.0, glam::Vec3::ZERO, false);
            rate::<false>(fluid, boundary, neighbours, kernel, &off)
        }
    }
    let (sum, max) = fluid
        .rho
        .par_chunks_mut(BLOCK)
        .zip(fluid.p_over_rho2.par_chunks_mut(BLOCK))
        .zip(fluid.drho.par_chunks(BLOCK))
        .map(|((rho_blk, dp_blk), drho_blk)| {
            let (mut sum, mut max) = (0.0f64, 0.0f32);
            for ((rho, dp), drho) in rho_blk.iter_mut().zip(dp_blk).zip(drho_blk) {
                *rho += drho * dt;
                *dp = params.pressure(*rho) / (*rho * *rho);
                let err = ((*rho - params.rho0) / params.rho0).max(0.0);
                sum += err as f64;
                max = max.max(err);
            }
            (sum, max)
        })
        .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1.max(b.1)));
    ((sum / fluid.len().max(1) as f64) as f32, max)
}

/// drho_i/dt into `f.drho`.
fn rate<const DIFFUSION: bool>(
    f: &mut FluidSet,
    b: &BoundarySet,
    nb: &NeighbourLists,
    kernel: &Kernel,
    diffusion: &DensityDiffusion,
) {
    let n = f.x.len();
    f.drho.resize(n, 0.0);
    let (x, v, rho, m) = (&f.x, &f.v, &f.rho, f.mass);
    let moving = b.has_moving();
    f.drho
        .par_chunks_mut(BLOCK)
        .enumerate()
        .for_each(|(blk, drho_blk)| {
            let base = blk * BLOCK;
            for (k, drho_i) in drho_blk.iter_mut().enumerate() {
                let i = base + k;
                let (xi, vi, rho_i) = (x[i], v[i], rho[i]);
                let mut div = 0.0f32;
                let mut diff = 0.0f32;
                nb.fluid(i).each(|j| {
                    let j = j as usize;
                    let x_ij = xi - x[j];
                    let r2 = x_ij.length_squared();
                    let grad = kernel.grad_w(x_ij, r2.sqrt());
                    div += m * (vi - v[j]).dot(grad);
                    if DIFFUSION {
                        diff += diffusion.pair(rho_i, rho[j], x_ij, r2, grad, m);
                    }
                });
                nb.boundary(i).each(|kb| {
                    let kb = kb as usize;
                    let x_ib = xi - b.x[kb];
                    let grad = kernel.grad_w(x_ib, x_ib.length());
                    let v_ib = if moving { vi - b.velocity(kb) } else { vi };
                    div += b.psi[kb] * v_ib.dot(grad);
                });
                *drho_i = if DIFFUSION {
                    div + diffusion.scale() * diff
                } else {
                    div
                };
            }
        });
}
