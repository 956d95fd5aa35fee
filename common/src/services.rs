//! iceoryx2 service names. Every run has its own prefix (`wcsph/<run id>`), so
//! runs and tests can run side by side without seeing each other.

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
            None => Err(format!("invalid service prefix `{value}`: expected `wcsph/<run id>`")),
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
