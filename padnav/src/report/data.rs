//! What the report plots besides the outcome's series (decimated as the recording was read,
//! [`crate::chain::outcome`]): the scenario's truths and the complementary filter's
//! frequency responses.

use crate::chain::Outcome;
use nalgebra::{Complex, Matrix3, Vector3};
use padnav_config::Scenario;
use padnav_frames::earth::W_IE_RADPS;
use padnav_frames::units::{ARCSEC, DEG, DEGPH, UG};
use std::f64::consts::TAU;

pub use crate::chain::outcome::MAX_POINTS_PER_SERIES;

/// Points of the frequency-response curves (log-spaced).
pub const FREQ_POINTS: usize = 400;

/// Scenario truths the figures compare against.
pub struct Truths {
    /// Gyro bias in S (deg/h), as configured (before any injected fault).
    pub gyro_bias_s_degph: [f64; 3],
    /// Vertical (down, in B) accelerometer bias (µg): the component the pad observes.
    pub vertical_accel_bias_ug: f64,
    /// Expected steady roll and pitch offsets from the unobservable horizontal accel biases (arcsec).
    pub unobservable_roll_arcsec: f64,
    pub unobservable_pitch_arcsec: f64,
    /// What the IMU senses on a still pad (B = N, ALGORITHMS.md): earth rate plus gyro bias
    /// (rad/s) and the specific force `−g^N` plus accel bias (m/s²), in S. Sway and rocking
    /// oscillate about these.
    pub still_pad_rate_s_radps: [f64; 3],
    pub still_pad_force_s_mps2: [f64; 3],
    /// The simulated theodolite's azimuth error of this run (arcsec; a constant drawn from
    /// the run's seed): the yaw the fine alignment settles to follows it. `None` when the
    /// scenario builds no simulator.
    pub optical_error_arcsec: Option<f64>,
}

/// What the figures draw from: the run's outcome (its series decimated as it was read)
/// and the scenario's truths.
pub struct Extract<'a> {
    pub outcome: &'a Outcome,
    pub truths: Truths,
}

/// Truths from the scenario alone (the same reasoning as `padnav align`'s summary).
pub fn truths(sc: &Scenario) -> Truths {
    let c_s_b = Matrix3::from_fn(|i, j| sc.imu.mounting[i][j]);
    let b_a_s_ug = Vector3::from(sc.imu.accel_bias_ug);
    let params = padnav_align::params::AlignParams::from_flight(&sc.flight_software());
    let c_b_s = c_s_b.transpose();
    let lat_rad = sc.site.lat_deg * DEG;
    // ALGORITHMS.md: w_ie^N = W_ie [cos L, 0, −sin L]; at rest f^N = −g^N
    let w_ie_n = W_IE_RADPS * Vector3::new(lat_rad.cos(), 0.0, -lat_rad.sin());
    let rate = c_b_s * w_ie_n + Vector3::from(sc.imu.gyro_bias_degph) * DEGPH;
    let force = c_b_s * -params.g_n_mps2 + b_a_s_ug * UG;
    let (roll, pitch) = padnav_align::coarse::expected_unobservable_offsets(
        &c_s_b,
        &(b_a_s_ug * UG),
        params.g_mps2(),
    );
    Truths {
        gyro_bias_s_degph: sc.imu.gyro_bias_degph,
        vertical_accel_bias_ug: (c_s_b * b_a_s_ug).z,
        unobservable_roll_arcsec: roll / ARCSEC,
        unobservable_pitch_arcsec: pitch / ARCSEC,
        still_pad_rate_s_radps: rate.into(),
        still_pad_force_s_mps2: force.into(),
        optical_error_arcsec: padnav_sensor::SensorSim::new(sc)
            .ok()
            .map(|s| s.optical_error_rad() / ARCSEC),
    }
}

/// The report's inputs for a run's outcome.
pub fn extract<'a>(sc: &Scenario, outcome: &'a Outcome) -> Extract<'a> {
    Extract {
        outcome,
        truths: truths(sc),
    }
}

/// The PI loop with its error LPF as a complementary filter (ALGORITHMS.md): from
/// `(τs + 1)s²θ̂ + (K1 s + K2)θ̂ = (τs + 1)s·ω̃ + (K1 s + K2)θ_ref`,
/// low-pass on the reference `L = (K1 s + K2)/(τs³ + s² + K1 s + K2)` and high-pass on
/// the integrated gyro `H = (τs + 1)s²/(τs³ + s² + K1 s + K2)`; `L + H = 1`.
/// Returns `(L, H)` at `s = j2πf`.
pub fn cf_response(k1: f64, k2: f64, tau_s: f64, f_hz: f64) -> (Complex<f64>, Complex<f64>) {
    let s = Complex::new(0.0, TAU * f_hz);
    let den = tau_s * s * s * s + s * s + k1 * s + k2;
    ((k1 * s + k2) / den, (tau_s * s + 1.0) * s * s / den)
}

/// Log-spaced frequencies spanning 3 decades either side of the loop's natural frequency
/// `√K2/2π`, extended to 2 Hz so the 1 Hz pad sway is on the plot.
pub fn cf_frequencies_hz(k2: f64) -> Vec<f64> {
    let f_n = k2.max(1e-12).sqrt() / TAU;
    let (lo, hi) = ((f_n * 1e-3).log10(), (f_n * 1e3).max(2.0).log10());
    (0..FREQ_POINTS)
        .map(|i| 10f64.powf(lo + (hi - lo) * i as f64 / (FREQ_POINTS - 1) as f64))
        .collect()
}

/// Magnitude in dB.
pub fn db(z: Complex<f64>) -> f64 {
    20.0 * z.norm().log10()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn complementary_filter_sums_to_one_with_the_theoretical_asymptotes() {
        // the paper's gains and the default LPF
        let (k1, k2, tau) = (0.04397, 0.00098651, 2.0);
        for f in cf_frequencies_hz(k2) {
            let (l, h) = cf_response(k1, k2, tau, f);
            assert!(
                (l + h - Complex::new(1.0, 0.0)).norm() < 1e-12,
                "L + H ≠ 1 at {f} Hz"
            );
        }
        // low frequency: L → 1, H ≈ ω²/K2 (+40 dB/decade)
        let w = TAU * 1e-6;
        let (l, h) = cf_response(k1, k2, tau, 1e-6);
        assert!((l.norm() - 1.0).abs() < 1e-6);
        assert!((h.norm() / (w * w / k2) - 1.0).abs() < 1e-3);
        // high frequency: H → 1, L ≈ K1/(τω²) with the LPF (−40 dB/decade), K1/ω without
        let w = TAU * 100.0;
        let (l, h) = cf_response(k1, k2, tau, 100.0);
        assert!((h.norm() - 1.0).abs() < 1e-3);
        assert!((l.norm() / (k1 / (tau * w * w)) - 1.0).abs() < 1e-3);
        let (l0, _) = cf_response(k1, k2, 0.0, 100.0);
        assert!((l0.norm() / (k1 / w) - 1.0).abs() < 1e-3);
    }
}
