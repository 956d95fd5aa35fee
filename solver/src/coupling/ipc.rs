//! The solver's end of the coupling over iceoryx2 (docs/protocol.md, "Coupling"):
//! it publishes on `<prefix>/coupling/forces` and notifies
//! `<prefix>/coupling/forces/ready`; it receives on `<prefix>/coupling/poses`,
//! woken by `<prefix>/coupling/poses/ready`. Every wait blocks on an iceoryx2
//! listener with a deadline; a rigid process that does not answer in time is
//! reported by name, dead or stuck.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use common::messages::{BodyForce, BodyState, ForcesHeader, PosesHeader};
use common::services::{self, BodyForces, BodyPoses, ServicePrefix, Wakeup};

use super::RigidLink;

/// How long the solver waits for the rigid process to start.
pub const STARTUP_TIMEOUT: Duration = Duration::from_secs(30);

pub struct IpcLink {
    prefix: ServicePrefix,
    count: usize,
    timeout: Duration,
    forces: Publisher<ipc::Service, [BodyForce], ForcesHeader>,
    forces_ready: Notifier<ipc::Service>,
    poses: Subscriber<ipc::Service, [BodyState], PosesHeader>,
    poses_ready: Listener<ipc::Service>,
    _services: (BodyForces, BodyPoses, Wakeup, Wakeup),
    _node: Node<ipc::Service>,
}

fn rigid_status(prefix: &ServicePrefix) -> &'static str {
    if services::node_alive(prefix, "rigid") {
        "it is running but stuck"
    } else {
        "it has exited or was killed"
    }
}

impl IpcLink {
    /// Opens the coupling services of the run and waits until the rigid process's
    /// ports exist (up to [`STARTUP_TIMEOUT`], or until `stop` is set: the launcher
    /// stops the run when the rigid process failed to start).
    pub fn connect(
        prefix: &ServicePrefix,
        count: usize,
        timeout: Duration,
        stop: &AtomicBool,
    ) -> Result<Self, String> {
        let node = services::named_node(prefix, "solver")?;
        let forces_service = services::open_body_forces(&node, prefix)?;
        let poses_service = services::open_body_poses(&node, prefix)?;
        let forces_wakeup = services::open_wakeup(&node, &prefix.body_forces_ready())?;
        let poses_wakeup = services::open_wakeup(&node, &prefix.body_poses_ready())?;
        let err = |what: &str, e: &dyn std::fmt::Debug| {
            format!("iceoryx2: cannot create the {what}: {e:?}")
        };
        let forces = forces_service
            .publisher_builder()
            .initial_max_slice_len(count.max(1))
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .create()
            .map_err(|e| err("force publisher", &e))?;
        let forces_ready = forces_wakeup
            .notifier_builder()
            .create()
            .map_err(|e| err("force notifier", &e))?;
        let poses_ready = poses_wakeup
            .listener_builder()
            .create()
            .map_err(|e| err("pose listener", &e))?;
        let poses = poses_service
            .subscriber_builder()
            .create()
            .map_err(|e| err("pose subscriber", &e))?;
        // The rigid process notifies poses/ready once its ports exist; checking the
        // counts after creating the listener cannot miss it.
        let start = Instant::now();
        loop {
            let ready = forces_service.dynamic_config().number_of_subscribers() >= 1
                && poses_service.dynamic_config().number_of_publishers() >= 1;
            if ready {
                break;
            }
            if stop.load(Ordering::Relaxed) {
                return Err(format!(
                    "stopped while waiting for the rigid process to connect to {} ({})",
                    prefix.body_forces(),
                    rigid_status(prefix)
                ));
            }
            let left = STARTUP_TIMEOUT.saturating_sub(start.elapsed());
            if left.is_zero() {
                return Err(format!(
                    "the rigid process did not connect to {} within {} s ({})",
                    prefix.body_forces(),
                    STARTUP_TIMEOUT.as_secs(),
                    rigid_status(prefix)
                ));
            }
            match poses_ready.timed_wait(|_| {}, left.min(Duration::from_millis(500))) {
                Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
                Err(e) => {
                    return Err(format!(
                        "iceoryx2: waiting for the rigid process failed: {e:?}"
                    ));
                }
            }
        }
        Ok(Self {
            prefix: prefix.clone(),
            count,
            timeout,
            forces,
            forces_ready,
            poses,
            poses_ready,
            _services: (forces_service, poses_service, forces_wakeup, poses_wakeup),
            _node: node,
        })
    }
}

impl RigidLink for IpcLink {
    fn send(&mut self, header: ForcesHeader, forces: &[BodyForce]) -> Result<(), String> {
        let mut sample = self
            .forces
            .loan_slice_uninit(forces.len())
            .map_err(|e| format!("iceoryx2: cannot loan a force message: {e:?}"))?;
        *sample.user_header_mut() = header;
        sample.write_from_slice(forces).send().map_err(|e| {
            format!(
                "iceoryx2: cannot send the forces of step {}: {e:?}",
                header.step
            )
        })?;
        self.forces_ready
            .notify()
            .map_err(|e| format!("iceoryx2: cannot notify the rigid process: {e:?}"))?;
        Ok(())
    }

    fn receive(&mut self, step: u64, out: &mut Vec<BodyState>) -> Result<(), String> {
        let deadline = Instant::now() + self.timeout;
        loop {
            while let Some(sample) = self
                .poses
                .receive()
                .map_err(|e| format!("iceoryx2: cannot receive poses: {e:?}"))?
            {
                let h = *sample.user_header();
                if h.step < step {
                    continue; // an older message (history): skip
                }
                check_poses(&h, sample.payload(), step, self.count)?;
                out.clear();
                out.extend_from_slice(sample.payload());
                return Ok(());
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(format!(
                    "the rigid process did not answer step {step} within {:.1} s ({}); see its error output above",
                    self.timeout.as_secs_f64(),
                    rigid_status(&self.prefix)
                ));
            }
            match self.poses_ready.timed_wait(|_| {}, left) {
                // A signal (Ctrl-C) interrupts the wait: the run loop handles it after the step.
                Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
                Err(e) => return Err(format!("iceoryx2: waiting for poses failed: {e:?}")),
            }
        }
    }

    fn finish(&mut self) {
        let end = ForcesHeader {
            step: common::messages::FORCES_END,
            ..Default::default()
        };
        let _ = self.send(end, &[]);
    }

    fn describe(&self) -> &'static str {
        "rigid process over iceoryx2"
    }
}

/// Rejects a malformed pose message: wrong step or count, or a non-finite or
/// non-unit pose.
pub fn check_poses(
    h: &PosesHeader,
    states: &[BodyState],
    step: u64,
    count: usize,
) -> Result<(), String> {
    if h.step != step {
        return Err(format!(
            "malformed pose message: it is for step {}, the fluid expects step {step} (out of order)",
            h.step
        ));
    }
    if h.count as usize != count || states.len() != count {
        return Err(format!(
            "malformed pose message: header says {} bodies, payload holds {}, the scene has {count}",
            h.count,
            states.len()
        ));
    }
    for (k, s) in states.iter().enumerate() {
        let values = s
            .position
            .iter()
            .chain(&s.rotation)
            .chain(&s.com)
            .chain(&s.linvel)
            .chain(&s.angvel);
        if values.clone().any(|v| !v.is_finite()) {
            return Err(format!(
                "malformed pose message for step {step}: body {k} has a non-finite value: {s:?}"
            ));
        }
        let norm = s.rotation.iter().map(|q| q * q).sum::<f32>().sqrt();
        if (norm - 1.0).abs() > 1e-3 {
            return Err(format!(
                "malformed pose message for step {step}: body {k}'s rotation is not a unit quaternion (|q| = {norm})"
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn malformed_pose_messages_are_rejected_with_the_reason() {
        let h = PosesHeader {
            step: 5,
            t: 0.2,
            count: 1,
        };
        let ok = BodyState {
            rotation: [0.0, 0.0, 0.0, 1.0],
            ..Default::default()
        };
        assert!(check_poses(&h, &[ok], 5, 1).is_ok());
        let e = check_poses(&h, &[ok], 6, 1).unwrap_err();
        assert!(e.contains("out of order"), "{e}");
        let e = check_poses(&PosesHeader { count: 3, ..h }, &[ok], 5, 1).unwrap_err();
        assert!(e.contains("header says 3 bodies"), "{e}");
        let nan = BodyState {
            position: [0.0, f32::NAN, 0.0],
            ..ok
        };
        let e = check_poses(&h, &[nan], 5, 1).unwrap_err();
        assert!(e.contains("non-finite"), "{e}");
        let skew = BodyState {
            rotation: [0.0, 0.0, 0.5, 0.5],
            ..ok
        };
        let e = check_poses(&h, &[skew], 5, 1).unwrap_err();
        assert!(e.contains("not a unit quaternion"), "{e}");
    }
}
