//! The rigid process: builds the scene's rapier world and steps it in lockstep
//! with the fluid over iceoryx2 (docs/protocol.md, "Coupling").
//!
//! Each turn it blocks on `<prefix>/coupling/forces/ready` (in slices of
//! [`LIVENESS_SLICE`], checking between them that the fluid process is alive),
//! takes the force message of step n, checks it, steps the world by its dt and
//! publishes the poses for step n + 1 on `<prefix>/coupling/poses`, then notifies
//! `<prefix>/coupling/poses/ready`. A message with the `FORCES_SNAPSHOT` flag
//! first hands the world's snapshot to the run's checkpoint writer; a run that
//! resumes starts from such a snapshot instead of the scene's initial state.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use iceoryx2::port::listener::ListenerWaitError;
use iceoryx2::prelude::*;

use common::messages::{
    BodyForce, BodyState, FORCES_END, FORCES_KNOWN_FLAGS, FORCES_SNAPSHOT, ForcesHeader,
    PosesHeader,
};
use common::scene::Scene;
use common::services::{self, ServicePrefix};

use crate::RigidWorld;

/// How often the rigid process checks that the fluid process is alive while waiting.
pub const LIVENESS_SLICE: Duration = Duration::from_millis(250);
/// After a stop request, how long without forces before the rigid process ends.
const STOP_SILENCE: Duration = Duration::from_secs(1);
/// How long it waits for the fluid process to appear.
pub const STARTUP_TIMEOUT: Duration = Duration::from_secs(30);

/// How the rigid process ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// The fluid process said the run is over.
    Finished,
    /// Stopped by a signal.
    Stopped,
}

/// Rejects a malformed force message: wrong step or count, or non-finite values.
pub fn check_forces(
    h: &ForcesHeader,
    forces: &[BodyForce],
    expected_step: u64,
    count: usize,
) -> Result<(), String> {
    if h.step != expected_step {
        return Err(format!(
            "malformed force message: it is for step {}, the rigid world is at step {expected_step} (out of order)",
            h.step
        ));
    }
    if h.count as usize != count || forces.len() != count {
        return Err(format!(
            "malformed force message: header says {} bodies, payload holds {}, the scene has {count}",
            h.count,
            forces.len()
        ));
    }
    if h.flags & !FORCES_KNOWN_FLAGS != 0 {
        return Err(format!(
            "malformed force message for step {}: unknown request flags {:#x} (a fluid process of another protocol version?)",
            h.step, h.flags
        ));
    }
    if !(h.dt.is_finite() && h.dt >= 0.0) {
        return Err(format!(
            "malformed force message for step {}: dt = {}",
            h.step, h.dt
        ));
    }
    for (k, f) in forces.iter().enumerate() {
        if f.force.iter().chain(&f.torque).any(|v| !v.is_finite()) {
            return Err(format!(
                "malformed force message for step {}: body {k} has a non-finite force {f:?}",
                h.step
            ));
        }
    }
    Ok(())
}

/// Writes the world's snapshot at a step: `(step, bytes)`.
pub type SnapshotWriter<'a> = &'a mut dyn FnMut(u64, &[u8]) -> Result<(), String>;

/// Where the rigid process's checkpoints come from and go to.
#[derive(Default)]
pub struct Checkpoints<'a> {
    /// A snapshot ([`RigidWorld::snapshot`]) to continue from instead of the
    /// scene's start, and the file it was read from (for errors).
    pub restore: Option<(std::path::PathBuf, Vec<u8>)>,
    /// Writes the snapshot of the world at a step (`(step, bytes)`) when the fluid
    /// process asks for one; `None` refuses such requests.
    pub write: Option<SnapshotWriter<'a>>,
}

/// Runs the rigid side of `scene` for the run `prefix` until the fluid process
/// ends the run, stops, or `stop` is set.
pub fn run(
    scene: &Scene,
    prefix: &ServicePrefix,
    stop: &AtomicBool,
    mut checkpoints: Checkpoints,
) -> Result<Ending, String> {
    let mut world = RigidWorld::new(scene)?;
    if let Some((path, bytes)) = &checkpoints.restore {
        world
            .restore(bytes)
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let count = world.len();
    let node = services::named_node(prefix, "rigid")?;
    let forces_service = services::open_body_forces(&node, prefix)?;
    let poses_service = services::open_body_poses(&node, prefix)?;
    let forces_wakeup = services::open_wakeup(&node, &prefix.body_forces_ready())?;
    let poses_wakeup = services::open_wakeup(&node, &prefix.body_poses_ready())?;
    let err =
        |what: &str, e: &dyn std::fmt::Debug| format!("iceoryx2: cannot create the {what}: {e:?}");
    let forces_ready = forces_wakeup
        .listener_builder()
        .create()
        .map_err(|e| err("force listener", &e))?;
    let forces = forces_service
        .subscriber_builder()
        .create()
        .map_err(|e| err("force subscriber", &e))?;
    let poses = poses_service
        .publisher_builder()
        .initial_max_slice_len(count.max(1))
        .backpressure_strategy(BackpressureStrategy::DiscardData)
        .create()
        .map_err(|e| err("pose publisher", &e))?;
    let poses_ready = poses_wakeup
        .notifier_builder()
        .create()
        .map_err(|e| err("pose notifier", &e))?;
    // Our ports exist: wake a solver that is already waiting for them.
    let _ = poses_ready.notify();

    let mut states: Vec<BodyState> = Vec::with_capacity(count);
    let started = Instant::now();
    let mut solver_seen = false;
    let mut stopped_at: Option<Instant> = None;
    // Ctrl-C reaches every process of the run: the rigid process keeps answering
    // until the fluid process, stopping after its current step, ends the run.
    let ending = |stop: &AtomicBool| {
        if stop.load(Ordering::Relaxed) {
            Ending::Stopped
        } else {
            Ending::Finished
        }
    };
    loop {
        let mut answered = false;
        while let Some(sample) = forces
            .receive()
            .map_err(|e| format!("iceoryx2: cannot receive forces: {e:?}"))?
        {
            let h = *sample.user_header();
            if h.step == FORCES_END {
                return Ok(ending(stop));
            }
            check_forces(&h, sample.payload(), world.step, count)?;
            if h.flags & FORCES_SNAPSHOT != 0 {
                let write = checkpoints.write.as_mut().ok_or_else(|| {
                    format!(
                        "the fluid process asked for a checkpoint of the rigid world at step {}, \
                         but this rigid process has no checkpoint folder (the launcher gives --checkpoint-dir DIR)",
                        h.step
                    )
                })?;
                write(world.step, &world.snapshot()?)?;
            }
            world.step(sample.payload(), h.dt);
            world.write_states(&mut states);
            let header = PosesHeader {
                step: world.step,
                t: world.t,
                count: count as u64,
            };
            let mut out = poses
                .loan_slice_uninit(count)
                .map_err(|e| format!("iceoryx2: cannot loan a pose message: {e:?}"))?;
            *out.user_header_mut() = header;
            out.write_from_slice(&states)
                .send()
                .map_err(|e| format!("iceoryx2: cannot send poses: {e:?}"))?;
            poses_ready
                .notify()
                .map_err(|e| format!("iceoryx2: cannot notify the fluid process: {e:?}"))?;
            answered = true;
            stopped_at = None;
        }
        if answered {
            continue;
        }
        match forces_ready.timed_wait(|_| {}, LIVENESS_SLICE) {
            Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
            Err(e) => return Err(format!("iceoryx2: waiting for forces failed: {e:?}")),
        }
        // An error here (the publisher's side gone) falls through to the liveness check.
        if forces.has_samples().unwrap_or(false) {
            continue;
        }
        // Nothing arrived in this slice. Stopped (Ctrl-C, or the launcher after the
        // fluid process died) and a second without forces: the fluid process has
        // ended its last step, or will not send one.
        if stop.load(Ordering::Relaxed) {
            let since = *stopped_at.get_or_insert_with(Instant::now);
            if since.elapsed() > STOP_SILENCE {
                return Ok(Ending::Stopped);
            }
        }
        // Is the fluid process still there?
        if services::node_alive(prefix, "solver") {
            solver_seen = true;
        } else if solver_seen && stop.load(Ordering::Relaxed) {
            return Ok(Ending::Stopped);
        } else if solver_seen {
            return Err(format!(
                "the fluid process (solver) of run {prefix} stopped at step {} (it exited or was killed)",
                world.step
            ));
        } else if started.elapsed() > STARTUP_TIMEOUT {
            return Err(format!(
                "the fluid process (solver) of run {prefix} did not appear within {} s",
                STARTUP_TIMEOUT.as_secs()
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn malformed_force_messages_are_rejected_with_the_reason() {
        let good = ForcesHeader {
            step: 3,
            t: 0.1,
            dt: 1e-4,
            count: 1,
            flags: 0,
        };
        let f = [BodyForce::default()];
        assert!(check_forces(&good, &f, 3, 1).is_ok());
        let e = check_forces(&good, &f, 4, 1).unwrap_err();
        assert!(e.contains("out of order"), "{e}");
        let e = check_forces(&ForcesHeader { count: 2, ..good }, &f, 3, 1).unwrap_err();
        assert!(e.contains("header says 2 bodies"), "{e}");
        let e = check_forces(&good, &f, 3, 2).unwrap_err();
        assert!(e.contains("the scene has 2"), "{e}");
        let e = check_forces(&ForcesHeader { dt: -1.0, ..good }, &f, 3, 1).unwrap_err();
        assert!(e.contains("dt = -1"), "{e}");
        let snapshot = ForcesHeader {
            flags: FORCES_SNAPSHOT,
            dt: 0.0,
            ..good
        };
        assert!(check_forces(&snapshot, &f, 3, 1).is_ok());
        let e = check_forces(&ForcesHeader { flags: 6, ..good }, &f, 3, 1).unwrap_err();
        assert!(e.contains("unknown request flags 0x6"), "{e}");
        let nan = [BodyForce {
            force: [f32::NAN, 0.0, 0.0],
            torque: [0.0; 3],
        }];
        let e = check_forces(&good, &nan, 3, 1).unwrap_err();
        assert!(e.contains("non-finite force"), "{e}");
    }
}
