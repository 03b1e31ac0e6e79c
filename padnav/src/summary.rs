//! The outcome of a chain run in one structure: what `padnav run` prints, what
//! `summary.json` holds, and what the report's summary table shows — one computation, so
//! the three cannot disagree.

use crate::command::run::{truth_state, ChainRun, Outcome};
use crate::pipeline::{euler_error_arcsec, nav_error};
use nalgebra::{Matrix3, Vector3};
use padnav_config::Scenario;
use padnav_messages::status::{EventKind, ServiceId};
use padnav_nav::orbit::{elements_from_ecef, OrbitalElements};
use padnav_runtime::Mode;
use padnav_telemetry::latency::{LatencySummary, Percentiles};
use padnav_telemetry::TelemetryCost;
use serde::Serialize;
use std::collections::BTreeMap;

/// `summary.json` file name in the run folder.
pub const SUMMARY_FILE: &str = "summary.json";
/// `report.html` file name in the run folder.
pub const REPORT_FILE: &str = "report.html";

#[derive(Debug, Clone, Serialize)]
pub struct RunFacts {
    pub run_id: String,
    pub scenario: String,
    pub mode: String,
    pub wait: String,
    pub seed: u64,
    pub samples: u64,
    pub mission_wall_s: f64,
    pub realtime_factor: f64,
    pub startup_s: f64,
    pub shutdown_s: f64,
    pub total_wall_s: f64,
    /// Optional services that ended during the run (the others went on).
    pub lost_services: Vec<String>,
    /// Why the recording ends early, if it does.
    pub recording_truncation: Option<String>,
    /// "FAULT INJECTION ON — …" when faults were injected.
    pub fault_injection: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct AlignmentFacts {
    pub handoff_sample: u64,
    /// Estimated − true attitude at the handoff, 3-2-1 Euler angles (arcsec).
    pub roll_error_arcsec: f64,
    pub pitch_error_arcsec: f64,
    pub yaw_error_arcsec: f64,
    pub liftoff_commanded_sample: Option<u64>,
    pub liftoff_detected_alignment_sample: Option<u64>,
    pub liftoff_detected_navigation_sample: Option<u64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct NavigationFacts {
    pub first_sample: u64,
    pub last_sample: u64,
    pub states: u64,
    /// Navigation − truth at the last state (separation).
    pub t_since_liftoff_s: f64,
    pub position_error_m: f64,
    pub position_error_n_m: f64,
    pub position_error_e_m: f64,
    pub position_error_d_m: f64,
    pub velocity_error_mps: f64,
    pub attitude_error_arcsec: f64,
    /// The state at separation (the OPM's): UTC epoch, ECEF position and Earth-relative
    /// velocity of the navigation and of the truth.
    pub separation: Option<padnav_telemetry::odm::Separation>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Orbit {
    pub a_km: f64,
    pub e: f64,
    pub inclination_deg: f64,
    pub raan_deg: f64,
    pub perigee_km: f64,
    pub apogee_km: f64,
}

impl From<&OrbitalElements> for Orbit {
    fn from(o: &OrbitalElements) -> Self {
        Orbit {
            a_km: o.a_m / 1e3,
            e: o.e,
            inclination_deg: o.incl_rad.to_degrees(),
            raan_deg: o.raan_rad.to_degrees(),
            perigee_km: o.perigee_alt_m / 1e3,
            apogee_km: o.apogee_alt_m / 1e3,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct OrbitPair {
    pub nav: Orbit,
    pub truth: Orbit,
}

#[derive(Debug, Clone, Serialize)]
pub struct AccountingRow {
    pub topic: String,
    pub source: String,
    pub received: u64,
    pub first: u64,
    pub last: u64,
    pub gaps: u64,
    pub dup: u64,
    pub ooo: u64,
}

/// Everything a chain run produced, in report units.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub run: RunFacts,
    pub alignment: Option<AlignmentFacts>,
    pub navigation: Option<NavigationFacts>,
    pub orbit: Option<OrbitPair>,
    /// Per hop, percentiles in µs (see padnav_telemetry::latency).
    pub latency: BTreeMap<String, Percentiles>,
    /// Sensor publish period − nominal period (µs).
    pub jitter: BTreeMap<String, Percentiles>,
    pub deadline_misses: Option<u64>,
    pub telemetry: Option<TelemetryCost>,
    pub accounting: Vec<AccountingRow>,
    /// Injected faults (none unless asked): one row per `[[faults]]` entry / `--fault`,
    /// `{index, spec, kind, target, injected, detected_by: {receiver: n}, detected}`.
    pub faults: Vec<serde_json::Value>,
    /// Every detection of the run, `[{service, kind, topic, count}]` (empty when nothing was
    /// wrong); telemetry's come from the recording.
    pub detections: Vec<serde_json::Value>,
    pub detections_total: u64,
    /// Per service, its named counts (samples accepted, rejected, missing, …).
    pub service_counts: BTreeMap<String, BTreeMap<String, u64>>,
}

/// Read a JSON file the telemetry service wrote, if it is there and sound.
fn read_json<T: serde::de::DeserializeOwned>(p: &std::path::Path) -> Option<T> {
    let text = std::fs::read_to_string(p).ok()?;
    match serde_json::from_str(&text) {
        Ok(v) => Some(v),
        Err(e) => {
            tracing::warn!("{}: {e}", p.display());
            None
        }
    }
}

/// The latency summary telemetry wrote beside the recording.
pub fn read_latency(dir: &std::path::Path) -> Option<LatencySummary> {
    read_json(&dir.join(padnav_telemetry::LATENCY_FILE))
}

/// Build the summary of a run from its decoded recording and the telemetry's files.
pub fn build(
    sc: &Scenario,
    scenario_name: &str,
    o: &Outcome,
    run: &ChainRun,
    mode: Mode,
) -> Summary {
    let t = &run.timings;
    let mission_s = sc.run.pad_duration_s + sc.run.flight_duration_s;
    let run_facts = RunFacts {
        run_id: run
            .dir
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        scenario: scenario_name.to_string(),
        mode: mode.name().into(),
        wait: sc.run.wait.name().into(),
        seed: sc.run.seed,
        samples: sc.pad_samples() + sc.flight_samples() + 1,
        mission_wall_s: t.mission_s,
        realtime_factor: mission_s / t.mission_s,
        startup_s: t.startup_s,
        shutdown_s: t.shutdown_s,
        total_wall_s: run.wall_s,
        lost_services: t.lost.clone(),
        recording_truncation: run.recording.truncation.clone(),
        fault_injection: crate::faults::banner(sc),
    };
    let tlm_det = crate::faults::recording_detections(&run.recording);
    let det = crate::faults::gather(&run.dir, run.timings.detections.as_ref(), &tlm_det);
    let event_sample = |kind: EventKind, source: Option<ServiceId>| {
        o.events
            .iter()
            .find(|e| e.kind == kind as u32 && source.is_none_or(|s| e.source == s as u32))
            .map(|e| e.header.sample_seq)
    };
    let alignment = o.handoff.as_ref().and_then(|h| {
        let k = h.header.sample_seq;
        let ts = truth_state(o.truth.get(&k)?);
        let g = padnav_frames::earth::ecef_to_geodetic(&ts.r_e_m);
        let c_true = padnav_frames::earth::c_n_e(g.lat_rad, g.lon_rad).transpose() * ts.c_b_e;
        let e = euler_error_arcsec(&Matrix3::from_fn(|i, j| h.c_b_n[i][j]), &c_true);
        Some(AlignmentFacts {
            handoff_sample: k,
            roll_error_arcsec: e[0],
            pitch_error_arcsec: e[1],
            yaw_error_arcsec: e[2],
            liftoff_commanded_sample: event_sample(EventKind::LiftoffCommanded, None),
            liftoff_detected_alignment_sample: event_sample(
                EventKind::LiftoffDetected,
                Some(ServiceId::Alignment),
            ),
            liftoff_detected_navigation_sample: event_sample(
                EventKind::LiftoffDetected,
                Some(ServiceId::Navigation),
            ),
        })
    });
    let (mut navigation, mut orbit) = (None, None);
    if let (Some(first), Some(last)) = (o.nav.first(), o.nav.last()) {
        if let Some(tr) = o.truth.get(&last.header.sample_seq) {
            let ts = truth_state(tr);
            let e = nav_error(last, &ts, sc.run.flight_duration_s);
            navigation = Some(NavigationFacts {
                first_sample: first.header.sample_seq,
                last_sample: last.header.sample_seq,
                states: o.nav.len() as u64,
                t_since_liftoff_s: e.t_since_liftoff_s,
                position_error_m: e.pos_m,
                position_error_n_m: e.pos_ned_m[0],
                position_error_e_m: e.pos_ned_m[1],
                position_error_d_m: e.pos_ned_m[2],
                velocity_error_mps: e.vel_mps,
                attitude_error_arcsec: e.att_total_arcsec,
                separation: padnav_telemetry::odm::separation(&run.recording).ok(),
            });
            let on = elements_from_ecef(
                &Vector3::from(last.r_e_m),
                &Vector3::from(last.v_e_mps),
                ts.t_s,
            );
            let ot = elements_from_ecef(&ts.r_e_m, &ts.v_e_mps, ts.t_s);
            orbit = Some(OrbitPair {
                nav: Orbit::from(&on),
                truth: Orbit::from(&ot),
            });
        }
    }
    let lat = read_latency(&run.dir);
    let latency = lat
        .as_ref()
        .map(|l| l.hops.iter().cloned().collect())
        .unwrap_or_default();
    let jitter = lat
        .as_ref()
        .and_then(|l| l.period_error.clone())
        .map(|p| BTreeMap::from([("sensor period error".to_string(), p)]))
        .unwrap_or_default();
    let accounting = o
        .accounting
        .topics
        .iter()
        .filter(|(_, _, a)| a.received > 0)
        .map(|(topic, src, a)| AccountingRow {
            topic: topic.name().into(),
            source: if *src == 0 {
                String::new()
            } else {
                padnav_telemetry::accounting::SOURCE_NAMES
                    .get(*src as usize)
                    .unwrap_or(&"?")
                    .to_string()
            },
            received: a.received,
            first: a.first.unwrap_or(0),
            last: a.last.unwrap_or(0),
            gaps: a.missing,
            dup: a.duplicates,
            ooo: a.out_of_order,
        })
        .collect();
    Summary {
        run: run_facts,
        alignment,
        navigation,
        orbit,
        latency,
        jitter,
        deadline_misses: lat
            .as_ref()
            .filter(|l| l.mode == "realtime")
            .map(|l| l.deadline_misses),
        telemetry: read_json(&run.dir.join(padnav_telemetry::COST_FILE)),
        accounting,
        faults: crate::faults::rows(sc, &det),
        detections: crate::faults::detection_rows(&det),
        detections_total: det.total(),
        service_counts: det.service_counts,
    }
}
