//! Audits the hard-case tests share: the energy balance of a run, and where a
//! particle stands against an open tank.

use glam::DVec3;

/// The energy balance of a run: the change of kinetic plus potential energy
/// since the start, as a share of the energy gravity has released since then
/// (P0 - P). Released energy below `floor` J counts as `floor`, so that a run
/// that has barely moved does not divide by nearly nothing.
#[derive(Debug, Clone, Copy)]
pub struct EnergyBalance {
    e0: f64,
    p0: f64,
    floor: f64,
}

impl EnergyBalance {
    /// From the kinetic and potential energy at the start, J.
    pub fn new(kinetic: f64, potential: f64, floor: f64) -> Self {
        Self {
            e0: kinetic + potential,
            p0: potential,
            floor,
        }
    }

    /// (E - E0) / max(P0 - P, floor) for the energies now. Viscosity, impacts and
    /// contacts only take energy out: a positive gain is energy the method made.
    pub fn gain(&self, kinetic: f64, potential: f64) -> f64 {
        (kinetic + potential - self.e0) / (self.p0 - potential).max(self.floor)
    }

    /// The potential energy at the start, J.
    pub fn initial_potential(&self) -> f64 {
        self.p0
    }
}

/// Whether `x` lies outside the footprint of the open tank `[0, 0, 0]..tank`
/// by more than `eps` (beside it, at any height).
pub fn outside_footprint(x: DVec3, tank: DVec3, eps: f64) -> bool {
    x.x < -eps || x.x > tank.x + eps || x.z < -eps || x.z > tank.z + eps
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Falling without loss keeps E; a gain of energy shows as its share of
    /// what gravity released.
    #[test]
    fn the_balance_is_the_gain_over_what_gravity_released() {
        let b = EnergyBalance::new(0.0, 10.0, 0.1);
        assert_eq!(b.gain(4.0, 6.0), 0.0);
        assert_eq!(b.gain(5.0, 6.0), 0.25);
        // Nothing released yet: over the floor.
        assert!((b.gain(0.05, 10.0) - 0.5).abs() < 1e-12);
        assert!(outside_footprint(
            DVec3::new(-0.2, 0.0, 0.1),
            DVec3::ONE,
            0.1
        ));
        assert!(!outside_footprint(
            DVec3::new(-0.05, 5.0, 0.1),
            DVec3::ONE,
            0.1
        ));
    }
}
