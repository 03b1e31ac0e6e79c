//! The paper's simulation (ALGORITHMS.md "The paper's simulation: what must be
//! reproduced"), through the sensor simulation and the service's messages. Times are from
//! the start of fine alignment; the steady window is 250–400 s.

mod common;

use common::{paper, paper_cases, run_pad, PadRun};
use nalgebra::{Matrix3, Vector3};
use padnav_align::FilterKind;
use padnav_config::{SwayAxis, SwayKind};
use padnav_frames::rot::skew;
use padnav_frames::units::{ARCSEC, DEGPH};

const STEADY: (f64, f64) = (250.0, 400.0);

fn print_run(label: &str, r: &PadRun) {
    let m = r.mean_err(STEADY.0, STEADY.1);
    let s = r.std_err(STEADY.0, STEADY.1);
    println!(
        "{label:>11}: mean roll {:+.3}″ pitch {:+.3}″ yaw {:+.3}″ (optical err {:+.3}″) | std {:.2} {:.2} {:.2}″ | \
         settle(4″) {:.1} s | max dev from final after 200 s {:.2}″ | bg settle(0.01) {:.1} s, max |bg err| after 400 s {:.4} deg/h | \
         bav settle(2µg) {:.1} s, max |bav err| {:.3} µg | Vz settle(1mm/s) {:.1} s, max |Vz| after 250 s {:.3} mm/s",
        m[0], m[1], m[2], r.optical_err_arcsec, s[0], s[1], s[2],
        r.attitude_settling(4.0), r.max_dev_from_final(200.0),
        r.gyro_bias_settling(0.01), r.max_bg_err(400.0),
        r.bav_settling(2.0), r.max_bav_err(STEADY.0, STEADY.1),
        r.vz_settling(1e-3), r.max_vz(250.0) * 1e3,
    );
}

/// Every "Done when" figure of the PI loop, for sway north, sway east and no sway.
#[test]
fn pi_loop_reproduces_the_paper_with_and_without_sway() {
    let runs: Vec<(&str, PadRun)> = paper_cases(FilterKind::Pi)
        .into_iter()
        .map(|(l, s)| (l, run_pad(&s)))
        .collect();
    for (label, r) in &runs {
        print_run(label, r);
        assert!((r.t_end() - 400.0).abs() < 0.02, "fine phase lasts 400 s");
        let m = r.mean_err(STEADY.0, STEADY.1);
        // ALGORITHMS.md: +8.26″ roll, +10.32″ pitch (±0.3″, issue 2), and our own
        // prediction from the biases agrees with those digits
        assert!((r.offsets.0 - 8.26).abs() < 0.01 && (r.offsets.1 - 10.32).abs() < 0.01);
        assert!((m[0] - 8.26).abs() < 0.3, "{label}: roll {}", m[0]);
        assert!((m[1] - 10.32).abs() < 0.3, "{label}: pitch {}", m[1]);
        assert!(
            (m[2] - r.optical_err_arcsec).abs() < 2.0,
            "{label}: yaw {} vs optical {}",
            m[2],
            r.optical_err_arcsec
        );
        assert!(r.max_dev_from_final(200.0) < 4.0, "{label}");
        assert!(
            r.max_bg_err(400.0) < 0.01,
            "{label}: {}",
            r.max_bg_err(400.0)
        );
        assert!(r.max_bav_err(STEADY.0, STEADY.1) < 2.0, "{label}");
        assert!(r.max_vz(250.0) < 1e-3, "{label}: {}", r.max_vz(250.0));
        // the service consumed every sample and rejected none
        assert_eq!(r.samples, 43_001);
        assert_eq!(r.states, 43_001);
        assert_eq!(r.last_state.samples_rejected, 0);
    }
    let no_sway = runs[2].1.mean_err(STEADY.0, STEADY.1);
    for (label, r) in &runs[..2] {
        let m = r.mean_err(STEADY.0, STEADY.1);
        for k in 0..3 {
            assert!(
                (m[k] - no_sway[k]).abs() < 1.0,
                "{label} axis {k}: {} vs no sway {}",
                m[k],
                no_sway[k]
            );
        }
        println!(
            "{label} − no sway: {:+.4} {:+.4} {:+.4}″",
            m[0] - no_sway[0],
            m[1] - no_sway[1],
            m[2] - no_sway[2]
        );
    }
}

/// The Kalman baseline on the same runs: same steady means within 1″, attitude settled no
/// later than the PI loop.
#[test]
fn kalman_baseline_reaches_the_same_means_and_settles_no_later() {
    for ((label, pi_sc), (_, kf_sc)) in paper_cases(FilterKind::Pi)
        .into_iter()
        .zip(paper_cases(FilterKind::Kf))
    {
        let pi = run_pad(&pi_sc);
        let kf = run_pad(&kf_sc);
        print_run(&format!("{label} PI"), &pi);
        print_run(&format!("{label} KF"), &kf);
        let (mp, mk) = (
            pi.mean_err(STEADY.0, STEADY.1),
            kf.mean_err(STEADY.0, STEADY.1),
        );
        for k in 0..3 {
            assert!(
                (mp[k] - mk[k]).abs() < 1.0,
                "{label} axis {k}: PI {} KF {}",
                mp[k],
                mk[k]
            );
        }
        assert!(
            kf.attitude_settling(4.0) <= pi.attitude_settling(4.0),
            "{label}"
        );
        println!(
            "{label}: settling (4″) PI {:.1} s, KF {:.1} s (ratio {:.1}); gyro bias (0.01 deg/h) PI {:.1} s, KF {:.1} s; \
             handoff 1σ tilt PI {:.2}″ KF {:.2}″, yaw PI {:.2}″ KF {:.2}″",
            pi.attitude_settling(4.0), kf.attitude_settling(4.0),
            pi.attitude_settling(4.0) / kf.attitude_settling(4.0).max(1e-9),
            pi.gyro_bias_settling(0.01), kf.gyro_bias_settling(0.01),
            pi.handoff.tilt_sigma_rad / ARCSEC, kf.handoff.tilt_sigma_rad / ARCSEC,
            pi.handoff.yaw_sigma_rad / ARCSEC, kf.handoff.yaw_sigma_rad / ARCSEC,
        );
    }
}

/// The scheduled PI loop (issue 18's "done when", paper case, all three pad scenarios):
/// attitude within 4″ of its final value ≤ 45 s after fine start, every gyro bias within
/// 0.02 deg/h ≤ 120 s, steady means (250–400 s) within 0.3″ of the paper loop's on the same
/// run, steady σ no larger than the paper loop's + 0.05″, |V̂z| < 1 mm/s from 150 s on.
#[test]
fn scheduled_pi_settles_like_the_kalman_filter_to_the_paper_loops_steady_state() {
    for ((label, pi_sc), (_, ps_sc)) in paper_cases(FilterKind::Pi)
        .into_iter()
        .zip(paper_cases(FilterKind::PiScheduled))
    {
        let pi = run_pad(&pi_sc);
        let ps = run_pad(&ps_sc);
        print_run(&format!("{label} PI"), &pi);
        print_run(&format!("{label} PI-sched"), &ps);
        assert!((ps.t_end() - 400.0).abs() < 0.02);
        let (mp, ms) = (
            pi.mean_err(STEADY.0, STEADY.1),
            ps.mean_err(STEADY.0, STEADY.1),
        );
        let (sp, ss) = (
            pi.std_err(STEADY.0, STEADY.1),
            ps.std_err(STEADY.0, STEADY.1),
        );
        let settle = ps.attitude_settling(4.0);
        let bias = ps.gyro_bias_settling(0.02);
        println!(
            "{label}: scheduled PI settles in {settle:.1} s (PI {:.1} s), gyro biases in {bias:.1} s (PI {:.1} s)",
            pi.attitude_settling(4.0),
            pi.gyro_bias_settling(0.02)
        );
        assert!(settle <= 45.0, "{label}: attitude settles at {settle} s");
        assert!(bias <= 120.0, "{label}: gyro biases settle at {bias} s");
        for k in 0..3 {
            assert!(
                (ms[k] - mp[k]).abs() < 0.3,
                "{label} axis {k}: mean {} vs the paper loop's {}",
                ms[k],
                mp[k]
            );
            assert!(
                ss[k] <= sp[k] + 0.05,
                "{label} axis {k}: σ {} vs the paper loop's {}",
                ss[k],
                sp[k]
            );
        }
        assert!(ps.max_vz(150.0) < 1e-3, "{label}: {}", ps.max_vz(150.0));
        assert_eq!(ps.last_state.samples_rejected, 0);
    }
}

/// Ideal sensors (no bias, no quantization, no sway), no initial error, exact optical
/// azimuth: the loop has no bias of its own, every error stays below 0.5″.
#[test]
fn ideal_sensors_and_no_initial_error_stay_below_half_an_arcsec() {
    for filter in [FilterKind::Pi, FilterKind::PiScheduled, FilterKind::Kf] {
        let mut sc = paper(SwayKind::None, SwayAxis::North, filter);
        sc.imu.gyro_bias_degph = [0.0; 3];
        sc.imu.accel_bias_ug = [0.0; 3];
        sc.imu.gyro_quantum_arcsec = 0.0;
        sc.imu.accel_quantum_mps = 0.0;
        sc.optical.azimuth_sigma_arcsec = 0.0;
        sc.alignment.initial_error_arcsec = [0.0; 3];
        let r = run_pad(&sc);
        let worst = r.err.iter().flatten().fold(0.0, |m: f64, v| m.max(v.abs()));
        // the coarse estimate itself (t = 0 of fine) is included
        println!("{filter:?} ideal: worst attitude error {worst:.3e}″, max |Vz| {:.3e} m/s, max |bg err| {:.3e} deg/h",
            r.max_vz(0.0), r.max_bg_err(0.0));
        assert!(worst < 0.5, "{filter:?}: {worst}″");
    }
}

/// Bias integrator off: single-axis theory says the type-1 loop settles at `ε = b/K1` per
/// axis. In three axes, with the earth-rate coupling (see tests/synthetic.rs for the
/// derivation), the estimate's error settles at `δ = (K1 I + [w×])⁻¹ (b^N + K1 ρ)`, ρ the
/// reference's own offset, while with the integrator on it settles at ρ; so the growth is
/// `δ_off − δ_on = (K1 I + [w×])⁻¹ (b^N − w × ρ)` ≈ b^N/K1 (the coupling is 0.17 %, far
/// below this test's resolution; the synthetic test resolves it).
#[test]
fn bias_integrator_off_grows_the_error_as_single_axis_theory_predicts() {
    let on_sc = paper(SwayKind::Translation, SwayAxis::North, FilterKind::Pi);
    let mut off_sc = on_sc.clone();
    off_sc.alignment.bias_integrator = false;
    let on = run_pad(&on_sc);
    let off = run_pad(&off_sc);
    let p = &on.params;
    let b_n = p.c_s_b * Vector3::from(on_sc.imu.gyro_bias_degph) * DEGPH; // B = N on the pad
    let rho = Vector3::from(on.mean_err(STEADY.0, STEADY.1)) * ARCSEC;
    let m = Matrix3::identity() * p.k1 + skew(&p.w_ie_n_radps);
    let pred = m.try_inverse().expect("invertible") * (b_n - p.w_ie_n_radps.cross(&rho)) / ARCSEC;
    let single_axis = b_n / p.k1 / ARCSEC;
    let (mo, mn) = (
        off.mean_err(STEADY.0, STEADY.1),
        on.mean_err(STEADY.0, STEADY.1),
    );
    for k in 0..3 {
        let growth = mo[k] - mn[k];
        println!(
            "axis {k}: integrator on {:+.3}″, off {:+.3}″, growth {:+.3}″, theory {:+.3}″ (b/K1 {:+.3}″)",
            mn[k], mo[k], growth, pred[k], single_axis[k]
        );
        // 0.3″ is the issue's own resolution of a steady mean (≈ 3 % of the 9–11″ growth)
        assert!(
            (growth - pred[k]).abs() < 0.3,
            "axis {k}: {growth} vs {}",
            pred[k]
        );
    }
}

/// Without the earth-rate term `exp(−[w_ie T×])` the gyro-bias integrator absorbs the earth
/// rate: the estimate becomes truth + C_N^B w_ie^N, |w_ie| = 15.04 deg/h.
#[test]
fn without_the_earth_rate_term_the_bias_estimate_absorbs_15_deg_per_h() {
    let mut sc = paper(SwayKind::Translation, SwayAxis::North, FilterKind::Pi);
    sc.alignment.earth_rate_compensation = false;
    let r = run_pad(&sc);
    let e = r.bg_err.last().expect("samples");
    let absorbed = Vector3::from(*e);
    let w_b = r.params.w_ie_n_radps / DEGPH; // C_N^B = I on the pad
    println!(
        "absorbed {:?} deg/h (|·| = {:.3}), C_N^B w_ie^N = {:?} deg/h",
        absorbed,
        absorbed.norm(),
        w_b
    );
    assert!((absorbed.norm() - 15.04).abs() < 0.02);
    assert!((absorbed - w_b).norm() < 0.01);
}

/// Coarse alignment: tilt, optical and gyrocompass azimuth against their predictions.
#[test]
fn coarse_errors_agree_with_their_predictions() {
    for (label, sc) in paper_cases(FilterKind::Pi) {
        let r = run_pad(&sc);
        let p = &r.prediction;
        let q_tilt = r.params.accel_quantum_mps
            / (r.params.coarse_samples as f64 * r.params.dt_s)
            / r.params.g_mps2()
            / ARCSEC;
        println!(
            "{label}: coarse roll {:+.2}″ (pred {:+.2}″), pitch {:+.2}″ (pred {:+.2}″), optical yaw {:+.2}″ (optical err {:+.2}″), \
             gyrocompass {:+.3}° (pred {:+.3}° ± {:.3}°); tilt resolution {:.2}″",
            r.coarse_err[0], p.roll_err_rad / ARCSEC, r.coarse_err[1], p.pitch_err_rad / ARCSEC,
            r.coarse_err[2], r.optical_err_arcsec,
            r.coarse_err[3] / 3600.0, p.gyrocompass_yaw_err_rad.to_degrees(), p.gyrocompass_quantization_rad.to_degrees(), q_tilt,
        );
        // the 30 s mean of quantized Δv is off by less than one quantum over 30 s
        assert!((r.coarse_err[0] - p.roll_err_rad / ARCSEC).abs() < q_tilt);
        assert!((r.coarse_err[1] - p.pitch_err_rad / ARCSEC).abs() < q_tilt);
        assert!((r.coarse_err[2] - r.optical_err_arcsec).abs() < 1e-6);
        // gyrocompass: within the pulse-resolution limit of the prediction
        assert!(
            (r.coarse_err[3] * ARCSEC - p.gyrocompass_yaw_err_rad).abs()
                < p.gyrocompass_quantization_rad
        );
    }
}

/// Beyond the paper: rigid rocking about the pad base (the gyros see the 1 Hz angular
/// oscillation of ±A/H = ±103″ and the true attitude follows it). The estimate follows
/// the rocking through the gyros while the 1 s window nulls it in the reference, so the
/// steady errors (estimated − true) stay where the translational sway leaves them: the
/// issue's "within 1″ of no sway".
#[test]
fn rocking_sway_keeps_the_no_sway_steady_state() {
    for filter in [FilterKind::Pi, FilterKind::Kf] {
        let still = run_pad(&paper(SwayKind::None, SwayAxis::North, filter));
        let ms = still.mean_err(STEADY.0, STEADY.1);
        for axis in [SwayAxis::North, SwayAxis::East] {
            let r = run_pad(&paper(SwayKind::Rocking, axis, filter));
            print_run(&format!("{filter:?} rocking {axis:?}"), &r);
            let m = r.mean_err(STEADY.0, STEADY.1);
            for k in 0..3 {
                assert!(
                    (m[k] - ms[k]).abs() < 1.0,
                    "{filter:?} {axis:?} axis {k}: {} vs {}",
                    m[k],
                    ms[k]
                );
            }
            assert!(r.max_bav_err(STEADY.0, STEADY.1) < 2.0);
        }
    }
}
