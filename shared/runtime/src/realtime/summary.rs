//! The reader of a run's records ([`super::Granted`], one per service): what flightctl
//! prints and `summary.json` holds of the run's scheduling.

use super::Granted;
use crate::Mode;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// One service's scheduling in a run, as its record says (flat: every value a scalar).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ServiceScheduling {
    pub pid: u32,
    /// What `[run.realtime]` asked for, in words (`fifo 50, memory locked`).
    pub requested: String,
    /// Policy and priority as the kernel reported them after the calls.
    pub policy: String,
    pub priority: i32,
    pub memory_locked: bool,
    /// Memory locked at start (KiB).
    pub locked_kib: Option<u64>,
    /// CPUs it may run on (`0-1`).
    pub cpus: String,
    pub timer_slack_ns: Option<u64>,
    /// What was refused and why (`fifo 50: …; memory lock: …`); absent when all was granted.
    pub refused: Option<String>,
    #[serde(skip)]
    refusals: Vec<super::Refusal>,
}

impl From<&Granted> for ServiceScheduling {
    fn from(g: &Granted) -> Self {
        ServiceScheduling {
            pid: g.pid,
            requested: g.requested.describe(),
            policy: g.policy.clone(),
            priority: g.priority,
            memory_locked: g.memory_locked,
            locked_kib: g.locked_kib,
            cpus: super::cpu_list(&g.cpus),
            timer_slack_ns: g.timer_slack_ns,
            refused: (!g.refused.is_empty()).then(|| {
                g.refused
                    .iter()
                    .map(|r| format!("{}: {}", r.what, r.reason))
                    .collect::<Vec<_>>()
                    .join("; ")
            }),
            refusals: g.refused.clone(),
        }
    }
}

/// The scheduling of every service of a real-time run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunScheduling {
    /// By service; a service that left no readable record is absent here and in `missing`.
    pub services: BTreeMap<String, ServiceScheduling>,
    /// Services without a readable record, each with why.
    pub missing: Vec<String>,
    /// Every service left a record and was granted all it asked for.
    pub all_granted: bool,
    /// Services that ran at a real-time policy (of 4).
    pub realtime_services: u32,
    /// flightctl's own scheduling (the thread that reads the records): normal, by design —
    /// it sequences by sample number and watches 10 Hz heartbeats, nothing it does has a
    /// deadline a busy host could break.
    pub flightctl: String,
}

impl RunScheduling {
    /// Read the records the services of the run in `dir` wrote. `None` in fast mode, where
    /// the services apply nothing (a fast run at real-time priority would hold its cores).
    pub fn read(dir: &Path, mode: Mode) -> Option<RunScheduling> {
        if mode != Mode::Realtime {
            return None;
        }
        let mut services = BTreeMap::new();
        let mut missing = Vec::new();
        for s in padnav_plan::realtime::SERVICES {
            match Granted::read(dir, s) {
                Ok(Some(g)) => {
                    services.insert(s.to_string(), ServiceScheduling::from(&g));
                }
                Ok(None) => missing.push(format!(
                    "{s}: left no record ({} missing)",
                    super::file_name(s)
                )),
                Err(e) => missing.push(format!("{s}: unreadable record: {e}")),
            }
        }
        let all_granted = missing.is_empty() && services.values().all(|s| s.refused.is_none());
        let realtime_services = services
            .values()
            .filter(|s| matches!(s.policy.as_str(), "fifo" | "rr"))
            .count() as u32;
        let flightctl = super::sys::scheduler_of(0).map_or_else(
            |e| format!("unknown ({e})"),
            |s| match s.policy {
                libc::SCHED_FIFO | libc::SCHED_RR => {
                    format!("{} {}", super::sys::policy_name(s.policy), s.priority)
                }
                p => super::sys::policy_name(p).to_string(),
            },
        );
        Some(RunScheduling {
            services,
            missing,
            all_granted,
            realtime_services,
            flightctl,
        })
    }

    /// The printed lines: one of what each service got, then a warning for each refusal and
    /// each missing record.
    pub fn lines(&self) -> Vec<String> {
        let got: Vec<String> = padnav_plan::realtime::SERVICES
            .iter()
            .filter_map(|s| {
                let x = self.services.get(*s)?;
                Some(if matches!(x.policy.as_str(), "fifo" | "rr") {
                    format!("{s} {} {}", x.policy, x.priority)
                } else {
                    format!("{s} {}", x.policy)
                })
            })
            .collect();
        let locked = self.services.values().filter(|s| s.memory_locked).count();
        let mut v = vec![format!(
            "scheduling (as the kernel reports it): {}; memory locked in {locked} of {}; flightctl {}",
            if got.is_empty() { "no record".to_string() } else { got.join(", ") },
            self.services.len(),
            self.flightctl
        )];
        for s in padnav_plan::realtime::SERVICES {
            let Some(x) = self.services.get(s) else {
                continue;
            };
            for r in &x.refusals {
                v.push(format!(
                    "warning: {s}: {} refused — {}; it ran at {}",
                    r.what,
                    r.reason,
                    if matches!(x.policy.as_str(), "fifo" | "rr") {
                        format!("{} {}", x.policy, x.priority)
                    } else {
                        format!("{} (normal priority)", x.policy)
                    }
                ));
            }
        }
        for m in &self.missing {
            v.push(format!("warning: scheduling of {m}"));
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::realtime::{Refusal, Request};
    use padnav_plan::Realtime;

    fn granted(service: &str, policy: &str, priority: i32, refused: Vec<Refusal>) -> Granted {
        Granted {
            service: service.into(),
            pid: 7,
            requested: Request::for_service(&Realtime::default(), service),
            policy: policy.into(),
            priority,
            reset_on_fork: true,
            memory_locked: refused.is_empty(),
            locked_kib: Some(100),
            stack_prefault_kib: 512,
            stack_kib: Some(600),
            cpus: vec![0, 1],
            timer_slack_ns: Some(1),
            refused,
        }
    }

    #[test]
    fn reads_every_record_and_names_the_missing_and_the_refused() {
        let dir = std::env::temp_dir().join(format!("padnav-rt-summary-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        granted("sensor", "fifo", 50, vec![]).write(&dir).unwrap();
        granted("alignment", "fifo", 45, vec![])
            .write(&dir)
            .unwrap();
        let no = vec![
            Refusal::new("fifo 45", "sched_setscheduler: EPERM"),
            Refusal::new("memory lock", "not attempted: RLIMIT_MEMLOCK"),
        ];
        granted("navigation", "other", 0, no).write(&dir).unwrap();
        assert!(RunScheduling::read(&dir, Mode::Fast).is_none());
        let r = RunScheduling::read(&dir, Mode::Realtime).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(!r.all_granted);
        assert_eq!(r.realtime_services, 2);
        assert_eq!(r.missing.len(), 1, "{:?}", r.missing);
        assert!(r.missing[0].starts_with("telemetry"));
        let nav = &r.services["navigation"];
        assert!(nav
            .refused
            .as_deref()
            .unwrap()
            .contains("fifo 45: sched_setscheduler"));
        let lines = r.lines();
        assert!(
            lines[0].contains("sensor fifo 50, alignment fifo 45, navigation other"),
            "{lines:?}"
        );
        assert!(lines[0].contains("memory locked in 2 of 3"), "{lines:?}");
        assert_eq!(lines.len(), 4, "{lines:?}");
        assert!(
            lines[1].starts_with("warning: navigation: fifo 45 refused"),
            "{lines:?}"
        );
        assert!(lines[3].contains("telemetry: left no record"), "{lines:?}");
        // the summary's shape: every value a scalar but `missing`
        let j = serde_json::to_value(&r).unwrap();
        assert_eq!(j["services"]["sensor"]["policy"], "fifo");
        assert!(j["services"]["sensor"].get("refused").is_some());
    }
}
