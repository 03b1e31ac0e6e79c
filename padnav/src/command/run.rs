//! `padnav run [--scenario F] [--fast|--realtime] [--out DIR]`: the whole chain as separate
//! processes on iceoryx2 — pad alignment, liftoff, flight — and its outcome.

use crate::flightctl::{sequence, Children, Processes, Threads};
use crate::scenario;
use crate::summary::Summary;
use anyhow::{Context, Result};
use nalgebra::{Matrix3, Vector3};
use padnav_bus::{ipc::IpcBus, local::LocalBus, RunId};
use padnav_config::Scenario;
use padnav_messages::status::ServiceId;
use padnav_messages::{AlignHandoff, NavState, Truth};
use padnav_runtime::Mode;
use padnav_sensor::truth::TruthState;
use padnav_telemetry::accounting::Accounting;
use padnav_telemetry::record::{read_recording, Recording};
use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// What a chain run leaves.
pub struct ChainRun {
    pub dir: PathBuf,
    pub wall_s: f64,
    pub timings: crate::flightctl::Timings,
    pub recording: Recording,
}

/// Everything the outcome needs, decoded from a recording.
pub struct Outcome {
    pub handoff: Option<AlignHandoff>,
    /// nav/state by IMU sample, in order.
    pub nav: Vec<NavState>,
    /// sim/truth by IMU sample.
    pub truth: HashMap<u64, Truth>,
    pub events: Vec<padnav_messages::SequenceEvent>,
    pub accounting: Accounting,
}

pub fn decode(rec: &Recording) -> Outcome {
    let mut o = Outcome {
        handoff: None,
        nav: Vec::new(),
        truth: HashMap::new(),
        events: Vec::new(),
        accounting: Accounting::new(),
    };
    for r in &rec.records {
        let Some(topic) = padnav_telemetry::record::topic_of(r.topic) else {
            continue;
        };
        if let Some(h) = r.decode::<AlignHandoff>() {
            o.handoff = Some(h);
        }
        if let Some(n) = r.decode::<NavState>() {
            o.nav.push(n);
        }
        if let Some(e) = r.decode::<padnav_messages::SequenceEvent>() {
            o.events.push(e);
        }
        if let Some(t) = r.decode::<Truth>() {
            o.truth.insert(t.header.sample_seq, t);
        }
        o.accounting.push_raw(topic, &r.payload);
    }
    o
}

pub fn truth_state(t: &Truth) -> TruthState {
    TruthState {
        t_s: t.header.t_sample_ns as f64 * 1e-9,
        r_e_m: Vector3::from(t.r_e_m),
        v_e_mps: Vector3::from(t.v_e_mps),
        a_e_mps2: Vector3::zeros(),
        c_b_e: Matrix3::from_fn(|i, j| t.c_b_e[i][j]),
        f_b_mps2: Vector3::from(t.f_b_mps2),
    }
}

/// Run the chain as processes; the recording lands in `<out_root>/<run-id>/`.
pub fn run_processes(
    sc: &Scenario,
    mode: Mode,
    out_root: &Path,
    show_progress: bool,
) -> Result<ChainRun> {
    let kills = padnav_faults::process::ProcessFaults::new(&sc.faults)
        .context("the scenario's process faults")?;
    if mode == Mode::Realtime && !kills.is_empty() {
        anyhow::bail!(
            "`kill` faults need fast mode (flightctl holds the sensor's clock while it kills and restarts a service; in real time the clock cannot wait); in real time use `[run] restart_crashed = true` for crashes"
        );
    }
    // mission time 0 is now in UTC unless `[time] utc_start` says otherwise; every process
    // of the run reads it from the resolved scenario below
    let mut sc = sc.clone();
    sc.time
        .resolve_utc_start(padnav_telemetry::timecode::wall_clock_unix_ns());
    let sc = &sc;
    let run_id = RunId::unique("run");
    let dir = out_root.join(run_id.as_str());
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let scen = dir.join("scenario.toml");
    std::fs::write(
        &scen,
        toml::to_string(sc).context("serializing the scenario")?,
    )
    .with_context(|| format!("writing {}", scen.display()))?;
    let term = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(sig, Arc::clone(&term))
            .context("installing the signal handler")?;
    }
    let bus = IpcBus::with_qos(
        run_id.clone(),
        "flightctl",
        padnav_runtime::plan::qos(sc, mode),
    )
    .context("creating the flightctl iceoryx2 node")?;
    if show_progress && !sc.faults.is_empty() {
        eprintln!(
            "run folder {} — switch a fault while it runs: padnav faults switch --run {} --fault N --off",
            dir.display(),
            dir.display()
        );
    }
    let t0 = std::time::Instant::now();
    let mut children = Processes::spawn(run_id.as_str(), &scen, mode, &dir)?;
    let total = sc.pad_samples() + sc.flight_samples();
    // fast: a bar (phase, mission time, samples/s); real time: a one-line live status
    let bar = show_progress.then(|| {
        let b = indicatif::ProgressBar::new(total);
        let template = match mode {
            Mode::Fast => "{msg:<32} [{bar:30}] {pos}/{len} samples",
            Mode::Realtime => "{msg}",
        };
        b.set_style(
            indicatif::ProgressStyle::with_template(template)
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let mut progress = |phase: &str, k: u64, live: &crate::flightctl::LiveStatus| {
        let Some(b) = &bar else { return };
        let t = k as f64 * sc.dt_s() - sc.run.pad_duration_s;
        let tt = if t < 0.0 {
            format!("T−{:.0} s", -t)
        } else {
            format!("T+{t:.0} s")
        };
        let rate = k as f64 / t0.elapsed().as_secs_f64().max(1e-9);
        b.set_position(k);
        b.set_message(match mode {
            Mode::Fast => format!("{phase:<6} {tt:>9} {rate:>9.0} samples/s"),
            Mode::Realtime => format!(
                "{phase:<6} {tt:>9}  {}  sample {k}/{total}",
                live_text(live)
            ),
        });
    };
    let res = sequence(
        &bus,
        sc,
        mode,
        &mut children,
        &|| term.load(Ordering::Relaxed),
        &mut progress,
    );
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let timings = match res {
        Ok(t) => t,
        Err(e) => {
            // a service that died before it attached makes the handshake time out: name it
            let mut dead = Vec::new();
            while let Some((_, name, how, ok)) = children.poll_exit() {
                if !ok {
                    dead.push(format!("service {name} {how}"));
                }
            }
            children.kill_all();
            let _ = bus.remove_run_resources();
            if !dead.is_empty() {
                return Err(e.context(format!("{} before the run started", dead.join("; "))));
            }
            return Err(e);
        }
    };
    let wall_s = t0.elapsed().as_secs_f64();
    let _ = bus.remove_run_resources();
    // every segment: a recorder restarted after a kill wrote the next one
    let recording = padnav_telemetry::read_run_recording(&dir).map_err(anyhow::Error::msg)?;
    Ok(ChainRun {
        dir,
        wall_s,
        timings,
        recording,
    })
}

/// The live part of the real-time status line: the alignment's residuals on the pad, the
/// navigation's height and speed in flight (from the heartbeats, 10 Hz).
fn live_text(live: &crate::flightctl::LiveStatus) -> String {
    match (live.nav, live.align) {
        (Some([h_m, v_mps]), _) if h_m.abs() < 10e3 => format!("h {h_m:.0} m  v {v_mps:.1} m/s"),
        (Some([h_m, v_mps]), _) => format!("h {:.2} km  v {v_mps:.1} m/s", h_m / 1e3),
        (None, Some([e_rad, vz_mps])) => format!(
            "|e_f| {:.2}″  V̂z {:+.2} mm/s",
            e_rad / padnav_frames::units::ARCSEC,
            vz_mps * 1e3
        ),
        (None, None) => String::new(),
    }
}

/// Run the chain as threads of this process on the crossbeam transport (same nodes).
pub fn run_threads(sc: &Scenario, mode: Mode) -> Result<Recording> {
    let bus = LocalBus::new(RunId::unique("local"));
    let (tx, rx) = std::sync::mpsc::channel::<Vec<u8>>();
    let mut handles = Vec::new();
    let period_ns = (sc.dt_s() * 1e9).round() as u64;
    {
        let b = bus.clone();
        handles.push((
            ServiceId::Telemetry,
            "telemetry".to_string(),
            Some(std::thread::spawn(move || {
                let (_, w) = padnav_telemetry::node::run(
                    &b,
                    mode,
                    period_ns,
                    Vec::with_capacity(64 << 20),
                    None,
                )
                .map_err(|e| e.to_string())?;
                tx.send(w).map_err(|e| e.to_string())
            })),
            None,
        ));
    }
    type NodeFn = fn(&LocalBus, &Scenario, Mode) -> Result<(), String>;
    let nodes: [(ServiceId, &str, NodeFn); 3] = [
        (ServiceId::Navigation, "navigation", |b, s, m| {
            padnav_nav::node::run(b, s, m)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }),
        (ServiceId::Alignment, "alignment", |b, s, m| {
            padnav_align::node::run(b, s, m)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }),
        (ServiceId::Sensor, "sensor", |b, s, m| {
            padnav_sensor::node::run(b, s, m)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }),
    ];
    for (id, name, f) in nodes {
        let (s, b) = (sc.clone(), bus.clone());
        handles.push((
            id,
            name.to_string(),
            Some(std::thread::spawn(move || f(&b, &s, mode))),
            None,
        ));
    }
    let mut children = Threads { handles };
    sequence(&bus, sc, mode, &mut children, &|| false, &mut |_, _, _| {})?;
    let bytes = rx.recv().context("telemetry thread gave no recording")?;
    Ok(read_recording(&bytes[..])?)
}

/// The outcome table, from the run's summary (the same numbers as `summary.json`).
pub fn print_outcome(s: &Summary, o: &Outcome, run: &ChainRun) {
    let r = &s.run;
    println!(
        "padnav run ({}) — {} samples through 5 processes: mission {:.3} s wall ({:.0}× real time); start-up {:.3} s, shutdown {:.3} s, total {:.2} s",
        r.mode, r.samples, r.mission_wall_s, r.realtime_factor, r.startup_s, r.shutdown_s, r.total_wall_s
    );
    for l in &r.lost_services {
        println!("warning: {l}; the chain went on without it");
    }
    if s.detections_total == 0 {
        println!("detections: none (every message of every topic in order, intact and plausible)");
    } else {
        println!("detections: {} in all", s.detections_total);
        println!(
            "  {:<10} {:<15} {:<17} {:>8} {:>8}",
            "receiver", "kind", "topic", "events", "samples"
        );
        for d in &s.detections {
            println!(
                "  {:<10} {:<15} {:<17} {:>8} {:>8}",
                d["service"].as_str().unwrap_or(""),
                d["kind"].as_str().unwrap_or(""),
                d["topic"].as_str().unwrap_or(""),
                d["count"].as_u64().unwrap_or(0),
                d["samples"].as_u64().unwrap_or(0)
            );
        }
    }
    for f in &s.faults {
        println!(
            "fault {}: {} — injected {}, detected {} ({})",
            f["index"],
            f["spec"].as_str().unwrap_or(""),
            f["injected"],
            f["detected"],
            f["detected_by"]
        );
    }
    if let Some(a) = &s.alignment {
        println!(
            "alignment at liftoff (sample {}, estimated − true): roll {:.2}″  pitch {:.2}″  yaw {:.2}″",
            a.handoff_sample, a.roll_error_arcsec, a.pitch_error_arcsec, a.yaw_error_arcsec
        );
        for (who, at) in [
            ("alignment", a.liftoff_detected_alignment_sample),
            ("navigation", a.liftoff_detected_navigation_sample),
        ] {
            let Some(at) = at else { continue };
            let order = match a.liftoff_commanded_sample {
                Some(c) if c <= at => format!("the command (sample {c}) came first"),
                Some(c) => format!("before the command (sample {c})"),
                None => "no command was seen".into(),
            };
            println!("liftoff confirmed by the {who}'s accelerometers at sample {at}: {order}");
        }
    }
    if let Some(n) = &s.navigation {
        println!(
            "navigation integrated samples {}..={} ({} states)",
            n.first_sample, n.last_sample, n.states
        );
        println!(
            "navigation − truth at separation: position {:.2} m (N {:.2}, E {:.2}, D {:.2}), velocity {:.4} m/s, attitude {:.2}″",
            n.position_error_m, n.position_error_n_m, n.position_error_e_m, n.position_error_d_m, n.velocity_error_mps, n.attitude_error_arcsec
        );
    }
    if let Some(ob) = &s.orbit {
        println!(
            "orbit (nav / truth): perigee {:.1} / {:.1} km, apogee {:.1} / {:.1} km, inclination {:.4} / {:.4}°",
            ob.nav.perigee_km, ob.truth.perigee_km, ob.nav.apogee_km, ob.truth.apogee_km, ob.nav.inclination_deg, ob.truth.inclination_deg
        );
    }
    if let Some(l) = crate::summary::read_latency(&run.dir) {
        println!();
        print!("{}", padnav_telemetry::latency::table(&l));
    }
    if let Some(c) = &s.telemetry {
        println!(
            "telemetry: {} records, {} packets downlinked ({} send errors), {:.2} s CPU in {:.2} s ({:.2} % of one core)",
            c.records, c.packets_sent, c.send_errors, c.cpu_s, c.wall_s, c.cpu_percent_of_one_core
        );
    }
    println!();
    println!(
        "sequence accounting (recording {}):",
        run.dir.join(padnav_telemetry::RECORDING_FILE).display()
    );
    print!("{}", o.accounting.table());
    println!(
        "summary: {}   report: {}",
        run.dir.join(crate::summary::SUMMARY_FILE).display(),
        run.dir.join(crate::summary::REPORT_FILE).display()
    );
}

/// Write `summary.json` and `report.html` of a run into its folder.
pub fn write_outputs(sc: &Scenario, s: &Summary, run: &ChainRun) -> Result<()> {
    let v = serde_json::to_value(s).context("encoding the summary")?;
    let p = run.dir.join(crate::summary::SUMMARY_FILE);
    std::fs::write(&p, serde_json::to_string_pretty(&v)?)
        .with_context(|| format!("writing {}", p.display()))?;
    let html = crate::report::render(sc, &run.recording, &v).context("rendering the report")?;
    let p = run.dir.join(crate::summary::REPORT_FILE);
    std::fs::write(&p, html).with_context(|| format!("writing {}", p.display()))?;
    Ok(())
}

pub fn run(
    scenario_path: Option<&Path>,
    realtime: bool,
    out: Option<&Path>,
    faults: &[String],
) -> Result<()> {
    let mut sc = scenario::load(scenario_path, scenario::DEFAULT_MISSION, "built-in naro1")?;
    let origin = scenario_path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "built-in naro1".into());
    // every fault checked before anything starts
    crate::faults::prepare(&mut sc, &origin, faults)?;
    if let Some(b) = crate::faults::banner(&sc) {
        println!("{b}");
    }
    let mode = if realtime { Mode::Realtime } else { Mode::Fast };
    let root = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("out"));
    let run = run_processes(&sc, mode, &root, std::io::stderr().is_terminal())?;
    if let Some(t) = &run.recording.truncation {
        eprintln!(
            "warning: recording truncated: {t} ({} bytes unreadable)",
            run.recording.trailing_bytes
        );
    }
    let o = decode(&run.recording);
    let name = scenario_path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "built-in naro1".into());
    let s = crate::summary::build(&sc, &name, &o, &run, mode);
    write_outputs(&sc, &s, &run)?;
    print_outcome(&s, &o, &run);
    // the state at separation and the ascent for flight dynamics (CCSDS OPM, OEM)
    match padnav_telemetry::odm::write_products(&run.dir, &s.run.run_id, &run.recording) {
        Ok(files) => files
            .iter()
            .for_each(|f| println!("orbit message: {}", f.display())),
        Err(e) => println!("orbit messages: none ({e})"),
    }
    Ok(())
}
