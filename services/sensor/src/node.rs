//! The sensor node loop, generic over the transport: the same code runs as the
//! `padnav-sensor` process (iceoryx2) and as a thread of the in-process run (crossbeam).
//!
//! Publishes `imu/samples`, `optical/azimuth`, `sim/truth`, `gps/fix` and the end-of-run
//! event;
//! paces them in real time with absolute deadlines, or as fast as back-pressure allows.

use crate::file::FileSource;
use crate::{truth_message, SensorSim};
use padnav_bus::{clock::monotonic_ns, Bus, PubConfig, Publish};
use padnav_config::Scenario;
use padnav_messages::status::{EventKind, ServiceId};
use padnav_messages::{GpsFix, ImuSample, OpticalAzimuth, SequenceEvent, Topic, Truth};
use padnav_runtime::detect::faulty_pub;
use padnav_runtime::{
    data_pub, event_pub, handshake_timeout, hb, pacing, sample_event, Mode, NodeCtx, NodeError,
};

/// Fast mode: wake consumers once per this many samples (padnav-bus FAST_NOTIFY_EVERY).
const FAST_BATCH: u64 = padnav_bus::limits::FAST_NOTIFY_EVERY as u64;
/// Real-time mode: start the first deadline this long after the start command, so every
/// consumer has gone back to sleep.
const REALTIME_LEAD_NS: u64 = 50_000_000;

/// What the sensor node measured.
#[derive(Debug, Clone, Default)]
pub struct SensorReport {
    pub samples: u64,
    /// Real time only: wake-up lateness after each deadline (ns), one per sample.
    pub lateness_ns: Vec<u32>,
    pub deadline_misses: u64,
    /// What the injected faults did (the IMU model's and the publishers').
    pub injected: Vec<padnav_faults::FaultReport>,
}

fn batched(cfg: PubConfig, mode: Mode) -> PubConfig {
    // the node flushes every FAST_BATCH samples itself in fast mode
    match mode {
        Mode::Fast => PubConfig {
            notify_every: 0,
            ..cfg
        },
        Mode::Realtime => cfg,
    }
}

/// The samples' origin: the simulated world or a recording (`[sensor] source`).
enum Source {
    Sim(Box<SensorSim>),
    File(Box<FileSource>),
}

/// One sample of either source, as published.
struct SourceOutput {
    imu: ImuSample,
    optical: Option<OpticalAzimuth>,
    truth: Option<Truth>,
    gps: Option<GpsFix>,
}

impl Source {
    fn new(sc: &Scenario) -> Result<Source, NodeError> {
        let e = |e: crate::SensorError| NodeError::Logic(e.to_string());
        Ok(match sc.sensor.source {
            padnav_config::SourceKind::Sim => Source::Sim(Box::new(SensorSim::new(sc).map_err(e)?)),
            padnav_config::SourceKind::File => {
                let f = FileSource::open(sc).map_err(e)?;
                let s = f.summary();
                tracing::info!(
                    imu_rows = s.imu_rows,
                    optical_rows = s.optical_rows,
                    truth_rows = s.truth_rows,
                    gps_rows = s.gps_rows,
                    liftoff_sample = s.liftoff_sample,
                    "sensor: file source"
                );
                if let Some(g) = s.gaps.first() {
                    tracing::warn!(
                        gaps = s.gap_count,
                        missing = s.missing_samples,
                        first_line = g.line,
                        "sensor: the IMU file has gaps (their samples are not published)"
                    );
                }
                Source::File(Box::new(f))
            }
        })
    }
    fn dt_s(&self) -> f64 {
        match self {
            Source::Sim(s) => s.dt_s(),
            Source::File(f) => f.dt_s(),
        }
    }
    fn last_sample(&self) -> u64 {
        match self {
            Source::Sim(s) => s.last_sample(),
            Source::File(f) => f.last_sample(),
        }
    }
    /// The next sample, `None` after the last; an error when a recording no longer reads as
    /// it did at start.
    fn next_sample(&mut self) -> Result<Option<SourceOutput>, NodeError> {
        Ok(match self {
            Source::Sim(s) => s.next_sample().map(|o| SourceOutput {
                truth: Some(truth_message(
                    &o.truth,
                    o.imu.header.seq,
                    o.imu.header.t_sample_ns,
                )),
                imu: o.imu,
                optical: o.optical,
                gps: o.gps,
            }),
            Source::File(f) => f
                .next_sample()
                .map_err(|e| NodeError::Logic(e.to_string()))?
                .map(|o| SourceOutput {
                    imu: o.imu,
                    optical: o.optical,
                    truth: o.truth,
                    gps: o.gps,
                }),
        })
    }
    /// A countdown hold or resume: a recording cannot be held (refused).
    fn set_liftoff(&mut self, at: Option<u64>) -> bool {
        match self {
            Source::Sim(s) => s.set_liftoff(at),
            Source::File(_) => false,
        }
    }
    fn set_imu_fault(&mut self, index: usize, on: bool) -> bool {
        match self {
            Source::Sim(s) => s.set_imu_fault(index, on),
            Source::File(_) => false,
        }
    }
    fn imu_fault_report(&self) -> Vec<padnav_faults::FaultReport> {
        match self {
            Source::Sim(s) => s.imu_fault_report(),
            Source::File(_) => Vec::new(),
        }
    }
}

/// Run the source (the simulator or a recording) to its end.
pub fn run<B: Bus>(bus: &B, sc: &Scenario, mode: Mode) -> Result<SensorReport, NodeError> {
    let mut sim = Source::new(sc)?;
    let plan = &sc.run_plan();
    // publishers first (padnav-runtime start-up rule)
    let hbp = NodeCtx::<B>::publishers_with_faults(bus, plan, ServiceId::Sensor)?;
    let n_imu = Topic::ImuSamples.subscribers().len();
    let n_opt = Topic::OpticalAzimuth.subscribers().len();
    let n_truth = Topic::SimTruth.subscribers().len();
    let n_gps = Topic::GpsFix.subscribers().len();
    let n_ev = Topic::SequenceEvents.subscribers().len();
    let mut imu =
        faulty_pub::<B, ImuSample>(bus, &batched(data_pub(mode, Topic::ImuSamples), mode), plan)?;
    let mut opt = faulty_pub::<B, OpticalAzimuth>(
        bus,
        &batched(data_pub(mode, Topic::OpticalAzimuth), mode),
        plan,
    )?;
    let mut truth =
        faulty_pub::<B, Truth>(bus, &batched(data_pub(mode, Topic::SimTruth), mode), plan)?;
    let mut gps =
        faulty_pub::<B, GpsFix>(bus, &batched(data_pub(mode, Topic::GpsFix), mode), plan)?;
    let mut ev =
        faulty_pub::<B, SequenceEvent>(bus, &event_pub(mode, Topic::SequenceEvents), plan)?;
    let mut ctx = NodeCtx::attach(bus, ServiceId::Sensor, mode, hbp)?;
    let t = handshake_timeout();
    imu.wait_for_subscribers(n_imu, t)?;
    opt.wait_for_subscribers(n_opt, t)?;
    truth.wait_for_subscribers(n_truth, t)?;
    gps.wait_for_subscribers(n_gps, t)?;
    ev.wait_for_subscribers(n_ev, t)?;
    ctx.set_state(hb::READY)?;
    ctx.wait_for_start()?;
    ctx.set_state(hb::RUNNING)?;
    let dt_ns = (sim.dt_s() * 1e9).round() as u64;
    let mut report = SensorReport::default();
    let t0 = if mode == Mode::Realtime {
        if !pacing::reduce_timer_slack() {
            tracing::warn!("could not reduce the timer slack; wake-ups will be up to 50 µs late");
        }
        report.lateness_ns.reserve(sim.last_sample() as usize + 1);
        // on the run's grid (pacing): the sample instants are the multiples of the period
        pacing::next_on_grid_ns(
            monotonic_ns() + REALTIME_LEAD_NS,
            core::time::Duration::from_nanos(dt_ns),
            core::time::Duration::ZERO,
        )
    } else {
        0
    };
    let mut last = 0;
    let mut next_k = 0u64;
    // a recording's gaps leave holes in the seq streams, as dropped messages would
    let mut next_truth_k: Option<u64> = None;
    loop {
        if mode == Mode::Realtime {
            // compute each sample just before its instant, not right after publishing the
            // last one: a flight step (~30 µs at 1 kHz truth) started at the instant would
            // hold the core the woken navigation is often placed on (sensor → navigation
            // measured 80 µs at p50 against 26 µs for the pad's 0.5 µs step)
            let wake = (t0 + next_k * dt_ns).saturating_sub(pacing::SENSOR_COMPUTE_LEAD_NS);
            pacing::sleep_until_ns(wake)?;
        }
        let Some(out) = sim.next_sample()? else {
            break;
        };
        let k = out.imu.header.seq;
        next_k = k + 1;
        let mut s = out.imu;
        // everything computed before the deadline: after it, only publishing
        let mut tr = out.truth;
        if ctx.hold_due(k) {
            // a process fault is due: everything before k is out, nothing of k yet
            opt.flush()?;
            imu.flush()?;
            truth.flush()?;
            gps.flush()?;
            ctx.last_sample_seq = k.saturating_sub(1);
            let mut e = sample_event(EventKind::Held, ServiceId::Sensor, k, s.header.t_sample_ns);
            ev.publish(&mut e)?;
            ev.flush()?;
            tracing::info!(sample = k, "sensor: holding for flightctl");
            ctx.hold()?;
        }
        if mode == Mode::Realtime {
            let deadline = t0 + k * dt_ns;
            pacing::sleep_until_ns(deadline)?;
            let late = monotonic_ns().saturating_sub(deadline);
            if late > dt_ns {
                report.deadline_misses += 1;
            }
            report.lateness_ns.push(late.min(u32::MAX as u64) as u32);
            s.header.t_in_ns = deadline;
        }
        if let Some(mut o) = out.optical {
            opt.publish(&mut o)?;
        }
        if k > 0 && k > last + 1 {
            imu.skip_seq(k - last - 1);
        }
        imu.publish(&mut s)?;
        if let Some(tr) = tr.as_mut() {
            let kt = tr.header.sample_seq;
            if let Some(n) = next_truth_k.filter(|&n| kt > n) {
                truth.skip_seq(kt - n);
            }
            next_truth_k = Some(kt + 1);
            truth.publish(tr)?;
        }
        if let Some(mut g) = out.gps {
            gps.publish(&mut g)?;
        }
        last = k;
        if mode == Mode::Realtime || k % FAST_BATCH == 0 {
            opt.flush()?;
            imu.flush()?;
            truth.flush()?;
            gps.flush()?;
            ctx.last_sample_seq = k;
            ctx.tick()?;
            if ctx.stop_requested {
                return Err(NodeError::Stopped);
            }
            if let Some(t0) = ctx.take_countdown() {
                // a ground hold or resume (real time, before liftoff): the pad phase goes on
                let ok = sim.set_liftoff(t0);
                tracing::info!(liftoff = ?t0, applied = ok, sample = k, "sensor: countdown");
            }
            // the sensor acts on no other command (Start came before the loop)
            ctx.take_commands().for_each(drop);
            for (i, on) in ctx.take_toggles() {
                // each fault lives in one place: the IMU model or one of the publishers
                let _ = sim.set_imu_fault(i, on)
                    || imu.injector_mut().set_enabled(i, on)
                    || opt.injector_mut().set_enabled(i, on)
                    || truth.injector_mut().set_enabled(i, on)
                    || gps.injector_mut().set_enabled(i, on)
                    || ev.injector_mut().set_enabled(i, on);
            }
        }
    }
    // held messages (delay, reorder) leave before the end of the stream
    opt.release_held()?;
    imu.release_held()?;
    truth.release_held()?;
    gps.release_held()?;
    opt.flush()?;
    imu.flush()?;
    truth.flush()?;
    gps.flush()?;
    report.samples = last + 1;
    let mut e = sample_event(
        EventKind::EndOfRun,
        ServiceId::Sensor,
        last,
        (last * dt_ns) as i64,
    );
    ev.publish(&mut e)?;
    ev.release_held()?;
    ev.flush()?;
    ctx.last_sample_seq = last;
    report.injected = sim.imu_fault_report();
    report.injected.extend(imu.injector().report());
    report.injected.extend(opt.injector().report());
    report.injected.extend(truth.injector().report());
    report.injected.extend(gps.injector().report());
    report.injected.extend(ev.injector().report());
    ctx.wait_for_stop()?;
    // after the last beat
    report.injected.extend(ctx.heartbeat_faults());
    report.injected.sort_by_key(|r| r.index);
    Ok(report)
}
