//! The navigation node loop, generic over the transport (iceoryx2 process or crossbeam
//! thread): the same [`NavigationService`] logic as the plain loop.
//!
//! Subscribes `imu/samples`, `align/handoff`, `control/command`; publishes `nav/state`
//! for every integrated sample and the liftoff-detected event. Samples published before
//! the handoff arrives wait in the service's history ring, so the handoff may arrive late.

use crate::checkpoint::NavCheckpoint;
use crate::{NavPhase, NavigationService};
use padnav_bus::{wait_any, Bus, BusError, PubConfig, Publish, Receive, WakeSource};
use padnav_flight::FlightSoftware;
use padnav_messages::imu::LiftoffDetector;
use padnav_messages::status::{EventKind, ServiceId};
use padnav_messages::{AlignHandoff, ImuSample, NavState, SequenceEvent, Topic};
use padnav_plan::RunPlan;
use padnav_runtime::detect::{faulty_pub, faulty_sub, Detections, FaultAccount, TopicWatch};
use padnav_runtime::restart::{Checkpoints, Resume};
use padnav_runtime::{
    data_pub, event_pub, handshake_timeout, hb, limits, sample_event, sub, Mode, NodeCtx, NodeError,
};

/// What the navigation node did.
#[derive(Debug, Clone, Default)]
pub struct NavReport {
    pub first_integrated: Option<u64>,
    pub last_integrated: u64,
    pub liftoff_detected_sample: Option<u64>,
    /// The last state published (stamps included).
    pub last_state: Option<NavState>,
    /// What it injected (its directed receivers' and its publishers' faults) and detected.
    pub faults: Option<FaultAccount>,
}

/// Real time: the IMU listener is created this many samples (1 s) before the scheduled
/// liftoff, well over the 19 ms its creation took at worst (measured).
const LISTEN_LEAD_SAMPLES: u64 = 100;

/// Run the navigation node to the end of the mission: built from the flight software's
/// configuration, its ports from the run's plan (faults, restarts).
pub fn run<B: Bus>(
    bus: &B,
    fs: &FlightSoftware,
    plan: &RunPlan,
    mode: Mode,
) -> Result<NavReport, NodeError> {
    run_with(bus, fs, plan, mode, &Checkpoints::off())
}

/// [`run`] with checkpoints (a scenario that restarts the navigation), or resuming from one
/// (the restarted process): it catches up from the sensor's `imu/samples` history; a gap
/// longer than that history is bridged by the cumulative counts in one step and flagged
/// DEGRADED with its length.
pub fn run_with<B: Bus>(
    bus: &B,
    fs: &FlightSoftware,
    plan: &RunPlan,
    mode: Mode,
    ckpts: &Checkpoints,
) -> Result<NavReport, NodeError> {
    let mut svc = NavigationService::new(fs);
    let resumed: Option<NavCheckpoint> = ckpts.load()?;
    // a replacement without a checkpoint is cold; one with it resumes (below)
    let mut resume = if ckpts.resume {
        Resume::cold()
    } else {
        Resume::none()
    };
    if let Some(c) = &resumed {
        let snap = c
            .snapshot()
            .map_err(|e| NodeError::Logic(format!("navigation checkpoint: {e}")))?;
        svc.resume(&snap);
        resume = Resume::after(snap.last_sample.header.seq);
        tracing::info!(
            sample = snap.last_sample.header.seq,
            "navigation: resuming from its checkpoint"
        );
    }
    let hbp = NodeCtx::<B>::publishers_with_faults(bus, plan, ServiceId::Navigation)?;
    let n_nav = Topic::NavState.subscribers().len();
    let n_ev = Topic::SequenceEvents.subscribers().len();
    let me = ServiceId::Navigation;
    let nav_cfg = PubConfig {
        first_seq: resumed.as_ref().map_or(0, |c| c.next_out_seq),
        ..data_pub(mode, Topic::NavState)
    };
    let mut nav_pub = faulty_pub::<B, NavState>(bus, &nav_cfg, plan)?;
    let mut ev =
        faulty_pub::<B, SequenceEvent>(bus, &event_pub(mode, Topic::SequenceEvents), plan)?;
    // a replacement catches up from the sensor's history
    let mut imu = faulty_sub::<B, ImuSample>(bus, &resume.imu_sub(), plan, me)?;
    let mut handoff =
        faulty_sub::<B, AlignHandoff>(bus, &sub(Topic::AlignHandoff.publishers().len()), plan, me)?;
    let mut ctx = NodeCtx::attach(bus, ServiceId::Navigation, mode, hbp)?;
    let t = handshake_timeout();
    if !resume.is_replacement() {
        // a replacement's subscribers announced themselves to the first process long ago
        nav_pub.wait_for_subscribers(n_nav, t)?;
        ev.wait_for_subscribers(n_ev, t)?;
    }
    ctx.set_state(hb::READY)?;
    if !resume.is_replacement() {
        // a replacement joins a running mission: the start was long ago
        ctx.wait_for_start()?;
    }
    ctx.set_state(hb::RUNNING)?;
    // the countdown's T0 (a ground hold moves it, below) and the last sample after it
    let mut liftoff = fs.pad_samples();
    let mut last = liftoff + fs.flight_samples();
    let dt = fs.dt_s();
    let mut detector = LiftoffDetector::new();
    let mut report = NavReport::default();
    let mut pub_err: Option<BusError> = None;
    let mut last_state: Option<NavState> = None;
    let mut det = Detections::new(me);
    let mut imu_watch = resume.imu_watch();
    let mut handoff_watch = TopicWatch::new(Topic::AlignHandoff);
    let mut done = false;
    let mut waiting_logged = false;
    let mut ending = false;
    let mut degraded = false;
    let mut seen_counters = svc.counters();
    while !done {
        if ending {
            // the end is announced: drain without sleeping
            imu.release_held();
            handoff.release_held();
        } else if mode == Mode::Realtime && svc.phase() == NavPhase::AwaitingHandoff {
            // on the pad the samples only fill the history ring: drain them on a period and
            // leave the sample instant to the alignment; the handoff still wakes at once
            let srcs: [&dyn WakeSource; 2] = [&handoff, ctx.commands()];
            let t =
                padnav_runtime::pacing::until_drain(padnav_runtime::pacing::SERVICE_DRAIN_PHASE);
            wait_any(&srcs, t)?;
            // not signalled for every pad sample (no listener) until shortly before the
            // liftoff: creating the listener takes 1–19 ms (measured at the first flight
            // sample: sensor → navigation up to 42 ms, three deadline misses), so it is made
            // while the samples only fill the ring, and its wake-ups are consumed here
            if ctx.last_sample_seq + LISTEN_LEAD_SAMPLES >= liftoff {
                imu.start_listening()?;
                imu.clear_wake()?;
            } else {
                imu.stop_listening();
            }
        } else {
            // in flight each sample wakes the navigation at once (samples that came while
            // not listening are seen by has_data before any sleep)
            imu.start_listening()?;
            let srcs: [&dyn WakeSource; 3] = [&imu, &handoff, ctx.commands()];
            wait_any(&srcs, limits::LOOP_TIMEOUT)?;
        }
        // samples first: the receive stamp is the hop's end, heartbeats and commands can wait
        while let Some(h) = handoff.receive()? {
            let mut emit = |mut e: SequenceEvent| {
                if let Err(err) = ev.publish(&mut e) {
                    pub_err.get_or_insert(err);
                }
            };
            handoff_watch.observe(&h.msg, &mut det, &mut emit);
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
            if resume.replayed(s.header.seq) {
                continue;
            }
            let mut emit = |mut e: SequenceEvent| {
                if let Err(err) = ev.publish(&mut e) {
                    pub_err.get_or_insert(err);
                }
            };
            if let Some(gap) = resume.first_gap(s.header.seq) {
                if gap > 0 {
                    // the sensor's history did not reach back to the checkpoint: the motion
                    // of `gap` intervals goes in as one step (no angle or velocity lost,
                    // its time resolution is)
                    svc.flag_degraded();
                    degraded = true;
                    tracing::warn!(
                        sample = s.header.seq,
                        gap,
                        "navigation DEGRADED: restart gap longer than the sensor's history"
                    );
                    emit(det.note(
                        EventKind::Degraded,
                        None,
                        s.header.seq,
                        s.header.t_sample_ns,
                        gap as f64,
                    ));
                }
            }
            // the sample's one CRC check: the service and the liftoff detector take it
            let Some(ok) = imu_watch.observe(&s, &mut det, &mut emit) else {
                continue;
            };
            svc.on_intact_imu(ok, &mut |n| {
                let mut m = *n;
                m.header.t_in_ns = r.t_recv_ns;
                if let Err(e) = nav_pub.publish(&mut m) {
                    pub_err.get_or_insert(e);
                }
                last_state = Some(m);
            });
            // the counters' growth since the last look (this sample, or a handoff's
            // catch-up of buffered samples)
            let after = svc.counters();
            let before = core::mem::replace(&mut seen_counters, after);
            let (k, t_ns) = (s.header.seq, s.header.t_sample_ns);
            for _ in before.implausible..after.implausible {
                let mut e = det.note(
                    EventKind::Implausible,
                    Some(Topic::ImuSamples),
                    k,
                    t_ns,
                    k as f64,
                );
                ev.publish(&mut e)?;
            }
            if svc.degraded() && !degraded {
                degraded = true;
                let lost = after.lost_at_handoff + after.rereferenced;
                tracing::warn!(sample = k, lost, "navigation DEGRADED");
                let mut e = det.note(EventKind::Degraded, None, k, t_ns, lost as f64);
                ev.publish(&mut e)?;
            }
            if let Some(e) = pub_err.take() {
                return Err(e.into());
            }
            if let Some(at) = detector.push_intact(ok, dt) {
                report.liftoff_detected_sample = Some(at);
                let mut e = sample_event(
                    EventKind::LiftoffDetected,
                    ServiceId::Navigation,
                    at,
                    s.header.t_sample_ns,
                );
                ev.publish(&mut e)?;
            }
            ctx.last_sample_seq = s.header.seq;
            if let Some(m) = last_state.as_ref() {
                // the live status the heartbeats carry (`Heartbeat::status`)
                let v = m.v_ned_mps;
                ctx.status = [m.h_m, (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()];
            }
            if ckpts.due(s.header.seq) {
                if let Some(snap) = svc.snapshot() {
                    ckpts.save(&NavCheckpoint::new(&snap))?;
                }
            }
            if s.header.seq >= last {
                if svc.phase() != NavPhase::AwaitingHandoff {
                    done = true;
                    break;
                }
                // every sample is here before the handoff (an alignment running behind in
                // fast mode, or a late handoff): they wait in the history ring, and the end
                // comes with the handoff or with the end of the stream, which flightctl
                // announces once the alignment has ended
                if !waiting_logged {
                    waiting_logged = true;
                    tracing::info!(
                        sample = s.header.seq,
                        "navigation: every sample received before the handoff; waiting for it"
                    );
                }
            }
        }
        if let Some(e) = pub_err.take() {
            return Err(e.into());
        }
        if ending && !done {
            done = true;
            let end = ctx.end_of_stream.unwrap_or(last);
            let mut emit = |mut e: SequenceEvent| {
                if let Err(err) = ev.publish(&mut e) {
                    pub_err.get_or_insert(err);
                }
            };
            imu_watch.topic.finish(end, &mut det, &mut emit);
            tracing::info!(
                last = ctx.last_sample_seq,
                end,
                "navigation: end of the IMU stream"
            );
        }
        nav_pub.flush()?;
        ev.flush()?;
        ctx.tick()?;
        if let Some(t0) = ctx.take_countdown() {
            // a ground hold (None) or resume before liftoff: the end moves with the liftoff
            if svc.phase() == NavPhase::AwaitingHandoff {
                liftoff = t0.unwrap_or(u64::MAX / 2);
                last = liftoff.saturating_add(fs.flight_samples());
                tracing::info!(liftoff = ?t0, "navigation: countdown");
            }
        }
        // the navigation acts on no other command
        ctx.take_commands().for_each(drop);
        for (i, on) in ctx.take_toggles() {
            let _ = imu.injector_mut().set_enabled(i, on)
                || handoff.injector_mut().set_enabled(i, on)
                || nav_pub.injector_mut().set_enabled(i, on)
                || ev.injector_mut().set_enabled(i, on);
        }
        if ctx.end_of_stream.is_some() {
            ending = true;
        }
        if ctx.stop_requested && !done {
            return Err(NodeError::Stopped);
        }
    }
    nav_pub.release_held()?;
    ev.release_held()?;
    nav_pub.flush()?;
    ev.flush()?;
    report.first_integrated = svc.first_integrated_seq();
    report.last_state = last_state;
    report.last_integrated = ctx.last_sample_seq;
    let mut faults = FaultAccount::new(me, &det);
    for inj in [
        imu.injector().report(),
        handoff.injector().report(),
        nav_pub.injector().report(),
        ev.injector().report(),
    ] {
        faults.injected.extend(inj);
    }
    let c = svc.counters();
    faults.counts = vec![
        ("imu_missing", imu_watch.topic.seq.counters().missing),
        ("integrated", c.integrated),
        ("missing_in_flight", c.missing),
        ("corrupt", c.corrupt),
        ("nonfinite", c.nonfinite),
        ("implausible", c.implausible),
        ("rereferenced", c.rereferenced),
        ("lost_at_handoff", c.lost_at_handoff),
        ("handoffs_rejected", c.handoffs_rejected),
        ("degraded", u64::from(svc.degraded())),
        ("imu_replayed_after_restart", resume.replayed),
    ];
    ctx.wait_for_stop()?;
    // after the last beat
    faults.injected.extend(ctx.heartbeat_faults());
    report.faults = Some(faults);
    Ok(report)
}
