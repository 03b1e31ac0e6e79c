//! Process faults (target: a service): the schedule of kills and restarts flightctl
//! carries out. Pure: it says what is due at a mission time; flightctl sends the SIGKILL
//! and spawns the restart.

use padnav_plan::{ConfigError, FaultKind, FaultSpec, FaultTarget};

/// One thing flightctl must do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProcessAction {
    /// SIGKILL the service (fault `index`).
    Kill { index: usize, service: &'static str },
    /// Start the service again (fault `index`).
    Restart { index: usize, service: &'static str },
}

impl ProcessAction {
    /// The service acted on.
    pub fn service(&self) -> &'static str {
        match self {
            ProcessAction::Kill { service, .. } | ProcessAction::Restart { service, .. } => service,
        }
    }
}

/// The kills and restarts of a scenario, in mission-time order.
#[derive(Debug, Clone, Default)]
pub struct ProcessFaults {
    /// (mission time s, action), sorted by time; a kill before its own restart.
    plan: Vec<(f64, ProcessAction)>,
    next: usize,
}

impl ProcessFaults {
    /// The `kill` faults of `faults` (a fault's index is its position).
    pub fn new(faults: &[FaultSpec]) -> Result<Self, ConfigError> {
        let mut plan = Vec::new();
        for (i, spec) in faults.iter().enumerate() {
            let f = spec.resolve("scenario", i)?;
            if let (
                FaultTarget::Service(service),
                FaultKind::Kill {
                    at_s,
                    restart,
                    restart_after_s,
                },
            ) = (f.target, &f.kind)
            {
                plan.push((*at_s, ProcessAction::Kill { index: i, service }));
                if *restart {
                    plan.push((
                        at_s + restart_after_s,
                        ProcessAction::Restart { index: i, service },
                    ));
                }
            }
        }
        // stable: at equal times entry order, and each kill was pushed before its restart
        plan.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(ProcessFaults { plan, next: 0 })
    }

    /// The services any kill targets (with or without a restart), each once.
    pub fn services(&self) -> Vec<&'static str> {
        let mut v: Vec<&'static str> = self.plan.iter().map(|(_, a)| a.service()).collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// The services a kill targets that are restarted later.
    pub fn restarted(&self) -> Vec<&'static str> {
        let mut v: Vec<&'static str> = self
            .plan
            .iter()
            .filter(|(_, a)| matches!(a, ProcessAction::Restart { .. }))
            .map(|(_, a)| a.service())
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Every action, in time order: (mission time s, action).
    pub fn plan(&self) -> &[(f64, ProcessAction)] {
        &self.plan
    }

    /// No process fault.
    pub fn is_empty(&self) -> bool {
        self.plan.is_empty()
    }

    /// The next action due at mission time `t_s` (s), each exactly once, in time order:
    /// call in a loop until `None` whenever mission time advances.
    pub fn next_due(&mut self, t_s: f64) -> Option<ProcessAction> {
        let (t, a) = *self.plan.get(self.next)?;
        if t <= t_s {
            self.next += 1;
            Some(a)
        } else {
            None
        }
    }

    /// Mission time of the next action not yet taken.
    pub fn next_time_s(&self) -> Option<f64> {
        self.plan.get(self.next).map(|p| p.0)
    }

    /// Actions not yet taken.
    pub fn remaining(&self) -> usize {
        self.plan.len() - self.next
    }
}

/// flightctl's budget for restarting crashed services: at most [`RestartBudget::MAX_RESTARTS`]
/// restarts of one service within [`RestartBudget::WINDOW_S`], each after a back-off that
/// doubles from [`RestartBudget::FIRST_BACKOFF_S`]; a service that crashes more often is
/// left down (no restart loop). Pure: times are given (s, any monotonic origin).
#[derive(Debug, Clone, Default)]
pub struct RestartBudget {
    /// Per service index: the times of its restarts.
    restarts: [Vec<f64>; 8],
}

impl RestartBudget {
    /// Restarts of one service allowed within the window.
    pub const MAX_RESTARTS: usize = 3;
    /// The window (s): a service that crashed three times in a minute has a fault a restart
    /// does not cure.
    pub const WINDOW_S: f64 = 60.0;
    /// Back-off before the first restart (s); doubles with each restart in the window.
    pub const FIRST_BACKOFF_S: f64 = 0.1;

    /// Whether service `i` may be restarted at `now_s`; if so the restart is counted and the
    /// back-off to wait first is returned (s).
    pub fn allow(&mut self, i: usize, now_s: f64) -> Option<f64> {
        let r = self.restarts.get_mut(i)?;
        r.retain(|t| now_s - t < Self::WINDOW_S);
        if r.len() >= Self::MAX_RESTARTS {
            return None;
        }
        let backoff = Self::FIRST_BACKOFF_S * (1u32 << r.len()) as f64;
        r.push(now_s);
        Some(backoff)
    }

    /// Restarts of service `i` in the window ending at `now_s`.
    pub fn recent(&self, i: usize, now_s: f64) -> usize {
        self.restarts.get(i).map_or(0, |r| {
            r.iter().filter(|t| now_s - **t < Self::WINDOW_S).count()
        })
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_restart_budget_backs_off_and_stops_a_restart_loop() {
        let mut b = super::RestartBudget::default();
        // 0.1, 0.2, 0.4 s, then refused within the minute
        assert_eq!(b.allow(1, 0.0), Some(0.1));
        assert_eq!(b.allow(1, 1.0), Some(0.2));
        assert_eq!(b.allow(1, 2.0), Some(0.4));
        assert_eq!(b.allow(1, 3.0), None);
        assert_eq!(b.recent(1, 3.0), 3);
        // another service has its own budget
        assert_eq!(b.allow(2, 3.0), Some(0.1));
        // a minute after the first restart, one slot is free again
        assert_eq!(b.allow(1, 60.5), Some(0.4));
        assert_eq!(b.allow(1, 60.6), None);
    }

    use super::*;

    #[test]
    fn kills_and_restarts_come_due_once_in_time_order() {
        let specs: Vec<FaultSpec> = [
            "telemetry:kill:at_s=300",
            "imu/samples:drop:p=0.1",
            "alignment:kill:at_s=100,restart=true,restart_after_s=2",
            "navigation:kill:at_s=101,restart=true",
        ]
        .iter()
        .map(|t| FaultSpec::parse_cli(t).unwrap())
        .collect();
        let mut p = ProcessFaults::new(&specs).unwrap();
        assert_eq!(p.remaining(), 5);
        assert_eq!(p.next_due(99.99), None);
        assert_eq!(
            p.next_due(100.0),
            Some(ProcessAction::Kill {
                index: 2,
                service: "alignment"
            })
        );
        assert_eq!(p.next_due(100.0), None);
        // a late call gets everything due, in order: kill before its own zero-delay restart
        let mut got = Vec::new();
        while let Some(a) = p.next_due(150.0) {
            got.push(a);
        }
        assert_eq!(
            got,
            [
                ProcessAction::Kill {
                    index: 3,
                    service: "navigation"
                },
                ProcessAction::Restart {
                    index: 3,
                    service: "navigation"
                },
                ProcessAction::Restart {
                    index: 2,
                    service: "alignment"
                },
            ]
        );
        assert_eq!(p.next_time_s(), Some(300.0));
        assert_eq!(p.next_due(1e9).map(|a| a.service()), Some("telemetry"));
        assert_eq!(p.next_due(1e9), None);
        assert!(ProcessFaults::new(&specs[1..2]).unwrap().is_empty());
    }
}
