//! Optional non-pressure effects, each a named module of the step (as in
//! SPlisHSPlasH). A scene switches an effect on; an effect that is off is never
//! constructed, so it costs no pass and no memory.

pub mod viscosity;

use glam::Vec3;

use common::scene::Scene;

use crate::boundary::BoundarySet;
use crate::fluid::FluidSet;
use crate::kernel::Kernel;
use crate::neighbours::NeighbourLists;

/// What an effect may read during the step.
pub struct StepView<'a> {
    pub fluid: &'a FluidSet,
    pub boundary: &'a BoundarySet,
    pub neighbours: &'a NeighbourLists,
    pub kernel: &'a Kernel,
    pub rest_density: f32,
}

/// A non-pressure effect: one pass over the particles that adds an acceleration.
pub trait Effect: Send + Sync {
    /// Name as it appears in statistics (`viscosity`, ...).
    fn name(&self) -> &'static str;
    /// Adds this effect's acceleration to `a` (indexed like the fluid).
    fn apply(&self, view: &StepView, a: &mut [Vec3]);
    /// The largest time step this effect allows for particle spacing `spacing`, if it limits it.
    fn dt_limit(&self, _spacing: f32) -> Option<f32> {
        None
    }
}

/// The effects a scene switches on, in the order they run.
pub fn effects_for(scene: &Scene) -> Vec<Box<dyn Effect>> {
    let mut effects: Vec<Box<dyn Effect>> = Vec::new();
    if let Some(v) = &scene.effects.viscosity
        && (v.fluid > 0.0 || v.boundary > 0.0)
    {
        effects.push(Box::new(viscosity::Viscosity::new(
            v.fluid as f32,
            v.boundary as f32,
            scene.support_radius() as f32,
        )));
    }
    effects
}
