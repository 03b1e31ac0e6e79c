//! Coarse alignment (ALGORITHMS.md "Coarse alignment"): tilt from the mean specific force
//! over the first `coarse_samples`, azimuth from the optical measurement, and the analytic
//! gyrocompass azimuth reported beside it — with the errors theory predicts for both.

use crate::params::AlignParams;
use crate::reference::{level_from_specific_force, RefFrame};
use nalgebra::{Matrix3, Vector3};
use padnav_frames::earth::W_IE_RADPS;
use padnav_frames::rot::euler321_from_dcm;

/// Which azimuth the fine alignment starts from and tracks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum YawSource {
    /// The optical (theodolite) measurement — the paper's choice.
    Optical,
    /// Analytic gyrocompassing — the fallback when no optical azimuth arrived in time.
    Gyrocompass,
}

/// What the coarse alignment found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoarseReport {
    /// Tilt from the mean specific force, 3-2-1 Euler roll and pitch of B in N (rad).
    pub roll_rad: f64,
    pub pitch_rad: f64,
    /// The optical azimuth at the end of coarse alignment, if one had arrived (rad).
    pub optical_yaw_rad: Option<f64>,
    /// Analytic gyrocompass azimuth `ψ0 = atan2(−ω'_y, ω'_x)` on the levelled mean rate (rad).
    pub gyrocompass_yaw_rad: f64,
    /// The azimuth fine alignment starts from.
    pub yaw_source: YawSource,
    /// Mean specific force in B (m/s²) and mean angular rate in B (rad/s).
    pub mean_specific_force_b_mps2: Vector3<f64>,
    pub mean_rate_b_radps: Vector3<f64>,
    /// Sample intervals averaged.
    pub intervals: u64,
}

/// Coarse errors (estimated − true) that theory predicts from the true sensor biases.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoarsePrediction {
    /// Tilt errors from the horizontal accelerometer biases (rad): `−b_a,y/g`, `b_a,x/g`.
    pub roll_err_rad: f64,
    pub pitch_err_rad: f64,
    /// Gyrocompass azimuth error, ≈ `−b_g,E/(W_ie cos L) − φ_err tan L` (rad).
    pub gyrocompass_yaw_err_rad: f64,
    /// Resolution limit of the gyrocompass azimuth from the gyro pulse weight: one pulse over
    /// the coarse interval, `q_g / (T_c W_ie cos L)` (rad) — "about ±0.3°" for Naro-1.
    pub gyrocompass_quantization_rad: f64,
}

/// Running sums of the coarse phase.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct CoarseSums {
    pub(crate) dtheta_b_rad: Vector3<f64>,
    pub(crate) dv_b_mps: Vector3<f64>,
    pub(crate) intervals: u64,
}

impl CoarseSums {
    #[inline]
    pub(crate) fn add(&mut self, dtheta_b_rad: &Vector3<f64>, dv_b_mps: &Vector3<f64>, n: u64) {
        self.dtheta_b_rad += dtheta_b_rad;
        self.dv_b_mps += dv_b_mps;
        self.intervals += n;
    }

    /// The coarse estimate and report; `None` until the specific force is usable.
    pub(crate) fn solve(
        &self,
        frame: &RefFrame,
        dt_s: f64,
    ) -> Option<(Matrix3<f64>, CoarseReport)> {
        if self.intervals == 0 {
            return None;
        }
        let t = self.intervals as f64 * dt_s;
        let f = self.dv_b_mps / t;
        let w = self.dtheta_b_rad / t;
        let level = level_from_specific_force(&f)?;
        let w_level = level * w;
        let psi_gc = (-w_level.y).atan2(w_level.x);
        let (yaw, source) = match frame.yaw() {
            Some(y) => (y, YawSource::Optical),
            None => (psi_gc, YawSource::Gyrocompass),
        };
        let c = frame.c_with_yaw(yaw, &level);
        let (roll, pitch, _) = euler321_from_dcm(&c);
        Some((
            c,
            CoarseReport {
                roll_rad: roll,
                pitch_rad: pitch,
                optical_yaw_rad: frame.yaw(),
                gyrocompass_yaw_rad: psi_gc,
                yaw_source: source,
                mean_specific_force_b_mps2: f,
                mean_rate_b_radps: w,
                intervals: self.intervals,
            },
        ))
    }
}

/// Attitude offsets (roll, pitch; rad, estimated − true) that the unobservable horizontal
/// accelerometer biases leave in any alignment on a level pad (B = N): the tilt of
/// `f^B = (b_x, b_y, −g + b_z)` with `b^B = C_S^B b^S`. ALGORITHMS.md: +8.26″ roll and
/// +10.32″ pitch for the paper's case with the default mounting.
pub fn expected_unobservable_offsets(
    c_s_b: &Matrix3<f64>,
    accel_bias_s_mps2: &Vector3<f64>,
    g_mps2: f64,
) -> (f64, f64) {
    let b = c_s_b * accel_bias_s_mps2;
    tilt_of_biased_level_force(&b, g_mps2)
}

/// Roll and pitch (rad) that `atan2(−f_y, −f_z)`, `atan2(f_x, √(f_y² + f_z²))` give for a
/// level body whose accelerometers carry bias `b^B`.
fn tilt_of_biased_level_force(b: &Vector3<f64>, g: f64) -> (f64, f64) {
    let f = Vector3::new(b.x, b.y, -g + b.z);
    let roll = (-f.y).atan2(-f.z);
    let pitch = f.x.atan2((f.y * f.y + f.z * f.z).sqrt());
    (roll, pitch)
}

/// Predicted coarse errors on the level pad from the *true* biases in B (the flight software
/// never knows them; a simulation does). Tilt: exact tilt of the biased specific force.
/// Gyrocompass: levelling with the tilt errors `(φ, θ)` rotates the down earth rate
/// `−W sin L` into the east channel by `φ W sin L` (and the north one by `−θ W sin L`), so
/// `ψ_err = atan2(−(b_g,E + φ W sin L), W cos L + b_g,N − θ W sin L)`, whose linearization is
/// ALGORITHMS.md's `−b_g,E/(W cos L) − φ tan L`.
pub fn predict_coarse_errors(
    params: &AlignParams,
    true_bias_gyro_b_radps: &Vector3<f64>,
    true_bias_accel_b_mps2: &Vector3<f64>,
) -> CoarsePrediction {
    let g = params.g_mps2();
    let (roll_err, pitch_err) = tilt_of_biased_level_force(true_bias_accel_b_mps2, g);
    let (sl, cl) = params.lat_rad.sin_cos();
    let w_h = W_IE_RADPS * cl;
    let w_v = W_IE_RADPS * sl;
    // On the level pad B = N: north and east bias components are x_B and y_B.
    let (b_n, b_e) = (true_bias_gyro_b_radps.x, true_bias_gyro_b_radps.y);
    let yaw_err = (-(b_e + roll_err * w_v)).atan2(w_h + b_n - pitch_err * w_v);
    let t_c = params.coarse_samples as f64 * params.dt_s;
    CoarsePrediction {
        roll_err_rad: roll_err,
        pitch_err_rad: pitch_err,
        gyrocompass_yaw_err_rad: yaw_err,
        gyrocompass_quantization_rad: params.gyro_quantum_rad / (t_c * w_h),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use padnav_config::Scenario;
    use padnav_frames::units::{ARCSEC, DEG, DEGPH, UG};

    #[test]
    fn paper_offsets_are_positive_8_26_and_10_32_arcsec() {
        let p = AlignParams::from_flight(&Scenario::default().flight_software());
        let (r, pi) = expected_unobservable_offsets(
            &p.c_s_b,
            &Vector3::new(50.0 * UG, 50.0 * UG, 40.0 * UG),
            p.g_mps2(),
        );
        // ALGORITHMS.md: +8.26″ roll, +10.32″ pitch (µg of 9.80665 m/s² over local g 9.797)
        assert!((r / ARCSEC - 8.26).abs() < 0.006, "{}", r / ARCSEC);
        assert!((pi / ARCSEC - 10.32).abs() < 0.006, "{}", pi / ARCSEC);
        // C_S^B = I: x_S, y_S are the horizontal axes → roll −b_y/g, pitch b_x/g
        let (r2, p2) = expected_unobservable_offsets(
            &Matrix3::identity(),
            &Vector3::new(50.0 * UG, 50.0 * UG, 40.0 * UG),
            p.g_mps2(),
        );
        assert!((r2 / ARCSEC + 10.32).abs() < 0.006 && (p2 / ARCSEC - 10.32).abs() < 0.006);
    }

    #[test]
    fn paper_gyrocompass_prediction_is_about_plus_2_3_deg() {
        let p = AlignParams::from_flight(&Scenario::default().flight_software());
        let bg_b = p.c_s_b * Vector3::new(0.2, -0.4, 0.5) * DEGPH;
        let ba_b = p.c_s_b * Vector3::new(50.0, 50.0, 40.0) * UG;
        // ALGORITHMS.md: the east gyro bias in B is −0.5 deg/h
        assert!((bg_b.y / DEGPH + 0.5).abs() < 1e-12);
        let pred = predict_coarse_errors(&p, &bg_b, &ba_b);
        let deg = pred.gyrocompass_yaw_err_rad / DEG;
        // linearized: 0.5 deg/h / (15.04 deg/h · cos 34.43°) = 0.0403 rad = 2.31°; the north
        // bias −0.4 deg/h shrinks the denominator 12.40 → 12.00 deg/h: 2.39°
        assert!((deg - 2.39).abs() < 0.01, "{deg}");
        // "2 arcsec gyro pulses over a 30 s mean limit that estimate to about ±0.3°"
        let q = pred.gyrocompass_quantization_rad / DEG;
        assert!((0.25..0.35).contains(&q), "{q}");
    }
}
