//! The outcome of a chain run in one structure: what `padnav run` prints, what
//! `summary.json` holds, and what the report's summary table shows — one computation, so
//! the three cannot disagree. Its verdict ([`crate::verdict`]) is the first and the last
//! line printed.
//!
//! This is also the one place the run folder's files are named: the products padnav writes
//! ([`SUMMARY_FILE`], [`REPORT_FILE`], [`SCENARIO_FILE`]) and, by their crates' constants,
//! what the services leave there (the recording's segments, latency, telemetry cost, the
//! XTCE definition, the navigation's own account, each service's fault account).

use crate::chain::{truth_state, ChainRun, Outcome};
pub use crate::compare::Orbit;
use crate::compare::{euler_error_arcsec, nav_error};
use crate::flightctl::{End, Fate};
use crate::verdict::{Evidence, FaultInjection, OwnAccounts, Reason, Verdict};
use anyhow::{Context, Result};
use nalgebra::{Matrix3, Vector3};
use padnav_config::Scenario;
use padnav_frames::units::ARCSEC;
use padnav_messages::status::{EventKind, ServiceId};
use padnav_nav::orbit::elements_from_ecef;
use padnav_telemetry::latency::{LatencySummary, Percentiles};
use padnav_telemetry::TelemetryCost;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// `summary.json`: everything printed, in numbers.
pub const SUMMARY_FILE: &str = "summary.json";
/// `report.html`: the run's page.
pub const REPORT_FILE: &str = "report.html";
/// `scenario.toml`: the resolved scenario every process of the run read.
pub const SCENARIO_FILE: &str = "scenario.toml";
/// What the services write beside them (owned by their crates).
pub const SERVICE_FILES: [&str; 5] = [
    padnav_telemetry::RECORDING_FILE,
    padnav_telemetry::LATENCY_FILE,
    padnav_telemetry::COST_FILE,
    padnav_telemetry::XTCE_FILE,
    padnav_nav::FINAL_STATE_FILE,
];

#[derive(Debug, Clone, Serialize)]
pub struct RunFacts {
    pub run_id: String,
    pub scenario: String,
    pub mode: String,
    pub wait: String,
    pub seed: u64,
    /// Samples the mission has (0..=liftoff + flight).
    pub samples: u64,
    /// From Start to every producer DONE (s); absent when the mission did not finish.
    pub mission_wall_s: Option<f64>,
    pub realtime_factor: Option<f64>,
    /// From the services' launch to the Start command: their ports made and attached (s).
    pub startup_s: Option<f64>,
    pub shutdown_s: Option<f64>,
    pub total_wall_s: f64,
    /// Optional services that ended during the run (the others went on).
    pub lost_services: Vec<String>,
    /// Why the recording is incomplete, if it is.
    pub recording_truncation: Option<String>,
    /// "FAULT INJECTION ON — …" when faults were injected.
    pub fault_injection: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct AlignmentFacts {
    pub handoff_sample: u64,
    /// The handoff's attitude of B in N, 3-2-1 Euler angles (deg), and its own 1σ tilt and
    /// azimuth uncertainty (arcsec): products of the flight software alone (absent when
    /// only the alignment's own account of the handoff exists).
    pub attitude_rpy_deg: Option<[f64; 3]>,
    pub tilt_sigma_arcsec: Option<f64>,
    pub yaw_sigma_arcsec: Option<f64>,
    /// Estimated − true attitude at the handoff, 3-2-1 Euler angles (arcsec); absent
    /// without the truth at that sample.
    pub roll_error_arcsec: Option<f64>,
    pub pitch_error_arcsec: Option<f64>,
    pub yaw_error_arcsec: Option<f64>,
    pub liftoff_commanded_sample: Option<u64>,
    pub liftoff_detected_alignment_sample: Option<u64>,
    pub liftoff_detected_navigation_sample: Option<u64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct NavigationFacts {
    pub first_sample: u64,
    pub last_sample: u64,
    pub states: u64,
    /// Time of the last integrated sample since liftoff (s).
    pub t_since_liftoff_s: f64,
    /// Whether the last state is the mission's last sample (satellite separation).
    pub at_separation: bool,
    /// Navigation − truth at the last state, in the true position's NED; absent without
    /// the truth at that sample.
    pub position_error_m: Option<f64>,
    pub position_error_n_m: Option<f64>,
    pub position_error_e_m: Option<f64>,
    pub position_error_d_m: Option<f64>,
    pub velocity_error_mps: Option<f64>,
    pub attitude_error_arcsec: Option<f64>,
    /// The navigation's own claimed 1σ at the last state (its error covariance, on
    /// nav/state): position N, E, D (m), velocity (m/s), attitude about N, E, D (arcsec);
    /// absent when it claims none.
    pub claimed_position_sigma_ned_m: Option<[f64; 3]>,
    pub claimed_velocity_sigma_ned_mps: Option<[f64; 3]>,
    pub claimed_attitude_sigma_arcsec: Option<[f64; 3]>,
    /// The state at separation (the OPM's): UTC epoch, ECEF position and Earth-relative
    /// velocity of the navigation and of the truth; absent when the last state is not the
    /// separation or the recording has no time correlation.
    pub separation: Option<padnav_telemetry::odm::Separation>,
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
    pub corrupt: u64,
}

/// One quantity of the flight test (Figs. 17–20) over the compared GPS fixes; in
/// `summary.json` under its name with its unit in the keys (`ins_minus_gps_rms_m`, …).
#[derive(Debug, Clone)]
pub struct FlightTestQuantity {
    pub quantity: String,
    pub unit: String,
    /// The unit's key suffix (`m`, `mps`, `deg`).
    pub key_unit: String,
    /// INS − GPS: RMS and largest magnitude.
    pub ins_minus_gps: Option<crate::chain::flight_test::Stat>,
    /// RMS of the GPS's own 1σ of the quantity at those fixes.
    pub gps_sigma_rms: Option<f64>,
    /// INS − truth at the same instants (absent without truth).
    pub ins_minus_truth: Option<crate::chain::flight_test::Stat>,
    /// GPS − truth, the GPS's own error (absent without truth).
    pub gps_error: Option<crate::chain::flight_test::Stat>,
    /// (GPS − truth) / the GPS's 1σ: RMS ≈ 1 when the receiver's 1σ is right.
    pub gps_error_normalized: Option<crate::chain::flight_test::Stat>,
}

/// The flight-test view (the paper's Figs. 13–20): what the flight software and a GPS show
/// without truth, with the truth-based numbers beside it where the truth exists.
#[derive(Debug, Clone, Serialize)]
pub struct FlightTestFacts {
    /// The alignment's filtered residuals e_f (the LPF's output) at liftoff, about N, E, D
    /// (arcsec), taken as its error by the flight test (the paper: within 4″).
    pub residual_at_liftoff_arcsec: Option<[f64; 3]>,
    /// Their mean over the last 10 s before liftoff (the reference's quantization noise
    /// averaged out), N, E, D (arcsec).
    pub residual_mean_10s_arcsec: Option<[f64; 3]>,
    /// The true alignment error at liftoff in the residual's convention (the rotation from
    /// the estimate to the truth, N, E, D, arcsec); absent without truth.
    pub true_alignment_error_arcsec: Option<[f64; 3]>,
    /// The GPS receiver's messages: fixes, outages, refusals.
    pub gps: crate::chain::flight_test::GpsTally,
    /// The `gps/fix` accounting: messages missing from the sequence (lost, or arrived with
    /// a failed CRC, which the accounting also counts under `gps_corrupt`) and CRC failures.
    pub gps_gaps: u64,
    pub gps_corrupt: u64,
    /// Altitude, speed, vertical and horizontal flight-path angle, INS − GPS.
    #[serde(serialize_with = "quantities_json")]
    pub quantities: Vec<FlightTestQuantity>,
}

/// `{"altitude": {"fixes": n, "ins_minus_gps_rms_m": …, "ins_minus_gps_max_m": …,
/// "gps_sigma_rms_m": …, "ins_minus_truth_rms_m": …, "ins_minus_truth_max_m": …,
/// "gps_error_rms_m": …, "gps_error_max_m": …}, …}` (absent values left out).
fn quantities_json<S: serde::Serializer>(
    q: &[FlightTestQuantity],
    s: S,
) -> Result<S::Ok, S::Error> {
    let mut m = serde_json::Map::new();
    for q in q {
        let u = &q.key_unit;
        let mut o = serde_json::Map::new();
        o.insert("fixes".into(), q.ins_minus_gps.map_or(0, |d| d.n).into());
        for (what, st) in [
            ("ins_minus_gps", q.ins_minus_gps),
            ("ins_minus_truth", q.ins_minus_truth),
            ("gps_error", q.gps_error),
        ] {
            if let Some(st) = st {
                o.insert(format!("{what}_rms_{u}"), st.rms.into());
                o.insert(format!("{what}_max_{u}"), st.max_abs.into());
            }
        }
        if let Some(st) = q.gps_error_normalized {
            o.insert("gps_error_normalized_rms_ratio".into(), st.rms.into());
            o.insert("gps_error_normalized_max_ratio".into(), st.max_abs.into());
        }
        if let Some(x) = q.gps_sigma_rms {
            o.insert(format!("gps_sigma_rms_{u}"), x.into());
        }
        m.insert(q.quantity.clone(), serde_json::Value::Object(o));
    }
    serde::Serialize::serialize(&serde_json::Value::Object(m), s)
}

/// What flightctl saw of the run.
#[derive(Debug, Clone, Serialize)]
pub struct SequenceFacts {
    /// `completed`, or why the run failed.
    pub end: String,
    pub started: bool,
    /// What became of each service.
    pub services: Vec<Fate>,
    /// The process faults and restarts carried out, in order.
    pub process_faults: Vec<String>,
}

/// Everything a chain run produced, in report units.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// NOMINAL, DEGRADED or FAILED ([`crate::verdict`]).
    pub verdict: Verdict,
    /// The named checks it was drawn from.
    pub reasons: Vec<Reason>,
    pub run: RunFacts,
    pub sequence: SequenceFacts,
    /// The alignment's handoff (absent when there was none).
    pub alignment: Option<AlignmentFacts>,
    /// The navigation's states (absent when it never integrated).
    pub navigation: Option<NavigationFacts>,
    /// The flight-test metrics (absent without a recording).
    pub flight_test: Option<FlightTestFacts>,
    /// The orbit of the last state, when it is the separation state and truth exists.
    pub orbit: Option<OrbitPair>,
    /// The navigation's own orbit at separation (with or without truth).
    pub orbit_navigation: Option<Orbit>,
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
    /// Real time: each service's scheduling as the kernel granted it, and what it refused.
    pub realtime: Option<padnav_runtime::realtime::RunScheduling>,
}

/// Read a JSON file a service wrote, if it is there and sound.
fn read_json<T: serde::de::DeserializeOwned>(p: &Path) -> Option<T> {
    let text = std::fs::read_to_string(p).ok()?;
    match serde_json::from_str(&text) {
        Ok(v) => Some(v),
        Err(e) => {
            tracing::warn!("{}: {e}", p.display());
            None
        }
    }
}

/// What the alignment and the navigation wrote of their own products at their end.
pub fn own_accounts(dir: &Path) -> OwnAccounts {
    let a = read_json::<serde_json::Value>(&dir.join(padnav_align::HANDOFF_FILE));
    let n = read_json::<serde_json::Value>(&dir.join(padnav_nav::FINAL_STATE_FILE));
    OwnAccounts {
        handoff: a.as_ref().and_then(|v| {
            let h = &v["handoff"];
            Some((
                h["sample_seq"].as_u64()?,
                h["status"].as_u64().unwrap_or(0) as u32,
            ))
        }),
        nav: n.as_ref().and_then(|v| {
            Some((
                v["first_integrated_sample"].as_u64()?,
                v["last_integrated_sample"].as_u64()?,
                v["last_state"]["samples_missing"].as_u64().unwrap_or(0),
                v["last_state"]["status"].as_u64().unwrap_or(0) as u32,
            ))
        }),
    }
}

/// Detections on the data path: every one but what a process fault or crash explains by
/// itself (the dead node, its restart, the heartbeat silence, and what the replacement
/// sends again), which the verdict's services check judges.
fn data_path_detections(det: &crate::faults::RunDetections, records_dropped: u64) -> u64 {
    let process = [
        EventKind::DeadNode,
        EventKind::Restarted,
        EventKind::HeartbeatLoss,
    ];
    let crashed = det.counts.iter().any(|((_, k, _), n)| {
        *n > 0 && (k == EventKind::DeadNode.name() || k == EventKind::Restarted.name())
    });
    det.counts
        .iter()
        .filter(|((_, k, _), _)| !process.iter().any(|p| p.name() == k))
        // a replacement re-publishes its states from its checkpoint: duplicates and late
        // ones for the recorder, explained by the restart
        .filter(|((s, k, _), _)| {
            !(crashed
                && s == "telemetry"
                && (k == EventKind::Duplicate.name()
                    || k == EventKind::OutOfOrder.name()
                    || k == EventKind::Gap.name()))
        })
        // records the recorder dropped for a slow disk leave gaps in the recording: the
        // recording check names them, they are no detection of the data path
        .filter(|((s, k, _), _)| {
            !(records_dropped > 0 && s == "telemetry" && k == EventKind::Gap.name())
        })
        .map(|(_, n)| n)
        .sum()
}

/// The latency summary telemetry wrote beside the recording.
pub fn read_latency(dir: &Path) -> Option<LatencySummary> {
    read_json(&dir.join(padnav_telemetry::LATENCY_FILE))
}

/// Build the summary of a run: its outcome as recorded (`None`: no recording), flightctl's
/// report, and the files the services wrote.
pub fn build(sc: &Scenario, scenario_name: &str, o: Option<&Outcome>, run: &ChainRun) -> Summary {
    let rep = &run.report;
    let mission_s = sc.run.pad_duration_s + sc.run.flight_duration_s;
    let dt = sc.dt_s();
    let liftoff = sc.pad_samples();
    let end = liftoff + sc.flight_samples();
    let run_facts = RunFacts {
        run_id: run
            .dir
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        scenario: scenario_name.to_string(),
        mode: run.mode.name().into(),
        wait: sc.run.wait.name().into(),
        seed: sc.run.seed,
        samples: end + 1,
        mission_wall_s: rep.mission_s,
        realtime_factor: rep.mission_s.map(|m| mission_s / m.max(1e-9)),
        startup_s: rep.startup_s,
        shutdown_s: rep.shutdown_s,
        total_wall_s: run.wall_s,
        lost_services: rep
            .fates
            .iter()
            .filter(|f| f.down_at_end && f.died.is_some())
            .filter(|f| {
                padnav_runtime::plan::OPTIONAL
                    .iter()
                    .any(|s| s.name() == f.service)
            })
            .map(|f| format!("{} {}", f.service, f.died.clone().unwrap_or_default()))
            .collect(),
        recording_truncation: o.and_then(|o| o.truncation.clone()),
        fault_injection: crate::faults::banner(sc),
    };
    let tlm_det = o
        .map(|o| o.tlm_detections.clone())
        .unwrap_or_else(|| padnav_runtime::detect::Detections::new(ServiceId::Telemetry));
    let det = crate::faults::gather(&run.dir, Some(&rep.detections), &tlm_det);
    let first_event = |kind: EventKind, source: Option<ServiceId>| {
        let o = o?;
        o.first_event
            .iter()
            .filter(|((k, s), _)| *k == kind as u32 && source.is_none_or(|x| *s == x as u32))
            .map(|(_, k)| *k)
            .min()
    };
    let alignment = o.and_then(|o| {
        let h = o.handoff?;
        let k = h.header.sample_seq;
        let e = o.truth_at_handoff.as_ref().map(|t| {
            let ts = truth_state(t);
            let g = padnav_frames::earth::ecef_to_geodetic(&ts.r_e_m);
            let c_true = padnav_frames::earth::c_n_e(g.lat_rad, g.lon_rad).transpose() * ts.c_b_e;
            euler_error_arcsec(&Matrix3::from_fn(|i, j| h.c_b_n[i][j]), &c_true)
        });
        let (r, p, y) =
            padnav_frames::rot::euler321_from_dcm(&Matrix3::from_fn(|i, j| h.c_b_n[i][j]));
        Some(AlignmentFacts {
            handoff_sample: k,
            attitude_rpy_deg: Some([r.to_degrees(), p.to_degrees(), y.to_degrees()]),
            tilt_sigma_arcsec: Some(h.tilt_sigma_rad / padnav_frames::units::ARCSEC),
            yaw_sigma_arcsec: Some(h.yaw_sigma_rad / padnav_frames::units::ARCSEC),
            roll_error_arcsec: e.map(|e| e[0]),
            pitch_error_arcsec: e.map(|e| e[1]),
            yaw_error_arcsec: e.map(|e| e[2]),
            liftoff_commanded_sample: first_event(EventKind::LiftoffCommanded, None),
            liftoff_detected_alignment_sample: first_event(
                EventKind::LiftoffDetected,
                Some(ServiceId::Alignment),
            ),
            liftoff_detected_navigation_sample: first_event(
                EventKind::LiftoffDetected,
                Some(ServiceId::Navigation),
            ),
        })
    });
    let (mut navigation, mut orbit, mut orbit_navigation) = (None, None, None);
    if let Some((o, first, last)) = o.and_then(|o| Some((o, o.nav_first?, o.nav_last?))) {
        let k = last.header.sample_seq;
        let t_since = (k as f64 - liftoff as f64) * dt;
        let truth = o
            .truth_at_nav_last
            .filter(|t| t.header.sample_seq == k)
            .map(|t| truth_state(&t));
        let e = truth.as_ref().map(|ts| nav_error(&last, ts, t_since));
        let at_separation = k == end;
        navigation = Some(NavigationFacts {
            first_sample: first.header.sample_seq,
            last_sample: k,
            states: o.nav_states,
            t_since_liftoff_s: t_since,
            at_separation,
            position_error_m: e.map(|e| e.pos_m),
            position_error_n_m: e.map(|e| e.pos_ned_m[0]),
            position_error_e_m: e.map(|e| e.pos_ned_m[1]),
            position_error_d_m: e.map(|e| e.pos_ned_m[2]),
            velocity_error_mps: e.map(|e| e.vel_mps),
            attitude_error_arcsec: e.map(|e| e.att_total_arcsec),
            claimed_position_sigma_ned_m: finite3(last.pos_sigma_ned_m),
            claimed_velocity_sigma_ned_mps: finite3(last.vel_sigma_ned_mps),
            claimed_attitude_sigma_arcsec: finite3(last.att_sigma_ned_rad.map(|v| v / ARCSEC)),
            separation: o
                .ascent
                .as_ref()
                .filter(|_| at_separation)
                .and_then(|a| padnav_telemetry::odm::separation_of(a).ok()),
        });
        if at_separation {
            orbit_navigation = Some(Orbit::from(&elements_from_ecef(
                &Vector3::from(last.r_e_m),
                &Vector3::from(last.v_e_mps),
                k as f64 * dt,
            )));
        }
        if let (true, Some(ts)) = (at_separation, truth) {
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
    // the services' own accounts where the recording lacks their products
    let own = own_accounts(&run.dir);
    let alignment = alignment.or_else(|| {
        let (k, _) = own.handoff?;
        Some(AlignmentFacts {
            handoff_sample: k,
            attitude_rpy_deg: None,
            tilt_sigma_arcsec: None,
            yaw_sigma_arcsec: None,
            roll_error_arcsec: None,
            pitch_error_arcsec: None,
            yaw_error_arcsec: None,
            liftoff_commanded_sample: first_event(EventKind::LiftoffCommanded, None),
            liftoff_detected_alignment_sample: None,
            liftoff_detected_navigation_sample: None,
        })
    });
    if navigation.is_none() {
        if let Some((k0, k1, _, _)) = own.nav {
            navigation = Some(NavigationFacts {
                first_sample: k0,
                last_sample: k1,
                states: k1.saturating_sub(k0) + 1,
                t_since_liftoff_s: (k1 as f64 - liftoff as f64) * dt,
                at_separation: k1 == end,
                position_error_m: None,
                position_error_n_m: None,
                position_error_e_m: None,
                position_error_d_m: None,
                velocity_error_mps: None,
                attitude_error_arcsec: None,
                claimed_position_sigma_ned_m: None,
                claimed_velocity_sigma_ned_mps: None,
                claimed_attitude_sigma_arcsec: None,
                separation: None,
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
        .map(|o| {
            o.accounting
                .topics
                .iter()
                .filter(|(_, _, a)| a.received > 0 || a.corrupt > 0)
                .map(|(topic, src, a)| AccountingRow {
                    topic: topic.name().into(),
                    source: if *src == 0 {
                        String::new()
                    } else {
                        ServiceId::from_u32(*src)
                            .map_or("?", |s| s.name())
                            .to_string()
                    },
                    received: a.received,
                    first: a.first.unwrap_or(0),
                    last: a.last.unwrap_or(0),
                    gaps: a.missing,
                    dup: a.duplicates,
                    ooo: a.out_of_order,
                    corrupt: a.corrupt,
                })
                .collect()
        })
        .unwrap_or_default();
    let fault_rows = crate::faults::rows(sc, &det);
    let injections: Vec<FaultInjection> = fault_rows
        .iter()
        .map(|f| FaultInjection {
            index: f["index"].as_u64().unwrap_or(0) as usize,
            spec: f["spec"].as_str().unwrap_or("").to_string(),
            injected: f["injected"].as_u64().unwrap_or(0),
        })
        .collect();
    let records_dropped = read_json::<TelemetryCost>(&run.dir.join(padnav_telemetry::COST_FILE))
        .map_or(0, |c| c.records_dropped);
    let reasons = crate::verdict::checks(&Evidence {
        sc,
        report: rep,
        outcome: o,
        faults: &injections,
        detections_total: data_path_detections(&det, records_dropped),
        own: &own,
        records_dropped,
    });
    Summary {
        verdict: crate::verdict::verdict(&reasons),
        reasons,
        run: run_facts,
        sequence: SequenceFacts {
            end: match &rep.end {
                End::Completed => "completed".into(),
                End::Failed(why) => why.clone(),
            },
            started: rep.started,
            services: rep.fates.clone(),
            process_faults: rep.log.clone(),
        },
        alignment,
        navigation,
        flight_test: o.map(flight_test_facts),
        orbit,
        orbit_navigation,
        latency,
        jitter,
        deadline_misses: lat
            .as_ref()
            .filter(|l| l.mode == "realtime")
            .map(|l| l.deadline_misses),
        telemetry: read_json(&run.dir.join(padnav_telemetry::COST_FILE)),
        accounting,
        faults: fault_rows,
        detections: crate::faults::detection_rows(&det),
        detections_total: det.total(),
        service_counts: det.service_counts,
        realtime: padnav_runtime::realtime::RunScheduling::read(&run.dir, run.mode),
    }
}

/// The flight-test metrics of an outcome.
fn flight_test_facts(o: &Outcome) -> FlightTestFacts {
    use crate::chain::flight_test::{true_alignment_error_arcsec, QUANTITIES};
    let f = &o.flight_test;
    let acc = o
        .accounting
        .topics
        .iter()
        .filter(|(t, _, _)| *t == padnav_messages::Topic::GpsFix)
        .fold((0, 0), |(g, c), (_, _, a)| (g + a.missing, c + a.corrupt));
    FlightTestFacts {
        residual_at_liftoff_arcsec: f.residual_at_liftoff_arcsec(o.handoff.as_ref()),
        residual_mean_10s_arcsec: f.residual_mean_before_liftoff_arcsec(),
        true_alignment_error_arcsec: o
            .handoff
            .as_ref()
            .zip(o.truth_at_handoff.as_ref())
            .map(|(h, t)| true_alignment_error_arcsec(h, t)),
        gps: f.tally,
        gps_gaps: acc.0,
        gps_corrupt: acc.1,
        quantities: f
            .quantities
            .iter()
            .zip(QUANTITIES)
            .map(|(q, (name, unit, key_unit))| FlightTestQuantity {
                quantity: name.into(),
                unit: unit.into(),
                key_unit: key_unit.into(),
                ins_minus_gps: q.ins_minus_gps_stat(),
                gps_sigma_rms: q.gps_sigma_rms(),
                ins_minus_truth: q.ins_minus_truth_stat(),
                gps_error: q.gps_error_stat(),
                gps_error_normalized: q.gps_error_normalized_stat(),
            })
            .collect(),
    }
}

/// The flight-test lines of the outcome table; nothing against truth unless it exists.
pub fn flight_test_lines(f: &FlightTestFacts) -> Vec<String> {
    let mut v = Vec::new();
    let a3 = |e: [f64; 3]| format!("N {:.2}″  E {:.2}″  D {:.2}″", e[0], e[1], e[2]);
    match f.residual_at_liftoff_arcsec {
        Some(r) => {
            let mut l = format!(
                "flight test: filtered residuals e_f at liftoff (the alignment's own view): {}",
                a3(r)
            );
            if let Some(m) = f.residual_mean_10s_arcsec {
                l += &format!(" (10 s mean before liftoff {})", a3(m));
            }
            if let Some(t) = f.true_alignment_error_arcsec {
                l += &format!("; true alignment error there {}", a3(t));
            }
            v.push(l);
        }
        None => v.push("flight test: no fine-alignment state at liftoff (no residuals)".into()),
    }
    let g = &f.gps;
    if g.messages == 0 && f.gps_gaps == 0 && f.gps_corrupt == 0 {
        v.push("flight test: no GPS fixes recorded (INS − GPS unavailable)".into());
        return v;
    }
    v.push(format!(
        "gps: {} messages, {} fixes ({} compared in flight, {} unmatched); not used: {} no fix (outage), {} inconsistent, {} stale, {} non-finite; missing {} ({} of them arrived corrupt)",
        g.messages, g.fixes, g.compared, g.unmatched, g.no_fix, g.inconsistent, g.stale, g.non_finite, f.gps_gaps, f.gps_corrupt
    ));
    for q in &f.quantities {
        let name = q.quantity.replace('_', " ");
        let Some(d) = q.ins_minus_gps else {
            v.push(format!("  INS − GPS {name}: no fix compared"));
            continue;
        };
        let mut l = format!(
            "  INS − GPS {name}: RMS {:.3} {u}, max {:.3} {u} over {} fixes (GPS 1σ {:.3} {u})",
            d.rms,
            d.max_abs,
            d.n,
            q.gps_sigma_rms.unwrap_or(f64::NAN),
            u = q.unit
        );
        if let (Some(t), Some(e)) = (q.ins_minus_truth, q.gps_error) {
            l += &format!(
                "; INS − truth RMS {:.3}, max {:.3}; GPS − truth RMS {:.3} ({:.2} of its 1σ)",
                t.rms,
                t.max_abs,
                e.rms,
                q.gps_error_normalized.map_or(f64::NAN, |n| n.rms)
            );
        }
        v.push(l);
    }
    v
}

/// The verdict line: `verdict: NOMINAL`, or the verdict with the failed checks.
pub fn verdict_line(s: &Summary) -> String {
    let failed: Vec<String> = s
        .reasons
        .iter()
        .filter(|r| !r.ok)
        .map(|r| format!("{}: {}", r.check, r.detail))
        .collect();
    if failed.is_empty() {
        format!("verdict: {}", s.verdict.name())
    } else {
        format!("verdict: {} — {}", s.verdict.name(), failed.join("; "))
    }
}

fn opt(v: Option<f64>, d: usize, unit: &str) -> String {
    v.map_or_else(|| "—".into(), |x| format!("{x:.d$}{unit}"))
}

/// The outcome table, from the run's summary (the same numbers as `summary.json`); the
/// verdict is its first and its last line.
pub fn print(s: &Summary, o: Option<&Outcome>, run: &ChainRun) {
    crate::say!("{}", verdict_line(s));
    let r = &s.run;
    match (r.mission_wall_s, r.realtime_factor) {
        (Some(m), Some(f)) => crate::say!(
            "padnav run ({}) — {} samples through 5 processes: mission {m:.3} s wall ({f:.0}× real time); start-up {}, shutdown {}, total {:.2} s",
            r.mode,
            r.samples,
            opt(r.startup_s, 3, " s"),
            opt(r.shutdown_s, 3, " s"),
            r.total_wall_s
        ),
        _ => crate::say!(
            "padnav run ({}) — the mission did not finish: {} (total {:.2} s)",
            r.mode, s.sequence.end, r.total_wall_s
        ),
    }
    s.realtime
        .iter()
        .for_each(|r| crate::say!("{}", r.lines().join("\n")));
    for l in &r.lost_services {
        crate::say!("warning: {l}; the chain went on without it");
    }
    for l in &s.sequence.process_faults {
        crate::say!("process fault: {l}");
    }
    if s.detections_total == 0 {
        crate::say!("detections: none");
    } else {
        crate::say!("detections: {} in all", s.detections_total);
        crate::say!(
            "  {:<10} {:<15} {:<17} {:>8} {:>8}",
            "receiver",
            "kind",
            "topic",
            "events",
            "samples"
        );
        for d in &s.detections {
            crate::say!(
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
        // a receiver another fault kept some of this one's messages from
        let short = f["sent_to"]
            .as_object()
            .is_some_and(|m| m.values().any(|n| *n != f["injected"]));
        let sent = if short {
            format!("; sent {}", f["sent_to"])
        } else {
            String::new()
        };
        crate::say!(
            "fault {}: {} — injected {}, detected {} ({}{sent})",
            f["index"],
            f["spec"].as_str().unwrap_or(""),
            f["injected"],
            f["detected"],
            f["detected_by"]
        );
    }
    match &s.alignment {
        Some(a) => {
            match (a.roll_error_arcsec, a.pitch_error_arcsec, a.yaw_error_arcsec) {
                (Some(r), Some(p), Some(y)) => crate::say!(
                    "alignment at liftoff (sample {}, estimated − true): roll {r:.2}″  pitch {p:.2}″  yaw {y:.2}″",
                    a.handoff_sample
                ),
                _ => crate::say!(
                    "alignment handed off at sample {}; its error is unknown: no truth at that sample",
                    a.handoff_sample
                ),
            }
            if let (Some(rpy), Some(ts), Some(ys)) =
                (a.attitude_rpy_deg, a.tilt_sigma_arcsec, a.yaw_sigma_arcsec)
            {
                crate::say!(
                    "alignment at liftoff (its own estimate): roll {:.5}°  pitch {:.5}°  yaw {:.5}°, 1σ tilt {ts:.2}″  azimuth {ys:.2}″",
                    rpy[0], rpy[1], rpy[2]
                );
            }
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
                crate::say!(
                    "liftoff confirmed by the {who}'s accelerometers at sample {at}: {order}"
                );
            }
        }
        None => crate::say!(
            "no alignment at liftoff: {}",
            s.reasons
                .iter()
                .find(|r| r.check == "alignment")
                .map_or("no handoff was recorded", |r| r.detail.as_str())
        ),
    }
    match &s.navigation {
        Some(n) => {
            crate::say!(
                "navigation integrated samples {}..={} ({} states)",
                n.first_sample,
                n.last_sample,
                n.states
            );
            let when = if n.at_separation {
                format!("at separation (T+{:.2} s)", n.t_since_liftoff_s)
            } else {
                format!(
                    "at its last state, T+{:.2} s — not separation",
                    n.t_since_liftoff_s
                )
            };
            match (n.position_error_m, n.velocity_error_mps, n.attitude_error_arcsec) {
                (Some(p), Some(v), Some(a)) => crate::say!(
                    "navigation − truth {when}: position {p:.2} m (N {}, E {}, D {}), velocity {v:.4} m/s, attitude {a:.2}″",
                    opt(n.position_error_n_m, 2, ""),
                    opt(n.position_error_e_m, 2, ""),
                    opt(n.position_error_d_m, 2, "")
                ),
                _ => crate::say!("navigation − truth {when}: unavailable (no truth at that sample)"),
            }
            if let (Some(p), Some(v), Some(a)) = (
                n.claimed_position_sigma_ned_m,
                n.claimed_velocity_sigma_ned_mps,
                n.claimed_attitude_sigma_arcsec,
            ) {
                crate::say!(
                    "navigation's claimed 1σ there: position N {:.2}, E {:.2}, D {:.2} m; velocity N {:.4}, E {:.4}, D {:.4} m/s; attitude N {:.2}, E {:.2}, D {:.2}″",
                    p[0], p[1], p[2], v[0], v[1], v[2], a[0], a[1], a[2]
                );
            }
        }
        None if s.reasons.iter().any(|r| r.check == "navigation" && !r.ok) => crate::say!(
            "navigation: none — {}",
            s.reasons
                .iter()
                .find(|r| r.check == "navigation")
                .map_or("", |r| r.detail.as_str())
        ),
        None => {}
    }
    if let Some(f) = &s.flight_test {
        for l in flight_test_lines(f) {
            crate::say!("{l}");
        }
    }
    if let (None, Some(on)) = (&s.orbit, &s.orbit_navigation) {
        if on.perigee_km > 0.0 && on.e < 1.0 {
            crate::say!(
                "orbit (navigation; truth unavailable): perigee {:.1} km, apogee {:.1} km, inclination {:.4}°",
                on.perigee_km, on.apogee_km, on.inclination_deg
            );
        } else {
            crate::say!(
                "no orbit: the state at separation is sub-orbital (perigee {:.1} km below the surface)",
                -on.perigee_km
            );
        }
    }
    if let Some(ob) = &s.orbit {
        if ob.nav.perigee_km > 0.0 && ob.nav.e < 1.0 {
            crate::say!(
                "orbit (nav / truth): perigee {:.1} / {:.1} km, apogee {:.1} / {:.1} km, inclination {:.4} / {:.4}°",
                ob.nav.perigee_km, ob.truth.perigee_km, ob.nav.apogee_km, ob.truth.apogee_km, ob.nav.inclination_deg, ob.truth.inclination_deg
            );
        } else {
            crate::say!(
                "no orbit: the state at separation is sub-orbital (perigee {:.1} km below the surface)",
                -ob.nav.perigee_km
            );
        }
    }
    if let Some(l) = read_latency(&run.dir) {
        crate::say!();
        crate::say_raw!("{}", padnav_telemetry::latency::table(&l));
    }
    if let Some(c) = &s.telemetry {
        crate::say!(
            "telemetry: {} records, {} packets downlinked ({} send errors), {:.2} s CPU in {:.2} s ({:.2} % of one core)",
            c.records, c.packets_sent, c.send_errors, c.cpu_s, c.wall_s, c.cpu_percent_of_one_core
        );
    }
    crate::say!();
    match o {
        Some(o) => {
            crate::say!(
                "sequence accounting (recording {}):",
                run.dir.join(padnav_telemetry::RECORDING_FILE).display()
            );
            crate::say_raw!("{}", o.accounting.table());
        }
        None => crate::say!("sequence accounting: no recording"),
    }
    crate::say!(
        "summary: {}   report: {}",
        run.dir.join(SUMMARY_FILE).display(),
        run.dir.join(REPORT_FILE).display()
    );
    if s.navigation
        .as_ref()
        .is_some_and(|n| n.separation.is_some())
    {
        crate::say!(
            "orbit messages: {}",
            [
                padnav_telemetry::odm::OPM_NAVIGATION,
                padnav_telemetry::odm::OEM_NAVIGATION,
            ]
            .map(|f| run.dir.join(f).display().to_string())
            .join("   ")
        );
    }
    crate::say!("{}", verdict_line(s));
}

/// Write `summary.json` and `report.html` of a run into its folder.
pub fn write(
    sc: &Scenario,
    s: &Summary,
    o: Option<&Outcome>,
    run: &ChainRun,
    ahead: Option<crate::report::filters::Ahead>,
) -> Result<()> {
    let v = serde_json::to_value(s).context("encoding the summary")?;
    let p = run.dir.join(SUMMARY_FILE);
    std::fs::write(&p, serde_json::to_string_pretty(&v)?)
        .with_context(|| format!("writing {}", p.display()))?;
    let empty;
    let o = match o {
        Some(o) => o,
        None => {
            empty = Outcome::empty(sc);
            &empty
        }
    };
    let html = crate::report::render_with(sc, o, &v, ahead).context("rendering the report")?;
    let p = run.dir.join(REPORT_FILE);
    std::fs::write(&p, html).with_context(|| format!("writing {}", p.display()))?;
    Ok(())
}

/// A run's products from what it left: its recording read once ([`Outcome::read`]), the
/// summary with its verdict, `summary.json` and `report.html` written (`ahead`: the report's
/// filter comparison, started while the run went on).
pub fn conclude(
    sc: &Scenario,
    scenario_name: &str,
    run: &mut ChainRun,
    ahead: Option<crate::report::filters::Ahead>,
) -> Result<(Summary, Option<Outcome>)> {
    let t = std::time::Instant::now();
    let o = match run.followed.take() {
        Some(o) => o?,
        None => Outcome::read(&run.dir, sc)?,
    };
    let run: &ChainRun = run;
    tracing::debug!(
        s = t.elapsed().as_secs_f64(),
        "products: the recording read"
    );
    let s = build(sc, scenario_name, o.as_ref(), run);
    write(sc, &s, o.as_ref(), run, ahead)?;
    tracing::debug!(
        s = t.elapsed().as_secs_f64(),
        "products: summary and report written"
    );
    // the state at separation and the ascent for flight dynamics (CCSDS OPM, OEM)
    if let (Some(a), Some(n)) = (o.as_ref().and_then(|o| o.ascent.as_ref()), &s.navigation) {
        if n.at_separation {
            padnav_telemetry::odm::write_ascent(&run.dir, &s.run.run_id, a)
                .map_err(anyhow::Error::msg)?;
        }
    }
    Ok((s, o))
}

/// `Some` when all three are finite (an infinite 1σ is no claim).
fn finite3(v: [f64; 3]) -> Option<[f64; 3]> {
    v.iter().all(|x| x.is_finite()).then_some(v)
}
