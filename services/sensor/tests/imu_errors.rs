//! The IMU error model proven feature by feature against closed forms (issue 20): scale
//! factor and misalignment on a known rotation and a known specific force, in the model and
//! through the whole sensor (quantized counts of a still pad); angle and velocity random walk
//! by the overlapping Allan deviation of a long static record. (Bias instability is not
//! modelled: the `[imu]` section has no key for it.)
//!
//! Every expectation is written here from the physical statement, not with the model's own
//! matrices: the default mounting `x_S` = nose (up on the pad) = `−z_B`, `y_S = x_B`,
//! `z_S = −y_B` (ALGORITHMS.md), a misalignment `m` (rotation vector in S) rotates the sensed
//! vector by `m` (Rodrigues' formula below: a misalignment about `z_S` puts `+m_z` of the
//! `x_S` input on `y_S`), the scale factor multiplies each S channel by `1 + sf·1e-6`, and the
//! bias adds `b·T` unscaled.

use nalgebra::Vector3;
use padnav_config::{Imu, Scenario, SwayKind};
use padnav_frames::earth::W_IE_RADPS;
use padnav_frames::units::{ARCSEC, DEG, DEGPH, UG};
use padnav_sensor::imu_model::ImuErrorModel;
use padnav_sensor::SensorSim;

/// IMU interval (s) — ALGORITHMS.md 100 Hz.
const T_S: f64 = 0.01;

/// B → S for the default mounting, written from the axis statements (not from the matrix).
fn b_to_s(v_b: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-v_b.z, v_b.x, -v_b.y)
}

/// Rotate `v` by the rotation vector `m` (Rodrigues): `v cos θ + (k × v) sin θ + k (k·v)(1 − cos θ)`.
fn rotate(m: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let th = m.norm();
    if th == 0.0 {
        return *v;
    }
    let k = m / th;
    v * th.cos() + k.cross(v) * th.sin() + k * k.dot(v) * (1.0 - th.cos())
}

/// The closed form of one measured increment in S.
fn expected(
    v_b: &Vector3<f64>,
    misalign_arcsec: [f64; 3],
    sf_ppm: [f64; 3],
    bias_per_s: Vector3<f64>,
) -> Vector3<f64> {
    let m = Vector3::from(misalign_arcsec) * ARCSEC;
    let v = rotate(&m, &b_to_s(v_b));
    Vector3::new(
        v.x * (1.0 + sf_ppm[0] * 1e-6),
        v.y * (1.0 + sf_ppm[1] * 1e-6),
        v.z * (1.0 + sf_ppm[2] * 1e-6),
    ) + bias_per_s * T_S
}

fn imu_with_errors() -> Imu {
    Imu {
        gyro_bias_degph: [0.2, -0.4, 0.5],
        accel_bias_ug: [50.0, 50.0, 40.0],
        gyro_scale_factor_ppm: [1000.0, -2000.0, 500.0],
        accel_scale_factor_ppm: [300.0, -700.0, 1500.0],
        misalignment_arcsec: [60.0, -30.0, 90.0],
        ..Imu::default()
    }
}

/// An hour on a still pad (no sway), pad phase only: 360,000 samples, cheap on the pad truth.
fn still_pad_hour() -> Scenario {
    let mut sc = Scenario::default();
    sc.pad.sway.kind = SwayKind::None;
    sc.run.pad_duration_s = 3600.0;
    sc.run.flight_duration_s = 0.0;
    sc
}

/// One increment of a known rotation (≈ 1.2 rad/s about a skew axis) and a known specific
/// force (gravity's reaction plus 0.5 g sideways) through the model, against the closed form.
/// The misalignment (≤ 90″, 4.4e-4 rad) moves the outputs by up to 1e-5 rad and 4e-5 m/s, the
/// scale factors by up to 2e-5 rad and 1.5e-4 m/s: a wrong sign or a per-mille for a ppm
/// shows at that size against a bound of a few ulps (1e-15 relative).
#[test]
fn scale_factor_and_misalignment_match_their_closed_form() {
    let imu = imu_with_errors();
    let mut model = ImuErrorModel::new(&imu, 1);
    let dtheta_b = Vector3::new(0.007, -0.011, 0.004);
    let dv_b = Vector3::new(4.9, -0.3, -9.8) * T_S;
    let (dth, dv) = model.measure(&dtheta_b, &dv_b, T_S);
    let bg = Vector3::from(imu.gyro_bias_degph) * DEGPH;
    let ba = Vector3::from(imu.accel_bias_ug) * UG;
    let eth = expected(
        &dtheta_b,
        imu.misalignment_arcsec,
        imu.gyro_scale_factor_ppm,
        bg,
    );
    let ev = expected(
        &dv_b,
        imu.misalignment_arcsec,
        imu.accel_scale_factor_ppm,
        ba,
    );
    println!(
        "gyro {dth:?} vs {eth:?}: {:.1e} rad; accel {dv:?} vs {ev:?}: {:.1e} m/s",
        (dth - eth).norm(),
        (dv - ev).norm()
    );
    assert!((dth - eth).norm() < 1e-15 * dtheta_b.norm() * 4.0);
    assert!((dv - ev).norm() < 1e-15 * dv_b.norm() * 4.0);
    // and the size of what is being tested: the errors move the outputs far beyond the bound
    let ideal = b_to_s(&dv_b) + ba * T_S;
    assert!(
        (dv - ideal).norm() > 1e-5,
        "the errors changed almost nothing"
    );
}

/// The convention pinned by its physics, one feature at a time: a misalignment of `m` about
/// `z_S` reads `+m` (rad) of an `x_S` rate on `y_S` and `−m` of a `y_S` rate on `x_S`; a scale
/// factor of +1000 ppm on `x_S` reads 1 g as 1.001 g.
#[test]
fn misalignment_and_scale_factor_signs() {
    let m_arcsec = 100.0;
    let imu = Imu {
        gyro_bias_degph: [0.0; 3],
        accel_bias_ug: [0.0; 3],
        misalignment_arcsec: [0.0, 0.0, m_arcsec],
        ..Imu::default()
    };
    let mut model = ImuErrorModel::new(&imu, 1);
    // x_S is −z_B: a rate along x_S alone is −ω along z_B
    let w = 0.01;
    let (dth, _) = model.measure(&Vector3::new(0.0, 0.0, -w), &Vector3::zeros(), T_S);
    let m = m_arcsec * ARCSEC;
    assert!((dth.y - m.sin() * w).abs() < 1e-18, "y_S reads {}", dth.y);
    assert!((dth.x - m.cos() * w).abs() < 1e-18);
    // y_S is x_B
    let (dth, _) = model.measure(&Vector3::new(w, 0.0, 0.0), &Vector3::zeros(), T_S);
    assert!((dth.x + m.sin() * w).abs() < 1e-18, "x_S reads {}", dth.x);

    let imu = Imu {
        gyro_bias_degph: [0.0; 3],
        accel_bias_ug: [0.0; 3],
        accel_scale_factor_ppm: [1000.0, 0.0, 0.0],
        ..Imu::default()
    };
    let mut model = ImuErrorModel::new(&imu, 1);
    let g = 9.80665;
    let (_, dv) = model.measure(&Vector3::zeros(), &Vector3::new(0.0, 0.0, -g * T_S), T_S);
    assert!(
        (dv.x - 1.001 * g * T_S).abs() < 1e-15,
        "x_S reads {}",
        dv.x / T_S
    );
}

/// The whole sensor on a still pad for an hour, scale factors and misalignment on, noise and
/// biases off: the cumulative counts of each S channel equal the closed form of the known
/// inputs — the earth rate `W_ie [cos L, 0, −sin L]` in B = N and the truth's specific force —
/// within the one pulse of the converter's floor. Sizes: over 3600 s the up channel turns
/// 8.5° (30,600″), so 500–2000 ppm are 15–61 gyro pulses; the misalignment moves gravity's
/// 35 km/s of Δv onto the other channels by 5–15 m/s, 3,000–9,000 accelerometer pulses.
#[test]
fn whole_sensor_counts_follow_the_closed_form_on_a_still_pad() {
    let mut sc = still_pad_hour();
    sc.imu = Imu {
        gyro_bias_degph: [0.0; 3],
        accel_bias_ug: [0.0; 3],
        ..imu_with_errors()
    };
    // the datasheet of a unit with these errors (the validation keeps the simulated unit
    // within 6σ of it): 2000 ppm and 90″ at most
    sc.datasheet.gyro_scale_factor_sigma_ppm = 2000.0 / 6.0;
    sc.datasheet.misalignment_sigma_arcsec = 90.0 / 6.0;
    let (qg, qa) = (
        sc.imu.gyro_quantum_arcsec * ARCSEC,
        sc.imu.accel_quantum_mps,
    );
    let mut sim = SensorSim::new(&sc).unwrap();
    let mut last = None;
    while let Some(o) = sim.next_sample() {
        last = Some(o);
    }
    let o = last.unwrap();
    let t = o.truth.t_s;
    let lat = sc.site.lat_deg * DEG;
    let w_ie_b = Vector3::new(lat.cos(), 0.0, -lat.sin()) * W_IE_RADPS;
    let th = expected(
        &(w_ie_b * t),
        sc.imu.misalignment_arcsec,
        sc.imu.gyro_scale_factor_ppm,
        Vector3::zeros(),
    );
    let v = expected(
        &(o.truth.f_b_mps2 * t),
        sc.imu.misalignment_arcsec,
        sc.imu.accel_scale_factor_ppm,
        Vector3::zeros(),
    );
    for i in 0..3 {
        let cg = o.imu.gyro_counts[i];
        let ca = o.imu.accel_counts[i];
        let (eg, ea) = (th[i] / qg, v[i] / qa);
        println!("axis {i}: gyro counts {cg} vs {eg:.2}, accel counts {ca} vs {ea:.2}");
        // floor: count ≤ closed form < count + 1, with 0.01 pulse for the rounding of the
        // 360,000 summed increments (≈ 3.6e5 · ε · 35 km/s = 1.3e-6 m/s = 8e-4 pulse)
        assert!(
            cg as f64 <= eg + 0.01 && eg < (cg + 1) as f64 + 0.01,
            "gyro {i}"
        );
        assert!(
            ca as f64 <= ea + 0.01 && ea < (ca + 1) as f64 + 0.01,
            "accel {i}"
        );
    }
    // the scale factor alone is many pulses on the up channel (what a wrong sign would flip)
    let sf_up = sc.imu.gyro_scale_factor_ppm[0] * 1e-6 * (w_ie_b * t).z.abs() / qg;
    assert!(sf_up > 10.0, "{sf_up} pulses");
}

/// Overlapping Allan variance of a cumulative quantity `x` (angle or velocity, sampled every
/// `tau0`) at cluster size `m`: `σ²(τ) = Σ (x_{k+2m} − 2x_{k+m} + x_k)² / (2τ²(N − 2m))`,
/// `τ = m τ0` (IEEE Std 952, Annex C; the second difference removes the constant rate and the
/// bias, so only the noise remains).
fn overlapping_adev(x: &[f64], tau0: f64, m: usize) -> f64 {
    let n = x.len();
    let tau = m as f64 * tau0;
    let mut s = 0.0;
    for k in 0..n - 2 * m {
        let d = x[k + 2 * m] - 2.0 * x[k + m] + x[k];
        s += d * d;
    }
    (s / (2.0 * tau * tau * (n - 2 * m) as f64)).sqrt()
}

/// ARW 0.01 deg/√h and VRW 0.01 m/s/√h on a still pad, an hour at 100 Hz (360,000 samples),
/// no quantization (the 2″ pulse would add `√3 q/τ` = 3.5″/s at 1 s, six times the ARW):
/// white noise gives `σ(τ) = N/√τ`, slope −½ on the log-log plot and `σ(1 s) = N`, with
/// N = 0.01·(π/180)/60 = 2.909e-6 rad/√s and 0.01/60 = 1.667e-4 m/s/√s. Resolution: the
/// overlapping estimator at τ has about 1.5·T/τ degrees of freedom (IEEE 952 C.2), so at
/// 1 s σ(ADEV)/ADEV ≈ 1/√(2·5400) = 1.0 %: the 5 % bound is 5σ; the slope from 0.1 s to
/// 10 s (σ ≈ 3 % at 10 s) is good to ±0.007, held to ±0.05.
#[test]
fn allan_deviation_recovers_arw_and_vrw() {
    let mut sc = still_pad_hour();
    sc.imu.gyro_quantum_arcsec = 0.0;
    sc.imu.accel_quantum_mps = 0.0;
    sc.imu.gyro_arw_deg_per_rthr = 0.01;
    sc.imu.accel_vrw_mps_per_rthr = 0.01;
    sc.datasheet.gyro_arw_deg_per_rthr = 0.01;
    let n_arw = 0.01 * DEG / 60.0;
    let n_vrw = 0.01 / 60.0;
    let mut sim = SensorSim::new(&sc).unwrap();
    let mut th: [Vec<f64>; 3] = Default::default();
    let mut v: [Vec<f64>; 3] = Default::default();
    while let Some(o) = sim.next_sample() {
        for i in 0..3 {
            th[i].push(o.imu.gyro_counts[i] as f64 * o.imu.gyro_quantum_rad);
            v[i].push(o.imu.accel_counts[i] as f64 * o.imu.accel_quantum_mps);
        }
    }
    assert_eq!(th[0].len(), 360_001);
    for (name, x, n) in [("gyro", &th, n_arw), ("accel", &v, n_vrw)] {
        for (i, xi) in x.iter().enumerate() {
            let a01 = overlapping_adev(xi, T_S, 10);
            let a1 = overlapping_adev(xi, T_S, 100);
            let a10 = overlapping_adev(xi, T_S, 1000);
            let slope = (a10 / a01).log10() / 2.0;
            println!(
                "{name} {i}: σ(0.1 s) {a01:.4e}, σ(1 s) {a1:.4e} ({:+.2} % of {n:.4e}), σ(10 s) {a10:.4e}, slope {slope:+.3}",
                (a1 / n - 1.0) * 100.0
            );
            assert!(
                (a1 / n - 1.0).abs() < 0.05,
                "{name} {i}: σ(1 s) = {a1:e} vs {n:e}"
            );
            assert!((slope + 0.5).abs() < 0.05, "{name} {i}: slope {slope}");
        }
    }
}
