//! Viscosity by the Laplacian form of the thesis, eqs. (8)-(9):
//!   eta lap v_i = eta 2(d+2) sum_j (m_j / rho_j) (v_ij . x_ij) / (|x_ij|^2 + 0.01 h^2) grad W_ij
//! between fluid particles, and against boundary samples with its own
//! coefficient, the sample's volume psi_b / rho_i and the wall at rest
//! (Akinci et al. 2012 for the boundary volume).

use glam::Vec3;
use rayon::prelude::*;

use super::{Effect, PairTerm, StepView, ViscosityTerm};
use crate::neighbours::BLOCK;

/// Dimension d of eq. (9).
const D: f32 = 3.0;

pub struct Viscosity {
    /// eta between fluid particles, m^2/s.
    pub fluid: f32,
    /// eta against boundaries, m^2/s.
    pub boundary: f32,
    /// 0.01 h^2 with h the support radius.
    eps_h2: f32,
}

impl Viscosity {
    pub fn new(fluid: f32, boundary: f32, support_radius: f32) -> Self {
        Self {
            fluid,
            boundary,
            eps_h2: 0.01 * support_radius * support_radius,
        }
    }
}

impl Effect for Viscosity {
    fn name(&self) -> &'static str {
        "viscosity"
    }

    fn apply(&self, view: &StepView, a: &mut [Vec3]) {
        let f = view.fluid;
        let b = view.boundary;
        let (x, v, rho, m) = (&f.x, &f.v, &f.rho, f.mass);
        let factor_f = self.fluid * 2.0 * (D + 2.0);
        let factor_b = self.boundary * 2.0 * (D + 2.0);
        a.par_chunks_mut(BLOCK)
            .enumerate()
            .for_each(|(blk, a_blk)| {
                let base = blk * BLOCK;
                for (k, ai) in a_blk.iter_mut().enumerate() {
                    let i = base + k;
                    let (xi, vi) = (x[i], v[i]);
                    let mut lap = Vec3::ZERO;
                    if factor_f > 0.0 {
                        view.neighbours.fluid(i).each(|j| {
                            let j = j as usize;
                            let x_ij = xi - x[j];
                            let r2 = x_ij.length_squared();
                            let grad = view.kernel.grad_w(x_ij, r2.sqrt());
                            lap +=
                                grad * (m * (vi - v[j]).dot(x_ij) / (rho[j] * (r2 + self.eps_h2)));
                        });
                        lap *= factor_f;
                    }
                    if factor_b > 0.0 {
                        let mut lap_b = Vec3::ZERO;
                        view.neighbours.boundary(i).each(|kb| {
                            let kb = kb as usize;
                            let x_ib = xi - b.x[kb];
                            let r2 = x_ib.length_squared();
                            let grad = view.kernel.grad_w(x_ib, r2.sqrt());
                            let psi = b.psi[kb] * b.viscous_weight(kb);
                            lap_b += grad * (psi * vi.dot(x_ib) / (r2 + self.eps_h2));
                        });
                        lap += lap_b * (factor_b / rho[i]);
                    }
                    *ai += lap;
                }
            });
    }

    /// The step fuses this effect into the pressure pass; `apply` is the same
    /// term as a pass of its own (kept for tests and as the readable reference).
    fn pair_term(&self) -> Option<PairTerm> {
        Some(PairTerm::Viscosity(ViscosityTerm {
            fluid: self.fluid * 2.0 * (D + 2.0),
            boundary: self.boundary * 2.0 * (D + 2.0),
            eps_h2: self.eps_h2,
        }))
    }

    /// Viscous limit dt <= 0.125 h^2 / eta (h the particle spacing).
    fn dt_limit(&self, spacing: f32) -> Option<f32> {
        let eta = self.fluid.max(self.boundary);
        (eta > 0.0).then(|| 0.125 * spacing * spacing / eta)
    }
}
