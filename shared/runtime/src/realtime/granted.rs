//! What one service was granted: `realtime-<service>.json` in the run folder, written at
//! start (like `faults-<service>.json` at the end), and logged.

use super::Request;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The file a service writes its [`Granted`] record to, in the run's output folder.
pub fn file_name(service: &str) -> String {
    format!("realtime-{service}.json")
}

/// One thing the kernel did not grant, and why.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Refusal {
    /// `fifo 50`, `memory lock`, `CPU 3`, `timer slack 1 ns`.
    pub what: String,
    /// The call that failed, its error, and what the host lacks.
    pub reason: String,
}

impl Refusal {
    pub fn new(what: &str, reason: impl Into<String>) -> Refusal {
        Refusal {
            what: what.to_string(),
            reason: reason.into(),
        }
    }
}

/// What a service asked for and what the kernel reports it has, after the calls.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Granted {
    /// `sensor`, `alignment`, `navigation`, `telemetry` (or `bare hop …` in `padnav latency`).
    pub service: String,
    pub pid: u32,
    pub requested: Request,
    /// The policy the kernel reports (`sched_getscheduler`): `fifo`, `rr`, `other`, …
    pub policy: String,
    /// The priority the kernel reports (`sched_getparam`); 0 at normal scheduling.
    pub priority: i32,
    /// Children start at normal scheduling (`SCHED_RESET_ON_FORK`).
    pub reset_on_fork: bool,
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)` succeeded.
    pub memory_locked: bool,
    /// `VmLck` right after (KiB): what the lock holds at start.
    pub locked_kib: Option<u64>,
    /// Stack touched at start (KiB).
    pub stack_prefault_kib: u64,
    /// `VmStk` after the prefault (KiB): the main thread's stack mapping.
    pub stack_kib: Option<u64>,
    /// The CPUs the thread may run on (`sched_getaffinity`).
    pub cpus: Vec<u32>,
    /// `PR_GET_TIMERSLACK` (ns); 0 at a real-time policy, whose threads the kernel gives no
    /// slack.
    pub timer_slack_ns: Option<u64>,
    /// Everything asked for and not granted; empty = all granted.
    pub refused: Vec<Refusal>,
}

impl Granted {
    /// Whether the thread runs at a real-time policy.
    pub fn is_realtime(&self) -> bool {
        matches!(self.policy.as_str(), "fifo" | "rr")
    }

    /// `fifo 50, memory locked (12345 KiB), CPUs 0-1` — what it has, in words.
    pub fn describe(&self) -> String {
        let mut s = if self.is_realtime() {
            format!("{} {}", self.policy, self.priority)
        } else {
            self.policy.clone()
        };
        if self.memory_locked {
            s += &format!(", memory locked ({} KiB)", self.locked_kib.unwrap_or(0));
        }
        s += &format!(", CPUs {}", super::cpu_list(&self.cpus));
        s
    }

    /// Log it: what was granted at `info`, each refusal as a warning naming it and why.
    pub fn log(&self) {
        tracing::info!(
            service = %self.service,
            pid = self.pid,
            "scheduling: asked {}, granted {}",
            self.requested.describe(),
            self.describe()
        );
        for r in &self.refused {
            tracing::warn!(
                service = %self.service,
                "real time: {} refused — {}; the service goes on with {}",
                r.what,
                r.reason,
                self.describe()
            );
        }
    }

    /// Write `realtime-<service>.json` into `dir` (created if need be).
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
        std::fs::write(dir.join(file_name(&self.service)), text)
    }

    /// Read `realtime-<service>.json` from `dir`: `Ok(None)` when there is none.
    pub fn read(dir: &Path, service: &str) -> Result<Option<Granted>, String> {
        let p = dir.join(file_name(service));
        match std::fs::read_to_string(&p) {
            Ok(text) => serde_json::from_str(&text)
                .map(Some)
                .map_err(|e| format!("{}: {e}", p.display())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(format!("{}: {e}", p.display())),
        }
    }
}
