//! `padnav faults matrix [--scenario F] [--out DIR]`: the standard fault set, each fault run
//! through the five processes (fast mode) against the same fault-free run; prints and writes
//! (`faults-matrix.json`, `faults-matrix.html`) what was injected, detected, missed, falsely
//! alarmed, and what it did to the alignment at liftoff and the navigation at separation.

use crate::command::run::{decode, run_processes};
use crate::faults::{detection_of, gather, prepare, recording_detections, RunDetections};
use anyhow::{Context, Result};
use nalgebra::{Matrix3, Vector3};
use padnav_config::Scenario;
use padnav_messages::{AlignHandoff, NavState};
use padnav_runtime::Mode;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Subcommand)]
pub enum FaultsCommand {
    /// Run the standard fault set, each against the same fault-free run, and tabulate.
    Matrix(MatrixArgs),
    /// Switch a fault of a running `padnav run` on or off (a `control/command` to every
    /// service; the recording keeps it).
    Switch(SwitchArgs),
}

#[derive(Debug, clap::Args)]
pub struct SwitchArgs {
    /// The running run's folder (`<out>/run-…`, printed when the run starts).
    #[arg(long)]
    pub run: PathBuf,
    /// Index of the fault in the run's `[[faults]]` list (0 = the first; `--fault`
    /// options of `padnav run` come after the scenario's own entries).
    #[arg(long)]
    pub fault: usize,
    /// Switch it on.
    #[arg(long, conflicts_with = "off", required_unless_present = "off")]
    pub on: bool,
    /// Switch it off.
    #[arg(long)]
    pub off: bool,
}

/// Send FaultOn / FaultOff for fault `a.fault` to every service of the run in `a.run`.
pub fn switch(a: &SwitchArgs) -> Result<()> {
    use padnav_bus::{ipc::IpcBus, Bus, Delivery, PubConfig, Publish, RunId};
    use padnav_messages::status::{CommandKind, ServiceId};
    let scen = a.run.join("scenario.toml");
    let sc = Scenario::load(&scen).with_context(|| {
        format!(
            "{} is not a run folder of `padnav run` (no readable scenario.toml)",
            a.run.display()
        )
    })?;
    let Some(spec) = sc.faults.get(a.fault) else {
        anyhow::bail!(
            "--fault {}: the run has {} fault(s) (0..={})",
            a.fault,
            sc.faults.len(),
            sc.faults.len().saturating_sub(1)
        );
    };
    let id = a
        .run
        .file_name()
        .and_then(|n| n.to_str())
        .context("the run folder has no name")?;
    let bus = IpcBus::new(RunId::new(id)?, "operator")
        .with_context(|| format!("joining run {id} (is it running?)"))?;
    let mut p = bus.publisher::<padnav_messages::ControlCommand>(&PubConfig {
        delivery: Delivery::Lossless {
            deadline: std::time::Duration::from_secs(2),
        },
        expected_subscribers: 0,
        optional_subscribers: 0,
        notify_every: 1,
        first_seq: 0,
    })?;
    let kind = if a.on {
        CommandKind::FaultOn
    } else {
        CommandKind::FaultOff
    };
    let mut c = padnav_messages::ControlCommand {
        kind: kind as u32,
        target: ServiceId::All as u32,
        arg: a.fault as u64,
        source: ServiceId::Operator as u32,
        ..Default::default()
    };
    let reached = p.publish(&mut c)?;
    p.flush()?;
    if reached == 0 {
        anyhow::bail!("run {id}: no service received the command (has the run ended?)");
    }
    // the services take commands between samples: keep the sample until they have
    std::thread::sleep(std::time::Duration::from_millis(500));
    println!(
        "fault {} ({}:{}) switched {} in run {id} ({reached} services reached)",
        a.fault,
        spec.target,
        spec.kind,
        if a.on { "on" } else { "off" }
    );
    Ok(())
}

#[derive(Debug, clap::Args)]
pub struct MatrixArgs {
    /// Scenario file (TOML); default: the built-in Naro-1 mission.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Output folder (default `out`); the runs and the matrix land in `<out>/faults-matrix/`.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// One case of the standard set: the fault, and its twin with the same fault directed at
/// the alignment only (the same handoff, so the navigation's own response shows apart).
struct Case {
    spec: String,
    twin: Option<String>,
}

fn standard_set(sc: &Scenario) -> Vec<Case> {
    let freeze_at = 0.6 * sc.run.pad_duration_s;
    use padnav_messages::Topic;
    let imu_topic = Topic::ImuSamples.name();
    let imu = |k: &str| Case {
        spec: format!("{imu_topic}:{k}"),
        twin: Some(format!("{imu_topic}>alignment:{k}")),
    };
    let on = |t: Topic, k: &str| Case {
        spec: format!("{}:{k}", t.name()),
        twin: None,
    };
    vec![
        imu("drop:p=0.01,burst=10"),
        imu("corrupt:p=0.01"),
        imu("nan:p=0.01,field=gyro_quantum_rad"),
        imu("spike:p=0.01,field=accel_counts,magnitude=1000000"),
        imu("duplicate:p=0.01"),
        imu("reorder:p=0.01,depth=1"),
        imu(&format!(
            "freeze:p=1,duration_s=3,count=1,start_s={freeze_at}"
        )),
        on(Topic::OpticalAzimuth, "corrupt:p=0.1"),
        on(Topic::AlignState, "corrupt:p=0.01"),
        on(Topic::NavState, "corrupt:p=0.01"),
        // a fast run beats only a few dozen times
        on(Topic::HealthHeartbeat, "corrupt:p=0.2"),
        // process faults: a kill in fine alignment, one in flight inside the sensor's
        // history, and the recorder's
        Case {
            spec: format!("alignment:kill:at_s={freeze_at},restart=true"),
            twin: None,
        },
        Case {
            spec: format!(
                "navigation:kill:at_s={},restart=true,restart_after_s=1",
                sc.run.pad_duration_s + 0.5 * sc.run.flight_duration_s
            ),
            twin: None,
        },
        Case {
            spec: format!(
                "telemetry:kill:at_s={},restart=true,restart_after_s=2",
                sc.run.pad_duration_s + 0.5 * sc.run.flight_duration_s
            ),
            twin: None,
        },
    ]
}

/// What one run gave.
struct Outcome {
    handoff: Option<AlignHandoff>,
    last_nav: Option<NavState>,
    det: RunDetections,
}

fn run_one(base: &Scenario, origin: &str, faults: &[String], root: &Path) -> Result<Outcome> {
    let mut sc = base.clone();
    prepare(&mut sc, origin, faults)?;
    let run = run_processes(&sc, Mode::Fast, root, false)
        .with_context(|| format!("running with {faults:?}"))?;
    let o = decode(&run.recording);
    let det = gather(
        &run.dir,
        run.timings.detections.as_ref(),
        &recording_detections(&run.recording),
    );
    Ok(Outcome {
        handoff: o.handoff,
        last_nav: o.nav.last().copied(),
        det,
    })
}

fn handoff_diff_arcsec(a: &Option<AlignHandoff>, b: &Option<AlignHandoff>) -> Option<f64> {
    let (a, b) = (a.as_ref()?, b.as_ref()?);
    let m = |h: &AlignHandoff| Matrix3::from_fn(|i, j| h.c_b_n[i][j]);
    Some(
        crate::pipeline::euler_error_arcsec(&m(a), &m(b))
            .iter()
            .fold(0.0f64, |x, y| x.max(y.abs())),
    )
}

fn nav_diff(a: &Option<NavState>, b: &Option<NavState>) -> Option<(f64, f64)> {
    let (a, b) = (a.as_ref()?, b.as_ref()?);
    Some((
        (Vector3::from(a.r_e_m) - Vector3::from(b.r_e_m)).norm(),
        (Vector3::from(a.v_e_mps) - Vector3::from(b.v_e_mps)).norm(),
    ))
}

pub fn run(c: &FaultsCommand) -> Result<()> {
    let a = match c {
        FaultsCommand::Matrix(a) => a,
        FaultsCommand::Switch(s) => return switch(s),
    };
    let sc = crate::scenario::load(
        a.scenario.as_deref(),
        crate::scenario::DEFAULT_MISSION,
        "built-in naro1",
    )?;
    let origin = a
        .scenario
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "built-in naro1".into());
    let root = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out"))
        .join("faults-matrix");
    std::fs::create_dir_all(&root).with_context(|| format!("creating {}", root.display()))?;
    let cases = standard_set(&sc);
    // every case checked before the first run
    for c in &cases {
        let mut s = sc.clone();
        prepare(&mut s, &origin, std::slice::from_ref(&c.spec))?;
    }
    let runs = 1 + cases.len() + cases.iter().filter(|c| c.twin.is_some()).count();
    let bar = indicatif::ProgressBar::new(runs as u64);
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        bar.set_style(
            indicatif::ProgressStyle::with_template("{msg:<48} [{bar:30}] {pos}/{len} runs")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
    } else {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar.set_message("fault-free");
    let free = run_one(&sc, &origin, &[], &root)?;
    bar.inc(1);
    let false_free = free.det.total();
    let mut rows = Vec::new();
    for c in &cases {
        bar.set_message(c.spec.clone());
        let r = run_one(&sc, &origin, std::slice::from_ref(&c.spec), &root)?;
        bar.inc(1);
        let twin = match &c.twin {
            Some(t) => {
                let o = run_one(&sc, &origin, std::slice::from_ref(t), &root)?;
                bar.inc(1);
                Some(o)
            }
            None => None,
        };
        let kind = c.spec.split(':').nth(1).unwrap_or("");
        let row = &crate::faults::rows(
            &{
                let mut s = sc.clone();
                prepare(&mut s, &origin, std::slice::from_ref(&c.spec))?;
                s
            },
            &r.det,
        )[0];
        let detected = row["detected"].as_u64().unwrap_or(0);
        let injected = row["injected"].as_u64().unwrap_or(0);
        let expected = detection_of(kind);
        // detections of other kinds; gaps by their net samples (a late sample takes back
        // the gap it opened)
        let others = |follow_on: bool| -> u64 {
            r.det
                .counts
                .iter()
                .filter(|((_, k, _), _)| Some(k.as_str()) != expected.map(|e| e.name()))
                // a frozen stream is also a run of refused samples on the pad
                .filter(|((_, k, _), _)| !(kind == "freeze" && k == "implausible"))
                .filter(|((_, k, _), _)| crate::faults::follows_from(kind, k) == follow_on)
                .map(|(key, n)| {
                    if key.1 == "gap" {
                        r.det.samples.get(key).copied().unwrap_or(0)
                    } else {
                        *n
                    }
                })
                .sum()
        };
        let false_alarms = others(false);
        let follow_on = others(true);
        let nav_counts = r.det.service_counts.get("navigation");
        let lost = nav_counts.map_or(0, |m| {
            m.get("lost_at_handoff").copied().unwrap_or(0)
                + m.get("rereferenced").copied().unwrap_or(0)
        });
        let (dp, dv) = nav_diff(&r.last_nav, &free.last_nav).unwrap_or((f64::NAN, f64::NAN));
        let own = twin
            .as_ref()
            .and_then(|t| nav_diff(&r.last_nav, &t.last_nav));
        rows.push(serde_json::json!({
            "fault": c.spec,
            "injected": injected,
            "detected": detected,
            "detected_by": row["detected_by"],
            "missed": injected.saturating_sub(detected),
            "false_alarms": false_alarms,
            "follow_on": follow_on,
            "alignment_effect_arcsec": handoff_diff_arcsec(&r.handoff, &free.handoff),
            "position_effect_m": dp,
            "velocity_effect_mps": dv,
            "navigation_own_position_effect_m": own.map(|x| x.0),
            "navigation_own_velocity_effect_mps": own.map(|x| x.1),
            "increments_lost": lost,
        }));
    }
    bar.finish_and_clear();
    let text = table(&rows, false_free);
    print!("{text}");
    let v = serde_json::json!({
        "scenario": origin,
        "seed": sc.run.seed,
        "fault_free_detections": false_free,
        "cases": rows,
    });
    let jp = root.join("faults-matrix.json");
    std::fs::write(&jp, serde_json::to_string_pretty(&v)?)
        .with_context(|| format!("writing {}", jp.display()))?;
    let hp = root.join("faults-matrix.html");
    std::fs::write(&hp, html(&rows, &origin, false_free))
        .with_context(|| format!("writing {}", hp.display()))?;
    println!("matrix: {}   {}", jp.display(), hp.display());
    Ok(())
}

const COLS: [(&str, &str); 11] = [
    ("fault", "fault"),
    ("injected", "injected"),
    ("detected", "detected"),
    ("missed", "missed"),
    ("false_alarms", "false alarms"),
    ("follow_on", "follow-on"),
    ("alignment_effect_arcsec", "align Δ (″)"),
    ("position_effect_m", "pos Δ (m)"),
    ("velocity_effect_mps", "vel Δ (m/s)"),
    ("navigation_own_position_effect_m", "nav own pos Δ (m)"),
    ("increments_lost", "increments lost"),
];

fn cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            if x.abs() < 1e-3 && x != 0.0 {
                format!("{x:.2e}")
            } else {
                format!("{x:.3}")
            }
        }
        serde_json::Value::Null => "—".into(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn table(rows: &[serde_json::Value], false_free: u64) -> String {
    let mut s = format!(
        "fault matrix (fast mode, five processes; Δ against the fault-free run, which counted {false_free} detections)\n"
    );
    s += &format!("{:<58}", COLS[0].1);
    for (_, h) in &COLS[1..] {
        s += &format!(" {h:>17}");
    }
    s += "\n";
    for r in rows {
        s += &format!("{:<58}", cell(&r[COLS[0].0]));
        for (k, _) in &COLS[1..] {
            s += &format!(" {:>17}", cell(&r[*k]));
        }
        s += "\n";
    }
    s += "nav own Δ: against a run whose alignment alone saw the same fault (the same handoff): what the navigation itself made of it\n";
    s
}

fn html(rows: &[serde_json::Value], origin: &str, false_free: u64) -> String {
    let esc = |t: &str| {
        t.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    let mut s = format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>padnav fault matrix</title>\
         <style>body{{font-family:sans-serif}}td,th{{padding:2px 8px;border-bottom:1px solid #ccc}}\
         td{{text-align:right}}td.t{{text-align:left}}</style></head><body>\
         <h1>Fault matrix</h1><p>Scenario {}; fast mode through the five processes; each fault \
         against the same fault-free run (which counted {false_free} detections).</p>\
         <table id=\"tbl-fault-matrix\" data-points=\"{}\"><tr>",
        esc(origin),
        rows.len()
    );
    for (_, h) in &COLS {
        s += &format!("<th>{}</th>", esc(h));
    }
    s += "</tr>\n";
    for r in rows {
        s += "<tr>";
        for (i, (k, _)) in COLS.iter().enumerate() {
            let c = if i == 0 { " class=\"t\"" } else { "" };
            s += &format!("<td{c}>{}</td>", esc(&cell(&r[*k])));
        }
        s += "</tr>\n";
    }
    s + "</table></body></html>\n"
}
