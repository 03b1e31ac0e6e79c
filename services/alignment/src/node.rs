//! The alignment node loop, generic over the transport (iceoryx2 process or crossbeam
//! thread): the same [`AlignmentService`] logic as the plain loop.
//!
//! Subscribes `imu/samples`, `optical/azimuth`, `control/command`; publishes `align/state`
//! every pad sample, `align/handoff` once at the liftoff sample, and sequence events.
//! Liftoff goes by sample number (the sequencer arms it before the start), never by
//! arrival time; the accelerometers confirm it and the event records which came first.

use crate::AlignmentService;
use padnav_bus::{wait_any, Bus, Publish, Receive, WakeSource};
use padnav_config::Scenario;
use padnav_messages::imu::LiftoffDetector;
use padnav_messages::status::{CommandKind, EventKind, ServiceId};
use padnav_messages::{AlignHandoff, AlignState, ImuSample, OpticalAzimuth, SequenceEvent, Topic};
use padnav_runtime::{
    data_pub, event, event_pub, handshake_timeout, hb, limits, sub, topology, Mode, NodeCtx,
    NodeError,
};

/// Liftoff source codes (`AlignHandoff::liftoff_source`).
pub const LIFTOFF_COMMANDED: u32 = 1;

/// What the alignment node did.
#[derive(Debug, Clone, Default)]
pub struct AlignReport {
    pub handoff: Option<AlignHandoff>,
    pub liftoff_detected_sample: Option<u64>,
    pub last_sample: u64,
}

/// Run the alignment node to the end of the scenario.
pub fn run<B: Bus>(bus: &B, sc: &Scenario, mode: Mode) -> Result<AlignReport, NodeError> {
    let mut svc = AlignmentService::new(sc);
    let hbp = NodeCtx::<B>::publishers(bus)?;
    let n_state = topology::subscribers(Topic::AlignState);
    let n_handoff = topology::subscribers(Topic::AlignHandoff);
    let n_ev = topology::subscribers(Topic::SequenceEvents);
    let mut state_pub = bus.publisher::<AlignState>(&data_pub(mode, Topic::AlignState))?;
    let mut handoff_pub = bus.publisher::<AlignHandoff>(&event_pub(mode, Topic::AlignHandoff))?;
    let mut ev = bus.publisher::<SequenceEvent>(&event_pub(mode, Topic::SequenceEvents))?;
    let mut imu = bus.subscriber::<ImuSample>(&sub(topology::publishers(Topic::ImuSamples)))?;
    let mut opt =
        bus.subscriber::<OpticalAzimuth>(&sub(topology::publishers(Topic::OpticalAzimuth)))?;
    let mut ctx = NodeCtx::attach(bus, ServiceId::Alignment, mode, hbp)?;
    let t = handshake_timeout();
    state_pub.wait_for_subscribers(n_state, t)?;
    handoff_pub.wait_for_subscribers(n_handoff, t)?;
    ev.wait_for_subscribers(n_ev, t)?;
    ctx.set_state(hb::READY)?;
    ctx.wait_for_start()?;
    // the countdown's T0 as armed by the sequencer; the scenario's schedule otherwise
    let mut liftoff = sc.pad_samples();
    for c in ctx.take_commands() {
        if c.kind == CommandKind::Liftoff as u32 {
            liftoff = c.arg;
        }
    }
    ctx.set_state(hb::RUNNING)?;
    let last = sc.pad_samples() + sc.flight_samples();
    let dt = sc.dt_s();
    let mut report = AlignReport::default();
    let mut detector = LiftoffDetector::new();
    let mut pending_optical: Option<OpticalAzimuth> = None;
    let mut done = false;
    while !done {
        if mode == Mode::Realtime && report.handoff.is_some() {
            // in flight only the liftoff confirmation is left: drain on a period and leave
            // the sample instant to the navigation
            let srcs: [&dyn WakeSource; 2] = [&opt, ctx.commands()];
            wait_any(&srcs, limits::PASSIVE_DRAIN_PERIOD)?;
            padnav_runtime::clear_wakes(&[&imu])?;
        } else {
            let srcs: [&dyn WakeSource; 3] = [&imu, &opt, ctx.commands()];
            wait_any(&srcs, limits::LOOP_TIMEOUT)?;
        }
        // samples first: the receive stamp is the hop's end, heartbeats and commands can wait
        while let Some(r) = imu.receive()? {
            let s = r.msg;
            let k = s.header.seq;
            // an optical measurement published before this sample is visible now: apply
            // every one up to this sample first, exactly as the plain loop orders them
            loop {
                if let Some(o) = pending_optical {
                    if o.header.sample_seq > k {
                        break;
                    }
                    svc.on_optical(&o);
                    pending_optical = None;
                }
                match opt.receive()? {
                    Some(o) => pending_optical = Some(o.msg),
                    None => break,
                }
            }
            if report.handoff.is_none() {
                if let Some(mut st) = svc.on_imu(&s) {
                    st.header.t_in_ns = r.t_recv_ns;
                    state_pub.publish(&mut st)?;
                }
                if k == liftoff {
                    let mut h = svc.handoff(LIFTOFF_COMMANDED);
                    h.header.t_in_ns = r.t_recv_ns;
                    handoff_pub.publish(&mut h)?;
                    handoff_pub.flush()?;
                    report.handoff = Some(h);
                    let mut e = event(
                        EventKind::LiftoffCommanded,
                        ServiceId::Alignment,
                        k,
                        s.header.t_sample_ns,
                        k as f64,
                    );
                    ev.publish(&mut e)?;
                }
            }
            if let Some(at) = detector.push(&s, dt) {
                report.liftoff_detected_sample = Some(at);
                let first = if report.handoff.is_some() {
                    "the command came first"
                } else {
                    "the accelerometers came first"
                };
                tracing::info!(
                    sample = at,
                    "liftoff confirmed by the accelerometers; {first}"
                );
                let mut e = event(
                    EventKind::LiftoffDetected,
                    ServiceId::Alignment,
                    at,
                    s.header.t_sample_ns,
                    at as f64,
                );
                ev.publish(&mut e)?;
            }
            ctx.last_sample_seq = k;
            if k >= last {
                done = true;
                break;
            }
        }
        state_pub.flush()?;
        ev.flush()?;
        ctx.tick()?;
        if ctx.stop_requested && !done {
            return Err(NodeError::Stopped);
        }
    }
    report.last_sample = ctx.last_sample_seq;
    ctx.wait_for_stop()?;
    Ok(report)
}
