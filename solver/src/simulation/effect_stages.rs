//! Steps 4 and 5b: the effects that run as passes of their own, and the
//! velocity filters once dt is known.

use super::*;

impl Simulation {
    /// Step 4: each effect the scene switched on adds its acceleration.
    pub(super) fn apply_effects(&mut self) {
        let mut a = std::mem::take(&mut self.fluid.a);
        let view = StepView {
            fluid: &self.fluid,
            boundary: &self.boundary,
            neighbours: &self.neighbours,
            kernel: &self.kernel,
            rest_density: self.params.rho0,
            dt: 0.0,
        };
        for (effect, (_, time, runs)) in self.effects.iter().zip(self.times.effects.iter_mut()) {
            if effect.pair_term().is_some() || effect.stage() != Stage::Acceleration {
                continue; // evaluated inside the pressure pass, or after dt is chosen
            }
            let start = Instant::now();
            effect.apply(&view, &mut a);
            *time += start.elapsed();
            *runs += 1;
        }
        self.fluid.a = a;
    }

    /// Step 5b: the velocity filters the scene switched on (XSPH), now that dt is known.
    pub(super) fn filter_velocities(&mut self, dt: f32) {
        if !self
            .effects
            .iter()
            .any(|e| e.stage() == Stage::VelocityFilter)
        {
            return;
        }
        let mut a = std::mem::take(&mut self.fluid.a);
        let view = StepView {
            fluid: &self.fluid,
            boundary: &self.boundary,
            neighbours: &self.neighbours,
            kernel: &self.kernel,
            rest_density: self.params.rho0,
            dt,
        };
        for (effect, (_, time, runs)) in self.effects.iter().zip(self.times.effects.iter_mut()) {
            if effect.stage() == Stage::VelocityFilter {
                let start = Instant::now();
                effect.apply(&view, &mut a);
                *time += start.elapsed();
                *runs += 1;
            }
        }
        self.fluid.a = a;
    }
}
