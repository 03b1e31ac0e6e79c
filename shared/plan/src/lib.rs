//! padnav-plan — the plan of a run that every process shares, flight software included:
//! how the services wait for samples (`[run] wait`), whether a crashed service restarts
//! (`[run] restart_crashed`), their real-time scheduling (`[run.realtime]`, [`realtime`]),
//! the faults to inject (`[[faults]]`, [`faults`]) and the seed of the fault draws; and the
//! configuration error every reader of a scenario reports ([`ConfigError`]).
//!
//! None of it is the simulated world (padnav-config's `Scenario` holds that and composes
//! this plan, [`RunPlan`], from its `[run]` and `[[faults]]` sections) and none of it is what
//! the flight software knows (padnav-flight). The runtime (padnav-runtime) and the fault
//! injectors (padnav-faults) take a [`RunPlan`], so the alignment and navigation processes
//! are started from their flight configuration and this plan alone. An `imu` fault entry
//! names a fault of the simulated IMU model; only the sensor's model acts on it (a
//! service's injectors take the bus faults of its own topics).

use serde::{Deserialize, Serialize};

pub mod faults;
pub mod realtime;
pub use faults::{CampaignCase, Fault, FaultKind, FaultParam, FaultSpec, FaultTarget};
pub use realtime::{Realtime, SchedPolicy};

/// A configuration error: names the file, the key and what is allowed.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read scenario {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("scenario {origin}: {message}")]
    Parse { origin: String, message: String },
    #[error("scenario {origin}: key `{key}` = {value} is out of range: {allowed}")]
    Range {
        origin: String,
        key: String,
        value: String,
        allowed: String,
    },
    #[error("scenario {origin}: key `{key}`: {message}")]
    Invalid {
        origin: String,
        key: String,
        message: String,
    },
}

/// The names of every topic (`[telemetry.decimation]` keys, fault targets), joined for an
/// error message; the topics themselves are declared in `padnav_messages::topics`.
pub fn topic_list() -> String {
    padnav_messages::topic_names()
        .collect::<Vec<_>>()
        .join(", ")
}

/// `[run] wait`: how a service waits for its next sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WaitStrategy {
    /// Sleep on the subscriptions' event listeners (`poll(2)`); the publisher wakes them.
    #[default]
    Event,
    /// Check the subscriptions in a loop, yielding the CPU between checks (`sched_yield`).
    Poll,
}
impl WaitStrategy {
    /// The name as written in scenarios and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            WaitStrategy::Event => "event",
            WaitStrategy::Poll => "poll",
        }
    }
}

/// `v` in `[lo, hi]` and finite, or the error naming the key, the value and the range
/// (`unit` says what the range is in); every section's check uses it.
pub fn check_range(
    origin: &str,
    key: &str,
    v: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<(), ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(ConfigError::Range {
            origin: origin.into(),
            key: key.into(),
            value: v.to_string(),
            allowed: format!("must be in [{lo}, {hi}] {unit}"),
        })
    }
}

/// What every process of a run is started with besides its own configuration (see the
/// crate's documentation): padnav-config's `Scenario::run_plan` composes it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunPlan {
    /// Seed of the run's random draws (the fault injectors' among them).
    pub seed: u64,
    /// How the services wait for their next sample.
    pub wait: WaitStrategy,
    /// Restart a service that crashes from its last checkpoint (`[run] restart_crashed`).
    pub restart_crashed: bool,
    /// Each service's scheduling in real time.
    pub realtime: Realtime,
    /// The faults to inject, in entry order (checked when the scenario was read).
    pub faults: Vec<FaultSpec>,
}
