//! flightctl — the sequencer: starts the services, waits until every one is attached and
//! ready (heartbeats), arms the countdown's liftoff sample, starts the sensor, follows the
//! run by heartbeats and events, stops everything in order, and reads the outcome from
//! the telemetry recording.
//!
//! The protocol ([`sequence`]) is generic over the transport and over how the services
//! run ([`Children`]): processes on iceoryx2 (`padnav run`) or threads on crossbeam (the
//! in-process run of the determinism contract) follow exactly the same steps.

use anyhow::{bail, Context, Result};
use padnav_bus::{wait_any, Bus, Publish, Receive, WakeSource};
use padnav_config::Scenario;
use padnav_messages::seq::SeqVerdict;
use padnav_messages::status::{CommandKind, EventKind, ServiceId};
use padnav_messages::{ControlCommand, Heartbeat, SequenceEvent, Topic};
use padnav_runtime::detect::{Detections, TopicWatch};
use padnav_runtime::{event_pub, handshake_timeout, hb, limits, plan, sub, Mode};
use std::time::{Duration, Instant};

/// Longest time from spawn to every service READY.
pub const READY_TIMEOUT: Duration = Duration::from_secs(60);
/// A service whose heartbeat is older than this is reported lost: 50 missed 10 Hz beats; in
/// fast mode a node beats between batches, and a loaded 2-core CI machine can hold one off
/// the CPU for seconds without anything being wrong.
pub const HEARTBEAT_LOSS: Duration = Duration::from_secs(5);
/// Longest wait for a service to finish the samples sent before a kill: the sensor is held,
/// so this is only its backlog (one fast-mode batch).
pub const DRAIN_TIMEOUT: Duration = Duration::from_secs(5);
/// Grace for a service to exit after Stop before it is killed.
pub const STOP_GRACE: Duration = Duration::from_secs(10);

/// The running services, however they run.
pub trait Children {
    /// A service that ended: `(service, name, how, ended well)`; None while all run.
    fn poll_exit(&mut self) -> Option<(ServiceId, String, String, bool)>;
    /// Wait until the named service ended, at most `timeout`; `Ok(true)` if it ended well.
    fn wait_exit(&mut self, service: ServiceId, timeout: Duration) -> Result<bool>;
    /// Stop every service hard (after a failure or a signal).
    fn kill_all(&mut self);
    /// SIGKILL one service and reap it (a process fault).
    fn kill(&mut self, service: ServiceId) -> Result<()>;
    /// Start a killed service again, resuming from its checkpoint.
    fn restart(&mut self, service: ServiceId) -> Result<()>;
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

/// Progress callback: (phase text, last sample seen by the sensor, the services' status).
pub type Progress<'a> = &'a mut dyn FnMut(&str, u64, &LiveStatus);

fn command(kind: CommandKind, target: ServiceId, arg: u64) -> ControlCommand {
    ControlCommand {
        kind: kind as u32,
        target: target as u32,
        arg,
        source: ServiceId::Flightctl as u32,
        ..Default::default()
    }
}

fn producers_finished(state: &[u32; 4]) -> bool {
    state[..3].iter().all(|&s| s >= hb::DONE)
}

/// Run the sequence on `bus` with the services in `children`. Returns when every service
/// has stopped cleanly; fails naming the service that died or hung.
/// Wall-clock phases of a run (s).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Timings {
    /// Optional services that ended during the run, with how (the run went on without them).
    pub lost: Vec<String>,
    /// From the sequencer's start to every service READY.
    pub startup_s: f64,
    /// From the Start command to every producer DONE (the mission itself).
    pub mission_s: f64,
    /// From DONE to every service stopped.
    pub shutdown_s: f64,
    /// The process faults carried out, in order ("alignment killed at sample 5000 (fault 0)").
    pub process_faults: Vec<String>,
    /// What flightctl detected itself (heartbeats, dead nodes) and, per (source, kind,
    /// topic), the highest count the services' detection events reported.
    #[serde(skip)]
    pub detections: Option<crate::flightctl::SeenDetections>,
}

/// Detections as flightctl saw them over a run.
#[derive(Debug, Clone)]
pub struct SeenDetections {
    /// flightctl's own detections.
    pub own: padnav_runtime::detect::Detections,
    /// From the services' events: (source service id, kind, topic id) → last count.
    pub reported: std::collections::BTreeMap<(u32, u32, u32), u64>,
    /// Detection events received (every one, including those a later one superseded).
    pub events: u64,
    /// Process faults carried out: fault index → (target service, kills).
    pub kills: std::collections::BTreeMap<usize, (String, u64)>,
}

impl SeenDetections {
    /// Take one `sequence/events` message: a detection (intact or not) is counted, and an
    /// intact one raises its (source, kind, topic) count. Returns whether it was a detection.
    pub fn tally(&mut self, m: &SequenceEvent) -> bool {
        if m.kind < EventKind::FIRST_DETECTION {
            return false;
        }
        self.events += 1;
        if padnav_messages::Message::crc_ok(m) {
            let c = self
                .reported
                .entry((m.source, m.kind, m.topic))
                .or_insert(0);
            *c = (*c).max(m.count);
        }
        true
    }
}

pub fn sequence<B: Bus>(
    bus: &B,
    sc: &Scenario,
    mode: Mode,
    children: &mut dyn Children,
    terminate: &dyn Fn() -> bool,
    progress: Progress,
) -> Result<Timings> {
    // delivery is checked by the handshake below; after telemetry stops first, a Stop reaches one fewer
    let mut cmd = bus.publisher::<ControlCommand>(&padnav_bus::PubConfig {
        expected_subscribers: 0,
        optional_subscribers: 0,
        ..event_pub(mode, Topic::ControlCommand)
    })?;
    let mut ev = bus.publisher::<SequenceEvent>(&event_pub(mode, Topic::SequenceEvents))?;
    // the ground segment: telecommand uplink, countdown holds, identity and time correlation
    let mut ground = padnav_telemetry::ground::GroundLink::open(bus, sc, mode, sc.pad_samples())?;
    let mut hbs = bus
        .subscriber::<Heartbeat>(&sub(Topic::HealthHeartbeat.publishers().len()))
        .context("waiting for the services' heartbeat publishers")?;
    let mut evs = bus
        .subscriber::<SequenceEvent>(&sub(Topic::SequenceEvents.publishers().len()))
        .context("waiting for the services' event publishers")?;
    cmd.wait_for_subscribers(
        Topic::ControlCommand.subscribers().len(),
        handshake_timeout(),
    )?;
    ev.wait_for_subscribers(
        Topic::SequenceEvents.subscribers().len(),
        handshake_timeout(),
    )?;
    let services = [
        ServiceId::Sensor,
        ServiceId::Alignment,
        ServiceId::Navigation,
        ServiceId::Telemetry,
    ];
    let mut state = [hb::STARTING; 4];
    // optional services (telemetry) that ended during the run
    let mut lost = [false; 4];
    let mut seen = [Instant::now(); 4];
    let mut hb_last_sample = [0u64; 4];
    let mut last_sample = 0u64;
    let idx = |s: u32| services.iter().position(|x| *x as u32 == s);
    let t_ready = Instant::now();
    let mut t_start = Instant::now();
    let mut timings = Timings::default();
    let mut started = false;
    let total = sc.pad_samples() + sc.flight_samples();
    let mut seen_det = SeenDetections {
        own: Detections::new(ServiceId::Flightctl),
        reported: Default::default(),
        events: 0,
        kills: Default::default(),
    };
    let mut hb_watch = [TopicWatch::joining(Topic::HealthHeartbeat); 4];
    let mut hb_lost = [false; 4];
    let mut hb_unmatched = 0u64;
    let mut end_announced = false;
    let mut live = LiveStatus::default();
    // process faults: kills and restarts at mission times, carried out while the sensor
    // holds its clock (fast mode) so that they land at the same sample every run
    let mut plan = padnav_faults::process::ProcessFaults::new(&sc.faults)
        .context("the scenario's process faults")?;
    if !plan.is_empty() && mode != Mode::Fast {
        bail!("process faults (kill) need fast mode: the sensor holds its clock while flightctl kills and restarts a service");
    }
    let hold_samples: Vec<u64> = {
        let mut v: Vec<u64> = plan
            .plan()
            .iter()
            // the first sample at or after the fault time (1e-9: 50 s / 0.01 s is 5000, not 5001)
            .map(|(t, _)| ((t / sc.dt_s() - 1e-9).ceil() as u64).max(1))
            .collect();
        v.dedup();
        v
    };
    // services killed and not (yet) restarted
    let mut down = [false; 4];
    let mut held_at: Option<u64> = None;
    let mut restarts = [0u32; 4];
    let mut budget = padnav_faults::process::RestartBudget::default();
    loop {
        {
            let srcs: [&dyn WakeSource; 2] = [&hbs, &evs];
            wait_any(&srcs, limits::LOOP_TIMEOUT)?;
        }
        while let Some(h) = hbs.receive()? {
            if !padnav_messages::Message::crc_ok(&h.msg) {
                hb_unmatched += 1;
                let mut e = seen_det.own.note(
                    EventKind::Crc,
                    Some(Topic::HealthHeartbeat),
                    h.msg.header.sample_seq,
                    0,
                    h.msg.header.seq as f64,
                );
                let _ = ev.publish(&mut e);
                continue;
            }
            if let Some(i) = idx(h.msg.service) {
                // a corrupt heartbeat's service is unknown: the next gap of any service's
                // beats takes it, it is not a loss
                let v = match hb_watch[i].seq.push(&h.msg) {
                    SeqVerdict::New { missing } if missing > 0 => {
                        let by_corrupt = missing.min(hb_unmatched);
                        hb_unmatched -= by_corrupt;
                        SeqVerdict::New {
                            missing: missing - by_corrupt,
                        }
                    }
                    v => v,
                };
                let k = h.msg.header.sample_seq;
                if let Some(mut e) =
                    seen_det
                        .own
                        .seq_verdict(Topic::HealthHeartbeat, v, k, h.msg.header.t_sample_ns)
                {
                    let _ = ev.publish(&mut e);
                }
                if hb_lost[i] {
                    hb_lost[i] = false;
                    tracing::info!(service = services[i].name(), "heartbeat back");
                }
                state[i] = h.msg.state;
                seen[i] = Instant::now();
                hb_last_sample[i] = h.msg.last_sample_seq;
                let status = h.msg.live_status().filter(|v| {
                    h.msg.state == hb::RUNNING && *v != [0.0; 2] && v.iter().all(|x| x.is_finite())
                });
                match services[i] {
                    ServiceId::Sensor => last_sample = h.msg.last_sample_seq,
                    ServiceId::Alignment if status.is_some() => live.align = status,
                    ServiceId::Navigation if status.is_some() => live.nav = status,
                    _ => {}
                }
            }
        }
        while let Some(e) = evs.receive()? {
            let m = e.msg;
            if m.kind == EventKind::Held as u32
                && m.source == ServiceId::Sensor as u32
                && padnav_messages::Message::crc_ok(&m)
            {
                held_at = Some(m.header.sample_seq);
                continue;
            }
            if seen_det.tally(&m) {
                tracing::debug!(
                    kind = EventKind::from_u32(m.kind).map_or("?", |k| k.name()),
                    source = m.source,
                    topic = m.topic,
                    sample = m.header.sample_seq,
                    count = m.count,
                    "detection"
                );
                continue;
            }
            tracing::info!(
                kind = m.kind,
                source = m.source,
                sample = m.header.sample_seq,
                "sequence event"
            );
        }
        let phase = padnav_telemetry::ground::Phase {
            started,
            last_sample,
        };
        ground.poll(phase, &mut ev)?;
        if let Some((svc, name, how, ok)) = children.poll_exit() {
            if !ok {
                let mut e =
                    seen_det
                        .own
                        .note(EventKind::DeadNode, None, last_sample, 0, svc as u32 as f64);
                let _ = ev.publish(&mut e);
                let _ = ev.flush();
            }
            let i = idx(svc as u32).unwrap_or(0);
            let may_restart = !ok
                && started
                && sc.run.restart_crashed
                && plan::RESTARTABLE.contains(&svc)
                && state[i] < hb::DONE;
            if let Some(backoff_s) = may_restart
                .then(|| budget.allow(i, t_ready.elapsed().as_secs_f64()))
                .flatten()
            {
                tracing::warn!(
                    "service {name} {how}; restarting it in {backoff_s} s (restart {} of at most {} in {} s)",
                    budget.recent(i, t_ready.elapsed().as_secs_f64()),
                    padnav_faults::process::RestartBudget::MAX_RESTARTS,
                    padnav_faults::process::RestartBudget::WINDOW_S
                );
                if mode == Mode::Fast {
                    // hold the clock at once, so the replacement catches up from the history
                    cmd.publish(&mut command(CommandKind::Hold, ServiceId::Sensor, 0))?;
                    cmd.flush()?;
                }
                std::thread::sleep(Duration::from_secs_f64(backoff_s));
                restarts[i] += 1;
                respawn(children, &mut hbs, svc, &mut state[i], &mut seen[i])?;
                hb_lost[i] = false;
                hb_watch[i] = TopicWatch::joining(Topic::HealthHeartbeat);
                let mut e = seen_det.own.note(
                    EventKind::Restarted,
                    None,
                    last_sample,
                    0,
                    restarts[i] as f64,
                );
                let _ = ev.publish(&mut e);
                let _ = ev.flush();
                timings
                    .process_faults
                    .push(format!("{name} {how}; restarted (attempt {})", restarts[i]));
                continue;
            }
            if may_restart {
                tracing::error!(
                    "service {name} {how}: {} restarts in the last {} s, no more (a restart loop)",
                    padnav_faults::process::RestartBudget::MAX_RESTARTS,
                    padnav_faults::process::RestartBudget::WINDOW_S
                );
            }
            if started && plan::OPTIONAL.contains(&svc) {
                // the recorder is not flight software: the flight goes on without it
                tracing::warn!("service {name} {how} during the run; the others go on");
                if let Some(i) = idx(svc as u32) {
                    lost[i] = true;
                }
                timings.lost.push(format!("{name} {how}"));
            } else if !ok || !producers_finished(&state) {
                children.kill_all();
                bail!("service {name} {how} during the run");
            }
        }
        if terminate() {
            let _ = cmd.publish(&mut command(CommandKind::Stop, ServiceId::All, 0));
            let _ = cmd.flush();
            for s in services {
                let _ = children.wait_exit(s, Duration::from_secs(2));
            }
            children.kill_all();
            bail!("stopped by signal");
        }
        if !started {
            if state.iter().all(|&s| s >= hb::READY) {
                // the countdown: arm T0 at the liftoff sample, then start the clock master
                cmd.publish(&mut command(
                    CommandKind::Liftoff,
                    ServiceId::All,
                    sc.pad_samples(),
                ))?;
                for k in &hold_samples {
                    cmd.publish(&mut command(CommandKind::Hold, ServiceId::Sensor, *k))?;
                }
                cmd.publish(&mut command(CommandKind::Start, ServiceId::All, 0))?;
                cmd.flush()?;
                started = true;
                t_start = Instant::now();
                timings.startup_s = t_ready.elapsed().as_secs_f64();
                progress("started", 0, &live);
            } else if t_ready.elapsed() > READY_TIMEOUT {
                children.kill_all();
                let missing: Vec<&str> = services
                    .iter()
                    .zip(state)
                    .filter(|(_, s)| *s < hb::READY)
                    .map(|(s, _)| (*s).name())
                    .collect();
                bail!(
                    "services not ready within {READY_TIMEOUT:?}: {}",
                    missing.join(", ")
                );
            }
            continue;
        }
        if let Some(k) = held_at.take() {
            let t_s = k as f64 * sc.dt_s();
            while let Some(a) = plan.next_due(t_s) {
                let Some(svc) = padnav_messages::status::ServiceId::named(a.service()) else {
                    bail!("process fault on unknown service {}", a.service());
                };
                let Some(i) = idx(svc as u32) else {
                    bail!(
                        "process fault on {}, which flightctl does not run",
                        a.service()
                    );
                };
                match a {
                    padnav_faults::process::ProcessAction::Kill { index, .. } => {
                        // let it finish what it was sent (the same kill point every run)
                        let t_drain = Instant::now();
                        while state[i] < hb::DONE
                            && hb_last_sample[i] + 1 < k
                            && t_drain.elapsed() < DRAIN_TIMEOUT
                        {
                            hbs.wait(limits::LOOP_TIMEOUT)?;
                            while let Some(h) = hbs.receive()? {
                                if padnav_messages::Message::crc_ok(&h.msg)
                                    && h.msg.service == svc as u32
                                {
                                    hb_last_sample[i] = h.msg.last_sample_seq;
                                    state[i] = h.msg.state;
                                }
                            }
                        }
                        tracing::warn!(
                            service = a.service(),
                            fault = index,
                            sample = k,
                            "process fault: SIGKILL"
                        );
                        children.kill(svc)?;
                        down[i] = true;
                        let mut e =
                            seen_det
                                .own
                                .note(EventKind::DeadNode, None, k, 0, svc as u32 as f64);
                        seen_det
                            .kills
                            .entry(index)
                            .or_insert_with(|| (a.service().to_string(), 0))
                            .1 += 1;
                        let _ = ev.publish(&mut e);
                        timings.process_faults.push(format!(
                            "{} killed at sample {k} (fault {index})",
                            a.service()
                        ));
                    }
                    padnav_faults::process::ProcessAction::Restart { index, .. } => {
                        restarts[i] += 1;
                        respawn(children, &mut hbs, svc, &mut state[i], &mut seen[i])?;
                        down[i] = false;
                        hb_lost[i] = false;
                        // the replacement's beats start a new sequence
                        hb_watch[i] = TopicWatch::joining(Topic::HealthHeartbeat);
                        let mut e =
                            seen_det
                                .own
                                .note(EventKind::Restarted, None, k, 0, restarts[i] as f64);
                        let _ = ev.publish(&mut e);
                        tracing::warn!(
                            service = a.service(),
                            fault = index,
                            sample = k,
                            attempt = restarts[i],
                            "process fault: restarted"
                        );
                        timings.process_faults.push(format!(
                            "{} restarted at sample {k} (fault {index}, attempt {})",
                            a.service(),
                            restarts[i]
                        ));
                    }
                }
            }
            let _ = ev.flush();
            cmd.publish(&mut command(CommandKind::Resume, ServiceId::Sensor, k))?;
            cmd.flush()?;
        }
        for i in 0..4 {
            if down[i] {
                continue;
            }
            if !lost[i] && !hb_lost[i] && seen[i].elapsed() > HEARTBEAT_LOSS && state[i] < hb::DONE
            {
                hb_lost[i] = true;
                tracing::warn!(
                    service = services[i].name(),
                    "heartbeat lost for {:?}",
                    seen[i].elapsed()
                );
                let mut e = seen_det.own.note(
                    EventKind::HeartbeatLoss,
                    Some(Topic::HealthHeartbeat),
                    last_sample,
                    0,
                    services[i] as u32 as f64,
                );
                let _ = ev.publish(&mut e);
                let _ = ev.flush();
            }
        }
        if !end_announced && state[0] >= hb::DONE {
            // the sensor has published everything: consumers that lost the last samples
            // finish on this instead of waiting for them
            end_announced = true;
            cmd.publish(&mut command(
                CommandKind::EndOfStream,
                ServiceId::All,
                last_sample,
            ))?;
            cmd.flush()?;
        }
        progress(
            if ground.liftoff_sample().is_none_or(|t0| last_sample <= t0) {
                "pad"
            } else {
                "flight"
            },
            last_sample.min(total),
            &live,
        );
        let producers_done = (0..3).all(|i| down[i] || state[i] >= hb::DONE);
        if producers_done {
            timings.mission_s = t_start.elapsed().as_secs_f64();
            let t_stop = Instant::now();
            // telemetry first: it drains everything while the producers still hold their data
            if !lost[3] && !down[3] {
                cmd.publish(&mut command(CommandKind::Stop, ServiceId::Telemetry, 0))?;
                cmd.flush()?;
                if !children.wait_exit(ServiceId::Telemetry, STOP_GRACE)? {
                    children.kill_all();
                    bail!("telemetry did not stop cleanly");
                }
            }
            cmd.publish(&mut command(CommandKind::Stop, ServiceId::All, 0))?;
            cmd.flush()?;
            for (i, s) in services[..3].iter().enumerate() {
                if down[i] {
                    continue;
                }
                if !children.wait_exit(*s, STOP_GRACE)? {
                    children.kill_all();
                    bail!("service {} did not stop cleanly", (*s).name());
                }
            }
            timings.shutdown_s = t_stop.elapsed().as_secs_f64();
            // the last detection events of the producers, sent before they stopped
            while let Some(e) = evs.receive()? {
                seen_det.tally(&e.msg);
            }
            timings.detections = Some(seen_det);
            return Ok(timings);
        }
    }
}

/// Start a killed or crashed service again (`--resume`) and wait until it is READY.
fn respawn<S: Receive<Heartbeat>>(
    children: &mut dyn Children,
    hbs: &mut S,
    svc: ServiceId,
    state: &mut u32,
    seen: &mut Instant,
) -> Result<()> {
    *state = hb::STARTING;
    children.restart(svc)?;
    let t_up = Instant::now();
    while *state < hb::READY {
        if t_up.elapsed() > READY_TIMEOUT {
            children.kill_all();
            bail!(
                "{} not ready within {READY_TIMEOUT:?} after its restart",
                svc.name()
            );
        }
        if let Some((s2, name, how, _)) = children.poll_exit() {
            if s2 == svc {
                children.kill_all();
                bail!("{name} {how} right after its restart");
            }
        }
        hbs.wait(limits::LOOP_TIMEOUT)?;
        while let Some(h) = hbs.receive()? {
            if padnav_messages::Message::crc_ok(&h.msg) && h.msg.service == svc as u32 {
                *state = h.msg.state;
                *seen = Instant::now();
            }
        }
    }
    Ok(())
}

/// The services as child processes.
pub struct Processes {
    pub children: Vec<(
        ServiceId,
        String,
        std::process::Child,
        Option<std::process::ExitStatus>,
    )>,
    /// How the services were started (a restart starts one again the same way).
    launch: Launch,
}

#[derive(Debug, Clone)]
struct Launch {
    run_id: String,
    scenario: std::path::PathBuf,
    mode: Mode,
    out: std::path::PathBuf,
    dirs: [std::path::PathBuf; 2],
    exe: std::path::PathBuf,
}

impl Launch {
    /// Start one service binary; `resume` for a restart after a kill.
    fn start(&self, bin: &str, resume: bool) -> Result<std::process::Child> {
        use std::os::unix::process::CommandExt;
        let path = self.dirs.iter().map(|d| d.join(bin)).find(|p| p.exists()).with_context(|| format!("service binary {bin} not found next to {} (build it: cargo build --release --workspace)", self.exe.display()))?;
        let mut c = std::process::Command::new(&path);
        c.args(["--run-id", &self.run_id, "--mode", self.mode.name()])
            .arg("--scenario")
            .arg(&self.scenario)
            .arg("--out")
            .arg(&self.out);
        if resume {
            c.arg("--resume");
        }
        c.stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null());
        // SAFETY: prctl in the forked child before exec; async-signal-safe.
        unsafe {
            c.pre_exec(|| {
                // die with flightctl: a SIGKILLed sequencer leaves no orphan services
                libc::prctl(
                    libc::PR_SET_PDEATHSIG,
                    libc::SIGKILL as libc::c_ulong,
                    0,
                    0,
                    0,
                );
                Ok(())
            });
        }
        let child = c
            .spawn()
            .with_context(|| format!("starting {}", path.display()))?;
        tracing::info!(service = bin, pid = child.id(), resume, "started");
        Ok(child)
    }
}

fn describe(status: std::process::ExitStatus) -> (String, bool) {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(0), _) => ("exited normally".into(), true),
        (Some(c), _) => (
            format!(
                "exited with status {c}{}",
                match c {
                    1 => " (failed; its reason is above)",
                    2 => " (bad arguments or scenario)",
                    3 => " (stopped before the end)",
                    _ => "",
                }
            ),
            false,
        ),
        (None, Some(s)) => (
            format!(
                "was killed by signal {s}{}",
                if s == libc::SIGKILL {
                    " (SIGKILL)"
                } else if s == libc::SIGSEGV {
                    " (SIGSEGV)"
                } else {
                    ""
                }
            ),
            false,
        ),
        _ => ("ended".into(), false),
    }
}

impl Processes {
    /// Spawn every service binary found next to this executable.
    pub fn spawn(
        run_id: &str,
        scenario: &std::path::Path,
        mode: Mode,
        out: &std::path::Path,
    ) -> Result<Processes> {
        let exe = std::env::current_exe().context("locating the padnav executable")?;
        let dir = exe
            .parent()
            .context("executable has no folder")?
            .to_path_buf();
        // test binaries live in target/<profile>/deps; the services one level up
        let dirs = [
            dir.clone(),
            dir.parent().map(|p| p.to_path_buf()).unwrap_or(dir.clone()),
        ];
        let launch = Launch {
            run_id: run_id.to_string(),
            scenario: scenario.to_path_buf(),
            mode,
            out: out.to_path_buf(),
            dirs,
            exe,
        };
        let mut children = Vec::new();
        for svc in plan::SERVICES {
            let bin = match svc {
                ServiceId::Sensor => "padnav-sensor",
                ServiceId::Alignment => "padnav-align",
                ServiceId::Navigation => "padnav-nav",
                _ => "padnav-telemetry",
            };
            let child = launch.start(bin, false)?;
            children.push((svc, bin.to_string(), child, None));
        }
        Ok(Processes { children, launch })
    }
}

impl Children for Processes {
    fn kill(&mut self, service: ServiceId) -> Result<()> {
        for (svc, name, child, status) in self.children.iter_mut() {
            if *svc == service && status.is_none() {
                child
                    .kill()
                    .with_context(|| format!("sending SIGKILL to {name}"))?;
                *status = Some(child.wait().with_context(|| format!("reaping {name}"))?);
                tracing::warn!(service = %name, "killed (process fault)");
                match padnav_bus::ipc::cleanup_dead_nodes() {
                    Ok(r) => tracing::info!(?r, "cleaned the dead node of {name}"),
                    Err(e) => tracing::warn!("cleaning the dead node of {name}: {e}"),
                }
            }
        }
        Ok(())
    }
    fn restart(&mut self, service: ServiceId) -> Result<()> {
        let launch = self.launch.clone();
        for (svc, name, child, status) in self.children.iter_mut() {
            if *svc == service {
                if status.is_none() {
                    bail!("{name} is still running; it cannot be restarted");
                }
                *child = launch.start(name, true)?;
                *status = None;
            }
        }
        Ok(())
    }
    fn poll_exit(&mut self) -> Option<(ServiceId, String, String, bool)> {
        for (svc, name, child, status) in self.children.iter_mut() {
            if status.is_none() {
                if let Ok(Some(s)) = child.try_wait() {
                    *status = Some(s);
                    let (how, ok) = describe(s);
                    if !ok {
                        // a killed process leaves its ports behind: remove them now, so no
                        // publisher waits on the dead node's full buffers
                        match padnav_bus::ipc::cleanup_dead_nodes() {
                            Ok(r) => tracing::info!(?r, "cleaned the dead node of {name}"),
                            Err(e) => tracing::warn!("cleaning the dead node of {name}: {e}"),
                        }
                    }
                    return Some((*svc, name.clone(), how, ok));
                }
            }
        }
        None
    }
    fn wait_exit(&mut self, service: ServiceId, timeout: Duration) -> Result<bool> {
        let t = Instant::now();
        for (svc, name, child, status) in self.children.iter_mut() {
            if *svc != service {
                continue;
            }
            loop {
                if let Some(s) = status {
                    let (how, ok) = describe(*s);
                    if !ok {
                        tracing::error!("{name} {how}");
                    }
                    return Ok(ok);
                }
                if let Some(s) = child
                    .try_wait()
                    .with_context(|| format!("waiting for {name}"))?
                {
                    *status = Some(s);
                    continue;
                }
                if t.elapsed() > timeout {
                    return Ok(false);
                }
                std::thread::sleep(Duration::from_millis(2));
            }
        }
        Ok(true)
    }
    fn kill_all(&mut self) {
        for (_, _, child, status) in self.children.iter_mut() {
            if status.is_none() {
                // SIGTERM first: the service stops its loop and releases its ports
                unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
            }
        }
        let t = Instant::now();
        for (_, _, child, status) in self.children.iter_mut() {
            while status.is_none() && t.elapsed() < Duration::from_secs(2) {
                if let Ok(Some(s)) = child.try_wait() {
                    *status = Some(s);
                } else {
                    std::thread::sleep(Duration::from_millis(5));
                }
            }
            if status.is_none() {
                let _ = child.kill();
                *status = child.wait().ok();
            }
        }
    }
}

/// A service thread: id, name, its handle until joined, and whether it ended well.
pub type ServiceThread = (
    ServiceId,
    String,
    Option<std::thread::JoinHandle<Result<(), String>>>,
    Option<bool>,
);

/// The services as threads of this process (crossbeam transport).
pub struct Threads {
    pub handles: Vec<ServiceThread>,
}

impl Children for Threads {
    fn poll_exit(&mut self) -> Option<(ServiceId, String, String, bool)> {
        for (svc, name, h, done) in self.handles.iter_mut() {
            if done.is_none() && h.as_ref().is_some_and(|h| h.is_finished()) {
                let r = h.take().map(|h| h.join());
                let (how, ok) = match r {
                    Some(Ok(Ok(()))) => ("ended normally".to_string(), true),
                    Some(Ok(Err(e))) => (format!("failed: {e}"), false),
                    _ => ("panicked".to_string(), false),
                };
                *done = Some(ok);
                return Some((*svc, name.clone(), how, ok));
            }
        }
        None
    }
    fn wait_exit(&mut self, service: ServiceId, timeout: Duration) -> Result<bool> {
        let t = Instant::now();
        for (svc, name, h, done) in self.handles.iter_mut() {
            if *svc != service {
                continue;
            }
            while done.is_none() {
                if h.as_ref().is_some_and(|h| h.is_finished()) {
                    let r = h.take().map(|h| h.join());
                    let ok = matches!(r, Some(Ok(Ok(()))));
                    if !ok {
                        tracing::error!("{name} failed: {r:?}");
                    }
                    *done = Some(ok);
                } else if t.elapsed() > timeout {
                    return Ok(false);
                } else {
                    std::thread::sleep(Duration::from_millis(1));
                }
            }
            return Ok(done.unwrap_or(false));
        }
        Ok(true)
    }
    fn kill_all(&mut self) {
        // threads cannot be killed: they see the Stop command or the closed bus and end
    }
    fn kill(&mut self, service: ServiceId) -> Result<()> {
        bail!(
            "process faults need the services as processes (`padnav run`); {} runs as a thread",
            service.name()
        )
    }
    fn restart(&mut self, service: ServiceId) -> Result<()> {
        self.kill(service)
    }
}
