//! What the report plots: time series pulled out of a recording (with the scenario's
//! truths), min/max decimation, and the complementary filter's frequency responses.

use crate::chain::plain::{pad_row, PadRow};
use crate::chain::{decode, truth_state, Outcome};
use crate::compare::{nav_error, NavError};
use nalgebra::{Complex, Matrix3, Vector3};
use padnav_config::Scenario;
use padnav_frames::earth::{c_n_e, W_IE_RADPS};
use padnav_frames::units::{ARCSEC, DEG, DEGPH, UG};
use padnav_messages::status::AlignPhase;
use padnav_messages::{AlignState, ImuSample, Truth};
use padnav_telemetry::record::Recording;
use std::f64::consts::TAU;

/// Points per plotted series at most: 1,000 min/max buckets keep every excursion visible
/// on a ~900 px wide plot and keep the full 97,000-sample mission's page near 1 MB.
pub const MAX_POINTS_PER_SERIES: usize = 2000;

/// Points of the frequency-response curves (log-spaced).
pub const FREQ_POINTS: usize = 400;

/// Reduce `(x, y)` to at most `max_points` points (≥ 2): equal-count buckets, each giving
/// its minimum and maximum in their original order, so spikes and the envelope survive.
/// Non-finite values are dropped first.
pub fn decimate_minmax(x: &[f64], y: &[f64], max_points: usize) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .map(|(&a, &b)| (a, b))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect();
    let max_points = max_points.max(2);
    if pts.len() <= max_points {
        return pts;
    }
    let buckets = max_points / 2;
    let mut out = Vec::with_capacity(buckets * 2);
    for b in 0..buckets {
        let lo = b * pts.len() / buckets;
        let hi = (b + 1) * pts.len() / buckets;
        let chunk = &pts[lo..hi];
        let (mut imin, mut imax) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[imin].1 {
                imin = i;
            }
            if p.1 > chunk[imax].1 {
                imax = i;
            }
        }
        let (a, c) = (imin.min(imax), imin.max(imax));
        out.push(chunk[a]);
        if c != a {
            out.push(chunk[c]);
        }
    }
    out
}

/// The fine-alignment time series (pad rows from [`pad_row`], the paper's Figs. 7–12).
#[derive(Default)]
pub struct PadData {
    /// Time since power-on (s), one per fine-phase alignment state.
    pub t_s: Vec<f64>,
    pub rows: Vec<PadRow>,
    /// The estimator's vertical accelerometer bias (µg).
    pub vertical_bias_ug: Vec<f64>,
}

/// IMU cumulative pulse counts on the pad since the first sample, per S axis (the
/// paper's Figs. 5–6), with the pulse weights the samples carry.
#[derive(Default)]
pub struct ImuData {
    pub t_s: Vec<f64>,
    pub gyro_counts: [Vec<f64>; 3],
    pub accel_counts: [Vec<f64>; 3],
    pub gyro_quantum_rad: f64,
    pub accel_quantum_mps: f64,
}

/// The flight: the true profile and navigation − truth.
#[derive(Default)]
pub struct FlightData {
    /// Time since liftoff (s) of each truth sample after liftoff.
    pub t_s: Vec<f64>,
    pub altitude_km: Vec<f64>,
    pub speed_mps: Vec<f64>,
    /// |specific force| the accelerometers sense (m/s²).
    pub specific_force_mps2: Vec<f64>,
    /// Navigation − truth at every nav state with a truth sample.
    pub errors: Vec<NavError>,
}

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
}

/// Everything extracted from one recording.
pub struct Extract {
    pub outcome: Outcome,
    pub pad: PadData,
    pub imu: ImuData,
    pub flight: FlightData,
    pub truths: Truths,
    pub liftoff_sample: u64,
    pub dt_s: f64,
}

/// Truths from the scenario alone (the same reasoning as `padnav align`'s summary).
pub fn truths(sc: &Scenario) -> Truths {
    let c_s_b = Matrix3::from_fn(|i, j| sc.imu.mounting[i][j]);
    let b_a_s_ug = Vector3::from(sc.imu.accel_bias_ug);
    let params = padnav_align::params::AlignParams::from_scenario(sc);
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
    }
}

/// Pull the report's series out of a recording.
pub fn extract(sc: &Scenario, rec: &Recording) -> Extract {
    let outcome = decode(rec);
    let dt_s = sc.dt_s();
    let liftoff = outcome
        .handoff
        .map(|h| h.header.sample_seq)
        .unwrap_or_else(|| sc.pad_samples());
    let site_c_n_e = c_n_e(sc.site.lat_deg * DEG, sc.site.lon_deg * DEG);
    let c_s_b = Matrix3::from_fn(|i, j| sc.imu.mounting[i][j]);
    let mut pad = PadData::default();
    let mut imu = ImuData::default();
    let mut flight_truth: Vec<Truth> = Vec::new();
    let mut first_imu: Option<ImuSample> = None;
    let mut last_imu_seq: Option<u64> = None;
    for r in &rec.records {
        if let Some(st) = r.decode::<AlignState>() {
            let k = st.header.sample_seq;
            if st.phase == AlignPhase::Coarse as u32 {
                continue;
            }
            if let Some(t) = outcome.truth.get(&k) {
                let t_s = k as f64 * dt_s;
                pad.rows
                    .push(pad_row(&st, &truth_state(t), &site_c_n_e, &c_s_b, t_s));
                pad.t_s.push(t_s);
                pad.vertical_bias_ug.push(st.bias_accel_vertical_mps2 / UG);
            }
        } else if let Some(s) = r.decode::<ImuSample>() {
            let k = s.header.seq;
            if k > liftoff || last_imu_seq.is_some_and(|l| k <= l) {
                continue;
            }
            last_imu_seq = Some(k);
            let s0 = *first_imu.get_or_insert(s);
            imu.t_s.push(s.header.t_sample_ns as f64 * 1e-9);
            for i in 0..3 {
                imu.gyro_counts[i].push((s.gyro_counts[i] - s0.gyro_counts[i]) as f64);
                imu.accel_counts[i].push((s.accel_counts[i] - s0.accel_counts[i]) as f64);
            }
            imu.gyro_quantum_rad = s.gyro_quantum_rad;
            imu.accel_quantum_mps = s.accel_quantum_mps;
        } else if let Some(t) = r.decode::<Truth>() {
            if t.header.sample_seq > liftoff {
                flight_truth.push(t);
            }
        }
    }
    flight_truth.sort_by_key(|t| t.header.sample_seq);
    flight_truth.dedup_by_key(|t| t.header.sample_seq);
    let since_liftoff = |k: u64| (k as f64 - liftoff as f64) * dt_s;
    let mut flight = FlightData::default();
    for t in &flight_truth {
        flight.t_s.push(since_liftoff(t.header.sample_seq));
        flight.altitude_km.push(t.h_m / 1e3);
        flight.speed_mps.push(Vector3::from(t.v_ned_mps).norm());
        flight
            .specific_force_mps2
            .push(Vector3::from(t.f_b_mps2).norm());
    }
    for n in &outcome.nav {
        if let Some(t) = outcome.truth.get(&n.header.sample_seq) {
            flight.errors.push(nav_error(
                n,
                &truth_state(t),
                since_liftoff(n.header.sample_seq),
            ));
        }
    }
    Extract {
        outcome,
        pad,
        imu,
        flight,
        truths: truths(sc),
        liftoff_sample: liftoff,
        dt_s,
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
    fn decimation_keeps_extremes_order_and_bound() {
        let x: Vec<f64> = (0..97_000).map(|i| i as f64 * 0.01).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (t * 0.3).sin()).collect();
        y[12_345] = 50.0; // a one-sample spike must survive
        y[80_000] = -50.0;
        let d = decimate_minmax(&x, &y, MAX_POINTS_PER_SERIES);
        assert!(d.len() <= MAX_POINTS_PER_SERIES && d.len() >= MAX_POINTS_PER_SERIES / 2);
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "time order kept");
        assert!(d.contains(&(x[12_345], 50.0)) && d.contains(&(x[80_000], -50.0)));
        // short series pass through; non-finite values are dropped
        let d = decimate_minmax(&[0.0, 1.0, 2.0], &[1.0, f64::NAN, 3.0], 2000);
        assert_eq!(d, vec![(0.0, 1.0), (2.0, 3.0)]);
    }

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
