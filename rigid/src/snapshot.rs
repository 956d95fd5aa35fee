//! The rigid world's complete state as bytes, for checkpoints: rapier's sets,
//! broad and narrow phase (contacts with their warm-start impulses) and island
//! manager (rapier's `serde-serialize`, encoded with postcard), plus what
//! [`RigidWorld`] keeps beside them. Restoring it into a world built from the
//! same scene continues the run exactly as if it had not stopped.

use rapier3d::math::Vector;
use rapier3d::prelude::PhysicsWorld;
use serde::{Deserialize, Serialize};

use crate::RigidWorld;

/// First bytes of a snapshot: the format and its version.
const MAGIC: &[u8; 8] = b"WCSPHRG1";

/// What a snapshot holds, as written (borrowing the world)...
#[derive(Serialize)]
struct StateRef<'a> {
    world: &'a PhysicsWorld,
    last_accel: Vec<[f32; 3]>,
    step: u64,
    t: f64,
}

/// ...and as read back: the same fields in the same order.
#[derive(Deserialize)]
struct State {
    world: PhysicsWorld,
    last_accel: Vec<[f32; 3]>,
    step: u64,
    t: f64,
}

impl RigidWorld {
    /// The world's state at the start of fluid step `self.step`.
    pub fn snapshot(&self) -> Result<Vec<u8>, String> {
        let state = StateRef {
            world: &self.world,
            last_accel: self.last_accel.iter().map(|a| a.to_array()).collect(),
            step: self.step,
            t: self.t,
        };
        let mut out = MAGIC.to_vec();
        out.extend(
            postcard::to_allocvec(&state)
                .map_err(|e| format!("the rigid world could not be encoded: {e}"))?,
        );
        Ok(out)
    }

    /// Replaces this world's state (built from the scene) with `bytes` from
    /// [`RigidWorld::snapshot`] of a world built from the same scene.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), String> {
        let body = bytes.strip_prefix(MAGIC.as_slice()).ok_or(
            "not a rigid-world snapshot of this version (it does not start with WCSPHRG1)",
        )?;
        let state: State = postcard::from_bytes(body).map_err(|e| {
            format!("the rigid-world snapshot is damaged or truncated ({e}); delete it and start the run anew")
        })?;
        if state.last_accel.len() != self.handles.len()
            || self
                .handles
                .iter()
                .any(|h| state.world.bodies.get(*h).is_none())
        {
            return Err(format!(
                "the snapshot holds {} bodies, the scene {}: it belongs to another scene",
                state.last_accel.len(),
                self.handles.len()
            ));
        }
        self.world = state.world;
        self.last_accel = state
            .last_accel
            .into_iter()
            .map(Vector::from_array)
            .collect();
        self.step = state.step;
        self.t = state.t;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use common::messages::{BodyForce, BodyState};

    fn scene() -> common::scene::Scene {
        let text = r#"
spacing = 0.01
[domain]
min = [-0.05, -0.05, -0.05]
max = [0.5, 0.5, 0.5]
[[fluid]]
shape = "box"
min = [0.0, 0.0, 0.0]
max = [0.1, 0.05, 0.1]
[[boundary]]
shape = "tank"
min = [0.0, 0.0, 0.0]
max = [0.4, 0.4, 0.4]
[[body]]
shape = "box"
size = [0.05, 0.05, 0.05]
density = 2000.0
position = [0.2, 0.1, 0.2]
rotation = [10.0, 20.0, 30.0]
[[body]]
shape = "sphere"
radius = 0.03
density = 1500.0
position = [0.22, 0.2, 0.21]
"#;
        common::scene::parse_scene(text, std::path::Path::new("snapshot.toml"), &[])
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// Steps `world` `n` times with a force that varies by step, returning the states.
    fn run(world: &mut RigidWorld, n: usize) -> Vec<BodyState> {
        let mut states = Vec::new();
        for _ in 0..n {
            let k = world.step as f32;
            let forces = [
                BodyForce {
                    force: [0.3 * (0.1 * k).sin(), 0.0, 0.1],
                    torque: [0.0, 0.001, 0.0],
                },
                BodyForce {
                    force: [0.0, 0.05, -0.2 * (0.07 * k).cos()],
                    torque: [0.0; 3],
                },
            ];
            world.step(&forces, 2e-3);
            let mut s = Vec::new();
            world.write_states(&mut s);
            states.extend(s);
        }
        states
    }

    #[test]
    fn a_restored_world_continues_exactly_as_the_uninterrupted_one() {
        let scene = scene();
        let mut world = RigidWorld::new(&scene).unwrap();
        // Long enough for the bodies to land and hold contacts (warm-started impulses).
        run(&mut world, 150);
        let bytes = world.snapshot().unwrap();
        let straight = run(&mut world, 100);
        let mut resumed = RigidWorld::new(&scene).unwrap();
        resumed.restore(&bytes).unwrap();
        assert_eq!(resumed.step, 150);
        let again = run(&mut resumed, 100);
        assert_eq!(straight.len(), again.len());
        for (a, b) in straight.iter().zip(&again) {
            assert_eq!(a.position, b.position);
            assert_eq!(a.rotation, b.rotation);
            assert_eq!(a.linvel, b.linvel);
            assert_eq!(a.angvel, b.angvel);
        }
        // The box has landed: the run reached contacts.
        assert!(straight.last().is_some_and(|s| s.position[1] < 0.09));
    }

    #[test]
    fn damaged_or_foreign_snapshots_are_refused_with_the_reason() {
        let scene = scene();
        let world = RigidWorld::new(&scene).unwrap();
        let bytes = world.snapshot().unwrap();
        let mut other = RigidWorld::new(&scene).unwrap();
        let e = other.restore(&bytes[..bytes.len() / 2]).unwrap_err();
        assert!(e.contains("damaged or truncated"), "{e}");
        let e = other.restore(b"PLY\n").unwrap_err();
        assert!(e.contains("WCSPHRG1"), "{e}");
    }
}
