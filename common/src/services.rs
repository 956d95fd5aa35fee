//! iceoryx2 service names and settings. Every run has its own prefix
//! (`wcsph/<run id>`), so runs and tests can run side by side without seeing
//! each other. Publisher and subscribers open services through the functions
//! here, so that whoever comes first creates them with the settings all agree on.

use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

use crate::messages::{FluidParticle, FrameHeader};

/// The fluid-frame service as a port factory.
pub type FluidFrames = PortFactory<ipc::Service, [FluidParticle], FrameHeader>;

/// A node for one process of a run. Signal handling is left to the process;
/// iceoryx2's own log is limited to errors unless `IOX2_LOG_LEVEL` says otherwise.
pub fn node() -> Result<Node<ipc::Service>, String> {
    set_log_level_from_env_or(LogLevel::Error);
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| format!("iceoryx2: cannot create a node: {e:?} (is /dev/shm writable?)"))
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
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| format!("iceoryx2: cannot open the service {name}: {e:?}"))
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
