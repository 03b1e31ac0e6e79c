//! The telemetry node loop, generic over the transport and the recording sink: subscribes
//! to every topic, records every sample with its receive time, accounts for every seq.

use crate::accounting::Accounting;
use crate::downlink::Downlink;
use crate::latency::{LatencyStats, LatencySummary};
use crate::record::{RecordError, Recorder};
use padnav_bus::{wait_any, Bus, Receive, SubConfig, WakeSource};
use padnav_messages::status::ServiceId;
use padnav_messages::{
    AlignHandoff, AlignState, GpsFix, Heartbeat, ImuSample, Message, NavState, OpticalAzimuth,
    RunIdentity, SequenceEvent, TelecommandAck, TimeCorrelation, Topic, Truth,
};
use padnav_runtime::{hb, limits, sub, Mode, NodeCtx, NodeError};
use std::io::Write;

/// What the telemetry node recorded.
#[derive(Debug, Clone)]
pub struct TelemetryReport {
    pub records: u64,
    pub accounting: Accounting,
    /// Latency and jitter of the run (see [`crate::latency`]).
    pub latency: LatencySummary,
    /// CCSDS packets sent and send errors of the downlink.
    pub packets_sent: u64,
    pub send_errors: u64,
}

fn rec_err(e: RecordError) -> NodeError {
    NodeError::Logic(format!("recording: {e}"))
}

/// No per-message work beyond recording.
fn ignore<M>(_: &M, _: u64) {}

fn drain<M: Message, S: Receive<M>, W: Write>(
    s: &mut S,
    rec: &mut Recorder<W>,
    acc: &mut Accounting,
    down: &mut Option<Downlink>,
    mut on: impl FnMut(&M, u64),
) -> Result<usize, NodeError> {
    let mut n = 0;
    while let Some(r) = s.receive()? {
        on(&r.msg, r.t_recv_ns);
        rec.write(&r.msg, r.t_recv_ns).map_err(rec_err)?;
        if let Some(d) = down.as_mut() {
            d.send(&r.msg);
        }
        acc.push(&r.msg);
        n += 1;
    }
    Ok(n)
}

/// Run until a Stop command, then drain everything once more and return. `downlink`: the
/// CCSDS space-packet sender, if the scenario enables it.
pub fn run<B: Bus, W: Write>(
    bus: &B,
    mode: Mode,
    period_ns: u64,
    sink: W,
    downlink: Option<Downlink>,
) -> Result<(TelemetryReport, W), NodeError> {
    run_with(bus, mode, period_ns, sink, downlink, false)
}

/// [`run`]; `joining` for a recorder restarted after a kill: it does not wait for the
/// start (the mission runs) and takes the sensor's IMU history.
pub fn run_with<B: Bus, W: Write>(
    bus: &B,
    mode: Mode,
    period_ns: u64,
    sink: W,
    mut downlink: Option<Downlink>,
    joining: bool,
) -> Result<(TelemetryReport, W), NodeError> {
    let hbp = NodeCtx::<B>::publishers(bus)?;
    // real time: every data topic is drained on a period (below), never slept on, so its
    // subscription has no listener and the publishers' notifications skip telemetry (one
    // `sendto(2)` less per sample in the sensor, ahead of or behind navigation's wake-up)
    let p = |t: Topic| SubConfig {
        listen: mode != Mode::Realtime,
        ..sub(t.publishers().len())
    };
    let imu_cfg = if joining {
        // a restarted recorder takes the sensor's IMU history: the gap it left is refilled
        // as far as the history reaches
        SubConfig {
            listen: mode != Mode::Realtime,
            ..padnav_runtime::restart::catchup_sub()
        }
    } else {
        p(Topic::ImuSamples)
    };
    let mut imu = bus.subscriber::<ImuSample>(&imu_cfg)?;
    let mut opt = bus.subscriber::<OpticalAzimuth>(&p(Topic::OpticalAzimuth))?;
    let mut truth = bus.subscriber::<Truth>(&p(Topic::SimTruth))?;
    let mut gps = bus.subscriber::<GpsFix>(&p(Topic::GpsFix))?;
    let mut ast = bus.subscriber::<AlignState>(&p(Topic::AlignState))?;
    let mut aho = bus.subscriber::<AlignHandoff>(&p(Topic::AlignHandoff))?;
    let mut nav = bus.subscriber::<NavState>(&p(Topic::NavState))?;
    let mut hbs = bus.subscriber::<Heartbeat>(&p(Topic::HealthHeartbeat))?;
    let mut evs = bus.subscriber::<SequenceEvent>(&p(Topic::SequenceEvents))?;
    // the ground segment's messages, from flightctl's ground link
    let mut acks = bus.subscriber::<TelecommandAck>(&p(Topic::UplinkTelecommand))?;
    let mut ident = bus.subscriber::<RunIdentity>(&p(Topic::RunIdentity))?;
    let mut corr = bus.subscriber::<TimeCorrelation>(&p(Topic::TimeCorrelation))?;
    let mut ctx = NodeCtx::attach(bus, ServiceId::Telemetry, mode, hbp)?;
    // the record holds every command, to any service (holds and resumes of the sensor too)
    ctx.keep_all_commands();
    let mut rec = Recorder::new(sink).map_err(rec_err)?;
    let mut acc = Accounting::new();
    let mut lat = LatencyStats::new(period_ns, mode == Mode::Realtime);
    ctx.set_state(hb::READY)?;
    // a restarted recorder joins a mission that started long ago
    let mut running = joining;
    loop {
        if mode == Mode::Realtime {
            // real time: drain on a period instead of on every sample's wake-up, so the
            // recorder never competes with alignment and navigation for a core at the
            // sample instant (the buffers hold 5 s); commands still wake it at once. The data
            // subscriptions do not listen: no wake-ups to clear
            let srcs: [&dyn WakeSource; 1] = [ctx.commands()];
            let t =
                padnav_runtime::pacing::until_drain(padnav_runtime::pacing::TELEMETRY_DRAIN_PHASE);
            wait_any(&srcs, t)?;
        } else {
            let srcs: [&dyn WakeSource; 13] = [
                &imu,
                &opt,
                &truth,
                &gps,
                &ast,
                &aho,
                &nav,
                &hbs,
                &evs,
                &acks,
                &ident,
                &corr,
                ctx.commands(),
            ];
            wait_any(&srcs, limits::LOOP_TIMEOUT)?;
        }
        ctx.tick()?;
        let stop = ctx.stop_requested;
        // the ones for telemetry itself are among all of them
        ctx.take_commands().for_each(drop);
        for c in ctx.take_all_commands() {
            rec.write(&c, padnav_bus::clock::monotonic_ns())
                .map_err(rec_err)?;
            if let Some(d) = downlink.as_mut() {
                d.send(&c);
            }
            acc.push(&c);
            if !running && c.kind == padnav_messages::status::CommandKind::Start as u32 {
                running = true;
            }
        }
        // drain until every subscription is empty in one pass (the final drain on Stop)
        loop {
            let mut n = 0;
            n += drain(&mut opt, &mut rec, &mut acc, &mut downlink, ignore)?;
            n += drain(&mut imu, &mut rec, &mut acc, &mut downlink, |m, t| {
                lat.push_imu(m, t)
            })?;
            n += drain(&mut truth, &mut rec, &mut acc, &mut downlink, ignore)?;
            n += drain(&mut gps, &mut rec, &mut acc, &mut downlink, ignore)?;
            n += drain(&mut ast, &mut rec, &mut acc, &mut downlink, |m, t| {
                lat.push_align(m, t)
            })?;
            n += drain(&mut aho, &mut rec, &mut acc, &mut downlink, ignore)?;
            n += drain(&mut nav, &mut rec, &mut acc, &mut downlink, |m, t| {
                lat.push_nav(m, t)
            })?;
            n += drain(&mut hbs, &mut rec, &mut acc, &mut downlink, ignore)?;
            n += drain(&mut evs, &mut rec, &mut acc, &mut downlink, ignore)?;
            n += drain(&mut acks, &mut rec, &mut acc, &mut downlink, ignore)?;
            n += drain(&mut ident, &mut rec, &mut acc, &mut downlink, ignore)?;
            n += drain(&mut corr, &mut rec, &mut acc, &mut downlink, ignore)?;
            if n == 0 || !stop {
                break;
            }
        }
        // hand every pass to the kernel: a killed recorder then loses at most the records
        // of its last pass, never the file's header
        rec.flush().map_err(rec_err)?;
        if running && ctx.state == hb::READY {
            ctx.set_state(hb::RUNNING)?;
        }
        if let Some(a) = acc.get(Topic::ImuSamples) {
            ctx.last_sample_seq = a.last.unwrap_or(0);
        }
        if stop {
            break;
        }
    }
    rec.finish().map_err(rec_err)?;
    let _ = ctx.set_state(hb::STOPPING);
    let records = rec.records();
    let (packets_sent, send_errors) = downlink
        .as_ref()
        .map(|d| (d.counters().sent_total(), d.counters().send_errors_total()))
        .unwrap_or((0, 0));
    Ok((
        TelemetryReport {
            records,
            accounting: acc,
            latency: lat.summary(),
            packets_sent,
            send_errors,
        },
        rec.into_inner(),
    ))
}
