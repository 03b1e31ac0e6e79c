//! The alignment node loop, generic over the transport (iceoryx2 process or crossbeam
//! thread): the same [`AlignmentService`] logic as the plain loop.
//!
//! Subscribes `imu/samples`, `optical/azimuth`, `control/command`; publishes `align/state`
//! every pad sample, `align/handoff` once at the liftoff sample, and sequence events.
//! Liftoff goes by sample number (the sequencer arms it before the start), never by
//! arrival time; the accelerometers confirm it and the event records which came first.

use crate::checkpoint::AlignCheckpoint;
use crate::AlignmentService;
use padnav_bus::{wait_any, Bus, PubConfig, Publish, Receive, WakeSource};
use padnav_flight::FlightSoftware;
use padnav_messages::imu::LiftoffDetector;
use padnav_messages::seq::SeqVerdict;
use padnav_messages::status::{CommandKind, EventKind, ServiceId};
use padnav_messages::{
    AlignHandoff, AlignState, ImuSample, Message, OpticalAzimuth, SequenceEvent, Topic,
};
use padnav_plan::RunPlan;
use padnav_runtime::detect::{
    decoder_detections, faulty_pub, faulty_sub, Detections, FaultAccount, TopicWatch,
};
use padnav_runtime::restart::{Checkpoints, Resume};
use padnav_runtime::{
    data_pub, event_pub, handshake_timeout, hb, limits, sample_event, sub, Mode, NodeCtx, NodeError,
};

/// Liftoff source codes (`AlignHandoff::liftoff_source`).
pub const LIFTOFF_COMMANDED: u32 = 1;

/// What the alignment node did.
#[derive(Debug, Clone)]
pub struct AlignReport {
    pub handoff: Option<AlignHandoff>,
    pub liftoff_detected_sample: Option<u64>,
    pub last_sample: u64,
    /// What it injected (its directed receivers' and its publishers' faults) and detected.
    pub faults: FaultAccount,
}

/// What the alignment process is started with: the flight software's configuration and,
/// in a simulated chain, the world's test perturbation of the coarse result (the paper's
/// case: `[alignment] initial_error_arcsec`, applied through the service's named test
/// hook). Zero on a flight computer: [`AlignSetup::flight`].
#[derive(Debug, Clone, PartialEq)]
pub struct AlignSetup {
    pub flight: FlightSoftware,
    /// Roll, pitch, yaw added to what coarse alignment hands fine alignment (rad).
    pub coarse_perturbation_rad: [f64; 3],
}

impl AlignSetup {
    /// The flight software's configuration alone, no test perturbation.
    pub fn flight(flight: FlightSoftware) -> Self {
        AlignSetup {
            flight,
            coarse_perturbation_rad: [0.0; 3],
        }
    }
}

/// Run the alignment node to the end of the mission.
pub fn run<B: Bus>(
    bus: &B,
    setup: &AlignSetup,
    plan: &RunPlan,
    mode: Mode,
) -> Result<AlignReport, NodeError> {
    run_with(bus, setup, plan, mode, &Checkpoints::off())
}

/// [`run`] with checkpoints (a run that restarts the alignment), or resuming from one (the
/// restarted process).
pub fn run_with<B: Bus>(
    bus: &B,
    setup: &AlignSetup,
    plan: &RunPlan,
    mode: Mode,
    ckpts: &Checkpoints,
) -> Result<AlignReport, NodeError> {
    // the flight software's configuration alone; the simulated world's coarse-result
    // perturbation (the paper's case) enters through the service's named test hook
    let fs = &setup.flight;
    let mut svc =
        AlignmentService::new(fs).with_coarse_perturbation_for_test(setup.coarse_perturbation_rad);
    let resumed: Option<AlignCheckpoint> = ckpts.load()?;
    // a replacement without a checkpoint is cold; one with it resumes (below)
    let mut resume = if ckpts.resume {
        Resume::cold()
    } else {
        Resume::none()
    };
    if let Some(c) = &resumed {
        let bad = |e: String| NodeError::Logic(format!("alignment checkpoint: {e}"));
        let (snap, last) = c.snapshot().map_err(|e| bad(e.to_string()))?;
        svc.resume(&snap, &last, c.next_state_seq)
            .map_err(|e| bad(e.to_string()))?;
        resume = Resume::after(last.header.seq);
        tracing::info!(
            sample = last.header.seq,
            "alignment: resuming from its checkpoint"
        );
    }
    let hbp = NodeCtx::<B>::publishers_with_faults(bus, plan, ServiceId::Alignment)?;
    let n_state = Topic::AlignState.subscribers().len();
    let n_handoff = Topic::AlignHandoff.subscribers().len();
    let n_ev = Topic::SequenceEvents.subscribers().len();
    let me = ServiceId::Alignment;
    let state_cfg = PubConfig {
        first_seq: svc.next_state_seq(),
        ..data_pub(mode, Topic::AlignState)
    };
    let mut state_pub = faulty_pub::<B, AlignState>(bus, &state_cfg, plan)?;
    let mut handoff_pub =
        faulty_pub::<B, AlignHandoff>(bus, &event_pub(mode, Topic::AlignHandoff), plan)?;
    let mut ev =
        faulty_pub::<B, SequenceEvent>(bus, &event_pub(mode, Topic::SequenceEvents), plan)?;
    // a replacement catches up from the sensor's history
    let mut imu = faulty_sub::<B, ImuSample>(bus, &resume.imu_sub(), plan, me)?;
    let mut opt = faulty_sub::<B, OpticalAzimuth>(
        bus,
        &sub(Topic::OpticalAzimuth.publishers().len()),
        plan,
        me,
    )?;
    let mut ctx = NodeCtx::attach(bus, ServiceId::Alignment, mode, hbp)?;
    let t = handshake_timeout();
    if !resume.is_replacement() {
        // a replacement's subscribers announced themselves to the first process long ago
        // (padnav-bus: a restarted publisher skips the handshake); they are all there
        state_pub.wait_for_subscribers(n_state, t)?;
        handoff_pub.wait_for_subscribers(n_handoff, t)?;
        ev.wait_for_subscribers(n_ev, t)?;
    }
    ctx.set_state(hb::READY)?;
    // the countdown's T0 as armed by the sequencer; the scenario's schedule otherwise
    let mut liftoff = resumed
        .as_ref()
        .map_or(fs.pad_samples(), |c| c.liftoff_sample);
    if !resume.is_replacement() {
        // a replacement joins a running mission: the start was long ago
        ctx.wait_for_start()?;
    }
    for c in ctx.take_commands() {
        if c.kind == CommandKind::Liftoff as u32 {
            liftoff = c.arg;
        }
    }
    ctx.set_state(hb::RUNNING)?;
    let mut last = liftoff.saturating_add(fs.flight_samples());
    let dt = fs.dt_s();
    let mut det = Detections::new(me);
    let mut imu_watch = resume.imu_watch();
    let mut opt_watch = TopicWatch::new(Topic::OpticalAzimuth);
    if resume.is_replacement() {
        // a replacement joins the theodolite's stream under way
        opt_watch.seq = padnav_messages::seq::SeqMonitor::joining();
    }
    let mut report = AlignReport {
        handoff: None,
        liftoff_detected_sample: None,
        last_sample: 0,
        faults: FaultAccount::new(me, &det),
    };
    let mut detector = LiftoffDetector::new();
    let mut pending_optical: Option<OpticalAzimuth> = None;
    let mut pub_err: Option<padnav_bus::BusError> = None;
    let mut done = false;
    // the stream's end once announced: one more drain, then finish
    let mut ending = false;
    while !done {
        if ending {
            // the end is announced: drain without sleeping
        } else if mode == Mode::Realtime && report.handoff.is_some() {
            // in flight only the liftoff confirmation is left: drain on a period and leave
            // the sample instant to the navigation
            let srcs: [&dyn WakeSource; 2] = [&opt, ctx.commands()];
            let t =
                padnav_runtime::pacing::until_drain(padnav_runtime::pacing::SERVICE_DRAIN_PHASE);
            wait_any(&srcs, t)?;
            // and stop being signalled for every sample (its listener is dropped)
            imu.stop_listening();
        } else {
            let srcs: [&dyn WakeSource; 3] = [&imu, &opt, ctx.commands()];
            wait_any(&srcs, limits::LOOP_TIMEOUT)?;
        }
        if ending {
            // messages a delay or reorder still holds arrive now, in order
            imu.release_held();
            opt.release_held();
        }
        // samples first: the receive stamp is the hop's end, heartbeats and commands can wait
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
            if imu_watch.observe(&s, &mut det, &mut emit).is_none() {
                // corrupt, duplicate or late: counted; the logic below would ignore it too
                continue;
            }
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
                    Some(o) => {
                        if let SeqVerdict::New { .. } =
                            opt_watch.observe(&o.msg, &mut det, &mut emit)
                        {
                            pending_optical = Some(o.msg);
                        }
                    }
                    None => break,
                }
            }
            if report.handoff.is_none() {
                svc.set_imu_fault(imu_watch.freeze.frozen());
                let before = svc.counters();
                let st = svc.on_imu(&s);
                let after = svc.counters();
                decoder_detections(&before.imu, &after.imu, &s, &mut det, &mut emit);
                if after.stuck_detections > before.stuck_detections {
                    // value: the S axis (0 = x, 1 = y, 2 = z)
                    let axis = svc.stuck_axis().map_or(-1.0, |a| a.axis as f64);
                    tracing::warn!(sample = k, axis, "alignment: a gyro axis is stuck");
                    emit(det.note(
                        EventKind::StuckAxis,
                        Some(Topic::ImuSamples),
                        k,
                        s.header.t_sample_ns,
                        axis,
                    ));
                }
                if let Some(mut st) = st {
                    st.header.t_in_ns = r.t_recv_ns;
                    // the live status the heartbeats carry (`Heartbeat::status`)
                    ctx.status = [
                        st.err_filtered_rad[0].hypot(st.err_filtered_rad[1]),
                        st.vz_mps,
                    ];
                    state_pub.publish(&mut st)?;
                    if ckpts.due(k) && k < liftoff {
                        if let Some(last) = svc.last_imu() {
                            ckpts.save(&AlignCheckpoint::new(
                                &svc.snapshot(),
                                last,
                                svc.next_state_seq(),
                                liftoff,
                            ))?;
                        }
                    }
                }
                // by sample number; a lost liftoff sample hands off at the first one after
                if k >= liftoff {
                    let mut h = svc.handoff(LIFTOFF_COMMANDED);
                    h.header.t_in_ns = r.t_recv_ns;
                    handoff_pub.publish(&mut h)?;
                    handoff_pub.flush()?;
                    report.handoff = Some(h);
                    let mut e = sample_event(
                        EventKind::LiftoffCommanded,
                        ServiceId::Alignment,
                        k,
                        s.header.t_sample_ns,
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
                let mut e = sample_event(
                    EventKind::LiftoffDetected,
                    ServiceId::Alignment,
                    at,
                    s.header.t_sample_ns,
                );
                ev.publish(&mut e)?;
            }
            ctx.last_sample_seq = k;
            if let Some(e) = pub_err.take() {
                return Err(e.into());
            }
            if k >= last {
                done = true;
                break;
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
                "alignment: end of the IMU stream"
            );
        }
        state_pub.flush()?;
        ev.flush()?;
        ctx.tick()?;
        if let Some(t0) = ctx.take_countdown() {
            // a ground hold (None) or resume, applied while before the armed liftoff
            if report.handoff.is_none() {
                liftoff = t0.unwrap_or(u64::MAX / 2);
                last = liftoff.saturating_add(fs.flight_samples());
                tracing::info!(liftoff = ?t0, "alignment: countdown");
            }
        }
        let at = ctx.last_sample_seq;
        for c in ctx.take_commands() {
            if c.kind == CommandKind::GroundAzimuth as u32 && report.handoff.is_none() {
                // the ground's optical azimuth, taken like the theodolite's
                let mut o = OpticalAzimuth {
                    yaw_rad: c.values[0],
                    sigma_rad: c.values[1],
                    ..Default::default()
                };
                o.header.sample_seq = at;
                o.header.t_sample_ns = c.header.t_sample_ns;
                o.seal();
                svc.on_optical(&o);
                tracing::info!(
                    yaw_rad = o.yaw_rad,
                    sigma_rad = o.sigma_rad,
                    "alignment: ground azimuth"
                );
            }
        }
        for (i, on) in ctx.take_toggles() {
            let _ = imu.injector_mut().set_enabled(i, on)
                || opt.injector_mut().set_enabled(i, on)
                || state_pub.injector_mut().set_enabled(i, on)
                || handoff_pub.injector_mut().set_enabled(i, on)
                || ev.injector_mut().set_enabled(i, on);
        }
        if ctx.end_of_stream.is_some() {
            ending = true;
        }
        if ctx.stop_requested && !done {
            return Err(NodeError::Stopped);
        }
    }
    state_pub.release_held()?;
    handoff_pub.release_held()?;
    ev.release_held()?;
    state_pub.flush()?;
    handoff_pub.flush()?;
    ev.flush()?;
    report.last_sample = ctx.last_sample_seq;
    let mut faults = FaultAccount::new(me, &det);
    for inj in [
        imu.injector().report(),
        opt.injector().report(),
        state_pub.injector().report(),
        handoff_pub.injector().report(),
        ev.injector().report(),
    ] {
        faults.injected.extend(inj);
    }
    let c = svc.counters();
    faults.counts = vec![
        ("imu_accepted", c.imu.accepted),
        ("imu_missing", imu_watch.topic.seq.counters().missing),
        ("imu_corrupt", c.imu.corrupt),
        ("imu_nonfinite", c.imu.nonfinite),
        ("imu_implausible", c.imu.implausible),
        ("optical_accepted", c.optical_accepted),
        ("optical_rejected", c.optical_rejected),
        ("states_published", c.states_published),
        ("imu_replayed_after_restart", resume.replayed),
    ];
    report.faults = faults;
    ctx.wait_for_stop()?;
    // after the last beat
    report.faults.injected.extend(ctx.heartbeat_faults());
    Ok(report)
}
