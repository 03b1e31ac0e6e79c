//! Restarts on the node side: the checkpoint a restarted service resumes from and how it
//! catches up (which services a scenario kills or restarts is the process plan,
//! [`crate::plan`]).
//!
//! A service that a `kill` fault restarts writes its state to `<out>/checkpoint-<service>.json`
//! every [`CHECKPOINT_PERIOD_SAMPLES`] samples (write to a temporary file, then rename: a
//! kill in the middle leaves the previous checkpoint whole). flightctl starts the
//! replacement with `--resume`; it reads the file and goes on from there, catching up from
//! the sensor's `imu/samples` history (see [`padnav_bus::ServiceQos::history_size`]).
//!
//! Checkpoints are written by the node shell, off the service's pure step logic, and only in
//! runs that restart that service: a run without process faults does no extra I/O.

use crate::NodeError;
use padnav_messages::status::ServiceId;
use padnav_plan::RunPlan;
use std::path::{Path, PathBuf};

/// Checkpoint period: one second of samples at 100 Hz. The replacement re-integrates at most
/// this many samples from the sensor's history, well inside its depth.
pub const CHECKPOINT_PERIOD_SAMPLES: u64 = 100;

/// Where and whether a node checkpoints, and whether it resumes.
#[derive(Debug, Clone, Default)]
pub struct Checkpoints {
    /// The checkpoint file; `None` = this run does not restart the service.
    path: Option<PathBuf>,
    /// Started by flightctl after a kill: resume from the file.
    pub resume: bool,
}

impl Checkpoints {
    /// No checkpoints (in-process runs, runs without a restart of this service).
    pub fn off() -> Self {
        Checkpoints::default()
    }

    /// Checkpoints of `service` in `out` when the scenario restarts it; `resume` from the
    /// command line (`--resume`).
    pub fn for_service(
        plan: &RunPlan,
        service: ServiceId,
        out: Option<&Path>,
        resume: bool,
    ) -> Self {
        let path = out
            .filter(|_| crate::plan::restarted_services(plan).contains(&service))
            .map(|d| d.join(format!("checkpoint-{}.json", service.name())));
        Checkpoints { path, resume }
    }

    /// Whether sample `k` is a checkpoint sample.
    pub fn due(&self, k: u64) -> bool {
        self.path.is_some() && k.is_multiple_of(CHECKPOINT_PERIOD_SAMPLES)
    }

    /// Write `v` atomically (temporary file, then rename).
    pub fn save<T: serde::Serialize>(&self, v: &T) -> Result<(), NodeError> {
        let Some(path) = &self.path else {
            return Ok(());
        };
        let text = serde_json::to_string(v)
            .map_err(|e| NodeError::Logic(format!("encoding the checkpoint: {e}")))?;
        let tmp = path.with_extension("json.tmp");
        std::fs::write(&tmp, text)
            .and_then(|_| std::fs::rename(&tmp, path))
            .map_err(|e| NodeError::Logic(format!("writing {}: {e}", path.display())))
    }

    /// The checkpoint to resume from: `None` when not resuming, or when resuming before the
    /// first checkpoint was written (a cold restart: [`Resume::cold`]). A checkpoint that
    /// exists but cannot be read or decoded is an error naming the file.
    pub fn load<T: serde::de::DeserializeOwned>(&self) -> Result<Option<T>, NodeError> {
        if !self.resume {
            return Ok(None);
        }
        let Some(path) = &self.path else {
            return Err(NodeError::Logic(
                "--resume, but this run does not restart the service (no checkpoint)".into(),
            ));
        };
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            // killed before its first checkpoint: a cold restart, from the beginning of its
            // own work ([`Resume::cold`])
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                tracing::warn!(
                    "{} does not exist (killed before its first checkpoint): starting from the beginning of the work on the sensor's history",
                    path.display()
                );
                return Ok(None);
            }
            Err(e) => return Err(NodeError::Logic(format!("reading {}: {e}", path.display()))),
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| NodeError::Logic(format!("{}: {e}", path.display())))
    }
}

/// The `imu/samples` subscription of a restarted consumer: the sensor's whole history
/// ([`padnav_bus::limits::IMU_CATCHUP_HISTORY`]) in a buffer of the usual size, which the
/// history fills; the live samples wait behind it (back-pressure). A larger buffer would let
/// the sensor run further ahead of the alignment than the navigation's pre-handoff ring
/// (`navigation.history_depth`) covers.
pub fn catchup_sub() -> padnav_bus::SubConfig {
    padnav_bus::SubConfig {
        buffer_size: padnav_bus::limits::DEFAULT_SUBSCRIBER_BUFFER,
        history: padnav_bus::limits::IMU_CATCHUP_HISTORY,
        ..crate::sub(padnav_messages::Topic::ImuSamples.publishers().len())
    }
}

/// Where a replacement takes over: the last IMU sample its checkpoint integrated. What the
/// alignment and navigation nodes share when resuming (a first start has none).
#[derive(Debug, Clone, Copy, Default)]
pub struct Resume {
    after: Option<u64>,
    /// A replacement without a checkpoint (killed before its first one): it joins the
    /// running mission and starts its work from the beginning, on the sensor's history.
    cold: bool,
    /// History samples skipped because the checkpoint already holds them (re-deliveries,
    /// not faults).
    pub replayed: u64,
    gap_checked: bool,
}

impl Resume {
    /// A first start.
    pub fn none() -> Self {
        Resume::default()
    }

    /// A replacement whose checkpoint integrated up to sample `seq`.
    pub fn after(seq: u64) -> Self {
        Resume {
            after: Some(seq),
            ..Resume::default()
        }
    }

    /// A replacement with no checkpoint to resume from (see [`Checkpoints::load`]).
    pub fn cold() -> Self {
        Resume {
            cold: true,
            ..Resume::default()
        }
    }

    pub fn is_resumed(&self) -> bool {
        self.after.is_some()
    }

    /// A replacement (from a checkpoint or cold): it joins a running mission, whose start
    /// and handshakes were long ago.
    pub fn is_replacement(&self) -> bool {
        self.after.is_some() || self.cold
    }

    /// The `imu/samples` subscription: with the sensor's history for a replacement.
    pub fn imu_sub(&self) -> padnav_bus::SubConfig {
        if self.is_replacement() {
            catchup_sub()
        } else {
            crate::sub(padnav_messages::Topic::ImuSamples.publishers().len())
        }
    }

    /// The receiver's IMU watch: a replacement expects the sample after its checkpoint; a
    /// cold one takes the stream from the oldest sample of the sensor's history (what came
    /// before is the outage, accounted as the process fault, not as lost samples).
    pub fn imu_watch(&self) -> crate::detect::ImuWatch {
        let mut w = crate::detect::ImuWatch::default();
        if let Some(r0) = self.after {
            w.topic.seq = padnav_messages::seq::SeqMonitor::new(r0 + 1);
        } else if self.cold {
            w.topic.seq = padnav_messages::seq::SeqMonitor::joining();
        }
        w
    }

    /// Whether sample `seq` is one the checkpoint already holds (counted in `replayed`).
    pub fn replayed(&mut self, seq: u64) -> bool {
        let old = self.after.is_some_and(|r0| seq <= r0);
        self.replayed += u64::from(old);
        old
    }

    /// For the first sample after the checkpoint (once): how many samples lie between the
    /// checkpoint and it — the part of the outage the sensor's history did not reach.
    pub fn first_gap(&mut self, seq: u64) -> Option<u64> {
        let r0 = self.after?;
        if std::mem::replace(&mut self.gap_checked, true) {
            return None;
        }
        Some(seq.saturating_sub(r0 + 1))
    }
}
