//! `padnav latency [--seconds N] [--wait poll|event]`: a real-time run of the chain for N
//! seconds and, in the same run and with the same wait strategy, a bare iceoryx2
//! publisher → subscriber hop (another process, the same payload size, 100 Hz, absolute
//! deadlines), so the stack's cost over the transport's floor is one ratio.
//!
//! The bare hop uses iceoryx2 directly (no padnav bus layer, no CRC, no handshake): the
//! publisher is a thread of this process, paced like the sensor (`clock_nanosleep` to
//! absolute deadlines, 1 ns timer slack); the subscriber is `padnav bare-hop-sub`, which
//! waits on an iceoryx2 event listener (`event`) or spins on `receive` with `sched_yield`
//! (`poll`) exactly as the services' `wait_any` does, and returns its HDR histogram.

use crate::command::run::{decode, print_outcome, run_processes, write_outputs};
use crate::scenario;
use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use iceoryx2::prelude::*;
use padnav_config::WaitStrategy;
use padnav_messages::ImuSample;
use padnav_runtime::{pacing, Mode};
use padnav_telemetry::latency::{percentiles, table, Percentiles};
use std::io::{BufRead, IsTerminal};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// The IMU period of the bare hop: the chain's 100 Hz.
const PERIOD_NS: u64 = 10_000_000;
/// The ascent profile ends at satellite separation, 540 s after liftoff (the Naro-1
/// profile in padnav-sensor): a longer measurement spends the rest on the pad.
const MAX_FLIGHT_S: f64 = 540.0;
/// Shortest pad phase of a latency run: 5 s coarse + 5 s fine, enough for a handoff.
const MIN_PAD_S: f64 = 10.0;
/// `seq` of the bare hop's last sample: tells the subscriber to report and exit.
const STOP_SEQ: u64 = u64::MAX;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WaitArg {
    Event,
    Poll,
}

impl From<WaitArg> for WaitStrategy {
    fn from(w: WaitArg) -> Self {
        match w {
            WaitArg::Event => WaitStrategy::Event,
            WaitArg::Poll => WaitStrategy::Poll,
        }
    }
}

#[derive(Debug, Args)]
pub struct LatencyArgs {
    /// Length of the real-time run (s): the flight takes up to 540 s of it, the pad the rest
    /// (at least 10 s).
    #[arg(long, default_value_t = 60.0)]
    pub seconds: f64,
    /// How every service (and the bare subscriber) waits for its next sample.
    #[arg(long, value_enum, default_value = "event")]
    pub wait: WaitArg,
    /// Scenario file (TOML) whose durations are replaced; default: the built-in mission.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Output folder; the run writes into `<out>/<run-id>/` (default `out`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct BareHopSubArgs {
    /// iceoryx2 service name of the bare hop.
    #[arg(long)]
    pub service: String,
    #[arg(long, value_enum)]
    pub wait: WaitArg,
}

fn service_name(s: &str) -> Result<ServiceName> {
    ServiceName::new(s).map_err(|e| anyhow::anyhow!("bare hop service name {s}: {e:?}"))
}

fn node() -> Result<Node<ipc::Service>> {
    let config = padnav_bus::config::iceoryx2_config().context("loading the iceoryx2 config")?;
    NodeBuilder::new()
        .config(config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| anyhow::anyhow!("creating the bare hop's iceoryx2 node: {e:?}"))
}

/// `padnav bare-hop-sub`: receive until the stop sample, print the hop's percentiles (JSON).
pub fn bare_hop_sub(a: &BareHopSubArgs) -> Result<()> {
    let node = node()?;
    let name = service_name(&a.service)?;
    let svc = node
        .service_builder(&name)
        .publish_subscribe::<ImuSample>()
        .open_or_create()
        .map_err(|e| anyhow::anyhow!("opening {}: {e:?}", a.service))?;
    let ev = node
        .service_builder(&name)
        .event()
        .open_or_create()
        .map_err(|e| anyhow::anyhow!("opening the event {}: {e:?}", a.service))?;
    let listener = ev
        .listener_builder()
        .create()
        .map_err(|e| anyhow::anyhow!("listener: {e:?}"))?;
    let sub = svc
        .subscriber_builder()
        .create()
        .map_err(|e| anyhow::anyhow!("subscriber: {e:?}"))?;
    let mut h = hdrhistogram::Histogram::<u64>::new_with_bounds(1, 100_000_000_000, 3)
        .context("histogram")?;
    loop {
        if a.wait == WaitArg::Event {
            listener
                .timed_wait(|_| {}, Duration::from_millis(100))
                .map_err(|e| anyhow::anyhow!("listener wait: {e:?}"))?;
        }
        let mut got = false;
        while let Some(s) = sub
            .receive()
            .map_err(|e| anyhow::anyhow!("receive: {e:?}"))?
        {
            let t_recv = padnav_bus::clock::monotonic_ns();
            got = true;
            let m = *s.payload();
            if m.header.seq == STOP_SEQ {
                let p = percentiles(&h, 0);
                println!("{}", serde_json::to_string(&p)?);
                return Ok(());
            }
            h.saturating_record(t_recv.saturating_sub(m.header.t_pub_ns).max(1));
        }
        if a.wait == WaitArg::Poll && !got {
            std::thread::yield_now();
        }
    }
}

/// The publisher side: spawn the subscriber, pace 100 Hz until `stop`, return its report.
fn bare_hop(wait: WaitArg, stop: Arc<AtomicBool>) -> Result<Percentiles> {
    let node = node()?;
    let svc_name = format!("padnav-bare/{}", padnav_bus::RunId::unique("hop").as_str());
    let name = service_name(&svc_name)?;
    let svc = node
        .service_builder(&name)
        .publish_subscribe::<ImuSample>()
        .open_or_create()
        .map_err(|e| anyhow::anyhow!("creating {svc_name}: {e:?}"))?;
    let ev = node
        .service_builder(&name)
        .event()
        .open_or_create()
        .map_err(|e| anyhow::anyhow!("creating the event {svc_name}: {e:?}"))?;
    let publisher = svc
        .publisher_builder()
        .create()
        .map_err(|e| anyhow::anyhow!("publisher: {e:?}"))?;
    let notifier = ev
        .notifier_builder()
        .create()
        .map_err(|e| anyhow::anyhow!("notifier: {e:?}"))?;
    let exe = std::env::current_exe().context("locating the padnav executable")?;
    let mut child = std::process::Command::new(exe)
        .args(["bare-hop-sub", "--service", &svc_name, "--wait"])
        .arg(match wait {
            WaitArg::Event => "event",
            WaitArg::Poll => "poll",
        })
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .context("starting the bare hop's subscriber process")?;
    // handshake: the subscriber and its listener exist before the first sample
    let t = std::time::Instant::now();
    while svc.dynamic_config().number_of_subscribers() < 1
        || ev.dynamic_config().number_of_listeners() < 1
    {
        if t.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            bail!("the bare hop's subscriber did not attach within 30 s");
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    // as the sensor: 1 ns timer slack, absolute deadlines
    pacing::reduce_timer_slack();
    // half a period off the sensor's instants (pacing's phase plan): the two measurements
    // share the run, not the instant
    let t0 = pacing::next_on_grid_ns(
        pacing::monotonic_ns() + 50_000_000,
        Duration::from_nanos(PERIOD_NS),
        pacing::BARE_HOP_PHASE,
    );
    let mut k = 0u64;
    let send = |seq: u64| -> Result<()> {
        let mut m = ImuSample::default();
        m.header.seq = seq;
        m.header.t_pub_ns = pacing::monotonic_ns();
        let s = publisher
            .loan_uninit()
            .map_err(|e| anyhow::anyhow!("loan: {e:?}"))?;
        s.write_payload(m)
            .send()
            .map_err(|e| anyhow::anyhow!("send: {e:?}"))?;
        notifier
            .notify()
            .map_err(|e| anyhow::anyhow!("notify: {e:?}"))?;
        Ok(())
    };
    while !stop.load(Ordering::Relaxed) {
        pacing::sleep_until_ns(t0 + k * PERIOD_NS)?;
        send(k)?;
        k += 1;
    }
    send(STOP_SEQ)?;
    let out = child.stdout.take().context("bare hop subscriber stdout")?;
    let mut line = String::new();
    std::io::BufReader::new(out)
        .read_line(&mut line)
        .context("reading the bare hop's report")?;
    let status = child
        .wait()
        .context("waiting for the bare hop subscriber")?;
    if !status.success() {
        bail!("the bare hop's subscriber {status}");
    }
    serde_json::from_str(line.trim()).with_context(|| format!("bare hop report `{}`", line.trim()))
}

fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else {
        f64::NAN
    }
}

pub fn run(a: &LatencyArgs) -> Result<()> {
    if !(a.seconds.is_finite() && (MIN_PAD_S + 1.0..=36_000.0).contains(&a.seconds)) {
        bail!(
            "--seconds {}: expected {}..=36000 s (a pad phase of at least {MIN_PAD_S} s and some flight)",
            a.seconds,
            MIN_PAD_S + 1.0
        );
    }
    let mut sc = scenario::load(
        a.scenario.as_deref(),
        scenario::DEFAULT_MISSION,
        "built-in naro1",
    )?;
    let pad_s = (a.seconds - MAX_FLIGHT_S).max(MIN_PAD_S);
    sc.run.pad_duration_s = pad_s;
    sc.run.coarse_duration_s = (pad_s / 2.0).min(sc.run.coarse_duration_s);
    sc.run.flight_duration_s = a.seconds - pad_s;
    sc.run.wait = a.wait.into();
    sc.validate("padnav latency")?;
    let root = a.out.clone().unwrap_or_else(|| PathBuf::from("out"));
    eprintln!(
        "padnav latency — {:.0} s real time ({pad_s:.0} s pad, {:.0} s flight), wait {}; bare iceoryx2 hop alongside",
        a.seconds,
        sc.run.flight_duration_s,
        sc.run.wait.name()
    );
    let stop = Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
    let wait = a.wait;
    let bare = std::thread::spawn(move || bare_hop(wait, s2));
    let chain = run_processes(&sc, Mode::Realtime, &root, std::io::stderr().is_terminal());
    stop.store(true, Ordering::Relaxed);
    let bare = bare
        .join()
        .map_err(|_| anyhow::anyhow!("the bare hop thread panicked"))?;
    let run = chain?;
    let bare = bare.context("the bare iceoryx2 hop")?;
    let o = decode(&run.recording);
    let s = crate::summary::build(&sc, "padnav latency", &o, &run, Mode::Realtime);
    write_outputs(&sc, &s, &run)?;
    print_outcome(&s, &o, &run);
    let Some(l) = crate::summary::read_latency(&run.dir) else {
        bail!("the telemetry service wrote no latency summary");
    };
    println!();
    println!("bare iceoryx2 hop, same run (publisher thread → subscriber process, {} B payload, 100 Hz, wait {}):", core::mem::size_of::<ImuSample>(), sc.run.wait.name());
    print!(
        "{}",
        table(&padnav_telemetry::latency::LatencySummary {
            mode: "bare".into(),
            budget_us: 0.0,
            deadline_misses: 0,
            joined: 0,
            unjoined: 0,
            hops: vec![("bare iceoryx2 hop".into(), bare.clone())],
            period_error: None,
        })
        .lines()
        .take(2)
        .map(|l| format!("{l}\n"))
        .collect::<String>()
    );
    println!();
    println!(
        "{:<30} {:>10} {:>10} {:>10} {:>10}",
        "chain hop / bare hop", "p50", "p99", "p99.9", "max"
    );
    let mut ratios = serde_json::Map::new();
    for (name, p) in &l.hops {
        if !name.starts_with("sensor→") {
            continue;
        }
        let r = [
            ratio(p.p50_us, bare.p50_us),
            ratio(p.p99_us, bare.p99_us),
            ratio(p.p999_us, bare.p999_us),
            ratio(p.max_us, bare.max_us),
        ];
        println!(
            "{name:<30} {:>9.2}× {:>9.2}× {:>9.2}× {:>9.2}×",
            r[0], r[1], r[2], r[3]
        );
        ratios.insert(
            name.clone(),
            serde_json::json!({"p50": r[0], "p99": r[1], "p999": r[2], "max": r[3]}),
        );
    }
    let report = serde_json::json!({
        "seconds": a.seconds,
        "wait": sc.run.wait.name(),
        "payload_bytes": core::mem::size_of::<ImuSample>(),
        "bare_hop": bare,
        "chain": l,
        "ratios_to_bare": ratios,
    });
    let p = run.dir.join("latency-vs-bare.json");
    std::fs::write(&p, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("writing {}", p.display()))?;
    println!("\nwritten: {}", p.display());
    Ok(())
}
