//! Navigation on a recorded IMU file from a known initial state (`padnav replay`): the
//! initial-state file and the replay loop.

use crate::chain::plain::nav_row;
use crate::output::NavRow;
use crate::Refused;
use anyhow::Result;
use nalgebra::{Matrix3, Vector3};
use padnav_config::Scenario;
use padnav_frames::rot::dcm_from_euler321;
use padnav_frames::units::{DEG, DEGPH, UG};
use padnav_messages::AlignHandoff;
use padnav_nav::params::{
    HANDOFF_ORTHONORMALITY_TOL, MAX_BODY_RATE_RADPS, MAX_SPECIFIC_FORCE_MPS2,
};
use padnav_nav::{NavInit, NavParams, Navigator};
use serde::Deserialize;

/// The `--initial` file (INTERFACES.md "Initial state").
#[derive(Debug, Clone, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub h_m: f64,
    pub v_ned_mps: [f64; 3],
    /// Roll, pitch, yaw of B in N (deg).
    pub rpy_deg: [f64; 3],
    /// `C_S^B` row by row; default identity (the IMU frame is B).
    pub mounting: Option<[[f64; 3]; 3]>,
    /// Time of the state (s); default: the first row's time minus one interval.
    pub t_s: Option<f64>,
    /// `C_B^N` row by row; when present it overrides `rpy_deg` (exact, for handoffs).
    pub c_b_n: Option<[[f64; 3]; 3]>,
    /// Gyro bias to compensate, in B (deg/h); default 0.
    pub bias_gyro_b_degph: Option<[f64; 3]>,
    /// Accelerometer bias to compensate, in B (µg); default 0.
    pub bias_accel_b_ug: Option<[f64; 3]>,
    /// Whether to apply coning/sculling compensation (default true).
    pub coning_sculling: Option<bool>,
}

/// Lowest height of an initial state (m): below the deepest ocean floor (Challenger Deep,
/// 10.9 km below sea level, GEBCO 2021) with a margin for the geoid (±110 m, EGM2008).
pub const MIN_HEIGHT_M: f64 = -12_000.0;
/// Highest height of an initial state (m): above geostationary altitude (35 786 km); the
/// mechanization's J2 gravity holds anywhere outside the Earth, but no IMU record of a
/// launch vehicle starts beyond that.
pub const MAX_HEIGHT_M: f64 = 40_000_000.0;
/// Largest Earth-relative speed of an initial state (m/s): above the escape speed at the
/// surface (11.19 km/s), so every Earth-bound state passes.
pub const MAX_SPEED_MPS: f64 = 12_000.0;

/// Check an initial state as a scenario is checked: every number finite, the position a
/// geodetic position (|lat| ≤ 90°, lon in [−180°, 360°] as `site.lon_deg`, height in
/// [[`MIN_HEIGHT_M`], [`MAX_HEIGHT_M`]]), the speed at most [`MAX_SPEED_MPS`], the pitch
/// within ±90°, and `c_b_n` and `mounting` proper rotations to
/// [`HANDOFF_ORTHONORMALITY_TOL`] (1e-9, the navigation's own test of a handoff attitude:
/// a `c_b_n` written by `padnav fly --initial-out` is exact to 1e-15 and one typed with 10
/// significant digits meets it, while 1e-9 of non-orthogonality is 0.2 mas of attitude,
/// far below the 1″ a handoff is judged by). `origin` names the file in the error.
pub fn validate_initial(init: &InitialState, origin: &str) -> Result<(), Refused> {
    let bad =
        |key: &str, value: String, why: &str| Refused(format!("{origin}: {key} = {value}: {why}"));
    let range = |key: &str, v: f64, lo: f64, hi: f64, unit: &str| {
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Err(bad(
                key,
                v.to_string(),
                &format!("must be in [{lo}, {hi}] {unit}"),
            ))
        }
    };
    range("lat_deg", init.lat_deg, -90.0, 90.0, "deg")?;
    range("lon_deg", init.lon_deg, -180.0, 360.0, "deg")?;
    range("h_m", init.h_m, MIN_HEIGHT_M, MAX_HEIGHT_M, "m")?;
    let finite3 = |key: &str, v: &[f64; 3]| {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(bad(key, format!("{v:?}"), "must be finite"))
        }
    };
    finite3("v_ned_mps", &init.v_ned_mps)?;
    let speed = Vector3::from(init.v_ned_mps).norm();
    if speed > MAX_SPEED_MPS {
        return Err(bad(
            "v_ned_mps",
            format!("{:?}", init.v_ned_mps),
            &format!(
                "speed {speed} m/s is above {MAX_SPEED_MPS} m/s (Earth escape speed 11.19 km/s)"
            ),
        ));
    }
    finite3("rpy_deg", &init.rpy_deg)?;
    range("rpy_deg[1]", init.rpy_deg[1], -90.0, 90.0, "deg (pitch)")?;
    if let Some(t) = init.t_s {
        if !t.is_finite() {
            return Err(bad("t_s", t.to_string(), "must be finite"));
        }
    }
    if let Some(b) = &init.bias_gyro_b_degph {
        finite3("bias_gyro_b_degph", b)?;
    }
    if let Some(b) = &init.bias_accel_b_ug {
        finite3("bias_accel_b_ug", b)?;
    }
    for (key, m) in [("c_b_n", &init.c_b_n), ("mounting", &init.mounting)] {
        if let Some(m) = m {
            let c = Matrix3::from_fn(|i, j| m[i][j]);
            let ortho = (c.transpose() * c - Matrix3::identity()).abs().max();
            let det = c.determinant();
            // written so that NaN fails the test
            if !(ortho <= HANDOFF_ORTHONORMALITY_TOL
                && (det - 1.0).abs() <= HANDOFF_ORTHONORMALITY_TOL)
            {
                return Err(bad(
                    key,
                    format!("{m:?}"),
                    &format!("must be a proper rotation matrix (orthonormal, det +1, to {HANDOFF_ORTHONORMALITY_TOL:e}); got det {det:.6}, orthonormality error {ortho:.2e}"),
                ));
            }
        }
    }
    Ok(())
}

/// Check every increment of `log` against the flight plausibility limits the navigation
/// applies to each sample (`MAX_BODY_RATE_RADPS` 400 °/s and `MAX_SPECIFIC_FORCE_MPS2`
/// 50 g, mean over the row's span): where the chain rejects such a sample as implausible, a
/// replay refuses the file at its line. `origin` names the file. `t_prev_s` is the initial
/// state's time; with `skip_before`, the rows up to it are the pad phase before the initial
/// state (a file from power-on, `padnav fly --imu-csv`) and are not replayed.
pub fn check_increments(
    log: &padnav_sensor::replay::ImuLog,
    t_prev_s: f64,
    skip_before: bool,
    origin: &str,
) -> Result<(), Refused> {
    let mut t_prev = t_prev_s;
    for (r, line) in log.rows.iter().zip(&log.lines) {
        if skip_before && r.t_s < t_prev_s + 0.5 * log.dt_s {
            continue;
        }
        let span = r.t_s - t_prev;
        // written so that NaN fails the tests
        let after = span > 0.0;
        if !after {
            return Err(Refused(format!(
                "{origin}:{line}: time {} s is not after the initial state's {} s",
                r.t_s, t_prev
            )));
        }
        let span_s = intervals_of(span, log.dt_s) as f64 * log.dt_s;
        let dth = Vector3::from(r.dtheta_rad).norm();
        let dv = Vector3::from(r.dv_mps).norm();
        let rate_ok = dth <= MAX_BODY_RATE_RADPS * span_s;
        let force_ok = dv <= MAX_SPECIFIC_FORCE_MPS2 * span_s;
        if !rate_ok {
            return Err(Refused(format!(
                "{origin}:{line}: |Δθ| {dth} rad over {span_s} s is a mean body rate of {:.1} °/s, beyond the navigation's plausibility limit of {:.0} °/s (the chain rejects such a sample)",
                (dth / span_s).to_degrees(),
                MAX_BODY_RATE_RADPS.to_degrees()
            )));
        }
        if !force_ok {
            return Err(Refused(format!(
                "{origin}:{line}: |Δv| {dv} m/s over {span_s} s is a mean specific force of {:.1} m/s², beyond the navigation's plausibility limit of {:.1} m/s² (50 g; the chain rejects such a sample)",
                dv / span_s,
                MAX_SPECIFIC_FORCE_MPS2
            )));
        }
        t_prev = r.t_s;
    }
    Ok(())
}

/// Intervals of the nominal `dt_s` in a span (at least one).
fn intervals_of(span_s: f64, dt_s: f64) -> u64 {
    ((span_s / dt_s).round() as u64).max(1)
}

/// A row of a file from power-on before the initial state's time (`init.t_s`): the pad
/// phase before it, not replayed.
fn skipped(init: &InitialState, t_s: f64, dt_s: f64) -> bool {
    init.t_s.is_some_and(|t0| t_s < t0 + 0.5 * dt_s)
}

/// A solution row that is not finite stops the replay: the error names the sample (1-based
/// row), its line and time.
pub fn ensure_finite(row: &NavRow, sample: usize, line: usize) -> Result<()> {
    let finite = [row.lat_deg, row.lon_deg, row.h_m]
        .iter()
        .chain(&row.v_ned_mps)
        .chain(&row.rpy_deg)
        .all(|x| x.is_finite());
    anyhow::ensure!(
        finite,
        "sample {sample} (line {line}, t {} s): the navigation solution is not finite; replay stopped",
        row.t_s
    );
    Ok(())
}

/// Navigate a parsed log from an initial state; one output row per input row. The initial
/// state and the increments are checked first ([`validate_initial`], [`check_increments`]).
pub fn replay_rows(
    init: &InitialState,
    log: &padnav_sensor::replay::ImuLog,
) -> Result<Vec<NavRow>> {
    replay_named(init, "initial state", log, "IMU file")
}

/// [`replay_rows`] with the files named in the errors.
pub fn replay_named(
    init: &InitialState,
    init_origin: &str,
    log: &padnav_sensor::replay::ImuLog,
    imu_origin: &str,
) -> Result<Vec<NavRow>> {
    validate_initial(init, init_origin)?;
    let t0_s = init.t_s.unwrap_or(log.rows[0].t_s - log.dt_s);
    check_increments(log, t0_s, init.t_s.is_some(), imu_origin)?;
    let c_s_b = init
        .mounting
        .map(|m| Matrix3::from_fn(|i, j| m[i][j]))
        .unwrap_or_else(Matrix3::identity);
    let c_b_n = match init.c_b_n {
        Some(m) => Matrix3::from_fn(|i, j| m[i][j]),
        None => dcm_from_euler321(
            init.rpy_deg[0] * DEG,
            init.rpy_deg[1] * DEG,
            init.rpy_deg[2] * DEG,
        ),
    };
    let bg = Vector3::from(init.bias_gyro_b_degph.unwrap_or([0.0; 3])) * DEGPH;
    let ba = Vector3::from(init.bias_accel_b_ug.unwrap_or([0.0; 3])) * UG;
    let nav_init = NavInit::from_geodetic(
        init.lat_deg * DEG,
        init.lon_deg * DEG,
        init.h_m,
        &Vector3::from(init.v_ned_mps),
        &c_b_n,
        &bg,
        &ba,
    );
    let params = NavParams {
        dt_s: log.dt_s,
        c_s_b,
        coning_sculling: init.coning_sculling.unwrap_or(true),
        history_depth: 0,
    };
    let mut nav = Navigator::new(&nav_init, &params);
    let mut t_prev = t0_s;
    let mut rows = Vec::with_capacity(log.rows.len());
    for (k, (r, line)) in log.rows.iter().zip(&log.lines).enumerate() {
        if skipped(init, r.t_s, log.dt_s) {
            continue;
        }
        let intervals = intervals_of(r.t_s - t_prev, log.dt_s);
        let dth_b = c_s_b * Vector3::from(r.dtheta_rad);
        let dv_b = c_s_b * Vector3::from(r.dv_mps);
        nav.step(&dth_b, &dv_b, intervals);
        let row = nav_row(r.t_s, &nav.solution());
        ensure_finite(&row, k + 1, *line)?;
        rows.push(row);
        t_prev = r.t_s;
    }
    Ok(rows)
}

/// Navigation's initial state (the handoff) in the replay `--initial` format, exact: the
/// handoff's `C_B^N` is carried as `c_b_n` beside the rounded `rpy_deg`.
pub fn initial_state(h: &AlignHandoff, sc: &Scenario, t0_s: f64) -> InitialState {
    let c = Matrix3::from_fn(|i, j| h.c_b_n[i][j]);
    let (r, pi, y) = padnav_frames::rot::euler321_from_dcm(&c);
    InitialState {
        lat_deg: h.lat_rad.to_degrees(),
        lon_deg: h.lon_rad.to_degrees(),
        h_m: h.h_m,
        v_ned_mps: [0.0; 3],
        rpy_deg: [r.to_degrees(), pi.to_degrees(), y.to_degrees()],
        mounting: Some(sc.imu.mounting),
        t_s: Some(t0_s),
        c_b_n: Some(h.c_b_n),
        bias_gyro_b_degph: Some(h.bias_gyro_b_radps.map(|b| b / DEGPH)),
        bias_accel_b_ug: Some(h.bias_accel_b_mps2.map(|b| b / UG)),
        coning_sculling: Some(sc.navigation.coning_sculling),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use padnav_sensor::replay::{ImuLog, ImuRow};

    fn good() -> InitialState {
        InitialState {
            lat_deg: 34.43,
            lon_deg: 127.53,
            h_m: 0.0,
            v_ned_mps: [0.0; 3],
            rpy_deg: [0.0; 3],
            mounting: None,
            t_s: Some(0.0),
            c_b_n: None,
            bias_gyro_b_degph: None,
            bias_accel_b_ug: None,
            coning_sculling: None,
        }
    }

    /// 100 rows at 100 Hz of a still IMU (specific force 9.8 m/s² up: Δv_z = −0.098 m/s).
    fn still_log() -> ImuLog {
        let rows: Vec<ImuRow> = (1..=100)
            .map(|k| ImuRow {
                t_s: k as f64 * 0.01,
                dtheta_rad: [0.0; 3],
                dv_mps: [0.0, 0.0, -0.098],
            })
            .collect();
        ImuLog {
            lines: (2..=101).collect(),
            rows,
            dt_s: 0.01,
            gaps: Vec::new(),
        }
    }

    fn refused(init: &InitialState) -> String {
        let e = replay_rows(init, &still_log()).expect_err("must be refused");
        assert!(e.downcast_ref::<Refused>().is_some(), "not a refusal: {e}");
        e.to_string()
    }

    #[test]
    fn a_good_initial_state_and_still_increments_replay() {
        let rows = replay_rows(&good(), &still_log()).unwrap();
        assert_eq!(rows.len(), 100);
    }

    #[test]
    fn bad_initial_states_are_refused_naming_the_key() {
        let mut i = good();
        i.lat_deg = f64::NAN;
        assert!(refused(&i).contains("lat_deg = NaN"));
        i.lat_deg = 1000.0;
        assert!(refused(&i).contains("lat_deg = 1000"));
        let mut i = good();
        i.h_m = -1e7;
        assert!(refused(&i).contains("h_m = -10000000"));
        let mut i = good();
        i.c_b_n = Some([[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]]);
        let e = refused(&i);
        // 2·I: CᵀC − I = 3·I, det 8
        assert!(
            e.contains("c_b_n") && e.contains("det 8.000000") && e.contains("3.00e0"),
            "{e}"
        );
        let mut i = good();
        i.mounting = Some([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]);
        assert!(
            refused(&i).contains("mounting"),
            "a reflection is not a rotation"
        );
        let mut i = good();
        i.v_ned_mps = [0.0, f64::INFINITY, 0.0];
        assert!(refused(&i).contains("v_ned_mps"));
    }

    #[test]
    fn a_rotation_rounded_to_ten_digits_is_accepted() {
        // yaw 30°: cos, sin to 10 significant digits (error ≤ 5e-11 per element)
        let (c, s) = (0.8660254038, 0.5);
        let mut i = good();
        i.c_b_n = Some([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]);
        validate_initial(&i, "x").unwrap();
    }

    #[test]
    fn an_implausible_increment_is_refused_at_its_line() {
        let mut log = still_log();
        // 0.5 rad in 0.01 s = 2865 °/s, beyond 400 °/s (limit 0.0698 rad per interval)
        log.rows[41].dtheta_rad[0] = 0.5;
        let e = replay_rows(&good(), &log).expect_err("refused");
        assert!(e.downcast_ref::<Refused>().is_some());
        let e = e.to_string();
        assert!(e.contains("IMU file:43:") && e.contains("400 °/s"), "{e}");
        // just under the limit is integrated
        let mut log = still_log();
        log.rows[41].dtheta_rad[0] = 0.99 * MAX_BODY_RATE_RADPS * 0.01;
        replay_rows(&good(), &log).unwrap();
        // 51 g of specific force over one interval
        let mut log = still_log();
        log.rows[9].dv_mps[2] = -51.0 * padnav_frames::units::G0_MPS2 * 0.01;
        let e = replay_rows(&good(), &log).expect_err("refused").to_string();
        assert!(
            e.contains("IMU file:11:") && e.contains("specific force"),
            "{e}"
        );
    }

    #[test]
    fn a_non_finite_solution_names_its_sample() {
        let row = NavRow {
            t_s: 1.5,
            lat_deg: 34.0,
            lon_deg: 127.0,
            h_m: f64::NAN,
            v_ned_mps: [0.0; 3],
            rpy_deg: [0.0; 3],
        };
        let e = ensure_finite(&row, 150, 151).unwrap_err().to_string();
        assert!(e.contains("sample 150 (line 151, t 1.5 s)"), "{e}");
        ensure_finite(&NavRow { h_m: 0.0, ..row }, 150, 151).unwrap();
    }
}
