//! `padnav latency [--seconds N] [--wait poll|event] [--load N] [--no-rt]`: a real-time run
//! of the chain for N seconds and, in the same run and with the same wait strategy, a bare
//! iceoryx2 publisher → subscriber hop (another process, the same payload size, 100 Hz,
//! absolute deadlines, scheduled as the sensor → navigation hop), so the stack's cost over
//! the transport's floor is one ratio. `--load N` runs N busy processes at normal priority
//! for the whole measurement ([`crate::load`]); `--no-rt` runs every service and the bare hop
//! at normal scheduling without the memory lock, for the comparison.
//!
//! The bare hop uses iceoryx2 directly (no padnav bus layer, no CRC, no handshake): the
//! publisher is a thread of this process, paced like the sensor (`clock_nanosleep` to
//! absolute deadlines, 1 ns timer slack); the subscriber is `padnav bare-hop-sub`, which
//! waits on an iceoryx2 event listener (`event`) or spins on `receive` with `sched_yield`
//! (`poll`) exactly as the services' `wait_any` does, and returns its HDR histogram.

use crate::bare_hop::{bare_hop, ratio, MAX_FLIGHT_S, MIN_PAD_S};
use crate::chain::processes::run_processes;
use crate::cli::{BareHopSubArgs, LatencyArgs};
use crate::scenario;
use anyhow::{bail, Context, Result};
use padnav_messages::ImuSample;
use padnav_runtime::realtime::Request;
use padnav_runtime::Mode;
use padnav_telemetry::latency::table;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

pub fn run(a: &LatencyArgs) -> Result<i32> {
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
    if a.no_rt {
        sc.run.realtime.policy = padnav_config::SchedPolicy::Other;
        sc.run.realtime.lock_memory = false;
    }
    if a.wait == crate::cli::WaitArg::Poll && sc.run.realtime.any_realtime() {
        bail!("--wait poll spins with sched_yield, and at real-time priority a spinning service keeps every normal task off its core: add --no-rt (or set [run.realtime] policy = \"other\")");
    }
    if a.load > crate::load::MAX_LOAD {
        bail!(
            "--load {}: expected 0..={} busy processes",
            a.load,
            crate::load::MAX_LOAD
        );
    }
    sc.validate("padnav latency")?;
    // the bare hop as the hop it is compared with; the memory lock is process-wide
    let rt = &sc.run.realtime;
    let pub_req = Request {
        lock_memory: false,
        ..Request::for_service(rt, "sensor")
    };
    let sub_req = Request::for_service(rt, "navigation");
    let root = a.out.clone().unwrap_or_else(|| PathBuf::from("out"));
    eprintln!(
        "padnav latency — {:.0} s real time ({pad_s:.0} s pad, {:.0} s flight), wait {}, {}, load {}; bare iceoryx2 hop alongside",
        a.seconds,
        sc.run.flight_duration_s,
        sc.run.wait.name(),
        if a.no_rt { "no real-time scheduling (--no-rt)" } else { "real-time scheduling as [run.realtime]" },
        a.load
    );
    // the load first, so the whole run is under it; dropped (ended) on every way out
    let mut load = match a.load {
        0 => None,
        n => Some(crate::load::BusyLoad::start(n, a.seconds)?),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
    let wait = a.wait;
    let bare = std::thread::spawn(move || bare_hop(wait, pub_req, sub_req, s2));
    let chain = run_processes(&sc, Mode::Realtime, &root, std::io::stderr().is_terminal());
    stop.store(true, Ordering::Relaxed);
    let bare = bare
        .join()
        .map_err(|_| anyhow::anyhow!("the bare hop thread panicked"))?;
    // checked while it still runs, then ended before the decoding: the load is the
    // measurement's, not the report's
    let load_report = load.as_mut().map(|l| l.report());
    drop(load);
    let mut run = chain?;
    let bare = bare.context("the bare iceoryx2 hop")?;
    let load_report = load_report.transpose()?;
    let (s, o) = crate::summary::conclude(&sc, "padnav latency", &mut run, None)?;
    crate::summary::print(&s, o.as_ref(), &run);
    let Some(l) = crate::summary::read_latency(&run.dir) else {
        bail!("the telemetry service wrote no latency summary");
    };
    if let Some(l) = &load_report {
        crate::say!("{}", l.line());
    }
    crate::say!();
    crate::say!("bare iceoryx2 hop, same run (publisher thread → subscriber process, {} B payload, 100 Hz, wait {}):", core::mem::size_of::<ImuSample>(), sc.run.wait.name());
    crate::say!("{}", bare.scheduling_lines().join("\n"));
    let crate::bare_hop::Bare {
        hop: bare,
        publisher,
        subscriber,
    } = bare;
    crate::say_raw!(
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
    crate::say!();
    crate::say!(
        "{:<30} {:>10} {:>10} {:>10} {:>10}",
        "chain hop / bare hop",
        "p50",
        "p99",
        "p99.9",
        "max"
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
        crate::say!(
            "{name:<30} {:>9.2}× {:>9.2}× {:>9.2}× {:>9.2}×",
            r[0],
            r[1],
            r[2],
            r[3]
        );
        ratios.insert(
            name.clone(),
            serde_json::json!({"p50": r[0], "p99": r[1], "p999": r[2], "max": r[3]}),
        );
    }
    let report = serde_json::json!({
        "seconds": a.seconds,
        "wait": sc.run.wait.name(),
        "no_rt": a.no_rt,
        "load": load_report,
        "scheduling": {
            "chain": s.realtime,
            "bare_publisher": publisher,
            "bare_subscriber": subscriber,
        },
        "payload_bytes": core::mem::size_of::<ImuSample>(),
        "bare_hop": bare,
        "chain": l,
        "ratios_to_bare": ratios,
    });
    let p = run.dir.join("latency-vs-bare.json");
    std::fs::write(&p, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("writing {}", p.display()))?;
    crate::say!("\nwritten: {}", p.display());
    Ok(s.verdict.exit_code())
}

/// `padnav bare-hop-sub` (hidden): the bare hop's subscriber process.
pub fn bare_hop_sub(a: &BareHopSubArgs) -> Result<()> {
    crate::bare_hop::bare_hop_sub(a)
}

/// `padnav busy-load` (hidden): one busy background process of `padnav latency --load`.
pub fn busy_load(give_up_s: f64) -> Result<()> {
    crate::load::busy_loop(give_up_s)
}
