//! The navigation node loop, generic over the transport (iceoryx2 process or crossbeam
//! thread): the same [`NavigationService`] logic as the plain loop.
//!
//! Subscribes `imu/samples`, `align/handoff`, `control/command`; publishes `nav/state`
//! for every integrated sample and the liftoff-detected event. Samples published before
//! the handoff arrives wait in the service's history ring, so the handoff may arrive late.

use crate::{NavPhase, NavigationService};
use padnav_bus::{wait_any, Bus, BusError, Publish, Receive, WakeSource};
use padnav_config::Scenario;
use padnav_messages::imu::LiftoffDetector;
use padnav_messages::status::{EventKind, ServiceId};
use padnav_messages::{AlignHandoff, ImuSample, NavState, SequenceEvent, Topic};
use padnav_runtime::{
    data_pub, event, event_pub, handshake_timeout, hb, limits, sub, topology, Mode, NodeCtx,
    NodeError,
};

/// What the navigation node did.
#[derive(Debug, Clone, Default)]
pub struct NavReport {
    pub first_integrated: Option<u64>,
    pub last_integrated: u64,
    pub liftoff_detected_sample: Option<u64>,
    /// The last state published (stamps included).
    pub last_state: Option<NavState>,
}

/// Run the navigation node to the end of the scenario.
pub fn run<B: Bus>(bus: &B, sc: &Scenario, mode: Mode) -> Result<NavReport, NodeError> {
    let mut svc = NavigationService::new(sc);
    let hbp = NodeCtx::<B>::publishers(bus)?;
    let n_nav = topology::subscribers(Topic::NavState);
    let n_ev = topology::subscribers(Topic::SequenceEvents);
    let mut nav_pub = bus.publisher::<NavState>(&data_pub(mode, Topic::NavState))?;
    let mut ev = bus.publisher::<SequenceEvent>(&event_pub(mode, Topic::SequenceEvents))?;
    let mut imu = bus.subscriber::<ImuSample>(&sub(topology::publishers(Topic::ImuSamples)))?;
    let mut handoff =
        bus.subscriber::<AlignHandoff>(&sub(topology::publishers(Topic::AlignHandoff)))?;
    let mut ctx = NodeCtx::attach(bus, ServiceId::Navigation, mode, hbp)?;
    let t = handshake_timeout();
    nav_pub.wait_for_subscribers(n_nav, t)?;
    ev.wait_for_subscribers(n_ev, t)?;
    ctx.set_state(hb::READY)?;
    ctx.wait_for_start()?;
    ctx.set_state(hb::RUNNING)?;
    let last = sc.pad_samples() + sc.flight_samples();
    let dt = sc.dt_s();
    let mut detector = LiftoffDetector::new();
    let mut report = NavReport::default();
    let mut pub_err: Option<BusError> = None;
    let mut last_state: Option<NavState> = None;
    let mut done = false;
    while !done {
        if mode == Mode::Realtime && svc.phase() == NavPhase::AwaitingHandoff {
            // on the pad the samples only fill the history ring: drain them on a period and
            // leave the sample instant to the alignment; the handoff still wakes at once
            let srcs: [&dyn WakeSource; 2] = [&handoff, ctx.commands()];
            wait_any(&srcs, limits::PASSIVE_DRAIN_PERIOD)?;
            padnav_runtime::clear_wakes(&[&imu])?;
        } else {
            let srcs: [&dyn WakeSource; 3] = [&imu, &handoff, ctx.commands()];
            wait_any(&srcs, limits::LOOP_TIMEOUT)?;
        }
        // samples first: the receive stamp is the hop's end, heartbeats and commands can wait
        while let Some(h) = handoff.receive()? {
            let t_in_ns = h.t_recv_ns;
            let r = svc.on_handoff(&h.msg, &mut |s| {
                let mut m = *s;
                m.header.t_in_ns = t_in_ns;
                if let Err(e) = nav_pub.publish(&mut m) {
                    pub_err.get_or_insert(e);
                }
                last_state = Some(m);
            });
            match r {
                Ok(rep) => tracing::info!(?rep, "navigation initialized from the handoff"),
                Err(e) => tracing::error!("{e}"),
            }
        }
        while let Some(r) = imu.receive()? {
            let s = r.msg;
            svc.on_imu(&s, &mut |n| {
                let mut m = *n;
                m.header.t_in_ns = r.t_recv_ns;
                if let Err(e) = nav_pub.publish(&mut m) {
                    pub_err.get_or_insert(e);
                }
                last_state = Some(m);
            });
            if let Some(e) = pub_err.take() {
                return Err(e.into());
            }
            if let Some(at) = detector.push(&s, dt) {
                report.liftoff_detected_sample = Some(at);
                let mut e = event(
                    EventKind::LiftoffDetected,
                    ServiceId::Navigation,
                    at,
                    s.header.t_sample_ns,
                    at as f64,
                );
                ev.publish(&mut e)?;
            }
            ctx.last_sample_seq = s.header.seq;
            if s.header.seq >= last {
                done = true;
                break;
            }
        }
        if let Some(e) = pub_err.take() {
            return Err(e.into());
        }
        nav_pub.flush()?;
        ev.flush()?;
        ctx.tick()?;
        if ctx.stop_requested && !done {
            return Err(NodeError::Stopped);
        }
    }
    report.first_integrated = svc.first_integrated_seq();
    report.last_state = last_state;
    report.last_integrated = ctx.last_sample_seq;
    ctx.wait_for_stop()?;
    Ok(report)
}
