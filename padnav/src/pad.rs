//! The pad's analysis (`padnav align`): coarse-alignment errors against their predictions,
//! settling times, steady-state statistics and the bias estimates at the end.

use crate::chain::plain::{PadOutcome, PadRow};
use crate::output::{Csv, ALIGN_HEADER};
use anyhow::Result;
use padnav_config::{FilterKind, Scenario};
use padnav_frames::units::ARCSEC;
use serde::Serialize;
use std::path::Path;

/// Steady-state window after the start of fine alignment (s), as in issue 2's acceptance.
pub const STEADY_WINDOW_S: (f64, f64) = (250.0, 400.0);

/// Settling bands (ALGORITHMS.md "what an independent model gives").
pub const ATT_BAND_ARCSEC: f64 = 4.0;

pub const GYRO_BAND_DEGPH: f64 = 0.02;

pub const ACCEL_BAND_UG: f64 = 2.0;

pub const VZ_BAND_MPS: f64 = 1e-3;

#[derive(Debug, Clone, Serialize)]
pub struct CoarseSummary {
    pub roll_err_arcsec: f64,
    pub pitch_err_arcsec: f64,
    pub optical_yaw_err_arcsec: Option<f64>,
    pub gyrocompass_yaw_err_arcsec: f64,
    pub predicted_roll_err_arcsec: f64,
    pub predicted_pitch_err_arcsec: f64,
    pub predicted_optical_yaw_err_arcsec: f64,
    pub predicted_gyrocompass_yaw_err_arcsec: f64,
    pub gyrocompass_quantization_arcsec: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Settling {
    /// Time after fine start from which the attitude stays within 4″ of its final value.
    pub attitude_s: Option<f64>,
    /// … every gyro bias estimate within 0.02 deg/h of truth.
    pub gyro_bias_s: Option<f64>,
    /// … the vertical accel bias within 2 µg of truth.
    pub accel_bias_s: Option<f64>,
    /// … |V̂z| below 1 mm/s.
    pub vz_s: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct AlignSummary {
    pub scenario: String,
    pub filter: String,
    pub coarse: CoarseSummary,
    pub settling_after_fine_start_s: Settling,
    pub steady_window_s: [f64; 2],
    pub steady_mean_err_arcsec: [f64; 3],
    pub steady_std_err_arcsec: [f64; 3],
    pub final_err_arcsec: [f64; 3],
    pub gyro_bias_estimate_s_degph: [f64; 3],
    pub gyro_bias_truth_s_degph: [f64; 3],
    pub gyro_bias_error_s_degph: [f64; 3],
    pub vertical_accel_bias_estimate_ug: f64,
    pub vertical_accel_bias_truth_ug: f64,
    pub vertical_accel_bias_error_ug: f64,
    pub max_abs_vz_after_settling_mps: f64,
    pub optical_error_arcsec: f64,
    pub expected_unobservable_roll_arcsec: f64,
    pub expected_unobservable_pitch_arcsec: f64,
    /// The handoff's claimed 1σ of the attitude error per NED axis (≈ roll, pitch, yaw on
    /// the level pad), from its covariance (arcsec).
    pub handoff_sigma_arcsec: [f64; 3],
    /// The handoff's error at liftoff, estimated − true roll, pitch, yaw (arcsec).
    pub handoff_err_arcsec: [f64; 3],
}

/// The vertical accelerometer bias in edge units (µg, along the down axis of N sensed in B).
fn vertical_ug(row: &PadRow, c_s_b: &nalgebra::Matrix3<f64>) -> f64 {
    // bias estimate in S → B; on the pad B ≈ N, so the vertical is z_B
    let b = c_s_b * nalgebra::Vector3::from(row.bias_accel_s_ug);
    b.z
}

/// Seconds after fine start (`t_fine_s`) from which every Euler error stays within
/// [`ATT_BAND_ARCSEC`] of its final value (the last row's); `None` if the last fine row is
/// still outside (or there is no fine row).
pub fn attitude_settling_s(rows: &[PadRow], t_fine_s: f64) -> Option<f64> {
    let last = rows.last()?;
    let mut first_in: Option<f64> = None;
    for r in rows.iter().filter(|r| r.fine) {
        let out = (0..3).any(|i| (r.err_arcsec[i] - last.err_arcsec[i]).abs() > ATT_BAND_ARCSEC);
        if out {
            first_in = None;
        } else if first_in.is_none() {
            first_in = Some(r.t_s - t_fine_s);
        }
    }
    first_in
}

/// Summarize a pad outcome.
pub fn summarize(sc: &Scenario, name: &str, pad: &PadOutcome) -> AlignSummary {
    let t_fine = sc.run.coarse_duration_s;
    let rows = &pad.rows;
    let f = &pad.facts;
    let fine: Vec<&PadRow> = rows.iter().filter(|r| r.fine).collect();
    let last = rows.last().copied().unwrap_or(PadRow {
        t_s: 0.0,
        fine: false,
        err_arcsec: [0.0; 3],
        bias_gyro_s_degph: [0.0; 3],
        bias_accel_s_ug: [0.0; 3],
        vz_mps: 0.0,
    });
    let truth_vertical_ug = (f.c_s_b * nalgebra::Vector3::from(f.bias_accel_s_ug)).z;
    // settling: the last time a condition was violated, relative to fine start
    let settle = |bad: &dyn Fn(&PadRow) -> bool| -> Option<f64> {
        match fine.iter().rposition(|r| bad(r)) {
            None => Some(0.0),
            Some(i) if i + 1 < fine.len() => Some(fine[i + 1].t_s - t_fine),
            _ => None,
        }
    };
    let att =
        settle(&|r| (0..3).any(|i| (r.err_arcsec[i] - last.err_arcsec[i]).abs() > ATT_BAND_ARCSEC));
    let gyro = settle(&|r| {
        (0..3).any(|i| (r.bias_gyro_s_degph[i] - f.bias_gyro_s_degph[i]).abs() > GYRO_BAND_DEGPH)
    });
    let accel = settle(&|r| (vertical_ug(r, &f.c_s_b) - truth_vertical_ug).abs() > ACCEL_BAND_UG);
    let vz = settle(&|r| r.vz_mps.abs() > VZ_BAND_MPS);
    let window: Vec<&PadRow> = fine
        .iter()
        .copied()
        .filter(|r| (STEADY_WINDOW_S.0..=STEADY_WINDOW_S.1).contains(&(r.t_s - t_fine)))
        .collect();
    let mut mean = [0.0; 3];
    let mut std = [0.0; 3];
    if !window.is_empty() {
        for i in 0..3 {
            let m = window.iter().map(|r| r.err_arcsec[i]).sum::<f64>() / window.len() as f64;
            mean[i] = m;
            std[i] = (window
                .iter()
                .map(|r| (r.err_arcsec[i] - m).powi(2))
                .sum::<f64>()
                / window.len() as f64)
                .sqrt();
        }
    }
    let settled_from = vz.unwrap_or(0.0).max(att.unwrap_or(0.0)) + t_fine;
    let max_vz = fine
        .iter()
        .filter(|r| r.t_s >= settled_from)
        .map(|r| r.vz_mps.abs())
        .fold(0.0, f64::max);
    let params = pad.align.params();
    let pred = padnav_align::coarse::predict_coarse_errors(
        params,
        &f.bias_gyro_b_radps,
        &f.bias_accel_b_mps2,
    );
    let (unobs_roll, unobs_pitch) = padnav_align::coarse::expected_unobservable_offsets(
        &f.c_s_b,
        &(nalgebra::Vector3::from(f.bias_accel_s_ug) * padnav_frames::units::UG),
        params.g_mps2(),
    );
    let coarse = pad.align.aligner().coarse_report();
    let truth_yaw = 0.0; // true attitude on the pad: B = N (rocking leaves yaw at 0)
    let coarse_summary = match coarse {
        Some(c) => CoarseSummary {
            roll_err_arcsec: c.roll_rad / ARCSEC,
            pitch_err_arcsec: c.pitch_rad / ARCSEC,
            optical_yaw_err_arcsec: c.optical_yaw_rad.map(|y| (y - truth_yaw) / ARCSEC),
            gyrocompass_yaw_err_arcsec: padnav_frames::rot::wrap_pi(
                c.gyrocompass_yaw_rad - truth_yaw,
            ) / ARCSEC,
            predicted_roll_err_arcsec: pred.roll_err_rad / ARCSEC,
            predicted_pitch_err_arcsec: pred.pitch_err_rad / ARCSEC,
            predicted_optical_yaw_err_arcsec: f.optical_error_arcsec,
            predicted_gyrocompass_yaw_err_arcsec: pred.gyrocompass_yaw_err_rad / ARCSEC,
            gyrocompass_quantization_arcsec: pred.gyrocompass_quantization_rad / ARCSEC,
        },
        None => CoarseSummary {
            roll_err_arcsec: f64::NAN,
            pitch_err_arcsec: f64::NAN,
            optical_yaw_err_arcsec: None,
            gyrocompass_yaw_err_arcsec: f64::NAN,
            predicted_roll_err_arcsec: pred.roll_err_rad / ARCSEC,
            predicted_pitch_err_arcsec: pred.pitch_err_rad / ARCSEC,
            predicted_optical_yaw_err_arcsec: f.optical_error_arcsec,
            predicted_gyrocompass_yaw_err_arcsec: pred.gyrocompass_yaw_err_rad / ARCSEC,
            gyrocompass_quantization_arcsec: pred.gyrocompass_quantization_rad / ARCSEC,
        },
    };
    let est_vertical = vertical_ug(&last, &f.c_s_b);
    AlignSummary {
        scenario: name.to_string(),
        filter: filter_name(sc.alignment.filter).into(),
        coarse: coarse_summary,
        settling_after_fine_start_s: Settling {
            attitude_s: att,
            gyro_bias_s: gyro,
            accel_bias_s: accel,
            vz_s: vz,
        },
        steady_window_s: [STEADY_WINDOW_S.0, STEADY_WINDOW_S.1],
        steady_mean_err_arcsec: mean,
        steady_std_err_arcsec: std,
        final_err_arcsec: last.err_arcsec,
        gyro_bias_estimate_s_degph: last.bias_gyro_s_degph,
        gyro_bias_truth_s_degph: f.bias_gyro_s_degph,
        gyro_bias_error_s_degph: [0, 1, 2]
            .map(|i| last.bias_gyro_s_degph[i] - f.bias_gyro_s_degph[i]),
        vertical_accel_bias_estimate_ug: est_vertical,
        vertical_accel_bias_truth_ug: truth_vertical_ug,
        vertical_accel_bias_error_ug: est_vertical - truth_vertical_ug,
        max_abs_vz_after_settling_mps: max_vz,
        optical_error_arcsec: f.optical_error_arcsec,
        expected_unobservable_roll_arcsec: unobs_roll / ARCSEC,
        expected_unobservable_pitch_arcsec: unobs_pitch / ARCSEC,
        handoff_sigma_arcsec: [0, 1, 2]
            .map(|i| pad.handoff.p_att_rad2[i][i].max(0.0).sqrt() / ARCSEC),
        handoff_err_arcsec: last.err_arcsec,
    }
}

/// The filter's name as the scenario spells it.
pub fn filter_name(f: FilterKind) -> &'static str {
    match f {
        FilterKind::Pi => "pi",
        FilterKind::PiScheduled => "pi-scheduled",
        FilterKind::Kf => "kf",
    }
}

fn opt_s(v: Option<f64>) -> String {
    v.map(|s| format!("{s:7.1} s"))
        .unwrap_or_else(|| "not settled".into())
}

/// Print the readable table.
pub fn print_summary(s: &AlignSummary) {
    let c = &s.coarse;
    crate::say!(
        "padnav align — {} ({} filter)",
        s.scenario,
        s.filter.to_uppercase()
    );
    crate::say!();
    crate::say!("coarse alignment (estimated − true)          measured      predicted");
    crate::say!(
        "  roll  (tilt from mean specific force)  {:>9.2}″  {:>9.2}″",
        c.roll_err_arcsec,
        c.predicted_roll_err_arcsec
    );
    crate::say!(
        "  pitch (tilt from mean specific force)  {:>9.2}″  {:>9.2}″",
        c.pitch_err_arcsec,
        c.predicted_pitch_err_arcsec
    );
    match c.optical_yaw_err_arcsec {
        Some(v) => crate::say!(
            "  yaw   (optical theodolite)             {:>9.2}″  {:>9.2}″ (the run's draw)",
            v,
            c.predicted_optical_yaw_err_arcsec
        ),
        None => crate::say!("  yaw   (optical theodolite)             no measurement arrived"),
    }
    crate::say!(
        "  yaw   (analytic gyrocompass)           {:>9.4}°  {:>9.4}°  (±{:.2}° from the gyro pulse weight)",
        c.gyrocompass_yaw_err_arcsec / 3600.0,
        c.predicted_gyrocompass_yaw_err_arcsec / 3600.0,
        c.gyrocompass_quantization_arcsec / 3600.0
    );
    crate::say!();
    let st = &s.settling_after_fine_start_s;
    crate::say!("settling after fine start");
    crate::say!(
        "  attitude within {ATT_BAND_ARCSEC}″ of final       {}",
        opt_s(st.attitude_s)
    );
    crate::say!(
        "  gyro biases within {GYRO_BAND_DEGPH} deg/h      {}",
        opt_s(st.gyro_bias_s)
    );
    crate::say!(
        "  vertical accel bias within {ACCEL_BAND_UG} µg  {}",
        opt_s(st.accel_bias_s)
    );
    crate::say!("  |V̂z| below 1 mm/s               {}", opt_s(st.vz_s));
    crate::say!();
    crate::say!(
        "steady state, {}–{} s after fine start   mean        std     expected offset",
        s.steady_window_s[0],
        s.steady_window_s[1]
    );
    crate::say!(
        "  roll  error  {:>10.3}″ {:>9.3}″  {:>9.2}″ (unobservable accel bias)",
        s.steady_mean_err_arcsec[0],
        s.steady_std_err_arcsec[0],
        s.expected_unobservable_roll_arcsec
    );
    crate::say!(
        "  pitch error  {:>10.3}″ {:>9.3}″  {:>9.2}″ (unobservable accel bias)",
        s.steady_mean_err_arcsec[1],
        s.steady_std_err_arcsec[1],
        s.expected_unobservable_pitch_arcsec
    );
    crate::say!(
        "  yaw   error  {:>10.3}″ {:>9.3}″  {:>9.2}″ (optical measurement error)",
        s.steady_mean_err_arcsec[2],
        s.steady_std_err_arcsec[2],
        s.optical_error_arcsec
    );
    crate::say!();
    crate::say!("bias estimates at the end (S axes)     estimate       truth       error");
    for (i, a) in ["x", "y", "z"].iter().enumerate() {
        crate::say!(
            "  gyro {a}_S               {:>12.4} {:>11.4} {:>11.4} deg/h",
            s.gyro_bias_estimate_s_degph[i],
            s.gyro_bias_truth_s_degph[i],
            s.gyro_bias_error_s_degph[i]
        );
    }
    crate::say!(
        "  vertical accel          {:>12.2} {:>11.2} {:>11.2} µg",
        s.vertical_accel_bias_estimate_ug,
        s.vertical_accel_bias_truth_ug,
        s.vertical_accel_bias_error_ug
    );
    crate::say!(
        "  max |V̂z| after settling {:>12.3} mm/s",
        s.max_abs_vz_after_settling_mps * 1e3
    );
    crate::say!();
    crate::say!("handoff (estimated − true)            error   claimed 1σ");
    for (i, a) in ["roll ", "pitch", "yaw  "].iter().enumerate() {
        crate::say!(
            "  {a}                         {:>9.3}″ {:>9.3}″",
            s.handoff_err_arcsec[i],
            s.handoff_sigma_arcsec[i]
        );
    }
}

/// Write the alignment time series (INTERFACES.md columns).
pub fn write_timeseries(p: &Path, rows: &[PadRow]) -> Result<()> {
    let mut csv = Csv::create(p, ALIGN_HEADER)?;
    for r in rows {
        csv.row(format_args!(
            "{:.2},{},{:.4},{:.4},{:.4},{:.6},{:.6},{:.6},{:.3},{:.3},{:.3},{:.6}",
            r.t_s,
            if r.fine { "fine" } else { "coarse" },
            r.err_arcsec[0],
            r.err_arcsec[1],
            r.err_arcsec[2],
            r.bias_gyro_s_degph[0],
            r.bias_gyro_s_degph[1],
            r.bias_gyro_s_degph[2],
            r.bias_accel_s_ug[0],
            r.bias_accel_s_ug[1],
            r.bias_accel_s_ug[2],
            r.vz_mps
        ))?;
    }
    csv.finish()
}
