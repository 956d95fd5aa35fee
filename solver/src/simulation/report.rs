//! What a step reports: its time step, limits and errors, and the phase timers.

use super::*;

/// Wall time spent in each phase of the step.
#[derive(Debug, Clone, Default)]
pub struct PhaseTimes {
    /// Grid sort, reordering, neighbour lists, and the density summation with them.
    pub neighbours: Duration,
    /// Pressures (eq. 6), or the continuity equation, and the boundary's pressure.
    pub density: Duration,
    /// Pressure accelerations and the effects fused into their pass.
    pub forces: Duration,
    /// One entry per effect, in the order they run (the velocity filters too).
    pub effects: Vec<(&'static str, Duration, u64)>,
    /// The time step's choice, symplectic Euler with the collision step, the
    /// particles that leave the domain and the push out of box obstacles.
    pub integrate: Duration,
    /// Forces sent to the rigid side and poses received (with the wait for them).
    pub exchange: Duration,
    /// Inlets and outflows.
    pub emitters: Duration,
}

impl PhaseTimes {
    /// All phases together: each stretch of the step is in exactly one.
    pub fn total(&self) -> Duration {
        self.neighbours
            + self.density
            + self.forces
            + self.effects.iter().map(|e| e.1).sum::<Duration>()
            + self.integrate
            + self.exchange
            + self.emitters
    }
}

/// What one step did.
#[derive(Debug, Clone, Copy)]
pub struct StepReport {
    pub dt: f32,
    pub limit: DtLimit,
    pub v_max: f32,
    pub a_max: f32,
    /// Mean and max compression (rho - rho0) / rho0 over the fluid, clamped at 0.
    pub density_error_mean: f32,
    pub density_error_max: f32,
    /// Particles that left the domain box this step and were removed: over the
    /// rim of an open tank (`spilled`), or below the boundary inside its
    /// footprint, through the floor (`leaked`).
    pub spilled: usize,
    pub leaked: usize,
    /// Particles found inside a static box obstacle after the position update
    /// and put back half a spacing in front of its nearest open face (a last
    /// resort, counted: the pressure and the collision step should have held them).
    pub pushed_out: usize,
}

/// Why a step failed.
#[derive(Debug, Clone)]
pub enum StepError {
    BlowUp(BlowUp),
    /// The rigid side of the coupling failed or stopped answering.
    Coupling(String),
    /// A moving wall's motion could not be evaluated.
    Motion(String),
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepError::BlowUp(b) => b.fmt(f),
            StepError::Coupling(m) => write!(f, "coupling: {m}"),
            StepError::Motion(m) => write!(f, "moving wall: {m}"),
        }
    }
}

/// A numerical blow-up: a non-finite or runaway state.
#[derive(Debug, Clone)]
pub struct BlowUp {
    pub step: u64,
    pub t: f64,
    pub particle: usize,
    pub message: String,
}

impl std::fmt::Display for BlowUp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "blow-up at step {} (t = {:.6} s), particle {}: {}",
            self.step, self.t, self.particle, self.message
        )
    }
}

impl Simulation {
    /// Each phase's share of `wall` (the time its steps took, or a whole run):
    /// the search with the density sum, the pressures (with the boundary's
    /// extrapolation), the pressure pass with the effects fused into it, each
    /// other effect, the integration, and the exchange and the emitters where
    /// the scene has them; `rest` names what lies outside them all. For
    /// `wcsph bench` and the run's summary.
    pub fn phase_shares(&self, wall: Duration, rest: &str) -> Vec<(String, f64)> {
        let (t, w) = (&self.times, wall.as_secs_f64().max(1e-12));
        // Effects fused into the pressure pass are timed with it.
        let fused: Vec<&str> = self
            .effects
            .iter()
            .filter(|e| e.pair_term().is_some())
            .map(|e| e.name())
            .collect();
        let forces = std::iter::once("forces")
            .chain(fused.iter().copied())
            .collect::<Vec<_>>()
            .join("+");
        let mut shares = vec![
            // The density summation rides along the neighbour search.
            ("search+rho".to_string(), t.neighbours.as_secs_f64() / w),
            ("p".to_string(), t.density.as_secs_f64() / w),
            (forces, t.forces.as_secs_f64() / w),
        ];
        for (name, d, _) in t.effects.iter().filter(|(n, _, _)| !fused.contains(n)) {
            shares.push((name.to_string(), d.as_secs_f64() / w));
        }
        shares.push(("integrate".to_string(), t.integrate.as_secs_f64() / w));
        // Only where the scene has them (their timestamps alone read 0.0x %).
        for (name, d) in [("exchange", t.exchange), ("emitters", t.emitters)] {
            if d.as_secs_f64() / w >= 0.005 {
                shares.push((name.to_string(), d.as_secs_f64() / w));
            }
        }
        shares.push((rest.to_string(), 1.0 - t.total().as_secs_f64() / w));
        shares
    }
}
