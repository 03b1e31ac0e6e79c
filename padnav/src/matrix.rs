//! The standard fault matrix (`padnav faults matrix`): each fault of the standard set run
//! through the five processes (fast mode) against the same fault-free run; what was
//! injected, detected, missed, falsely alarmed, and what it did to the alignment at liftoff
//! and the navigation at separation.

use crate::chain::processes::run_processes;
use crate::compare::{handoff_diff_arcsec, nav_diff};
use crate::faults::{detection_of, gather, prepare, RunDetections};
use anyhow::{Context, Result};
use padnav_config::Scenario;
use padnav_messages::{AlignHandoff, NavState};
use padnav_runtime::Mode;
use std::path::{Path, PathBuf};

/// One case of the standard set: the fault, and its twin with the same fault directed at
/// the alignment only (the same handoff, so the navigation's own response shows apart).
pub(crate) struct Case {
    pub spec: String,
    pub twin: Option<String>,
}

pub(crate) fn standard_set(sc: &Scenario) -> Vec<Case> {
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
pub(crate) struct Outcome {
    handoff: Option<AlignHandoff>,
    last_nav: Option<NavState>,
    det: RunDetections,
    /// How the run ended (`None`: completed).
    failed: Option<String>,
}

pub(crate) fn run_one(
    base: &Scenario,
    origin: &str,
    faults: &[String],
    root: &Path,
) -> Result<Outcome> {
    run_one_keep(base, origin, faults, root, true)
}

/// [`run_one`], removing the run's folder after reading it unless `keep`.
pub(crate) fn run_one_keep(
    base: &Scenario,
    origin: &str,
    faults: &[String],
    root: &Path,
    keep: bool,
) -> Result<Outcome> {
    let mut sc = base.clone();
    prepare(&mut sc, origin, faults)?;
    let run = run_processes(&sc, Mode::Fast, root, false)
        .with_context(|| format!("running with {faults:?}"))?;
    let o = crate::chain::Outcome::read(&run.dir, &sc)?;
    let tlm = o.as_ref().map_or_else(
        || padnav_runtime::detect::Detections::new(padnav_messages::status::ServiceId::Telemetry),
        |o| o.tlm_detections.clone(),
    );
    let det = gather(&run.dir, Some(&run.report.detections), &tlm);
    if !keep {
        std::fs::remove_dir_all(&run.dir)
            .with_context(|| format!("removing {}", run.dir.display()))?;
    }
    Ok(Outcome {
        handoff: o.as_ref().and_then(|o| o.handoff),
        last_nav: o.as_ref().and_then(|o| o.nav_last),
        det,
        failed: match &run.report.end {
            crate::flightctl::End::Completed => None,
            crate::flightctl::End::Failed(why) => Some(why.clone()),
        },
    })
}

/// Columns: JSON key, heading, unit of its numbers (`None`: text or counts).
const COLS: [(&str, &str, Option<&str>); 11] = [
    ("fault", "fault", None),
    ("injected", "injected", None),
    ("detected", "detected", None),
    ("missed", "missed", None),
    ("false_alarms", "false alarms", None),
    ("follow_on", "follow-on", None),
    ("alignment_effect_arcsec", "align Δ (″)", Some("arcsec")),
    ("position_effect_m", "pos Δ (m)", Some("m")),
    ("velocity_effect_mps", "vel Δ (m/s)", Some("m/s")),
    (
        "navigation_own_position_effect_m",
        "nav own pos Δ (m)",
        Some("m"),
    ),
    ("increments_lost", "increments lost", None),
];

/// A cell: a number in its column's unit precision ([`crate::report::fmt`]), counts as
/// integers, absent values as `—`.
fn cell(v: &serde_json::Value, unit: Option<&str>) -> String {
    match v {
        serde_json::Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            crate::report::fmt::unit(x, unit.unwrap_or("ratio"))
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
    for (_, h, _) in &COLS[1..] {
        s += &format!(" {h:>17}");
    }
    s += "\n";
    for r in rows {
        s += &format!("{:<58}", cell(&r[COLS[0].0], None));
        for (k, _, u) in &COLS[1..] {
            s += &format!(" {:>17}", cell(&r[*k], *u));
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
         td{{text-align:right;white-space:nowrap}}td.t{{text-align:left}}</style></head><body>\
         <h1>Fault matrix</h1><p>Scenario {}; fast mode through the five processes; each fault \
         against the same fault-free run (which counted {false_free} detections).</p>\
         <table id=\"tbl-fault-matrix\" data-points=\"{}\"><tr>",
        esc(origin),
        rows.len()
    );
    for (_, h, _) in &COLS {
        s += &format!("<th>{}</th>", esc(h));
    }
    s += "</tr>\n";
    for r in rows {
        s += "<tr>";
        for (i, (k, _, u)) in COLS.iter().enumerate() {
            let c = match (i, u) {
                (0, _) => " class=\"t\"".to_string(),
                (_, Some(u)) if r[*k].is_f64() => format!(" data-unit=\"{u}\""),
                _ => String::new(),
            };
            s += &format!("<td{c}>{}</td>", esc(&cell(&r[*k], *u)));
        }
        s += "</tr>\n";
    }
    s + "</table></body></html>\n"
}

/// The matrix: one row per case of the standard set.
pub struct Matrix {
    pub origin: String,
    pub seed: u64,
    /// Detections of the fault-free run (false alarms of the baseline).
    pub fault_free_detections: u64,
    pub rows: Vec<serde_json::Value>,
}

/// Run the standard set against one fault-free run of `sc` (each run's folder under
/// `root`); `progress(case, runs done, runs)` before each run.
pub fn run(
    sc: &Scenario,
    origin: &str,
    root: &Path,
    progress: &mut dyn FnMut(&str, usize, usize),
) -> Result<Matrix> {
    let cases = standard_set(sc);
    // every case checked before the first run
    for c in &cases {
        let mut s = sc.clone();
        prepare(&mut s, origin, std::slice::from_ref(&c.spec))?;
    }
    let runs = 1 + cases.len() + cases.iter().filter(|c| c.twin.is_some()).count();
    progress("fault-free", 0, runs);
    let mut done = 0;
    let free = run_one(sc, origin, &[], root)?;
    done += 1;
    let false_free = free.det.total();
    let mut rows = Vec::new();
    for c in &cases {
        progress(&c.spec, done, runs);
        let r = run_one(sc, origin, std::slice::from_ref(&c.spec), root)?;
        done += 1;
        let twin = match &c.twin {
            Some(t) => {
                let o = run_one(sc, origin, std::slice::from_ref(t), root)?;
                done += 1;
                Some(o)
            }
            None => None,
        };
        rows.push(case_row(sc, origin, &c.spec, &free, &r, twin.as_ref())?);
    }
    Ok(Matrix {
        origin: origin.to_string(),
        seed: sc.run.seed,
        fault_free_detections: false_free,
        rows,
    })
}

/// What makes the matrix fail its own check, one line per case (empty: it holds): a case
/// that injected nothing tests nothing; a missed detection, a false alarm, a failed run, or
/// a fault-free run with any detection.
pub fn problems(m: &Matrix) -> Vec<String> {
    let mut v = Vec::new();
    if m.fault_free_detections > 0 {
        v.push(format!(
            "the fault-free run counted {} detections (false alarms of the baseline)",
            m.fault_free_detections
        ));
    }
    for r in &m.rows {
        let fault = r["fault"].as_str().unwrap_or("?");
        let n = |k: &str| r[k].as_u64().unwrap_or(0);
        if n("injected") == 0 {
            v.push(format!("{fault}: injected nothing, so it tests nothing"));
        }
        if n("missed") > 0 {
            v.push(format!(
                "{fault}: {} of {} missed",
                n("missed"),
                n("injected")
            ));
        }
        if n("false_alarms") > 0 {
            v.push(format!("{fault}: {} false alarms", n("false_alarms")));
        }
        if r["run_failed"].as_bool().unwrap_or(false) {
            v.push(format!("{fault}: the run failed"));
        }
    }
    v
}

/// The row of one case: its run `r` (and `twin`) against the fault-free run `free`.
pub(crate) fn case_row(
    sc: &Scenario,
    origin: &str,
    spec: &str,
    free: &Outcome,
    r: &Outcome,
    twin: Option<&Outcome>,
) -> Result<serde_json::Value> {
    let kind = spec.split(':').nth(1).unwrap_or("");
    let row = &crate::faults::rows(
        &{
            let mut s = sc.clone();
            prepare(&mut s, origin, &[spec.to_string()])?;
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
        m.get("lost_at_handoff").copied().unwrap_or(0) + m.get("rereferenced").copied().unwrap_or(0)
    });
    let (dp, dv) = nav_diff(&r.last_nav, &free.last_nav).unwrap_or((f64::NAN, f64::NAN));
    let own = twin
        .as_ref()
        .and_then(|t| nav_diff(&r.last_nav, &t.last_nav));
    Ok(serde_json::json!({
        "fault": spec,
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
        "run_failed": r.failed,
    }))
}

/// The matrix as a text table.
pub fn text(m: &Matrix) -> String {
    table(&m.rows, m.fault_free_detections)
}

/// Write `faults-matrix.json` and `faults-matrix.html` into `root`; returns their paths.
pub fn write(root: &Path, m: &Matrix) -> Result<(PathBuf, PathBuf)> {
    let v = serde_json::json!({
        "scenario": m.origin,
        "seed": m.seed,
        "fault_free_detections": m.fault_free_detections,
        "cases": m.rows,
    });
    let jp = root.join("faults-matrix.json");
    std::fs::write(&jp, serde_json::to_string_pretty(&v)?)
        .with_context(|| format!("writing {}", jp.display()))?;
    let hp = root.join("faults-matrix.html");
    std::fs::write(&hp, html(&m.rows, &m.origin, m.fault_free_detections))
        .with_context(|| format!("writing {}", hp.display()))?;
    Ok((jp, hp))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matrix(rows: Vec<serde_json::Value>, fault_free: u64) -> Matrix {
        Matrix {
            origin: "test".into(),
            seed: 1,
            fault_free_detections: fault_free,
            rows,
        }
    }

    fn row(fault: &str, injected: u64, detected: u64, false_alarms: u64) -> serde_json::Value {
        serde_json::json!({"fault": fault, "injected": injected, "detected": detected,
            "missed": injected.saturating_sub(detected), "false_alarms": false_alarms,
            "run_failed": false})
    }

    #[test]
    fn a_case_that_injected_nothing_fails_the_matrix_naming_it() {
        let m = matrix(
            vec![
                row("imu/samples:drop:p=0.01", 10, 10, 0),
                row("health/heartbeat:corrupt:p=0.2", 0, 0, 0),
            ],
            0,
        );
        let p = problems(&m);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(p[0].starts_with("health/heartbeat:corrupt:p=0.2: injected nothing"));
    }

    #[test]
    fn misses_false_alarms_and_a_noisy_baseline_fail_it() {
        let m = matrix(vec![row("a", 10, 9, 0), row("b", 5, 5, 2)], 3);
        let p = problems(&m);
        assert_eq!(p.len(), 3, "{p:?}");
        assert!(matrix(vec![row("a", 10, 10, 0)], 0).rows.len() == 1);
        assert!(problems(&matrix(vec![row("a", 10, 10, 0)], 0)).is_empty());
    }
}
