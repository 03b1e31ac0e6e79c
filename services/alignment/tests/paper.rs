//! The paper's simulation (ALGORITHMS.md "The paper's simulation: what must be
//! reproduced"), through the sensor simulation and the service's messages. Times are from
//! the start of fine alignment; the steady window is 250–400 s.

mod common;

use common::{paper, paper_cases, run_pad, PadRun};
use nalgebra::{Matrix3, Vector3};
use padnav_align::FilterKind;
use padnav_config::{SwayAxis, SwayKind, TruthGravity};
use padnav_frames::rot::skew;
use padnav_frames::units::{ARCSEC, DEGPH};

const STEADY: (f64, f64) = (250.0, 400.0);

fn print_run(label: &str, r: &PadRun) {
    let m = r.mean_err(STEADY.0, STEADY.1);
    let s = r.std_err(STEADY.0, STEADY.1);
    println!(
        "{label:>11}: mean roll {:+.3}″ pitch {:+.3}″ yaw {:+.3}″ (optical err {:+.3}″) | std {:.2} {:.2} {:.2}″ | \
         settle(4″) {:.1} s | max dev from final after 200 s {:.2}″ | bg settle(0.02) {:.1} s, (0.01) {:.1} s, max |bg err| after 400 s {:.4} deg/h | \
         bav settle(2µg) {:.1} s, max |bav err| {:.3} µg | Vz settle(1mm/s) {:.1} s, max |Vz| after 250 s {:.3} mm/s",
        m[0], m[1], m[2], r.optical_err_arcsec, s[0], s[1], s[2],
        r.attitude_settling(4.0), r.max_dev_from_final(200.0),
        r.gyro_bias_settling(0.02), r.gyro_bias_settling(0.01), r.max_bg_err(400.0),
        r.bav_settling(2.0), r.max_bav_err(STEADY.0, STEADY.1),
        r.vz_settling(1e-3), r.max_vz(250.0) * 1e3,
    );
}

/// Per axis, `a` within `tol` of `b` (arcsec); `what` names the two in the message.
fn assert_axes_within(what: &str, a: [f64; 3], b: [f64; 3], tol: f64) {
    for k in 0..3 {
        assert!(
            (a[k] - b[k]).abs() < tol,
            "{what} axis {k}: {} vs {}",
            a[k],
            b[k]
        );
    }
}

/// The paper cases, each run with the paper's PI loop and with `other`, both printed:
/// (label, the PI loop's run, `other`'s run).
fn against_the_pi_loop(other: FilterKind) -> impl Iterator<Item = (&'static str, PadRun, PadRun)> {
    paper_cases(FilterKind::Pi)
        .into_iter()
        .zip(paper_cases(other))
        .map(move |((label, pi_sc), (_, other_sc))| {
            let (pi, o) = (run_pad(&pi_sc), run_pad(&other_sc));
            print_run(&format!("{label} PI"), &pi);
            print_run(&format!("{label} {other:?}"), &o);
            (label, pi, o)
        })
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
        // prediction from the biases agrees with those digits. The paper's world had one
        // gravity for truth and model; ours has the truth's plumb line 0.135″ north of the
        // model's at Naro (common::deflection_arcsec: pitch −δg_N/g), removed here by its
        // closed form before the paper's numbers are compared
        assert!((r.offsets.0 - 8.26).abs() < 0.01 && (r.offsets.1 - 10.32).abs() < 0.01);
        let (d_roll, d_pitch) = r.deflection;
        assert!((m[0] - d_roll - 8.26).abs() < 0.3, "{label}: roll {}", m[0]);
        assert!(
            (m[1] - d_pitch - 10.32).abs() < 0.3,
            "{label}: pitch {}",
            m[1]
        );
        // yaw ends on the optical reference it is steered to: the loop is type 2, so a
        // constant reference leaves no steady error; what remains is the mean of the 2″ gyro
        // pulse sawtooth (std q/√12 = 0.58″) over the 150 s window. The yaw channel (z_S) sees
        // only its 0.5 deg/h bias (no earth rate east), one pulse per 4 s, ~37 sawtooth periods:
        // the mean of a sawtooth over a non-whole number of periods is off by at most
        // q/(2·37) = 0.03″. Bound 0.1″ (the previous 2″ was the optical σ itself).
        assert!(
            (m[2] - r.optical_err_arcsec).abs() < 0.1,
            "{label}: yaw {} vs optical {}",
            m[2],
            r.optical_err_arcsec
        );
        assert!(r.max_dev_from_final(200.0) < 4.0, "{label}");
        // the independent model (ALGORITHMS.md): attitude inside 4″ of final after 105–130 s;
        // ±10 % for the quantization ripple's phase on the band's edge
        let settle = r.attitude_settling(4.0);
        assert!(
            (0.9 * 105.0..=1.1 * 130.0).contains(&settle),
            "{label}: {settle} s"
        );
        assert!(
            r.max_bg_err(400.0) < 0.01,
            "{label}: {}",
            r.max_bg_err(400.0)
        );
        // ... and gyro biases within 0.02 deg/h after about 210 s, held to the end (checked
        // over time, not at the last sample): the last exit from the band is at most 10 %
        // after the model's 210 s
        let bg_settle = r.gyro_bias_settling(0.02);
        assert!(
            bg_settle <= 1.1 * 210.0,
            "{label}: gyro bias settles at {bg_settle} s"
        );
        assert!(r.max_bav_err(STEADY.0, STEADY.1) < 2.0, "{label}");
        assert!(r.max_vz(250.0) < 1e-3, "{label}: {}", r.max_vz(250.0));
        // the service consumed every sample and rejected none
        assert_eq!(r.samples, 43_001);
        assert_eq!(r.states, 43_001);
        assert_eq!(r.last_state.samples_rejected, 0);
    }
    // sway north, sway east and no sway within 0.01″ of each other (ALGORITHMS.md's
    // independent model): the 1 s window nulls a 1 Hz sway exactly (whole periods), so the
    // sway reaches the steady state only through the quantization's changed phases
    let no_sway = runs[2].1.mean_err(STEADY.0, STEADY.1);
    for (label, r) in &runs[..2] {
        let m = r.mean_err(STEADY.0, STEADY.1);
        assert_axes_within(&format!("{label} against no sway"), m, no_sway, 0.01);
        println!(
            "{label} − no sway: {:+.4} {:+.4} {:+.4}″",
            m[0] - no_sway[0],
            m[1] - no_sway[1],
            m[2] - no_sway[2]
        );
    }
}

/// The Kalman baseline on the same runs: the same steady means (both end on the offsets the
/// unobservable accelerometer biases set; 0.3″ is the resolution of a steady mean),
/// its bias estimates and V̂z on the truth within the paper's bands, and settled at least twice
/// as fast as the PI loop (ALGORITHMS.md's independent model: a well-tuned KF reaches the same
/// steady state 2–8 times sooner; with the LPF'd measurement this one is faster still:
/// 9.5/1.5/9.5 s against 130/127/127 s).
#[test]
fn kalman_baseline_reaches_the_same_means_on_the_truth_and_settles_twice_as_fast() {
    for (label, pi, kf) in against_the_pi_loop(FilterKind::Kf) {
        let (mp, mk) = (
            pi.mean_err(STEADY.0, STEADY.1),
            kf.mean_err(STEADY.0, STEADY.1),
        );
        assert_axes_within(&format!("{label}: PI against KF"), mp, mk, 0.3);
        assert!(
            kf.attitude_settling(4.0) <= 0.5 * pi.attitude_settling(4.0),
            "{label}: KF {} s, PI {} s",
            kf.attitude_settling(4.0),
            pi.attitude_settling(4.0)
        );
        // the KF's own estimates against the truth, in the PI loop's bands (ALGORITHMS.md:
        // "gyro bias and vertical accel bias estimates converge to their true values"; V̂z
        // below 1 mm/s; the vertical bias against what the pad can observe, common::PadRun)
        assert!(
            kf.max_bg_err(400.0) < 0.01,
            "{label}: {}",
            kf.max_bg_err(400.0)
        );
        assert!(
            kf.gyro_bias_settling(0.02) <= pi.gyro_bias_settling(0.02),
            "{label}: KF gyro bias {} s, PI {} s",
            kf.gyro_bias_settling(0.02),
            pi.gyro_bias_settling(0.02)
        );
        assert!(
            kf.max_bav_err(STEADY.0, STEADY.1) < 2.0,
            "{label}: {} µg",
            kf.max_bav_err(STEADY.0, STEADY.1)
        );
        assert!(kf.max_vz(250.0) < 1e-3, "{label}: {}", kf.max_vz(250.0));
        // and the yaw on the optical reference as the PI loop's (0.1″, see above)
        assert!(
            (mk[2] - kf.optical_err_arcsec).abs() < 0.1,
            "{label}: yaw {}",
            mk[2]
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
    for (label, pi, ps) in against_the_pi_loop(FilterKind::PiScheduled) {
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
        let what = format!("{label}: mean against the paper loop's");
        assert_axes_within(&what, ms, mp, 0.3);
        for k in 0..3 {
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

/// Issue 20: the Kalman baseline on a mid-latitude pad (45° N) swaying 1.5 cm east at 0.8 Hz,
/// a frequency the 1 s tilt window does not null. The window-mean specific force keeps a
/// horizontal ripple `A(2πf)² · sin(πfT_w)/(πfT_w)` = 0.379 m/s² · 0.234 = 0.089 m/s², a tilt
/// ripple of 0.089/9.81 rad ≈ 1,870″ at 0.8 Hz about north (roll), zero-mean. The PI loop
/// meets it through its LPF (τ = 2 s divides it by √(1 + (2πfτ)²) ≈ 10); before this issue
/// the KF took it raw and its steady roll sat 1.54″ from the PI loop's, wandering ±5″ (std
/// 4.7″, "within 4″ of final" only at 399.6 s). With the same LPF on its measurement
/// (kf.rs) both must end on the same steady means: within 0.3″ per axis (the bound;
/// the means' own resolution is the ±1.2″ quantization ripple averaged over 150 s), and both
/// on the offsets the accelerometer biases predict (the independent model) within the paper
/// tests' 0.3″.
#[test]
fn kalman_baseline_under_off_window_sway_ends_on_the_pi_loops_steady_means() {
    let case = |filter| {
        let mut sc = paper(SwayKind::Translation, SwayAxis::East, filter);
        sc.site.lat_deg = 45.0;
        sc.pad.sway.amplitude_m = 0.015;
        sc.pad.sway.frequency_hz = 0.8;
        sc
    };
    let pi = run_pad(&case(FilterKind::Pi));
    let kf = run_pad(&case(FilterKind::Kf));
    print_run("45° 0.8 Hz east PI", &pi);
    print_run("45° 0.8 Hz east KF", &kf);
    let (mp, mk) = (
        pi.mean_err(STEADY.0, STEADY.1),
        kf.mean_err(STEADY.0, STEADY.1),
    );
    println!(
        "KF − PI steady means: {:+.3} {:+.3} {:+.3}″",
        mk[0] - mp[0],
        mk[1] - mp[1],
        mk[2] - mp[2]
    );
    assert_axes_within("KF against PI", mk, mp, 0.3);
    for (label, r, m) in [("PI", &pi, mp), ("KF", &kf, mk)] {
        // offsets from the biases plus the truth's plumb line against the model's (1.2″ in
        // pitch at 45° N for the zonal field: common::deflection_arcsec)
        let (d_roll, d_pitch) = r.deflection;
        assert!(
            (m[0] - r.offsets.0 - d_roll).abs() < 0.3,
            "{label} roll {}",
            m[0]
        );
        assert!(
            (m[1] - r.offsets.1 - d_pitch).abs() < 0.3,
            "{label} pitch {}",
            m[1]
        );
    }
    // and the KF settles: inside the 4″ band of its final value before the steady window
    assert!(
        kf.attitude_settling(4.0) < STEADY.0,
        "KF settles at {} s",
        kf.attitude_settling(4.0)
    );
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
        // and the truth's gravity the alignment's own model: no world error either (the
        // zonal field's 0.135″ deflection is the next test's)
        sc.truth.gravity = TruthGravity::Wgs84J2;
        let r = run_pad(&sc);
        let worst = r.err.iter().flatten().fold(0.0, |m: f64, v| m.max(v.abs()));
        // the coarse estimate itself (t = 0 of fine) is included
        println!("{filter:?} ideal: worst attitude error {worst:.3e}″, max |Vz| {:.3e} m/s, max |bg err| {:.3e} deg/h",
            r.max_vz(0.0), r.max_bg_err(0.0));
        assert!(worst < 0.5, "{filter:?}: {worst}″");
    }
}

/// The truth's gravity field against the alignment's model (issue 20): the paper's case flown
/// in the truth's EGM2008 zonal field and in the alignment's own WGS-84 J2 field, every other
/// input the same. On a still pad an accelerometer bias and a gravity-model error enter the
/// vertical channel alike, `V̇_z = f_z + g_model − b̂_av`, so the vertical bias estimate moves
/// by `g_model,D − |g_true|` (+8.14 µg at Naro: true gravity 8.0e-5 m/s² weaker than J2's);
/// the tilt reference levels on the true plumb line, so pitch moves by `−δg_N/g` (−0.135″;
/// common::deflection_arcsec). Bounds: 0.3 µg on the steady mean of the vertical bias (its
/// steady ripple is ±0.15 µg) and 0.02″ on the steady means (two runs with the same
/// quantization history agree to 0.01″, the sway test's resolution; the deflection moves the
/// converter's phases a little).
#[test]
fn the_truth_s_richer_gravity_moves_the_vertical_bias_and_the_tilt_by_its_closed_form() {
    let zonal_sc = paper(SwayKind::Translation, SwayAxis::North, FilterKind::Pi);
    let mut j2_sc = zonal_sc.clone();
    j2_sc.truth.gravity = TruthGravity::Wgs84J2;
    let (zonal, j2) = (run_pad(&zonal_sc), run_pad(&j2_sc));
    // the J2 truth is the model (to the rounding of two implementations)
    assert!(j2.gravity_model_error_ug.abs() < 1e-9);
    assert!(j2.deflection.0.abs() < 1e-9 && j2.deflection.1.abs() < 1e-9);
    let mean = |v: &[f64], t: &[f64]| {
        let w: Vec<f64> = v
            .iter()
            .zip(t)
            .filter(|(_, &t)| (STEADY.0..=STEADY.1).contains(&t))
            .map(|(v, _)| *v)
            .collect();
        w.iter().sum::<f64>() / w.len() as f64
    };
    // bav_err is against the effective bias: add the model error back for the raw estimate
    let shift_ug =
        (mean(&zonal.bav_err, &zonal.t) + zonal.gravity_model_error_ug) - mean(&j2.bav_err, &j2.t);
    let (mz, mj) = (
        zonal.mean_err(STEADY.0, STEADY.1),
        j2.mean_err(STEADY.0, STEADY.1),
    );
    println!(
        "vertical bias estimate zonal − J2 truth {shift_ug:+.3} µg (closed form {:+.3} µg); \
         roll {:+.4}″ pitch {:+.4}″ yaw {:+.4}″ (closed form {:+.4} {:+.4}″)",
        zonal.gravity_model_error_ug,
        mz[0] - mj[0],
        mz[1] - mj[1],
        mz[2] - mj[2],
        zonal.deflection.0,
        zonal.deflection.1
    );
    // the effect is real (beyond the paper's 2 µg band) and it is the closed form
    assert!(zonal.gravity_model_error_ug.abs() > 2.0);
    assert!((shift_ug - zonal.gravity_model_error_ug).abs() < 0.3);
    assert!((mz[0] - mj[0] - zonal.deflection.0).abs() < 0.02);
    assert!((mz[1] - mj[1] - zonal.deflection.1).abs() < 0.02);
    assert!((mz[2] - mj[2]).abs() < 0.02);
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
            let what = format!("{filter:?} {axis:?} against no sway");
            assert_axes_within(&what, m, ms, 1.0);
            assert!(r.max_bav_err(STEADY.0, STEADY.1) < 2.0);
        }
    }
}
