//! The sequencer as a state machine: one method per input — a heartbeat, an event, a
//! child's exit, the clock, an operator's stop — and the actions it asks for in return
//! (commands and events to publish, services to kill or start again). It does no I/O and
//! reads no clock: times come in as seconds since the sequencer started, so every
//! transition is unit-tested without processes (below). [`super::run`] drives it on a bus
//! with real children.
//!
//! States: [`Phase::Starting`] (every service to READY, then the countdown is armed and the
//! clock master started) → [`Phase::Running`] (heartbeats, detections, crashes and their
//! restarts, the process faults of the plan while the sensor holds its clock) →
//! [`Phase::Stopping`] (telemetry first, it drains everything; then the rest) → done, or
//! [`Phase::Failed`] with a named reason. Every wait has a deadline.

use padnav_config::Scenario;
use padnav_faults::process::{ProcessAction, ProcessFaults, RestartBudget};
use padnav_messages::seq::SeqVerdict;
use padnav_messages::status::{CommandKind, EventKind, ServiceId};
use padnav_messages::{ControlCommand, Heartbeat, Message, SequenceEvent, Topic};
use padnav_runtime::build::BuildIdentity;
use padnav_runtime::detect::{Detections, TopicWatch};
use padnav_runtime::{hb, plan, Mode};
use std::collections::BTreeMap;

/// Longest time from spawn to every service READY, and for a restarted service to be READY
/// again: every process of a run starts within a second on an idle machine; a loaded 2-core
/// CI machine took up to ~10 s.
pub const READY_TIMEOUT_S: f64 = 30.0;
/// A service whose heartbeat is older than this is reported lost: 50 missed 10 Hz beats; in
/// fast mode a node beats between batches, and a loaded 2-core CI machine can hold one off
/// the CPU for seconds without anything being wrong.
pub const HEARTBEAT_LOSS_S: f64 = 5.0;
/// A running service silent this long is given up on: the run fails naming it (a hung
/// process that neither beats nor exits).
pub const SILENT_FAIL_S: f64 = 30.0;
/// Fast mode: the clock master's sample not advancing for this long (while nothing is held)
/// is a stalled chain; the run fails naming who is behind. A fast mission takes well under
/// a second; 30 s covers a loaded machine.
pub const STALL_S: f64 = 30.0;
/// Longest wait for a service to finish the samples sent before a kill: the sensor is held,
/// so this is only its backlog (one fast-mode batch).
pub const DRAIN_TIMEOUT_S: f64 = 5.0;
/// Grace for a service to exit after Stop before it is killed.
pub const STOP_GRACE_S: f64 = 10.0;
/// Grace after an operator's stop (SIGINT/SIGTERM) before every child is killed.
pub const SIGNAL_GRACE_S: f64 = 2.0;

/// The services flightctl runs, in its table's order.
pub const SERVICES: [ServiceId; 4] = [
    ServiceId::Sensor,
    ServiceId::Alignment,
    ServiceId::Navigation,
    ServiceId::Telemetry,
];

fn idx(s: ServiceId) -> Option<usize> {
    SERVICES.iter().position(|x| *x == s)
}

/// What the sequencer asks its driver to do, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Publish a command on `control/command`.
    Command(ControlCommand),
    /// Publish one of flightctl's own events (a detection) on `sequence/events`.
    Event(SequenceEvent),
    /// SIGKILL the service and reap it (a process fault).
    Kill(ServiceId),
    /// Start the service again, resuming from its checkpoint (or cold, without one).
    Restart(ServiceId),
    /// Stop every child now (after a failure).
    KillAll,
}

/// How a run ended, for the driver: the sequencer is done when this is `Some`.
#[derive(Debug, Clone, PartialEq)]
pub enum End {
    /// Every service stopped cleanly.
    Completed,
    /// The run could not go on or did not stop cleanly: why.
    Failed(String),
}

/// What became of one service over the run.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Fate {
    pub service: String,
    /// The last heartbeat state seen.
    pub last_state: String,
    /// The last IMU sample its heartbeat named.
    pub last_sample: u64,
    /// Reached DONE (its work finished) and stopped cleanly.
    pub finished: bool,
    /// Killed by a process fault of the plan (fault indices).
    pub killed_by: Vec<usize>,
    /// Restarts (after a kill of the plan or a crash).
    pub restarts: u32,
    /// How it ended, when it ended badly ("was killed by signal 9 (SIGKILL)").
    pub died: Option<String>,
    /// Down at the end (killed or crashed and not restarted).
    pub down_at_end: bool,
    /// Heartbeat losses noted (silences longer than [`HEARTBEAT_LOSS_S`]).
    pub heartbeat_losses: u64,
}

/// Detections as flightctl saw them over a run.
#[derive(Debug, Clone)]
pub struct SeenDetections {
    /// flightctl's own detections.
    pub own: Detections,
    /// From the services' events: (source service id, kind, topic id) → last count.
    pub reported: BTreeMap<(u32, u32, u32), u64>,
    /// Detection events received (every one, including those a later one superseded).
    pub events: u64,
    /// Process faults carried out: fault index → (target service, kills).
    pub kills: BTreeMap<usize, (String, u64)>,
}

impl Default for SeenDetections {
    fn default() -> Self {
        SeenDetections::new()
    }
}

impl SeenDetections {
    /// Nothing seen yet.
    pub fn new() -> Self {
        SeenDetections {
            own: Detections::new(ServiceId::Flightctl),
            reported: BTreeMap::new(),
            events: 0,
            kills: BTreeMap::new(),
        }
    }

    /// Take one `sequence/events` message: a detection (intact or not) is counted, and an
    /// intact one raises its (source, kind, topic) count. Returns whether it was a detection.
    pub fn tally(&mut self, m: &SequenceEvent) -> bool {
        if m.kind < EventKind::FIRST_DETECTION {
            return false;
        }
        self.events += 1;
        if m.crc_ok() {
            let c = self
                .reported
                .entry((m.source, m.kind, m.topic))
                .or_insert(0);
            *c = (*c).max(m.count);
        }
        true
    }
}

/// What the services' heartbeats last said of their outputs ([`Heartbeat::status`]), for
/// the live display; `None` until a running service's beat carried one.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LiveStatus {
    /// Alignment: horizontal filtered attitude error `|e_f|` (rad), vertical velocity (m/s).
    pub align: Option<[f64; 2]>,
    /// Navigation: height above the ellipsoid (m), speed relative to the Earth (m/s).
    pub nav: Option<[f64; 2]>,
}

/// Where the sequence is.
#[derive(Debug, Clone, PartialEq)]
pub enum Phase {
    /// Waiting for every service's READY (until `deadline_s`).
    Starting { deadline_s: f64 },
    /// The mission runs.
    Running,
    /// A crashed service is restarted: not before `at_s` (the budget's back-off), then
    /// READY by `deadline_s`.
    Restarting {
        service: ServiceId,
        at_s: f64,
        started: bool,
        deadline_s: f64,
    },
    /// The sensor holds its clock at sample `at` while the plan's process faults due then
    /// are carried out one by one.
    Holding { at: u64, step: HoldStep },
    /// Stopping: `telemetry_first` until the recorder has exited, then the rest.
    Stopping {
        telemetry_first: bool,
        deadline_s: f64,
    },
    /// An operator's stop: every child has until `deadline_s`.
    Interrupted { deadline_s: f64 },
    /// Done.
    Ended,
}

/// A step of the process faults at a hold.
#[derive(Debug, Clone, PartialEq)]
pub enum HoldStep {
    /// Take the next action due.
    Next,
    /// A kill: the target finishes what it was sent first (until `deadline_s`).
    Draining {
        service: ServiceId,
        index: usize,
        deadline_s: f64,
    },
    /// A restart: the replacement must be READY by `deadline_s`.
    AwaitReady {
        service: ServiceId,
        index: usize,
        deadline_s: f64,
    },
}

#[derive(Debug, Clone)]
struct Svc {
    state: u32,
    seen_s: f64,
    last_sample: u64,
    watch: TopicWatch,
    /// Silent longer than the loss limit (noted once until it beats again).
    silent: bool,
    /// Killed or crashed and not (yet) restarted.
    down: bool,
    /// The optional recorder, gone for good: the flight goes on without it.
    lost: bool,
    fate: Fate,
}

/// The sequencer. Build it with the scenario and the mode; feed it inputs; take its
/// [`Sequencer::actions`] after each.
pub struct Sequencer {
    mode: Mode,
    pad_samples: u64,
    total_samples: u64,
    dt_s: f64,
    restart_crashed: bool,
    svc: [Svc; 4],
    phase: Phase,
    plan: ProcessFaults,
    holds: Vec<u64>,
    held_at: Option<u64>,
    budget: RestartBudget,
    det: SeenDetections,
    /// Corrupt heartbeats not yet matched to a gap of some service's beats.
    hb_unmatched: u64,
    /// The end of the IMU stream announced: [to the alignment and telemetry, to the
    /// navigation].
    end_announced: [bool; 2],
    /// After the end announcement: the alignment's and the navigation's progress (their
    /// samples and states, summed) and when it last changed (s).
    tail: Option<(u64, f64)>,
    live: LiveStatus,
    /// The clock master's last sample (its heartbeats).
    last_sample: u64,
    progress_s: f64,
    /// Faults of the plan on heartbeats (named when heartbeats go missing).
    heartbeat_faults: Vec<String>,
    actions: Vec<Action>,
    end: Option<End>,
    t_start_s: Option<f64>,
    t_producers_done_s: Option<f64>,
    t_end_s: Option<f64>,
    /// The process faults carried out and the restarts, in order, in words.
    log: Vec<String>,
    started: bool,
    /// The build every child must be (flightctl's own).
    expected: BuildIdentity,
    /// Why the run is being ended, when an operator stopped it.
    end_reason: Option<String>,
}

fn command(kind: CommandKind, target: ServiceId, arg: u64) -> Action {
    Action::Command(ControlCommand {
        kind: kind as u32,
        target: target as u32,
        arg,
        source: ServiceId::Flightctl as u32,
        ..Default::default()
    })
}

fn state_name(s: u32) -> String {
    padnav_messages::status::HeartbeatState::from_u32(s)
        .map_or_else(|| format!("state {s}"), |x| x.name().to_string())
}

impl Sequencer {
    /// A sequencer for `sc` in `mode`, started at time 0. The plan's process faults are
    /// checked here: a plan the design cannot carry out is an error naming the fault.
    pub fn new(sc: &Scenario, mode: Mode, expected: BuildIdentity) -> Result<Sequencer, String> {
        let plan = ProcessFaults::new(&sc.faults).map_err(|e| e.to_string())?;
        check_plan(&plan, mode)?;
        let holds: Vec<u64> = {
            let mut v: Vec<u64> = plan
                .plan()
                .iter()
                // the first sample at or after the fault time (1e-9: 50 s / 0.01 s is 5000, not 5001)
                .map(|(t, _)| ((t / sc.dt_s() - 1e-9).ceil() as u64).max(1))
                .collect();
            v.dedup();
            v
        };
        let heartbeat_faults = sc
            .faults
            .iter()
            .enumerate()
            .filter(|(_, f)| f.target.split('>').next() == Some(Topic::HealthHeartbeat.name()))
            .map(|(i, f)| format!("fault {i} ({f})"))
            .collect();
        let svc = SERVICES.map(|s| Svc {
            state: hb::STARTING,
            seen_s: 0.0,
            last_sample: 0,
            watch: TopicWatch::joining(Topic::HealthHeartbeat),
            silent: false,
            down: false,
            lost: false,
            fate: Fate {
                service: s.name().to_string(),
                last_state: state_name(hb::STARTING),
                ..Default::default()
            },
        });
        Ok(Sequencer {
            mode,
            pad_samples: sc.pad_samples(),
            total_samples: sc.pad_samples() + sc.flight_samples(),
            dt_s: sc.dt_s(),
            restart_crashed: sc.run.restart_crashed,
            svc,
            phase: Phase::Starting {
                deadline_s: READY_TIMEOUT_S,
            },
            plan,
            holds,
            held_at: None,
            budget: RestartBudget::default(),
            det: SeenDetections::new(),
            hb_unmatched: 0,
            end_announced: [false; 2],
            tail: None,
            live: LiveStatus::default(),
            last_sample: 0,
            progress_s: 0.0,
            heartbeat_faults,
            actions: Vec::with_capacity(16),
            end: None,
            t_start_s: None,
            t_producers_done_s: None,
            t_end_s: None,
            log: Vec::new(),
            started: false,
            expected,
            end_reason: None,
        })
    }

    // ---- outputs -------------------------------------------------------------------------

    /// The actions asked for since the last call, in order.
    pub fn actions(&mut self) -> std::vec::Drain<'_, Action> {
        self.actions.drain(..)
    }

    /// How the run ended, once it has.
    pub fn end(&self) -> Option<&End> {
        self.end.as_ref()
    }

    pub fn phase(&self) -> &Phase {
        &self.phase
    }

    /// The clock master's last sample, and the phase of the mission it is in.
    pub fn progress(&self) -> (&'static str, u64) {
        let k = self.last_sample.min(self.total_samples);
        let text = if !self.started {
            "start"
        } else if k <= self.pad_samples {
            "pad"
        } else {
            "flight"
        };
        (text, k)
    }

    pub fn live(&self) -> &LiveStatus {
        &self.live
    }

    pub fn detections(&self) -> &SeenDetections {
        &self.det
    }

    /// What became of each service.
    pub fn fates(&self) -> Vec<Fate> {
        self.svc.iter().map(|s| s.fate.clone()).collect()
    }

    /// The process faults and restarts carried out, in order.
    pub fn log(&self) -> &[String] {
        &self.log
    }

    /// Whether the countdown started (every service was READY).
    pub fn started(&self) -> bool {
        self.started
    }

    /// (start-up, mission, shutdown) times (s), as far as they happened.
    pub fn timings(&self) -> (Option<f64>, Option<f64>, Option<f64>) {
        let startup = self.t_start_s;
        let mission = match (self.t_start_s, self.t_producers_done_s) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        };
        let shutdown = match (self.t_producers_done_s, self.t_end_s) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        };
        (startup, mission, shutdown)
    }

    /// How soon the driver should come back without an input (s): short while it waits
    /// for exits, the loop period otherwise.
    pub fn poll_period_s(&self) -> f64 {
        match self.phase {
            Phase::Stopping { .. } | Phase::Interrupted { .. } => 0.002,
            Phase::Restarting { started: false, .. } => 0.01,
            _ => 0.1,
        }
    }

    // ---- inputs --------------------------------------------------------------------------

    /// A heartbeat arrived (intact or not).
    pub fn on_heartbeat(&mut self, h: &Heartbeat, now_s: f64) {
        if !h.crc_ok() {
            self.hb_unmatched += 1;
            let e = self.det.own.note(
                EventKind::Crc,
                Some(Topic::HealthHeartbeat),
                h.header.sample_seq,
                0,
                h.header.seq as f64,
            );
            self.actions.push(Action::Event(e));
            return;
        }
        let Some(i) = ServiceId::from_u32(h.service).and_then(idx) else {
            return;
        };
        let theirs = BuildIdentity {
            version: h.build_version,
            hash: h.build_hash,
        };
        if theirs != self.expected && !matches!(self.phase, Phase::Ended) {
            self.fail(format!(
                "{} (pid {}) is another build: {}; flightctl is {} — a stale or foreign executable (rebuild, or point --service-exe at this build)",
                SERVICES[i].name(),
                h.pid,
                theirs.describe(),
                self.expected.describe()
            ));
            return;
        }
        // a corrupt heartbeat's service is unknown: the next gap of any service's beats
        // takes it, it is not a loss
        let v = match self.svc[i].watch.seq.push(h) {
            SeqVerdict::New { missing } if missing > 0 => {
                let by_corrupt = missing.min(self.hb_unmatched);
                self.hb_unmatched -= by_corrupt;
                SeqVerdict::New {
                    missing: missing - by_corrupt,
                }
            }
            v => v,
        };
        if let Some(e) = self.det.own.seq_verdict(
            Topic::HealthHeartbeat,
            v,
            h.header.sample_seq,
            h.header.t_sample_ns,
        ) {
            self.actions.push(Action::Event(e));
        }
        let s = &mut self.svc[i];
        if s.silent {
            s.silent = false;
            tracing::info!(service = SERVICES[i].name(), "heartbeat back");
        }
        s.state = h.state;
        s.seen_s = now_s;
        s.last_sample = h.last_sample_seq;
        s.fate.last_state = state_name(h.state);
        s.fate.last_sample = h.last_sample_seq;
        let status = h.live_status().filter(|v| {
            h.state == hb::RUNNING && *v != [0.0; 2] && v.iter().all(|x| x.is_finite())
        });
        match SERVICES[i] {
            ServiceId::Sensor => {
                if h.last_sample_seq != self.last_sample {
                    self.progress_s = now_s;
                }
                self.last_sample = h.last_sample_seq;
            }
            ServiceId::Alignment if status.is_some() => self.live.align = status,
            ServiceId::Navigation if status.is_some() => self.live.nav = status,
            _ => {}
        }
        self.step(now_s);
    }

    /// A `sequence/events` message arrived.
    pub fn on_event(&mut self, m: &SequenceEvent, now_s: f64) {
        if m.kind == EventKind::Held as u32 && m.source == ServiceId::Sensor as u32 && m.crc_ok() {
            self.held_at = Some(m.header.sample_seq);
            self.step(now_s);
            return;
        }
        if self.det.tally(m) {
            tracing::debug!(
                kind = EventKind::from_u32(m.kind).map_or("?", |k| k.name()),
                source = m.source,
                topic = m.topic,
                sample = m.header.sample_seq,
                count = m.count,
                "detection"
            );
        }
    }

    /// A child ended: `ok` when it exited normally, `how` in words.
    pub fn on_child_exit(&mut self, service: ServiceId, how: &str, ok: bool, now_s: f64) {
        let Some(i) = idx(service) else {
            return;
        };
        let name = service.name();
        if matches!(self.phase, Phase::Ended) {
            // the run is decided: this exit is the stop (or kill) that followed its end,
            // neither a dead node nor a process fault
            self.svc[i].down = true;
            return;
        }
        if !ok {
            self.svc[i].fate.died = Some(how.to_string());
            let e = self.det.own.note(
                EventKind::DeadNode,
                None,
                self.last_sample,
                0,
                service as u32 as f64,
            );
            self.actions.push(Action::Event(e));
        }
        self.svc[i].down = true;
        match self.phase.clone() {
            Phase::Stopping { .. } | Phase::Interrupted { .. } => {
                if !ok && !matches!(self.phase, Phase::Interrupted { .. }) {
                    self.fail(format!("{name} {how} while stopping"));
                    return;
                }
                // telemetry's work ends at its Stop; the producers' at DONE
                self.svc[i].fate.finished =
                    ok && (self.svc[i].state >= hb::DONE || SERVICES[i] == ServiceId::Telemetry);
                self.step(now_s);
                return;
            }
            Phase::Starting { .. } => {
                self.fail(format!("{name} {how} before the run started"));
                return;
            }
            Phase::Holding {
                step: HoldStep::AwaitReady { service: s, .. },
                ..
            } if s == service => {
                self.fail(format!("{name} {how} right after its restart"));
                return;
            }
            Phase::Restarting {
                service: s,
                started: true,
                ..
            } if s == service => {
                self.fail(format!("{name} {how} right after its restart"));
                return;
            }
            _ => {}
        }
        let finished_work = self.svc[i].state >= hb::DONE;
        if ok && finished_work {
            // a service may end on its own after DONE (the threads of an in-process run)
            self.svc[i].fate.finished = true;
            self.step(now_s);
            return;
        }
        let may_restart = !ok
            && self.restart_crashed
            && plan::RESTARTABLE.contains(&service)
            && !finished_work
            && !matches!(self.phase, Phase::Restarting { .. } | Phase::Holding { .. });
        if may_restart {
            if let Some(backoff_s) = self.budget.allow(i, now_s) {
                tracing::warn!(
                    "service {name} {how}; restarting it in {backoff_s} s (restart {} of at most {} in {} s)",
                    self.budget.recent(i, now_s),
                    RestartBudget::MAX_RESTARTS,
                    RestartBudget::WINDOW_S
                );
                if self.mode == Mode::Fast {
                    // hold the clock at once, so the replacement catches up from the history
                    self.actions
                        .push(command(CommandKind::Hold, ServiceId::Sensor, 0));
                }
                self.phase = Phase::Restarting {
                    service,
                    at_s: now_s + backoff_s,
                    started: false,
                    deadline_s: now_s + backoff_s + READY_TIMEOUT_S,
                };
                return;
            }
            // the failure below names the budget; this is its detail
            tracing::info!(
                "service {name} {how}: {} restarts in the last {} s, no more (a restart loop)",
                RestartBudget::MAX_RESTARTS,
                RestartBudget::WINDOW_S
            );
        }
        if plan::OPTIONAL.contains(&service) {
            // the recorder is not flight software: the flight goes on without it
            tracing::warn!("service {name} {how} during the run; the others go on");
            self.svc[i].lost = true;
            self.svc[i].fate.down_at_end = true;
            self.log
                .push(format!("{name} {how}; the flight went on without it"));
            self.step(now_s);
            return;
        }
        let budget_note = if may_restart {
            format!(
                " ({} restarts in {} s already: no restart loop)",
                RestartBudget::MAX_RESTARTS,
                RestartBudget::WINDOW_S
            )
        } else {
            String::new()
        };
        self.fail(format!("{name} {how} during the run{budget_note}"));
    }

    /// The clock: deadlines, heartbeat losses, the restart back-off.
    pub fn on_timer(&mut self, now_s: f64) {
        self.step(now_s);
    }

    /// An operator's stop (SIGINT/SIGTERM): stop every service, fail the run.
    pub fn on_operator_stop(&mut self, now_s: f64) {
        if matches!(self.phase, Phase::Interrupted { .. } | Phase::Ended) {
            return;
        }
        self.actions
            .push(command(CommandKind::Stop, ServiceId::All, 0));
        self.phase = Phase::Interrupted {
            deadline_s: now_s + SIGNAL_GRACE_S,
        };
        self.end_reason = Some("stopped by signal".into());
        self.step(now_s);
    }

    /// The driver could not carry out an action (a kill, a restart, a command): the run
    /// fails with that reason.
    pub fn on_action_failed(&mut self, reason: String) {
        if self.end.is_none() {
            self.fail(reason);
        }
    }

    // ---- transitions ---------------------------------------------------------------------

    fn fail(&mut self, reason: String) {
        if matches!(self.end, Some(End::Failed(_))) {
            // the first failure is the run's reason; what follows is its consequence
            tracing::warn!("{reason} (after the run had failed)");
            return;
        }
        // the reason is the run's verdict, printed once by `padnav run`
        tracing::info!("{reason}");
        self.actions.push(Action::KillAll);
        for s in self.svc.iter_mut() {
            s.fate.down_at_end = s.fate.down_at_end || !s.fate.finished;
        }
        self.end = Some(End::Failed(reason));
        self.phase = Phase::Ended;
    }

    /// The live services that have not finished, with their last samples, as one phrase.
    fn behind(&self) -> String {
        (1..4)
            .filter(|i| self.alive(*i) && self.svc[*i].state < hb::DONE)
            .map(|i| {
                format!(
                    "{} at sample {}",
                    SERVICES[i].name(),
                    self.svc[i].last_sample
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn producers_done(&self) -> bool {
        self.svc[..3].iter().all(|s| s.down || s.state >= hb::DONE)
    }

    fn alive(&self, i: usize) -> bool {
        !self.svc[i].down && !self.svc[i].lost
    }

    fn step(&mut self, now_s: f64) {
        loop {
            let before = self.phase.clone();
            self.step_once(now_s);
            if self.phase == before || self.end.is_some() {
                break;
            }
        }
    }

    fn step_once(&mut self, now_s: f64) {
        match self.phase.clone() {
            Phase::Starting { deadline_s } => {
                if self.svc.iter().all(|s| s.state >= hb::READY) {
                    // the countdown: arm T0 at the liftoff sample, then start the clock master
                    self.actions.push(command(
                        CommandKind::Liftoff,
                        ServiceId::All,
                        self.pad_samples,
                    ));
                    for k in std::mem::take(&mut self.holds) {
                        self.actions
                            .push(command(CommandKind::Hold, ServiceId::Sensor, k));
                    }
                    self.actions
                        .push(command(CommandKind::Start, ServiceId::All, 0));
                    self.started = true;
                    self.t_start_s = Some(now_s);
                    self.progress_s = now_s;
                    for s in self.svc.iter_mut() {
                        s.seen_s = now_s;
                    }
                    self.phase = Phase::Running;
                } else if now_s > deadline_s {
                    let missing: Vec<&str> = SERVICES
                        .iter()
                        .zip(&self.svc)
                        .filter(|(_, s)| s.state < hb::READY)
                        .map(|(s, _)| s.name())
                        .collect();
                    let why = self.heartbeat_fault_note();
                    self.fail(format!(
                        "services not ready within {READY_TIMEOUT_S} s: {}{why}",
                        missing.join(", ")
                    ));
                }
            }
            Phase::Running => self.running(now_s),
            Phase::Restarting {
                service,
                at_s,
                started,
                deadline_s,
            } => {
                let i = idx(service).unwrap_or(0);
                if !started {
                    if now_s >= at_s {
                        self.respawn(i);
                        self.phase = Phase::Restarting {
                            service,
                            at_s,
                            started: true,
                            deadline_s,
                        };
                    }
                } else if self.svc[i].state >= hb::READY && !self.svc[i].down {
                    self.svc[i].fate.restarts += 1;
                    let n = self.svc[i].fate.restarts;
                    let e = self.det.own.note(
                        EventKind::Restarted,
                        None,
                        self.last_sample,
                        0,
                        n as f64,
                    );
                    self.actions.push(Action::Event(e));
                    let how = self.svc[i].fate.died.clone().unwrap_or_default();
                    self.log
                        .push(format!("{} {how}; restarted (attempt {n})", service.name()));
                    self.phase = Phase::Running;
                } else if now_s > deadline_s {
                    self.fail(format!(
                        "{} not ready within {READY_TIMEOUT_S} s after its restart",
                        service.name()
                    ));
                }
            }
            Phase::Holding { at, step } => self.holding(at, step, now_s),
            Phase::Stopping {
                telemetry_first,
                deadline_s,
            } => {
                if telemetry_first {
                    if !self.alive(3) {
                        self.actions
                            .push(command(CommandKind::Stop, ServiceId::All, 0));
                        self.phase = Phase::Stopping {
                            telemetry_first: false,
                            deadline_s: now_s + STOP_GRACE_S,
                        };
                    } else if now_s > deadline_s {
                        self.fail(format!(
                            "telemetry did not stop within {STOP_GRACE_S} s after Stop"
                        ));
                    }
                } else if (0..3).all(|i| !self.alive(i)) {
                    self.t_end_s = Some(now_s);
                    self.end = Some(End::Completed);
                    self.phase = Phase::Ended;
                } else if now_s > deadline_s {
                    let late: Vec<&str> = (0..3)
                        .filter(|i| self.alive(*i))
                        .map(|i| SERVICES[i].name())
                        .collect();
                    self.fail(format!(
                        "{} did not stop within {STOP_GRACE_S} s after Stop",
                        late.join(", ")
                    ));
                }
            }
            Phase::Interrupted { deadline_s } => {
                if (0..4).all(|i| !self.alive(i)) || now_s > deadline_s {
                    let reason = self
                        .end_reason
                        .take()
                        .unwrap_or_else(|| "stopped by signal".into());
                    self.fail(reason);
                }
            }
            Phase::Ended => {}
        }
    }

    fn heartbeat_fault_note(&self) -> String {
        if self.heartbeat_faults.is_empty() {
            String::new()
        } else {
            format!(
                " (the fault plan injects into {}: {})",
                Topic::HealthHeartbeat.name(),
                self.heartbeat_faults.join("; ")
            )
        }
    }

    fn running(&mut self, now_s: f64) {
        // silences: a loss noted once; a long one fails the run
        for (i, service) in SERVICES.iter().enumerate() {
            let s = &self.svc[i];
            if s.down || s.lost || s.state >= hb::DONE {
                continue;
            }
            let quiet = now_s - s.seen_s;
            if quiet > SILENT_FAIL_S {
                let why = self.heartbeat_fault_note();
                self.fail(format!(
                    "{} silent for {quiet:.0} s (no heartbeat, still running){why}",
                    service.name()
                ));
                return;
            }
            if !s.silent && quiet > HEARTBEAT_LOSS_S {
                tracing::warn!(service = service.name(), "heartbeat lost for {quiet:.1} s");
                self.svc[i].silent = true;
                self.svc[i].fate.heartbeat_losses += 1;
                let e = self.det.own.note(
                    EventKind::HeartbeatLoss,
                    Some(Topic::HealthHeartbeat),
                    self.last_sample,
                    0,
                    *service as u32 as f64,
                );
                self.actions.push(Action::Event(e));
            }
        }
        if self.mode == Mode::Fast
            && self.held_at.is_none()
            && self.svc[0].state < hb::DONE
            && now_s - self.progress_s > STALL_S
        {
            self.fail(format!(
                "no progress for {STALL_S} s: the sensor stays at sample {} ({})",
                self.last_sample,
                self.behind()
            ));
            return;
        }
        if let Some(k) = self.held_at.take() {
            self.phase = Phase::Holding {
                at: k,
                step: HoldStep::Next,
            };
            return;
        }
        let sensor_ended = self.svc[0].state >= hb::DONE || self.svc[0].down;
        if !self.end_announced[0] && sensor_ended {
            // the sensor has published everything: consumers that lost the last samples
            // finish on this instead of waiting for them — the alignment (and telemetry)
            // now, the navigation once the alignment has ended (below)
            self.end_announced[0] = true;
            for to in [ServiceId::Alignment, ServiceId::Telemetry] {
                self.actions
                    .push(command(CommandKind::EndOfStream, to, self.last_sample));
            }
        }
        // the navigation's stream is also the alignment's handoff: an alignment that ran
        // behind (fast mode) may publish it after the navigation has every IMU sample, and
        // the navigation then integrates the flight from its history ring — so its end comes
        // when the alignment has ended (done, or down with no restart coming)
        let alignment_ended = self.svc[1].state >= hb::DONE
            || (self.svc[1].down
                && !matches!(self.phase, Phase::Restarting { .. } | Phase::Holding { .. }));
        if self.end_announced[0] && !self.end_announced[1] && alignment_ended {
            self.end_announced[1] = true;
            self.actions.push(command(
                CommandKind::EndOfStream,
                ServiceId::Navigation,
                self.last_sample,
            ));
        }
        if self.svc[0].down && self.svc[0].state < hb::DONE {
            // the clock master is gone: no more samples will come
            let how = self.svc[0]
                .fate
                .died
                .clone()
                .unwrap_or_else(|| "ended".into());
            self.fail(format!(
                "the sensor (the clock master) {how} at sample {}: the mission cannot go on",
                self.last_sample
            ));
            return;
        }
        if self.end_announced[0] && !self.producers_done() {
            // after the sensor's end the others drain what is queued (at most a few buffers
            // in fast mode) and finish: a consumer that goes on neither advancing nor
            // finishing fails the run, named, instead of holding the end forever
            let tail: u64 = (1..3)
                .map(|i| {
                    self.svc[i]
                        .last_sample
                        .wrapping_add(u64::from(self.svc[i].state))
                })
                .fold(0, u64::wrapping_add);
            if self.tail.is_none_or(|(t, _)| t != tail) {
                self.tail = Some((tail, now_s));
            } else if let Some((_, since)) = self.tail {
                if now_s - since > STALL_S {
                    self.fail(format!(
                        "no progress for {STALL_S} s after the sensor's end: {}",
                        self.behind()
                    ));
                    return;
                }
            }
        }
        if self.producers_done() {
            self.t_producers_done_s = Some(now_s);
            for s in self.svc.iter_mut() {
                s.fate.down_at_end = s.down || s.lost;
            }
            // telemetry first: it drains everything while the producers still hold their data
            if self.alive(3) {
                self.actions
                    .push(command(CommandKind::Stop, ServiceId::Telemetry, 0));
                self.phase = Phase::Stopping {
                    telemetry_first: true,
                    deadline_s: now_s + STOP_GRACE_S,
                };
            } else {
                self.actions
                    .push(command(CommandKind::Stop, ServiceId::All, 0));
                self.phase = Phase::Stopping {
                    telemetry_first: false,
                    deadline_s: now_s + STOP_GRACE_S,
                };
            }
        }
    }

    fn respawn(&mut self, i: usize) {
        let s = &mut self.svc[i];
        s.state = hb::STARTING;
        s.silent = false;
        // the replacement's beats start a new sequence
        s.watch = TopicWatch::joining(Topic::HealthHeartbeat);
        s.down = false;
        self.actions.push(Action::Restart(SERVICES[i]));
    }

    fn holding(&mut self, at: u64, step: HoldStep, now_s: f64) {
        match step {
            HoldStep::Next => {
                let t_s = at as f64 * self.dt_s;
                match self.plan.next_due(t_s) {
                    None => {
                        self.actions
                            .push(command(CommandKind::Resume, ServiceId::Sensor, at));
                        self.progress_s = now_s;
                        self.phase = Phase::Running;
                    }
                    Some(ProcessAction::Kill { index, service }) => {
                        let Some(svc) = ServiceId::named(service) else {
                            self.fail(format!(
                                "process fault {index} on unknown service {service}"
                            ));
                            return;
                        };
                        self.phase = Phase::Holding {
                            at,
                            step: HoldStep::Draining {
                                service: svc,
                                index,
                                deadline_s: now_s + DRAIN_TIMEOUT_S,
                            },
                        };
                    }
                    Some(ProcessAction::Restart { index, service }) => {
                        let Some(svc) = ServiceId::named(service) else {
                            self.fail(format!(
                                "process fault {index} on unknown service {service}"
                            ));
                            return;
                        };
                        let i = idx(svc).unwrap_or(0);
                        self.respawn(i);
                        self.phase = Phase::Holding {
                            at,
                            step: HoldStep::AwaitReady {
                                service: svc,
                                index,
                                deadline_s: now_s + READY_TIMEOUT_S,
                            },
                        };
                    }
                }
            }
            HoldStep::Draining {
                service,
                index,
                deadline_s,
            } => {
                let i = idx(service).unwrap_or(0);
                let s = &self.svc[i];
                // let it finish what it was sent (the same kill point every run)
                let drained = s.down || s.state >= hb::DONE || s.last_sample + 1 >= at;
                if !drained && now_s <= deadline_s {
                    return;
                }
                if !drained {
                    tracing::warn!(
                        service = service.name(),
                        "did not finish its backlog within {DRAIN_TIMEOUT_S} s; killing it anyway"
                    );
                }
                tracing::warn!(
                    service = service.name(),
                    fault = index,
                    sample = at,
                    "process fault: SIGKILL"
                );
                if !self.svc[i].down {
                    self.actions.push(Action::Kill(service));
                    self.svc[i].down = true;
                }
                self.svc[i].fate.killed_by.push(index);
                let e = self
                    .det
                    .own
                    .note(EventKind::DeadNode, None, at, 0, service as u32 as f64);
                self.actions.push(Action::Event(e));
                self.det
                    .kills
                    .entry(index)
                    .or_insert_with(|| (service.name().to_string(), 0))
                    .1 += 1;
                self.log.push(format!(
                    "{} killed at sample {at} (fault {index})",
                    service.name()
                ));
                self.phase = Phase::Holding {
                    at,
                    step: HoldStep::Next,
                };
            }
            HoldStep::AwaitReady {
                service,
                index,
                deadline_s,
            } => {
                let i = idx(service).unwrap_or(0);
                if self.svc[i].state >= hb::READY && !self.svc[i].down {
                    self.svc[i].fate.restarts += 1;
                    let n = self.svc[i].fate.restarts;
                    let e = self
                        .det
                        .own
                        .note(EventKind::Restarted, None, at, 0, n as f64);
                    self.actions.push(Action::Event(e));
                    tracing::warn!(
                        service = service.name(),
                        fault = index,
                        sample = at,
                        attempt = n,
                        "process fault: restarted"
                    );
                    self.log.push(format!(
                        "{} restarted at sample {at} (fault {index}, attempt {n})",
                        service.name()
                    ));
                    self.phase = Phase::Holding {
                        at,
                        step: HoldStep::Next,
                    };
                } else if now_s > deadline_s {
                    self.fail(format!(
                        "{} not ready within {READY_TIMEOUT_S} s after its restart (fault {index})",
                        service.name()
                    ));
                }
            }
        }
    }
}

/// Refuse a process-fault plan the design cannot carry out, before anything starts.
pub fn check_plan(plan: &ProcessFaults, mode: Mode) -> Result<(), String> {
    if !plan.is_empty() && mode != Mode::Fast {
        return Err("`kill` faults need fast mode (flightctl holds the sensor's clock while it kills and restarts a service; in real time the clock cannot wait); in real time use `[run] restart_crashed = true` for crashes".into());
    }
    for (_, a) in plan.plan() {
        if let ProcessAction::Restart { index, service } = a {
            if *service == ServiceId::Sensor.name() {
                return Err(format!(
                    "fault {index}: the sensor cannot be restarted: it is the clock master, and a new one would start the mission's time again (kill it without `restart` to see the chain lose its clock)"
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use padnav_messages::status::CommandKind;

    const ID: BuildIdentity = BuildIdentity {
        version: 1_000,
        hash: 0xfeed,
    };

    fn sc() -> Scenario {
        let mut s = Scenario::default();
        s.run.pad_duration_s = 40.0;
        s.run.flight_duration_s = 10.0;
        s
    }

    /// Heartbeats numbered per service, as the nodes beat.
    struct Beats([u64; 4]);
    impl Beats {
        fn hb(&mut self, s: ServiceId, state: u32, last: u64) -> Heartbeat {
            let i = idx(s).unwrap();
            let mut h = Heartbeat {
                service: s as u32,
                state,
                last_sample_seq: last,
                pid: 100 + i as u64,
                build_version: ID.version,
                build_hash: ID.hash,
                ..Default::default()
            };
            h.header.seq = self.0[i];
            self.0[i] += 1;
            h.seal();
            h
        }
    }

    fn commands(a: &[Action]) -> Vec<(u32, u32, u64)> {
        a.iter()
            .filter_map(|x| match x {
                Action::Command(c) => Some((c.kind, c.target, c.arg)),
                _ => None,
            })
            .collect()
    }

    fn cmd(k: CommandKind, t: ServiceId, arg: u64) -> (u32, u32, u64) {
        (k as u32, t as u32, arg)
    }

    /// Every service beats READY at `t`: the run starts.
    /// The run ended failed, and its reason names every one of `parts`.
    fn assert_failed(q: &Sequencer, parts: &[&str]) {
        match q.end() {
            Some(End::Failed(why)) => assert!(parts.iter().all(|p| why.contains(p)), "{why}"),
            e => panic!("{e:?}"),
        }
    }

    /// Heartbeats of several services at one time `t`: (service, state, last sample).
    fn beats(q: &mut Sequencer, b: &mut Beats, t: f64, hbs: &[(ServiceId, u32, u64)]) {
        for &(s, state, last) in hbs {
            q.on_heartbeat(&b.hb(s, state, last), t);
        }
    }

    fn started(q: &mut Sequencer, b: &mut Beats, t: f64) -> Vec<Action> {
        for s in SERVICES {
            q.on_heartbeat(&b.hb(s, hb::READY, 0), t);
        }
        q.actions().collect()
    }

    #[test]
    fn ready_services_get_the_countdown_then_the_start() {
        let mut q = Sequencer::new(&sc(), Mode::Fast, ID).unwrap();
        let mut b = Beats([0; 4]);
        q.on_heartbeat(&b.hb(ServiceId::Sensor, hb::READY, 0), 0.1);
        assert!(commands(&q.actions().collect::<Vec<_>>()).is_empty());
        assert!(matches!(q.phase(), Phase::Starting { .. }));
        let a = started(&mut q, &mut b, 0.2);
        assert_eq!(
            commands(&a),
            vec![
                cmd(CommandKind::Liftoff, ServiceId::All, 4000),
                cmd(CommandKind::Start, ServiceId::All, 0)
            ]
        );
        assert_eq!(*q.phase(), Phase::Running);
        assert!(q.started());
    }

    #[test]
    fn a_service_not_ready_in_time_fails_the_run_by_name() {
        let mut q = Sequencer::new(&sc(), Mode::Fast, ID).unwrap();
        let mut b = Beats([0; 4]);
        for s in [
            ServiceId::Sensor,
            ServiceId::Alignment,
            ServiceId::Telemetry,
        ] {
            q.on_heartbeat(&b.hb(s, hb::READY, 0), 1.0);
        }
        q.on_timer(READY_TIMEOUT_S + 0.1);
        let a: Vec<_> = q.actions().collect();
        assert!(a.contains(&Action::KillAll));
        assert_failed(&q, &["navigation"]);
    }

    #[test]
    fn a_child_of_another_build_is_refused_naming_it() {
        let mut q = Sequencer::new(&sc(), Mode::Fast, ID).unwrap();
        let mut b = Beats([0; 4]);
        let mut h = b.hb(ServiceId::Navigation, hb::READY, 0);
        h.build_hash = 0xbad;
        h.seal();
        q.on_heartbeat(&h, 0.5);
        assert_failed(&q, &["navigation", "another build"]);
    }

    /// The navigation waits for the alignment's end (the handoff may come last); an alignment
    /// that neither advances nor finishes after the sensor's end fails the run, named, after
    /// [`STALL_S`] — the end is never held forever.
    #[test]
    fn a_consumer_stuck_after_the_sensors_end_fails_the_run_by_name() {
        let mut q = Sequencer::new(&sc(), Mode::Fast, ID).unwrap();
        let mut b = Beats([0; 4]);
        started(&mut q, &mut b, 0.0);
        beats(
            &mut q,
            &mut b,
            1.0,
            &[
                (ServiceId::Sensor, hb::DONE, 5000),
                (ServiceId::Alignment, hb::RUNNING, 4000),
                (ServiceId::Navigation, hb::RUNNING, 5000),
                (ServiceId::Telemetry, hb::RUNNING, 5000),
            ],
        );
        let _ = q.actions().count();
        // still beating, no further
        for t in [10.0, 20.0, 30.0] {
            beats(
                &mut q,
                &mut b,
                t,
                &[
                    (ServiceId::Alignment, hb::RUNNING, 4000),
                    (ServiceId::Navigation, hb::RUNNING, 5000),
                    (ServiceId::Telemetry, hb::RUNNING, 5000),
                ],
            );
            assert!(q.end().is_none(), "failed at {t} s, before {STALL_S} s");
        }
        q.on_heartbeat(&b.hb(ServiceId::Alignment, hb::RUNNING, 4000), 31.5);
        assert_failed(&q, &["after the sensor's end", "alignment at sample 4000"]);
    }

    #[test]
    fn the_end_stops_telemetry_first_then_the_rest() {
        let mut q = Sequencer::new(&sc(), Mode::Fast, ID).unwrap();
        let mut b = Beats([0; 4]);
        started(&mut q, &mut b, 0.0);
        q.on_heartbeat(&b.hb(ServiceId::Sensor, hb::DONE, 5000), 1.0);
        let a: Vec<_> = q.actions().collect();
        assert_eq!(
            commands(&a),
            vec![
                cmd(CommandKind::EndOfStream, ServiceId::Alignment, 5000),
                cmd(CommandKind::EndOfStream, ServiceId::Telemetry, 5000)
            ]
        );
        q.on_heartbeat(&b.hb(ServiceId::Alignment, hb::DONE, 5000), 1.1);
        let a: Vec<_> = q.actions().collect();
        assert_eq!(
            commands(&a),
            vec![cmd(CommandKind::EndOfStream, ServiceId::Navigation, 5000)]
        );
        q.on_heartbeat(&b.hb(ServiceId::Navigation, hb::DONE, 5000), 1.2);
        let a: Vec<_> = q.actions().collect();
        assert_eq!(
            commands(&a),
            vec![cmd(CommandKind::Stop, ServiceId::Telemetry, 0)]
        );
        q.on_child_exit(ServiceId::Telemetry, "exited normally", true, 1.3);
        let a: Vec<_> = q.actions().collect();
        assert_eq!(
            commands(&a),
            vec![cmd(CommandKind::Stop, ServiceId::All, 0)]
        );
        for s in [
            ServiceId::Sensor,
            ServiceId::Alignment,
            ServiceId::Navigation,
        ] {
            assert!(q.end().is_none());
            q.on_child_exit(s, "exited normally", true, 1.4);
        }
        assert_eq!(q.end(), Some(&End::Completed));
        assert!(q.fates().iter().all(|f| f.finished && !f.down_at_end));
        let (start, mission, shutdown) = q.timings();
        assert_eq!((start, mission), (Some(0.0), Some(1.2)));
        assert!((shutdown.unwrap() - 0.2).abs() < 1e-12);
    }

    #[test]
    fn a_service_that_does_not_stop_fails_the_run_after_the_grace() {
        let mut q = Sequencer::new(&sc(), Mode::Fast, ID).unwrap();
        let mut b = Beats([0; 4]);
        started(&mut q, &mut b, 0.0);
        for s in [
            ServiceId::Sensor,
            ServiceId::Alignment,
            ServiceId::Navigation,
        ] {
            q.on_heartbeat(&b.hb(s, hb::DONE, 5000), 1.0);
        }
        q.on_timer(1.0 + STOP_GRACE_S + 0.1);
        assert_failed(&q, &["telemetry did not stop"]);
    }

    #[test]
    fn silence_is_a_heartbeat_loss_then_a_named_failure() {
        let mut q = Sequencer::new(&sc(), Mode::Realtime, ID).unwrap();
        let mut b = Beats([0; 4]);
        started(&mut q, &mut b, 0.0);
        for t in [1.0, 2.0, 3.0, 4.0, 5.0, 6.0] {
            for s in [
                ServiceId::Sensor,
                ServiceId::Navigation,
                ServiceId::Telemetry,
            ] {
                q.on_heartbeat(&b.hb(s, hb::RUNNING, (t * 100.0) as u64), t);
            }
        }
        let losses = q
            .actions()
            .filter(|a| matches!(a, Action::Event(e) if e.kind == EventKind::HeartbeatLoss as u32))
            .count();
        assert_eq!(losses, 1, "the alignment's silence is noted once");
        assert!(q.end().is_none(), "a loss alone does not end the run");
        q.on_timer(SILENT_FAIL_S + 0.5);
        assert_failed(&q, &["alignment silent"]);
    }

    #[test]
    fn fast_mode_without_progress_is_a_stall() {
        let mut q = Sequencer::new(&sc(), Mode::Fast, ID).unwrap();
        let mut b = Beats([0; 4]);
        started(&mut q, &mut b, 0.0);
        for k in 1..=40 {
            let t = k as f64;
            for s in SERVICES {
                q.on_heartbeat(&b.hb(s, hb::RUNNING, 1234), t);
            }
        }
        assert_failed(&q, &["no progress"]);
    }

    #[test]
    fn a_crash_is_restarted_within_the_budget_and_the_clock_resumes() {
        let mut s = sc();
        s.run.restart_crashed = true;
        let mut q = Sequencer::new(&s, Mode::Fast, ID).unwrap();
        let mut b = Beats([0; 4]);
        started(&mut q, &mut b, 0.0);
        q.on_child_exit(
            ServiceId::Navigation,
            "was killed by signal 9 (SIGKILL)",
            false,
            1.0,
        );
        let a: Vec<_> = q.actions().collect();
        assert!(a
            .iter()
            .any(|x| matches!(x, Action::Event(e) if e.kind == EventKind::DeadNode as u32)));
        assert_eq!(
            commands(&a),
            vec![cmd(CommandKind::Hold, ServiceId::Sensor, 0)]
        );
        q.on_timer(1.05);
        assert!(
            !q.actions()
                .any(|x| x == Action::Restart(ServiceId::Navigation)),
            "back-off first"
        );
        q.on_timer(1.11);
        assert!(q
            .actions()
            .any(|x| x == Action::Restart(ServiceId::Navigation)));
        // the sensor announces its hold meanwhile; the replacement comes up
        let mut held = SequenceEvent {
            kind: EventKind::Held as u32,
            source: ServiceId::Sensor as u32,
            ..Default::default()
        };
        held.header.sample_seq = 4321;
        held.seal();
        q.on_event(&held, 1.2);
        let mut fresh = Beats([0; 4]);
        q.on_heartbeat(&fresh.hb(ServiceId::Navigation, hb::READY, 4320), 1.5);
        let a: Vec<_> = q.actions().collect();
        assert!(a
            .iter()
            .any(|x| matches!(x, Action::Event(e) if e.kind == EventKind::Restarted as u32)));
        assert_eq!(
            commands(&a),
            vec![cmd(CommandKind::Resume, ServiceId::Sensor, 4321)]
        );
        assert_eq!(*q.phase(), Phase::Running);
        let f = &q.fates()[2];
        assert_eq!((f.restarts, f.down_at_end), (1, false));
    }

    #[test]
    fn a_dead_flight_service_fails_the_run_and_a_dead_recorder_does_not() {
        let mut q = Sequencer::new(&sc(), Mode::Fast, ID).unwrap();
        let mut b = Beats([0; 4]);
        started(&mut q, &mut b, 0.0);
        q.on_child_exit(
            ServiceId::Telemetry,
            "was killed by signal 9 (SIGKILL)",
            false,
            1.0,
        );
        assert!(q.end().is_none(), "the flight goes on without its recorder");
        assert!(q.fates()[3].down_at_end);
        q.on_child_exit(ServiceId::Alignment, "exited with status 1", false, 2.0);
        assert_failed(&q, &["alignment exited with status 1"]);
    }

    #[test]
    fn a_planned_kill_and_restart_happen_while_the_sensor_holds() {
        let mut s = sc();
        s.faults = vec![padnav_config::FaultSpec::parse_cli(
            "navigation:kill:at_s=42,restart=true,restart_after_s=0",
        )
        .unwrap()];
        let mut q = Sequencer::new(&s, Mode::Fast, ID).unwrap();
        let mut b = Beats([0; 4]);
        let a = started(&mut q, &mut b, 0.0);
        assert!(commands(&a).contains(&cmd(CommandKind::Hold, ServiceId::Sensor, 4200)));
        let mut held = SequenceEvent {
            kind: EventKind::Held as u32,
            source: ServiceId::Sensor as u32,
            ..Default::default()
        };
        held.header.sample_seq = 4200;
        held.seal();
        q.on_event(&held, 1.0);
        assert!(
            q.actions().next().is_none(),
            "the navigation has its backlog to finish"
        );
        q.on_heartbeat(&b.hb(ServiceId::Navigation, hb::RUNNING, 4199), 1.1);
        let a: Vec<_> = q.actions().collect();
        assert!(a.contains(&Action::Kill(ServiceId::Navigation)));
        assert!(
            a.contains(&Action::Restart(ServiceId::Navigation)),
            "restart_after_s = 0"
        );
        let mut fresh = Beats([0; 4]);
        q.on_heartbeat(&fresh.hb(ServiceId::Navigation, hb::READY, 4199), 1.3);
        let a: Vec<_> = q.actions().collect();
        assert_eq!(
            commands(&a),
            vec![cmd(CommandKind::Resume, ServiceId::Sensor, 4200)]
        );
        let f = &q.fates()[2];
        assert_eq!((f.killed_by.clone(), f.restarts), (vec![0], 1));
        assert_eq!(
            q.detections().kills.get(&0),
            Some(&("navigation".to_string(), 1))
        );
    }

    #[test]
    fn the_clock_master_killed_for_good_ends_the_run_within_the_pass() {
        let mut s = sc();
        s.faults = vec![padnav_config::FaultSpec::parse_cli("sensor:kill:at_s=10").unwrap()];
        let mut q = Sequencer::new(&s, Mode::Fast, ID).unwrap();
        let mut b = Beats([0; 4]);
        started(&mut q, &mut b, 0.0);
        let mut held = SequenceEvent {
            kind: EventKind::Held as u32,
            source: ServiceId::Sensor as u32,
            ..Default::default()
        };
        held.header.sample_seq = 1000;
        held.seal();
        q.on_heartbeat(&b.hb(ServiceId::Sensor, hb::RUNNING, 999), 0.9);
        q.on_event(&held, 1.0);
        assert_failed(&q, &["clock master"]);
    }

    #[test]
    fn plans_the_design_cannot_carry_out_are_refused_before_anything_starts() {
        let mut s = sc();
        s.faults =
            vec![padnav_config::FaultSpec::parse_cli("sensor:kill:at_s=10,restart=true").unwrap()];
        let e = Sequencer::new(&s, Mode::Fast, ID).err().unwrap();
        assert!(e.contains("clock master"), "{e}");
        s.faults = vec![padnav_config::FaultSpec::parse_cli("navigation:kill:at_s=10").unwrap()];
        let e = Sequencer::new(&s, Mode::Realtime, ID).err().unwrap();
        assert!(e.contains("fast mode"), "{e}");
    }

    #[test]
    fn an_operator_stop_stops_everyone_and_fails_the_run() {
        let mut q = Sequencer::new(&sc(), Mode::Realtime, ID).unwrap();
        let mut b = Beats([0; 4]);
        started(&mut q, &mut b, 0.0);
        q.on_operator_stop(3.0);
        let a: Vec<_> = q.actions().collect();
        assert_eq!(
            commands(&a),
            vec![cmd(CommandKind::Stop, ServiceId::All, 0)]
        );
        for s in SERVICES {
            q.on_child_exit(
                s,
                "exited with status 3 (stopped before the end)",
                false,
                3.1,
            );
        }
        match q.end() {
            Some(End::Failed(why)) => assert_eq!(why, "stopped by signal"),
            e => panic!("{e:?}"),
        }
    }

    #[test]
    fn a_corrupt_heartbeat_is_a_crc_detection_not_a_loss() {
        let mut q = Sequencer::new(&sc(), Mode::Fast, ID).unwrap();
        let mut b = Beats([0; 4]);
        started(&mut q, &mut b, 0.0);
        let mut h = b.hb(ServiceId::Sensor, hb::RUNNING, 10);
        h.last_sample_seq ^= 1;
        q.on_heartbeat(&h, 0.5);
        q.on_heartbeat(&b.hb(ServiceId::Sensor, hb::RUNNING, 20), 0.6);
        let kinds: Vec<u32> = q
            .actions()
            .filter_map(|a| match a {
                Action::Event(e) => Some(e.kind),
                _ => None,
            })
            .collect();
        assert_eq!(
            kinds,
            vec![EventKind::Crc as u32],
            "the hole it left is not a gap"
        );
    }
}
