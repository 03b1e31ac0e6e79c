//! The flight's analysis (`padnav fly`): the handoff's error, the errors at the flight's
//! events, the orbit, and the error budget (each error source alone).

use crate::chain::plain::{run_mission, HandoffSource, MissionOutcome};
use crate::compare::{euler_error_arcsec, nav_error, NavError, Orbit};
use anyhow::{Context, Result};
use nalgebra::{Matrix3, Vector3};
use padnav_config::{Scenario, SwayKind, TruthGravity};
use padnav_frames::rot::dcm_from_euler321;
use padnav_frames::units::{ARCSEC, UG};
use padnav_messages::{AlignHandoff, Message};
use padnav_nav::orbit::{elements_from_ecef, OrbitalElements};
use serde::Serialize;

#[derive(Debug, Clone, Serialize)]
pub struct EventError {
    pub event: String,
    pub error: NavError,
}

/// Sample index of the truth/nav vectors for an event time after liftoff.
fn index_at(out: &MissionOutcome, t_since_liftoff_s: f64) -> Option<usize> {
    let i = (t_since_liftoff_s / out.dt_s).round() as usize;
    (i >= 1 && i <= out.nav.len()).then(|| i - 1)
}

/// Errors at every flight event; orbit at the last sample.
pub fn flight_errors(
    out: &MissionOutcome,
) -> (Vec<EventError>, Option<(OrbitalElements, OrbitalElements)>) {
    let mut ev = Vec::new();
    for (name, t) in &out.events {
        if let Some(i) = index_at(out, *t) {
            ev.push(EventError {
                event: name.clone(),
                error: nav_error(&out.nav[i], &out.truth[i], *t),
            });
        }
    }
    let orbit = match (out.nav.last(), out.truth.last()) {
        (Some(n), Some(t)) => Some((
            elements_from_ecef(&Vector3::from(n.r_e_m), &Vector3::from(n.v_e_mps), t.t_s),
            elements_from_ecef(&t.r_e_m, &t.v_e_mps, t.t_s),
        )),
        _ => None,
    };
    (ev, orbit)
}

/// Separation-time error vector (pos NED, vel NED, inclination) of a run.
pub fn separation_error(out: &MissionOutcome) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
    let n = out.nav.last()?;
    let t = out.truth.last()?;
    let e = nav_error(n, t, 0.0);
    let (on, ot) = flight_errors(out).1?;
    Some((
        Vector3::from(e.pos_ned_m),
        Vector3::from(e.vel_ned_mps),
        (on.incl_rad - ot.incl_rad).to_degrees(),
    ))
}

#[derive(Debug, Clone, Serialize)]
pub struct FlySummary {
    pub scenario: String,
    /// Handoff attitude error at liftoff, estimated − true roll/pitch/yaw (arcsec).
    pub handoff_err_arcsec: [f64; 3],
    pub handoff_sample: u64,
    pub first_nav_sample: u64,
    pub events: Vec<EventError>,
    pub orbit_nav: Option<Orbit>,
    pub orbit_truth: Option<Orbit>,
    pub inclination_err_deg: Option<f64>,
    pub budget: Option<Vec<BudgetRow>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct BudgetRow {
    pub source: String,
    /// Contribution at satellite separation: position error NED (m), velocity error NED (m/s), inclination (deg).
    pub pos_ned_m: [f64; 3],
    pub vel_ned_mps: [f64; 3],
    pub incl_deg: f64,
}

/// A handoff with a given attitude and biases (error-budget runs), sealed.
pub fn synthetic_handoff(
    template: &AlignHandoff,
    c_b_n: &Matrix3<f64>,
    bg_b: &Vector3<f64>,
    ba_b: &Vector3<f64>,
) -> AlignHandoff {
    let mut h = *template;
    h.c_b_n = padnav_sensor::rows(c_b_n);
    h.bias_gyro_b_radps = (*bg_b).into();
    h.bias_accel_b_mps2 = (*ba_b).into();
    h.bias_accel_vertical_mps2 = ba_b.z;
    h.seal();
    h
}

fn ideal(sc: &Scenario) -> Scenario {
    let mut s = sc.clone();
    s.imu.gyro_bias_degph = [0.0; 3];
    s.imu.accel_bias_ug = [0.0; 3];
    s.imu.gyro_quantum_arcsec = 0.0;
    s.imu.accel_quantum_mps = 0.0;
    s.imu.gyro_arw_deg_per_rthr = 0.0;
    s.imu.accel_vrw_mps_per_rthr = 0.0;
    s
}

/// Position error NED (m), velocity error NED (m/s) and inclination error (deg) at separation.
type SeparationError = (Vector3<f64>, Vector3<f64>, f64);

/// The budget's first two rows (issue 20), both with ideal sensors and a perfect handoff:
/// "mechanization", flown in the navigation's own WGS-84 J2 field, is the algorithm's own
/// error; "gravity model" is the same flight in the scenario's truth field (`[truth]
/// gravity`) minus that one: the error of the navigation's gravity model alone. Returns the
/// rows and the second flight, the baseline every later row is differenced against (so none
/// of them carries the gravity error, and the rows still add up to the total).
fn reference_rows(
    sc: &Scenario,
    base_sc: &Scenario,
    run: impl Fn(&Scenario) -> Result<SeparationError>,
) -> Result<(Vec<BudgetRow>, SeparationError)> {
    let mut j2_sc = base_sc.clone();
    j2_sc.truth.gravity = TruthGravity::Wgs84J2;
    let mech = run(&j2_sc)?;
    let base = if base_sc.truth.gravity == TruthGravity::Wgs84J2 {
        mech
    } else {
        run(base_sc)?
    };
    let row = |source: &str, p: Vector3<f64>, v: Vector3<f64>, i: f64| BudgetRow {
        source: source.into(),
        pos_ned_m: p.into(),
        vel_ned_mps: v.into(),
        incl_deg: i,
    };
    let mech_name = if sc.pad.sway.kind == SwayKind::None {
        "mechanization (ideal sensors, perfect handoff)"
    } else {
        "mechanization + pad sway at liftoff"
    };
    let rows = vec![
        row(mech_name, mech.0, mech.1, mech.2),
        row(
            "gravity model (truth's field − navigation's J2)",
            base.0 - mech.0,
            base.1 - mech.1,
            base.2 - mech.2,
        ),
    ];
    Ok((rows, base))
}

/// The error budget: each source alone against an ideal baseline run with the same truth.
pub fn budget(sc: &Scenario, full: &MissionOutcome) -> Result<Vec<BudgetRow>> {
    let pad = full
        .pad
        .as_ref()
        .context("the budget needs the alignment run")?;
    let h = full.handoff;
    let c_true = {
        let g = padnav_frames::earth::ecef_to_geodetic(&pad.truth_at_liftoff.r_e_m);
        padnav_frames::earth::c_n_e(g.lat_rad, g.lon_rad).transpose() * pad.truth_at_liftoff.c_b_e
    };
    let (tr, tp, ty) = padnav_frames::rot::euler321_from_dcm(&c_true);
    let d =
        euler_error_arcsec(&Matrix3::from_fn(|i, j| h.c_b_n[i][j]), &c_true).map(|a| a * ARCSEC);
    let zero = Vector3::zeros();
    let c_s_b = pad.facts.c_s_b;
    let c_b_s = c_s_b.transpose();
    let ba_b_true = pad.facts.bias_accel_b_mps2;
    // vertical on the pad is z_B (B = N at liftoff)
    let ba_vert_b = Vector3::new(0.0, 0.0, ba_b_true.z);
    let ba_horiz_b = Vector3::new(ba_b_true.x, ba_b_true.y, 0.0);
    let base_sc = ideal(sc);
    let run = |s: &Scenario,
               c: Matrix3<f64>,
               bg: Vector3<f64>,
               ba: Vector3<f64>|
     -> Result<(Vector3<f64>, Vector3<f64>, f64)> {
        let o = run_mission(
            s,
            HandoffSource::Given(Box::new(synthetic_handoff(&h, &c, &bg, &ba))),
            false,
        )?;
        separation_error(&o).context("no flight")
    };
    let (mut rows, base) = reference_rows(sc, &base_sc, |s| run(s, c_true, zero, zero))?;
    let push = |rows: &mut Vec<BudgetRow>, name: &str, r: (Vector3<f64>, Vector3<f64>, f64)| {
        rows.push(BudgetRow {
            source: name.into(),
            pos_ned_m: (r.0 - base.0).into(),
            vel_ned_mps: (r.1 - base.1).into(),
            incl_deg: r.2 - base.2,
        });
    };
    for (i, name) in [
        "initial roll error",
        "initial pitch error",
        "initial yaw error",
    ]
    .iter()
    .enumerate()
    {
        let mut e = [tr, tp, ty];
        e[i] += d[i];
        push(
            &mut rows,
            name,
            run(&base_sc, dcm_from_euler321(e[0], e[1], e[2]), zero, zero)?,
        );
    }
    let mut s = base_sc.clone();
    s.imu.gyro_bias_degph = sc.imu.gyro_bias_degph;
    push(
        &mut rows,
        "residual gyro bias",
        run(&s, c_true, Vector3::from(h.bias_gyro_b_radps), zero)?,
    );
    let mut s = base_sc.clone();
    s.imu.accel_bias_ug = (c_b_s * ba_horiz_b / UG).into();
    push(
        &mut rows,
        "horizontal accel bias (unobservable)",
        run(&s, c_true, zero, zero)?,
    );
    let mut s = base_sc.clone();
    s.imu.accel_bias_ug = (c_b_s * ba_vert_b / UG).into();
    push(
        &mut rows,
        "vertical accel bias error",
        run(&s, c_true, zero, Vector3::from(h.bias_accel_b_mps2))?,
    );
    // Floor quantization is not superposable: its effect depends on each converter's phase
    // at liftoff, which every other error shifts. Its row is therefore the full run minus the
    // same run (same handoff, every other error on) with quantization off.
    let mut s = sc.clone();
    s.imu.gyro_quantum_arcsec = 0.0;
    s.imu.accel_quantum_mps = 0.0;
    let no_quant = run_mission(&s, HandoffSource::Given(Box::new(h)), false)?;
    let (np, nv, ni) = separation_error(&no_quant).context("no flight")?;
    let (tp, tv, ti) = separation_error(full).context("no flight")?;
    rows.push(BudgetRow {
        source: "quantization (full run − same run unquantized)".into(),
        pos_ned_m: (tp - np).into(),
        vel_ned_mps: (tv - nv).into(),
        incl_deg: ti - ni,
    });
    Ok(rows)
}

pub fn summarize(
    sc: &Scenario,
    name: &str,
    out: &MissionOutcome,
    with_budget: bool,
) -> Result<FlySummary> {
    let pad = out.pad.as_ref().context("no pad phase")?;
    let c_true = {
        let g = padnav_frames::earth::ecef_to_geodetic(&pad.truth_at_liftoff.r_e_m);
        padnav_frames::earth::c_n_e(g.lat_rad, g.lon_rad).transpose() * pad.truth_at_liftoff.c_b_e
    };
    let handoff_err =
        euler_error_arcsec(&Matrix3::from_fn(|i, j| out.handoff.c_b_n[i][j]), &c_true);
    let (events, orbit) = flight_errors(out);
    let budget = if with_budget {
        Some(budget(sc, out)?)
    } else {
        None
    };
    Ok(FlySummary {
        scenario: name.into(),
        handoff_err_arcsec: handoff_err,
        handoff_sample: out.handoff.header.sample_seq,
        first_nav_sample: out.nav.first().map(|n| n.header.sample_seq).unwrap_or(0),
        events,
        orbit_nav: orbit.map(|o| Orbit::from(&o.0)),
        orbit_truth: orbit.map(|o| Orbit::from(&o.1)),
        inclination_err_deg: orbit.map(|(n, t)| (n.incl_rad - t.incl_rad).to_degrees()),
        budget,
    })
}

pub fn print_summary(s: &FlySummary) {
    crate::say!("padnav fly — {}", s.scenario);
    crate::say!();
    crate::say!(
        "alignment handoff at sample {} (estimated − true): roll {:.2}″  pitch {:.2}″  yaw {:.2}″; navigation from sample {}",
        s.handoff_sample, s.handoff_err_arcsec[0], s.handoff_err_arcsec[1], s.handoff_err_arcsec[2], s.first_nav_sample
    );
    crate::say!();
    crate::say!("navigation − truth          T+ (s)   pos N/E/D (m)                    |pos| (m)  vel N/E/D (m/s)           |vel| (m/s)  att (″)");
    for e in &s.events {
        let x = &e.error;
        crate::say!(
            "  {:<24} {:>7.1}  {:>9.2} {:>9.2} {:>9.2}  {:>9.2}  {:>7.3} {:>7.3} {:>7.3}  {:>9.4}  {:>7.2}",
            e.event, x.t_since_liftoff_s, x.pos_ned_m[0], x.pos_ned_m[1], x.pos_ned_m[2], x.pos_m, x.vel_ned_mps[0], x.vel_ned_mps[1], x.vel_ned_mps[2], x.vel_mps, x.att_total_arcsec
        );
    }
    if let Some(x) = s.events.last().map(|e| &e.error) {
        crate::say!();
        crate::say!("at {} the navigation claims (1σ of its error covariance)      pos N/E/D (m)             vel N/E/D (m/s)           att N/E/D (″)", s.events.last().map(|e| e.event.as_str()).unwrap_or("the end"));
        for (what, p, v, a) in [
            ("error", x.pos_ned_m, x.vel_ned_mps, x.att_arcsec),
            (
                "claimed 1σ",
                x.pos_sigma_ned_m,
                x.vel_sigma_ned_mps,
                x.att_sigma_arcsec,
            ),
        ] {
            crate::say!(
                "  {what:<32} {:>9.2} {:>9.2} {:>9.2}  {:>7.3} {:>7.3} {:>7.3}  {:>7.2} {:>7.2} {:>7.2}",
                p[0], p[1], p[2], v[0], v[1], v[2], a[0], a[1], a[2]
            );
        }
    }
    if let (Some(n), Some(t)) = (&s.orbit_nav, &s.orbit_truth) {
        crate::say!();
        crate::say!("orbit at separation       a (km)      e        i (deg)   RAAN (deg)  perigee (km)  apogee (km)");
        for (who, o) in [("navigation", n), ("truth", t)] {
            crate::say!(
                "  {who:<18} {:>10.2} {:>9.5} {:>10.4} {:>10.4} {:>12.2} {:>12.2}",
                o.a_km,
                o.e,
                o.inclination_deg,
                o.raan_deg,
                o.perigee_km,
                o.apogee_km
            );
        }
    }
    if let Some(b) = &s.budget {
        crate::say!();
        crate::say!("error budget at satellite separation (each source alone)   pos N/E/D (m)                  vel N/E/D (m/s)          incl (deg)");
        let mut sum_p = Vector3::zeros();
        let mut sum_v = Vector3::zeros();
        let mut sum_i = 0.0;
        for r in b {
            crate::say!(
                "  {:<46} {:>9.2} {:>9.2} {:>9.2}  {:>7.3} {:>7.3} {:>7.3}  {:>10.5}",
                r.source,
                r.pos_ned_m[0],
                r.pos_ned_m[1],
                r.pos_ned_m[2],
                r.vel_ned_mps[0],
                r.vel_ned_mps[1],
                r.vel_ned_mps[2],
                r.incl_deg
            );
            sum_p += Vector3::from(r.pos_ned_m);
            sum_v += Vector3::from(r.vel_ned_mps);
            sum_i += r.incl_deg;
        }
        crate::say!(
            "  {:<46} {:>9.2} {:>9.2} {:>9.2}  {:>7.3} {:>7.3} {:>7.3}  {:>10.5}",
            "sum of the sources",
            sum_p.x,
            sum_p.y,
            sum_p.z,
            sum_v.x,
            sum_v.y,
            sum_v.z,
            sum_i
        );
        if let Some(e) = s.events.last() {
            let x = &e.error;
            crate::say!(
                "  {:<46} {:>9.2} {:>9.2} {:>9.2}  {:>7.3} {:>7.3} {:>7.3}  {:>10.5}",
                "total (all sources together)",
                x.pos_ned_m[0],
                x.pos_ned_m[1],
                x.pos_ned_m[2],
                x.vel_ned_mps[0],
                x.vel_ned_mps[1],
                x.vel_ned_mps[2],
                s.inclination_err_deg.unwrap_or(0.0)
            );
        }
    }
}
