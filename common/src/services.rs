//! iceoryx2 service names and settings. Every run has its own prefix
//! (`wcsph/<run id>`), so runs and tests can run side by side without seeing
//! each other. Publisher and subscribers open services through the functions
//! here, so that whoever comes first creates them with the settings all agree on.

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

use iceoryx2::service::port_factory::event::PortFactory as EventFactory;

use crate::messages::{
    BodyForce, BodyState, DescriptionHeader, FluidParticle, ForcesHeader, FrameHeader, PosesHeader,
};

/// The fluid-frame service as a port factory.
pub type FluidFrames = PortFactory<ipc::Service, [FluidParticle], FrameHeader>;
/// The coupling's force service (solver to rigid process).
pub type BodyForces = PortFactory<ipc::Service, [BodyForce], ForcesHeader>;
/// The coupling's pose service (rigid process to solver, renderer and others).
pub type BodyPoses = PortFactory<ipc::Service, [BodyState], PosesHeader>;
/// The scene description service (solver to renderers).
pub type SceneDescriptions = PortFactory<ipc::Service, [u8], DescriptionHeader>;
/// An event service that wakes the receiver of a pub-sub service.
pub type Wakeup = EventFactory<ipc::Service>;

/// A node for one process of a run. Signal handling is left to the process;
/// iceoryx2's own log is limited to errors unless `IOX2_LOG_LEVEL` says otherwise.
pub fn node() -> Result<Node<ipc::Service>, String> {
    set_log_level_from_env_or(LogLevel::Error);
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| format!("iceoryx2: cannot create a node: {e:?} (is /dev/shm writable?)"))
}

/// A node named after its role in the run (`<prefix>/<role>`), so that a peer can
/// tell whether it is alive ([`node_alive`]).
pub fn named_node(prefix: &ServicePrefix, role: &str) -> Result<Node<ipc::Service>, String> {
    set_log_level_from_env_or(LogLevel::Error);
    let name = prefix.node_name(role);
    let node_name: NodeName = name
        .as_str()
        .try_into()
        .map_err(|e| format!("iceoryx2: bad node name {name}: {e:?}"))?;
    NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| format!("iceoryx2: cannot create a node: {e:?} (is /dev/shm writable?)"))
}

/// Whether the run's node for `role` exists and its process is alive.
pub fn node_alive(prefix: &ServicePrefix, role: &str) -> bool {
    set_log_level_from_env_or(LogLevel::Error);
    let name = prefix.node_name(role);
    let mut alive = false;
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Alive(view) = &state
            && view
                .details()
                .as_ref()
                .is_some_and(|d| d.name().as_str() == name)
        {
            alive = true;
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    alive
}

/// Removes what nodes of crashed processes left in shared memory (any run's).
/// Returns how many dead nodes were cleaned up.
pub fn remove_dead_nodes() -> usize {
    set_log_level_from_env_or(LogLevel::Error);
    let mut cleaned = 0;
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Dead(view) = state
            && view.try_remove_stale_resources().is_ok()
        {
            cleaned += 1;
        }
        CallbackProgression::Continue
    });
    cleaned
}

fn service_name(name: &str) -> Result<ServiceName, String> {
    name.try_into()
        .map_err(|e| format!("iceoryx2: bad service name {name}: {e:?}"))
}

/// Processes (iceoryx2 nodes) that may have a service of a run open at once:
/// the solver, the rigid process, the launcher's tools and renderers, each node
/// one (iceoryx2's own default, stated so that every side asks for the same).
pub const MAX_NODES: usize = 20;

/// Opens or creates the run's force service: one publisher (the solver), one
/// subscriber (the rigid process), no history (forces belong to one step).
pub fn open_body_forces(
    node: &Node<ipc::Service>,
    prefix: &ServicePrefix,
) -> Result<BodyForces, String> {
    let name = prefix.body_forces();
    node.service_builder(&service_name(&name)?)
        .publish_subscribe::<[BodyForce]>()
        .user_header::<ForcesHeader>()
        .max_publishers(1)
        .max_subscribers(2)
        .history_size(0)
        .subscriber_max_buffer_size(4)
        .subscriber_max_borrowed_samples(2)
        .max_nodes(MAX_NODES)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| format!("iceoryx2: cannot open the service {name}: {e:?}"))
}

/// Opens or creates the run's pose service: one publisher (the rigid process),
/// eight subscribers (the solver, renderers, tools), the latest poses kept for
/// late subscribers.
pub fn open_body_poses(
    node: &Node<ipc::Service>,
    prefix: &ServicePrefix,
) -> Result<BodyPoses, String> {
    let name = prefix.body_poses();
    node.service_builder(&service_name(&name)?)
        .publish_subscribe::<[BodyState]>()
        .user_header::<PosesHeader>()
        .max_publishers(1)
        .max_subscribers(8)
        .history_size(1)
        .subscriber_max_buffer_size(4)
        .subscriber_max_borrowed_samples(2)
        .max_nodes(MAX_NODES)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| format!("iceoryx2: cannot open the service {name}: {e:?}"))
}

/// Opens or creates the run's scene description service: one publisher (the
/// solver), eight subscribers, the one description kept for late subscribers.
pub fn open_scene_description(
    node: &Node<ipc::Service>,
    prefix: &ServicePrefix,
) -> Result<SceneDescriptions, String> {
    let name = prefix.scene_description();
    node.service_builder(&service_name(&name)?)
        .publish_subscribe::<[u8]>()
        .user_header::<DescriptionHeader>()
        .max_publishers(1)
        .max_subscribers(8)
        .history_size(1)
        .subscriber_max_buffer_size(1)
        .subscriber_max_borrowed_samples(1)
        .max_nodes(MAX_NODES)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| format!("iceoryx2: cannot open the service {name}: {e:?}"))
}

/// Opens or creates the event service `name` (a wake-up for a pub-sub service).
pub fn open_wakeup(node: &Node<ipc::Service>, name: &str) -> Result<Wakeup, String> {
    node.service_builder(&service_name(name)?)
        .event()
        .max_notifiers(2)
        .max_listeners(2)
        .max_nodes(MAX_NODES)
        .open_or_create()
        .map_err(|e| format!("iceoryx2: cannot open the event service {name}: {e:?}"))
}

/// Opens or creates the run's fluid-frame service: at most one publisher (the
/// solver), eight subscribers, the latest frame kept for late subscribers, and a
/// buffer of two frames per subscriber whose oldest is overwritten (a slow
/// subscriber never blocks the solver).
pub fn open_fluid_frames(
    node: &Node<ipc::Service>,
    prefix: &ServicePrefix,
) -> Result<FluidFrames, String> {
    let name = prefix.fluid_frames();
    let service_name: ServiceName = name
        .as_str()
        .try_into()
        .map_err(|e| format!("iceoryx2: bad service name {name}: {e:?}"))?;
    node.service_builder(&service_name)
        .publish_subscribe::<[FluidParticle]>()
        .user_header::<FrameHeader>()
        .max_publishers(1)
        .max_subscribers(8)
        .history_size(1)
        .subscriber_max_buffer_size(2)
        .subscriber_max_borrowed_samples(2)
        .max_nodes(MAX_NODES)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| format!("iceoryx2: cannot open the service {name}: {e:?}"))
}

/// How many publishers a run's frame service has: 0 once the solver has gone.
pub fn frame_publishers(service: &FluidFrames) -> usize {
    use iceoryx2::service::port_factory::PortFactory as _;
    service.dynamic_config().number_of_publishers()
}

/// Environment variable through which the launcher hands the run's prefix to
/// every process it starts (including a user-supplied renderer).
pub const PREFIX_ENV: &str = "WCSPH_SERVICE_PREFIX";

/// A run's service prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServicePrefix(String);

impl ServicePrefix {
    /// The prefix `wcsph/<run_id>`; `run_id` must be ASCII letters, digits, `-` or `_`.
    pub fn new(run_id: &str) -> Result<Self, String> {
        if run_id.is_empty()
            || !run_id
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(format!(
                "invalid run id `{run_id}`: use ASCII letters, digits, `-` or `_`"
            ));
        }
        Ok(Self(format!("wcsph/{run_id}")))
    }

    /// A prefix unique to this process and moment.
    pub fn unique() -> Self {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        Self(format!("wcsph/run-{}-{nanos:09}", std::process::id()))
    }

    /// Parses a prefix as handed over in [`PREFIX_ENV`].
    pub fn from_env_value(value: &str) -> Result<Self, String> {
        match value.strip_prefix("wcsph/") {
            Some(id) => Self::new(id),
            None => Err(format!(
                "invalid service prefix `{value}`: expected `wcsph/<run id>`"
            )),
        }
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// Publish-subscribe service carrying fluid frames:
    /// payload `[FluidParticle]`, user header `FrameHeader`.
    pub fn fluid_frames(&self) -> String {
        format!("{}/fluid/frames", self.0)
    }

    /// Publish-subscribe service carrying the fluid's forces on the bodies:
    /// payload `[BodyForce]`, user header `ForcesHeader`.
    pub fn body_forces(&self) -> String {
        format!("{}/coupling/forces", self.0)
    }

    /// Event service notified after each force message.
    pub fn body_forces_ready(&self) -> String {
        format!("{}/coupling/forces/ready", self.0)
    }

    /// Publish-subscribe service carrying the bodies' states:
    /// payload `[BodyState]`, user header `PosesHeader`.
    pub fn body_poses(&self) -> String {
        format!("{}/coupling/poses", self.0)
    }

    /// Event service notified after each pose message (and once when the rigid
    /// process's ports exist).
    pub fn body_poses_ready(&self) -> String {
        format!("{}/coupling/poses/ready", self.0)
    }

    /// Publish-subscribe service carrying the static scene description:
    /// payload `[u8]` (TOML text), user header `DescriptionHeader`.
    pub fn scene_description(&self) -> String {
        format!("{}/scene/description", self.0)
    }

    /// Node name of a role (`solver`, `rigid`, `renderer`) in this run.
    pub fn node_name(&self, role: &str) -> String {
        format!("{}/{role}", self.0)
    }
}

impl std::fmt::Display for ServicePrefix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_are_validated_and_round_trip() {
        let p = ServicePrefix::new("test-1").unwrap();
        assert_eq!(p.fluid_frames(), "wcsph/test-1/fluid/frames");
        assert_eq!(ServicePrefix::from_env_value(p.as_str()).unwrap(), p);
        assert!(ServicePrefix::new("a/b").is_err());
        assert!(ServicePrefix::from_env_value("other/x").is_err());
        assert_ne!(ServicePrefix::unique().as_str(), "");
    }
}
