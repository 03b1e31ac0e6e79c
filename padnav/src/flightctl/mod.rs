//! flightctl — the sequencer: starts the services, waits until every one is attached and
//! ready (heartbeats), arms the countdown's liftoff sample, starts the sensor, follows the
//! run by heartbeats and events, carries out the plan's process faults, stops everything in
//! order, and says how the run ended.
//!
//! The decisions are [`Sequencer`]'s, a state machine without I/O ([`sequencer`]); this
//! module's [`sequence`] is its driver on a bus, generic over the transport and over how
//! the services run ([`Children`]): processes on iceoryx2 (`padnav run`) or threads on
//! crossbeam (the in-process run of the determinism contract) follow exactly the same
//! steps.

pub mod children;
pub mod sequencer;

pub use children::{Children, Launch, Processes, ServiceExe, ServiceThread, Threads};
pub use sequencer::{Action, End, Fate, LiveStatus, SeenDetections, Sequencer};

use anyhow::Result;
use padnav_bus::{wait_any, Bus, BusError, Publish, Receive, WakeSource};
use padnav_config::Scenario;
use padnav_messages::status::ServiceId;
use padnav_messages::{ControlCommand, Heartbeat, SequenceEvent, Topic};
use padnav_runtime::build::BuildIdentity;
use padnav_runtime::{event_pub, handshake_timeout, sub, Mode};
use std::time::{Duration, Instant};

/// Progress callback: (phase text, last sample seen by the sensor, the services' status).
pub type Progress<'a> = &'a mut dyn FnMut(&str, u64, &LiveStatus);

/// What flightctl saw of a run: the sequencer's side of the verdict's evidence.
#[derive(Debug, Clone)]
pub struct SequenceReport {
    /// How it ended.
    pub end: End,
    /// Whether the countdown started (every service was READY).
    pub started: bool,
    /// What became of each service.
    pub fates: Vec<Fate>,
    /// The process faults and restarts carried out, in order, in words.
    pub log: Vec<String>,
    /// flightctl's own detections and the services' reported counts.
    pub detections: SeenDetections,
    /// From the services' launch (processes spawned or threads started) to the Start command:
    /// their ports made and attached, every READY (s).
    pub startup_s: Option<f64>,
    /// From Start to every producer DONE (s): the mission itself.
    pub mission_s: Option<f64>,
    /// From DONE to every service stopped (s).
    pub shutdown_s: Option<f64>,
}

impl SequenceReport {
    fn failed_before_start(reason: String, seq: Option<&Sequencer>) -> SequenceReport {
        SequenceReport {
            end: End::Failed(reason),
            started: false,
            fates: seq.map(|s| s.fates()).unwrap_or_default(),
            log: Vec::new(),
            detections: seq.map_or_else(SeenDetections::new, |s| s.detections().clone()),
            startup_s: None,
            mission_s: None,
            shutdown_s: None,
        }
    }
}

/// How long one attempt of a watched handshake waits before the children are looked at.
const HANDSHAKE_SLICE: Duration = Duration::from_millis(200);

/// Retry `f` (a subscriber's attach, a publisher's handshake) in short slices until it
/// succeeds or [`handshake_timeout`] passes, failing at once, by name, when a child dies
/// meanwhile.
fn watched<T>(
    children: &mut dyn Children,
    what: &str,
    mut f: impl FnMut(Duration) -> Result<T, BusError>,
) -> Result<T, String> {
    let t0 = Instant::now();
    loop {
        match f(HANDSHAKE_SLICE) {
            Ok(x) => return Ok(x),
            Err(BusError::PublisherTimeout { .. } | BusError::HandshakeTimeout { .. })
                if t0.elapsed() < handshake_timeout() =>
            {
                if let Some((svc, how, _)) = children.poll_exit() {
                    return Err(format!("{} {how} before it attached ({what})", svc.name()));
                }
            }
            Err(e) => return named_on_death(children, what, Err(e)),
        }
    }
}

/// A start-up step failed: after an operator's SIGINT/SIGTERM that is the reason (iceoryx2
/// reports the signal as the step's error: `Interrupt`, `InterruptSignal`), else the step's.
fn stopped_or(terminated: bool, reason: String) -> String {
    if terminated {
        tracing::debug!("start-up interrupted by the stop: {reason}");
        "stopped by signal".into()
    } else {
        reason
    }
}

/// A port's creation or handshake failed: a service that died while it created a port
/// leaves the port half made (iceoryx2: HangsInCreation), and the others fail on it — the
/// death is the cause, so it is named first.
fn named_on_death<T>(
    children: &mut dyn Children,
    what: &str,
    r: Result<T, BusError>,
) -> Result<T, String> {
    r.map_err(|e| {
        let dead = exits_within(children, DEATH_GRACE);
        if dead.is_empty() {
            format!("{what}: {e}")
        } else {
            format!("{dead} before it attached ({what}: {e})")
        }
    })
}

/// How long a failed handshake waits for a dying child to be reaped, so that its death,
/// not its consequence, is the reason given.
const DEATH_GRACE: Duration = Duration::from_millis(500);

/// The services that ended within `grace`, those killed by a signal first (the others'
/// errors are usually its consequence), as one phrase; empty when none did.
fn exits_within(children: &mut dyn Children, grace: Duration) -> String {
    let t0 = Instant::now();
    let mut dead: Vec<(ServiceId, String)> = Vec::new();
    loop {
        while let Some((svc, how, ok)) = children.poll_exit() {
            if !ok {
                dead.push((svc, how));
            }
        }
        if !dead.is_empty() || t0.elapsed() >= grace {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    dead.sort_by_key(|(_, how)| !how.contains("signal"));
    dead.iter()
        .map(|(s, how)| format!("{} {how}", s.name()))
        .collect::<Vec<_>>()
        .join("; ")
}

/// Run the sequence on `bus` with the services in `children`, until it ends (completed or
/// failed, with its reason). `Err` only when the bus itself fails.
pub fn sequence<B: Bus>(
    bus: &B,
    sc: &Scenario,
    mode: Mode,
    build: BuildIdentity,
    children: &mut dyn Children,
    terminate: &dyn Fn() -> bool,
    progress: Progress,
) -> Result<SequenceReport> {
    let launched = children.launched_at().unwrap_or_else(Instant::now);
    let mut seq = match Sequencer::new(sc, mode, build) {
        Ok(s) => s,
        Err(e) => {
            children.kill_all();
            return Ok(SequenceReport::failed_before_start(e, None));
        }
    };
    // delivery is checked by the handshake below; after telemetry stops first, a Stop
    // reaches one fewer
    // the ports, then every service attached to them
    let ports = (|| -> Result<_, String> {
        let cmd = bus.publisher::<ControlCommand>(&padnav_bus::PubConfig {
            expected_subscribers: 0,
            optional_subscribers: 0,
            ..event_pub(mode, Topic::ControlCommand)
        });
        let cmd = named_on_death(children, "the command publisher", cmd)?;
        let ev = bus.publisher::<SequenceEvent>(&event_pub(mode, Topic::SequenceEvents));
        let ev = named_on_death(children, "the event publisher", ev)?;
        // the ground segment: telecommand uplink, countdown holds, identity and time
        // correlation
        let ground = padnav_telemetry::ground::GroundLink::open(bus, sc, mode, sc.pad_samples())
            .map_err(|e| format!("the ground link: {e}"))?;
        let (mut cmd, mut ev) = (cmd, ev);
        let hbs = watched(children, "the services' heartbeat publishers", |t| {
            bus.subscriber::<Heartbeat>(&padnav_bus::SubConfig {
                attach_timeout: t,
                ..sub(Topic::HealthHeartbeat.publishers().len())
            })
        })?;
        let evs = watched(children, "the services' event publishers", |t| {
            bus.subscriber::<SequenceEvent>(&padnav_bus::SubConfig {
                attach_timeout: t,
                ..sub(Topic::SequenceEvents.publishers().len())
            })
        })?;
        let n = Topic::ControlCommand.subscribers().len();
        watched(children, "the services' command subscriptions", |t| {
            cmd.wait_for_subscribers(n, t)
        })?;
        let n = Topic::SequenceEvents.subscribers().len();
        watched(children, "the recorder's event subscription", |t| {
            ev.wait_for_subscribers(n, t)
        })?;
        Ok((cmd, ev, ground, hbs, evs))
    })();
    let (mut cmd, mut ev, mut ground, mut hbs, mut evs) = match ports {
        Ok(x) => x,
        Err(reason) => {
            children.kill_all();
            return Ok(SequenceReport::failed_before_start(
                stopped_or(terminate(), reason),
                Some(&seq),
            ));
        }
    };
    let t0 = Instant::now();
    // the sequencer's clock starts here: its start-up adds the launch and the attachment
    let attach_s = t0.duration_since(launched).as_secs_f64();
    tracing::debug!(attach_s, "flightctl: every service attached");
    let mut actions: Vec<Action> = Vec::with_capacity(16);
    loop {
        {
            let srcs: [&dyn WakeSource; 2] = [&hbs, &evs];
            wait_any(&srcs, Duration::from_secs_f64(seq.poll_period_s()))?;
        }
        let now = t0.elapsed().as_secs_f64();
        while let Some(h) = hbs.receive()? {
            seq.on_heartbeat(&h.msg, now);
        }
        while let Some(e) = evs.receive()? {
            seq.on_event(&e.msg, now);
        }
        // the ground's telecommands, checked and routed onto control/command
        ground.poll(
            padnav_telemetry::ground::Phase {
                started: seq.started(),
                last_sample: seq.progress().1,
            },
            &mut ev,
        )?;
        while let Some((svc, how, ok)) = children.poll_exit() {
            seq.on_child_exit(svc, &how, ok, now);
        }
        if terminate() {
            seq.on_operator_stop(now);
        }
        seq.on_timer(now);
        // carry the actions out; one that fails ends the run with its reason (and what
        // that asks for is carried out in the next pass)
        for _ in 0..4 {
            actions.extend(seq.actions());
            if actions.is_empty() {
                break;
            }
            for a in actions.drain(..) {
                let r: Result<(), String> = match a {
                    Action::Command(mut c) => cmd
                        .publish(&mut c)
                        .and_then(|_| cmd.flush())
                        .map(|_| ())
                        .map_err(|e| format!("sending a command: {e}")),
                    Action::Event(mut e) => {
                        // flightctl's own detections: the recorder may be gone
                        let _ = ev.publish(&mut e);
                        let _ = ev.flush();
                        Ok(())
                    }
                    Action::Kill(s) => children
                        .kill(s)
                        .map_err(|e| format!("killing {}: {e:#}", s.name())),
                    Action::Restart(s) => children
                        .restart(s)
                        .map_err(|e| format!("restarting {}: {e:#}", s.name())),
                    Action::KillAll => {
                        children.kill_all();
                        Ok(())
                    }
                };
                if let Err(reason) = r {
                    seq.on_action_failed(reason);
                }
            }
        }
        // a countdown hold moves the liftoff: the ground link knows the armed one
        let (text, k) = seq.progress();
        let text = match (text, ground.liftoff_sample()) {
            ("pad" | "flight", Some(t0)) if k <= t0 => "pad",
            ("pad" | "flight", Some(_)) => "flight",
            (t, _) => t,
        };
        progress(text, k, seq.live());
        if seq.end().is_some() {
            break;
        }
    }
    // the last detection events of the producers, sent before they stopped
    let now = t0.elapsed().as_secs_f64();
    while let Ok(Some(e)) = evs.receive() {
        seq.on_event(&e.msg, now);
    }
    while let Some((svc, how, ok)) = children.poll_exit() {
        seq.on_child_exit(svc, &how, ok, now);
    }
    let (startup_s, mission_s, shutdown_s) = seq.timings();
    let startup_s = startup_s.map(|s| s + attach_s);
    Ok(SequenceReport {
        end: seq
            .end()
            .cloned()
            .unwrap_or(End::Failed("the sequence did not end".into())),
        started: seq.started(),
        fates: seq.fates(),
        log: seq.log().to_vec(),
        detections: seq.detections().clone(),
        startup_s,
        mission_s,
        shutdown_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Children of which one was SIGKILLed and one failed on the half-made port it left.
    struct Dead(Vec<(ServiceId, String, bool)>);

    impl Children for Dead {
        fn poll_exit(&mut self) -> Option<(ServiceId, String, bool)> {
            self.0.pop()
        }
        fn kill_all(&mut self) {}
        fn kill(&mut self, _: ServiceId) -> Result<()> {
            Ok(())
        }
        fn restart(&mut self, _: ServiceId) -> Result<()> {
            Ok(())
        }
    }

    /// What opening a port a dead process left half made gives.
    fn half_made(service: &str) -> BusError {
        BusError::Iceoryx {
            service: service.into(),
            what: "open publish-subscribe",
            detail: "PublishSubscribeOpenError(HangsInCreation)".into(),
        }
    }

    #[test]
    fn a_port_error_after_a_death_names_the_dead_service_first() {
        let mut kids = Dead(vec![
            (
                ServiceId::Navigation,
                "was killed by signal 9 (SIGKILL)".into(),
                false,
            ),
            (ServiceId::Sensor, "exited with code 1".into(), false),
        ]);
        let r: Result<(), String> = watched(&mut kids, "the heartbeat publishers", |_| {
            Err(half_made("health/heartbeat"))
        });
        let e = r.unwrap_err();
        assert!(e.starts_with("navigation was killed by signal 9"), "{e}");
        assert!(e.contains("sensor exited with code 1"), "{e}");
        assert!(e.contains("HangsInCreation"), "{e}");
    }

    /// flightctl's own port, created before any handshake (CI: the navigation SIGKILLed while
    /// it created `sequence/events` left it half made, and flightctl's open failed on it).
    #[test]
    fn a_failed_port_creation_after_a_death_names_the_dead_service_first() {
        let mut kids = Dead(vec![(
            ServiceId::Navigation,
            "was killed by signal 9 (SIGKILL)".into(),
            false,
        )]);
        let r: Result<(), String> = named_on_death(
            &mut kids,
            "the event publisher",
            Err(half_made("sequence/events")),
        );
        let e = r.unwrap_err();
        assert!(e.starts_with("navigation was killed by signal 9"), "{e}");
        assert!(e.contains("the event publisher"), "{e}");
    }

    #[test]
    fn a_port_error_with_every_service_alive_is_given_as_it_is() {
        let mut kids = Dead(Vec::new());
        let r: Result<(), String> = watched(&mut kids, "the heartbeat publishers", |_| {
            Err(BusError::Config("x".into()))
        });
        assert_eq!(
            r.unwrap_err(),
            "the heartbeat publishers: bus configuration: x"
        );
    }
}
