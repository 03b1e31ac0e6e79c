//! `padnav service telemetry` — the telemetry process: records every topic to `<out>/recording.pnr`.

use anyhow::{Context, Result};
use padnav_config::Scenario;
use padnav_runtime::shell;

/// The service process's body: `padnav service <name> …` runs it under the common shell
/// (`padnav_runtime::shell::run`).
pub fn run(args: &shell::Args<Scenario>) -> Result<()> {
    let t0 = std::time::Instant::now();
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| std::path::PathBuf::from("."));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    // a restart (after a kill) writes the next segment beside the first one's file
    let segment = if args.resume {
        crate::next_segment(&dir)
    } else {
        0
    };
    let path = dir.join(crate::segment_file(segment));
    let file =
        std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
    std::fs::write(dir.join(crate::XTCE_FILE), crate::xtce::xtce_document())
        .context("writing the XTCE definition")?;
    let t = &args.config.telemetry;
    let period_ns = (args.config.dt_s() * 1e9).round() as u64;
    let mut time = args.config.time.clone();
    if time.utc_start.is_none() {
        // `padnav run` resolves it for every process of the run; a telemetry started by hand
        // takes its own start
        time.resolve_utc_start(crate::timecode::wall_clock_unix_ns());
        tracing::warn!(
            utc_start = time.utc_start.as_deref().unwrap_or(""),
            "time.utc_start not set: mission time 0 is this process's start"
        );
    }
    let clock = crate::timecode::MissionClock::from_config(&time, period_ns)?;
    let downlink = if args.mode == padnav_runtime::Mode::Fast && !t.downlink_fast {
        None
    } else {
        crate::downlink_from(t, clock).context("opening the downlink socket")?
    };
    let bus = args
        .bus("telemetry")
        .context("creating the iceoryx2 node")?;
    // the disk writes go to a writer thread: a slow disk drops records (counted), it never
    // holds up the loop that drains the flight software's topics
    let max_wait = match args.mode {
        padnav_runtime::Mode::Fast => crate::sink::FAST_MAX_WAIT,
        padnav_runtime::Mode::Realtime => std::time::Duration::ZERO,
    };
    let sink =
        crate::sink::QueuedSink::new(file, max_wait).context("starting the recorder's writer")?;
    let (report, w) =
        crate::node::run_with(&bus, args.mode, period_ns, sink, downlink, args.resume)?;
    let written = w
        .finish()
        .with_context(|| format!("writing {}", path.display()))?;
    if written.dropped > 0 {
        tracing::warn!(
            dropped = written.dropped,
            "recording incomplete: the disk did not keep up"
        );
    }
    let table = report.accounting.table();
    std::fs::write(dir.join("accounting.txt"), &table).context("writing accounting.txt")?;
    std::fs::write(
        dir.join(crate::LATENCY_FILE),
        serde_json::to_string_pretty(&report.latency).context("encoding the latency summary")?,
    )
    .context("writing latency.json")?;
    let cpu_s = crate::process_cpu_s();
    let wall_s = t0.elapsed().as_secs_f64();
    let cost = crate::TelemetryCost {
        records: report.records,
        records_dropped: written.dropped,
        packets_sent: report.packets_sent,
        send_errors: report.send_errors,
        cpu_s,
        wall_s,
        cpu_percent_of_one_core: 100.0 * cpu_s / wall_s,
    };
    std::fs::write(
        dir.join(crate::COST_FILE),
        serde_json::to_string_pretty(&cost).context("encoding the telemetry cost")?,
    )
    .context("writing telemetry.json")?;
    tracing::info!(
        records = report.records,
        packets = report.packets_sent,
        send_errors = report.send_errors,
        "telemetry done"
    );
    Ok(())
}
