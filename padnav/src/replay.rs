//! Navigation on a recorded IMU file from a known initial state (`padnav replay`): the
//! initial-state file and the replay loop.

use crate::chain::plain::nav_row;
use crate::output::NavRow;
use anyhow::Result;
use nalgebra::{Matrix3, Vector3};
use padnav_config::Scenario;
use padnav_frames::rot::dcm_from_euler321;
use padnav_frames::units::{DEG, DEGPH, UG};
use padnav_messages::AlignHandoff;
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

/// Navigate a parsed log from an initial state; one output row per input row.
pub fn replay_rows(
    init: &InitialState,
    log: &padnav_sensor::replay::ImuLog,
) -> Result<Vec<NavRow>> {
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
    let mut t_prev = init.t_s.unwrap_or(log.rows[0].t_s - log.dt_s);
    let mut rows = Vec::with_capacity(log.rows.len());
    for (r, line) in log.rows.iter().zip(&log.lines) {
        if init.t_s.is_some_and(|t0| r.t_s < t0 + 0.5 * log.dt_s) {
            // a file from power-on (`padnav fly --imu-csv`): the rows up to the initial
            // state's time are the pad phase before it
            continue;
        }
        let span = r.t_s - t_prev;
        anyhow::ensure!(
            span > 0.0,
            "line {line}: time {} s is not after the initial state's {} s",
            r.t_s,
            t_prev
        );
        let intervals = ((span / log.dt_s).round() as u64).max(1);
        let dth_b = c_s_b * Vector3::from(r.dtheta_rad);
        let dv_b = c_s_b * Vector3::from(r.dv_mps);
        nav.step(&dth_b, &dv_b, intervals);
        rows.push(nav_row(r.t_s, &nav.solution()));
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
