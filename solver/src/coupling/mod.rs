//! Two-way coupling with the rigid bodies. Each fluid step n the solver sends the
//! force and torque the fluid exerted on every body during dt_n (summed from the
//! Akinci 2012 boundary reactions) and receives the poses for step n + 1. The
//! other side is a [`RigidLink`]: the rigid process over iceoryx2 ([`ipc`]), or the
//! same rapier world inside this process ([`InProcess`], a test and fallback path).

pub mod bench;
pub mod ipc;

use std::path::PathBuf;

use common::messages::{BodyForce, BodyState, FORCES_SNAPSHOT, ForcesHeader};
use rigid::RigidWorld;

/// The rigid side of the coupling, as the solver sees it.
pub trait RigidLink {
    /// Sends the forces of one fluid step (step 0 with dt = 0 asks for the initial poses).
    fn send(&mut self, header: ForcesHeader, forces: &[BodyForce]) -> Result<(), String>;
    /// Waits for the poses at the start of step `step` and writes them to `out`.
    fn receive(&mut self, step: u64, out: &mut Vec<BodyState>) -> Result<(), String>;
    /// Tells the rigid side that the run is over.
    fn finish(&mut self) {}
    /// Short description for the summary.
    fn describe(&self) -> &'static str;
}

/// A simulation of `scene` coupled to a rigid world stepped in this process
/// (a scene without bodies gets none).
pub fn in_process(scene: &common::scene::Scene) -> Result<crate::simulation::Simulation, String> {
    let mut sim = crate::simulation::Simulation::new(scene)?;
    if !scene.body.is_empty() {
        let world = RigidWorld::new(scene)?;
        sim.attach(Box::new(InProcess::new(world)))
            .map_err(|e| e.to_string())?;
    }
    Ok(sim)
}

/// The rigid world stepped inside the fluid process: the same code as the rigid
/// process, without the transport.
pub struct InProcess {
    pub world: RigidWorld,
    pending: Option<(ForcesHeader, Vec<BodyForce>)>,
    /// The checkpoint folder the world's snapshots go to, when the run checkpoints.
    checkpoints: Option<PathBuf>,
}

impl InProcess {
    pub fn new(world: RigidWorld) -> Self {
        Self {
            world,
            pending: None,
            checkpoints: None,
        }
    }

    /// Writes the world's snapshot into `dir` when the fluid asks for one (as the
    /// rigid process does).
    pub fn with_checkpoints(mut self, dir: PathBuf) -> Self {
        self.checkpoints = Some(dir);
        self
    }
}

impl RigidLink for InProcess {
    fn send(&mut self, header: ForcesHeader, forces: &[BodyForce]) -> Result<(), String> {
        if header.flags & FORCES_SNAPSHOT != 0 {
            let dir = self.checkpoints.as_ref().ok_or(
                "a rigid-world snapshot was asked for, but the in-process rigid world has no checkpoint folder",
            )?;
            if self.world.step != header.step {
                return Err(format!(
                    "a snapshot for step {} was asked for; the in-process rigid world is at step {}",
                    header.step, self.world.step
                ));
            }
            crate::checkpoint::write_rigid(dir, self.world.step, &self.world.snapshot()?)?;
        }
        let pending = self.pending.get_or_insert_with(|| (header, Vec::new()));
        pending.0 = header;
        pending.1.clear();
        pending.1.extend_from_slice(forces);
        Ok(())
    }

    fn receive(&mut self, step: u64, out: &mut Vec<BodyState>) -> Result<(), String> {
        if let Some((header, forces)) = &self.pending
            && header.dt > 0.0
            && self.world.step == header.step
        {
            self.world.step(forces, header.dt);
        }
        if self.world.step != step {
            return Err(format!(
                "in-process rigid world is at step {}, the fluid expects {step}",
                self.world.step
            ));
        }
        self.world.write_states(out);
        Ok(())
    }

    fn describe(&self) -> &'static str {
        "in process"
    }
}
