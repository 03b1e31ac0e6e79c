//! `[run.realtime]`: how each service process is scheduled in a real-time run.
//!
//! ```toml
//! [run.realtime]
//! policy = "fifo"            # "fifo" | "rr" | "other"
//! priority.sensor = 50       # 1..=99, higher runs first; 0 = normal scheduling for that one
//! priority.alignment = 45
//! priority.navigation = 45
//! priority.telemetry = 10
//! lock_memory = true         # mlockall(MCL_CURRENT | MCL_FUTURE), stack prefaulted
//! cpu.sensor = 1             # optional: pin a service to one CPU (none by default)
//! ```
//!
//! The defaults are what a user on a busy host wants (issue 17: eight busy processes at
//! normal priority made 130 deadline misses in 30 s; the same run under `chrt -f 50` none):
//! - the **sensor** highest: it is the clock master, and its release is the instant every
//!   deadline is measured from;
//! - **alignment and navigation** one level below, at the *same* priority. Each is the service
//!   the loop waits for in one phase (the alignment on the pad, the navigation in flight) and
//!   the passive one in the other; the phase plan (`padnav_runtime::pacing`) puts the passive
//!   one's drain 3 ms after a sample instant, long after the woken one finished (~40 µs), so
//!   they never contend in a nominal step. Any static order between them would favour the
//!   wrong one in one of the phases; at equal priority under `fifo` neither preempts the
//!   other, and a late overlap costs at most one drain of two samples;
//! - **telemetry** lowest, but still real-time: above every normal task, so on a loaded host
//!   the recorder keeps up (a recorder 5 s behind fills its buffers and back-pressures the
//!   sensor), below all flight software.
//!
//! Fast mode never applies these (a fast run is CPU-bound by design: at real-time priority it
//! would hold its cores for the whole run). `policy = "other"` (or `padnav latency --no-rt`)
//! runs every service at normal scheduling, as before this table existed.

use crate::{check_range as range, ConfigError, WaitStrategy};
use serde::{Deserialize, Serialize};

/// Highest `SCHED_FIFO`/`SCHED_RR` priority on Linux (`sched_get_priority_max`).
pub const MAX_PRIORITY: i64 = 99;
/// Highest CPU number an affinity can name (glibc `CPU_SETSIZE` is 1024).
pub const MAX_CPU: i64 = 1023;

/// Scheduling policy of the services in a real-time run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SchedPolicy {
    /// `SCHED_FIFO`: runs until it blocks or a higher priority preempts it.
    #[default]
    Fifo,
    /// `SCHED_RR`: as `fifo`, with a time slice among equal priorities.
    Rr,
    /// `SCHED_OTHER`: normal scheduling (the priorities are not used).
    Other,
}

impl SchedPolicy {
    /// The name as written in scenarios.
    pub fn name(self) -> &'static str {
        match self {
            SchedPolicy::Fifo => "fifo",
            SchedPolicy::Rr => "rr",
            SchedPolicy::Other => "other",
        }
    }
}

/// `[run.realtime.priority]`: per service, 1..=99; 0 = normal scheduling for that service.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Priorities {
    pub sensor: i64,
    pub alignment: i64,
    pub navigation: i64,
    pub telemetry: i64,
}
impl Default for Priorities {
    fn default() -> Self {
        // the order and its reasons: the module documentation
        Priorities {
            sensor: 50,
            alignment: 45,
            navigation: 45,
            telemetry: 10,
        }
    }
}

/// `[run.realtime.cpu]`: per service, the one CPU it may run on; none = any.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Cpus {
    pub sensor: Option<i64>,
    pub alignment: Option<i64>,
    pub navigation: Option<i64>,
    pub telemetry: Option<i64>,
}

/// `[run.realtime]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Realtime {
    /// `fifo` (default), `rr` or `other`.
    pub policy: SchedPolicy,
    pub priority: Priorities,
    /// Lock every page of the service in memory (`mlockall(MCL_CURRENT | MCL_FUTURE)`), with
    /// its stack prefaulted at start: no page fault on the 100 Hz path.
    pub lock_memory: bool,
    pub cpu: Cpus,
}
impl Default for Realtime {
    fn default() -> Self {
        Realtime {
            policy: SchedPolicy::Fifo,
            priority: Priorities::default(),
            lock_memory: true,
            cpu: Cpus::default(),
        }
    }
}

/// The services `[run.realtime]` names, in the order of its tables.
pub const SERVICES: [&str; 4] = ["sensor", "alignment", "navigation", "telemetry"];

impl Realtime {
    /// The priority of a service by name ([`SERVICES`]); 0 for any other name.
    pub fn priority_of(&self, service: &str) -> i64 {
        let p = &self.priority;
        match service {
            "sensor" => p.sensor,
            "alignment" => p.alignment,
            "navigation" => p.navigation,
            "telemetry" => p.telemetry,
            _ => 0,
        }
    }

    /// The CPU a service is pinned to, by name ([`SERVICES`]).
    pub fn cpu_of(&self, service: &str) -> Option<i64> {
        let c = &self.cpu;
        match service {
            "sensor" => c.sensor,
            "alignment" => c.alignment,
            "navigation" => c.navigation,
            "telemetry" => c.telemetry,
            _ => None,
        }
    }

    /// Whether any service would run at a real-time policy.
    pub fn any_realtime(&self) -> bool {
        self.policy != SchedPolicy::Other && SERVICES.iter().any(|s| self.priority_of(s) > 0)
    }

    /// Check every value against its range, and refuse a spin at real-time priority (the
    /// scenario's `[run] wait`); `origin` names the file in errors.
    pub fn validate(&self, origin: &str, wait: WaitStrategy) -> Result<(), ConfigError> {
        for s in SERVICES {
            range(
                origin,
                &format!("run.realtime.priority.{s}"),
                self.priority_of(s) as f64,
                0.0,
                MAX_PRIORITY as f64,
                "(1 lowest real-time, 99 highest; 0 = normal scheduling for this service)",
            )?;
            if let Some(c) = self.cpu_of(s) {
                range(
                    origin,
                    &format!("run.realtime.cpu.{s}"),
                    c as f64,
                    0.0,
                    MAX_CPU as f64,
                    "(a CPU number, as in /sys/devices/system/cpu)",
                )?;
            }
        }
        if wait == WaitStrategy::Poll && self.any_realtime() {
            return Err(ConfigError::Invalid {
                origin: origin.into(),
                key: "run.wait".into(),
                message: format!(
                    "\"poll\" spins with sched_yield, and at real-time priority (run.realtime.policy = \"{}\") a spinning service keeps every normal task off its core: use wait = \"event\", or run.realtime.policy = \"other\"",
                    self.policy.name()
                ),
            });
        }
        Ok(())
    }
}
