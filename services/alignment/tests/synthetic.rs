//! The loop against theory on synthetic, exactly known stationary inputs (no quantization,
//! no noise): `Δθ^B = (C_N^B w_ie^N + b_g) T`, `Δv^B = (C_N^B(−g^N) + b_a) T`. Free of
//! simulation effects, these resolve the theory to ~1e-3 arcsec.

use nalgebra::{Matrix3, Vector3};
use padnav_align::{predict_coarse_errors, AlignParams, Aligner, FilterKind, Phase, YawSource};
use padnav_config::Scenario;
use padnav_frames::rot::{dcm_from_euler321, euler321_from_dcm, skew};
use padnav_frames::units::{ARCSEC, DEG, DEGPH, UG};

mod common;
use common::euler_err;

struct Stationary {
    dtheta: Vector3<f64>,
    dv: Vector3<f64>,
    c_true: Matrix3<f64>,
}

fn stationary(
    p: &AlignParams,
    c_b_n: Matrix3<f64>,
    bg_b: Vector3<f64>,
    ba_b: Vector3<f64>,
) -> Stationary {
    let c_n_b = c_b_n.transpose();
    Stationary {
        dtheta: (c_n_b * p.w_ie_n_radps + bg_b) * p.dt_s,
        dv: (c_n_b * (-p.g_n_mps2) + ba_b) * p.dt_s,
        c_true: c_b_n,
    }
}

/// The flight software's parameters and the simulated world's perturbation of the coarse
/// result (the alignment's test mode).
struct Params {
    p: AlignParams,
    perturbation_rad: [f64; 3],
}
impl std::ops::Deref for Params {
    type Target = AlignParams;
    fn deref(&self) -> &AlignParams {
        &self.p
    }
}
impl std::ops::DerefMut for Params {
    fn deref_mut(&mut self) -> &mut AlignParams {
        &mut self.p
    }
}

fn params(filter: FilterKind, initial_error_arcsec: [f64; 3]) -> Params {
    let mut s = Scenario::default();
    s.alignment.filter = filter;
    s.alignment.initial_error_arcsec = initial_error_arcsec;
    Params {
        p: AlignParams::from_flight(&s.flight_software()),
        perturbation_rad: s.coarse_perturbation_rad(),
    }
}

fn new_aligner(p: &Params) -> Aligner {
    let mut a = Aligner::new(&p.p);
    a.set_coarse_perturbation_for_test(p.perturbation_rad);
    a
}

/// `a` and `b` estimate the same: their attitude errors differ by less than `att_arcsec`
/// per axis, their gyro biases by less than `bias_degph`.
fn assert_same_estimate(
    what: &str,
    (a, b): (&Aligner, &Aligner),
    inp: &Stationary,
    att_arcsec: f64,
    bias_degph: f64,
) {
    let (sa, sb) = (a.snapshot(), b.snapshot());
    let ea = euler_err(&sa.c_b_n, &inp.c_true);
    let eb = euler_err(&sb.c_b_n, &inp.c_true);
    let db = (sa.bias_gyro_b_radps - sb.bias_gyro_b_radps).norm() / DEGPH;
    println!("{what}: {ea:?} against {eb:?}, bias difference {db:e} deg/h");
    for j in 0..3 {
        assert!((ea[j] - eb[j]).abs() < att_arcsec);
    }
    assert!(db < bias_degph);
}

/// Run `seconds` of pad time; returns the aligner. The optical yaw is the true one.
fn run(p: &Params, inp: &Stationary, seconds: f64) -> Aligner {
    let mut a = new_aligner(p);
    let (_, _, yaw) = euler321_from_dcm(&inp.c_true);
    a.set_optical_yaw(yaw);
    let n = (seconds / p.dt_s).round() as u64;
    for _ in 0..n {
        assert!(a.step(&inp.dtheta, &inp.dv, 1));
    }
    a
}

#[test]
fn ideal_inputs_without_initial_error_stay_below_half_an_arcsec_pi_and_kf() {
    for filter in [FilterKind::Pi, FilterKind::Kf] {
        let p = params(filter, [0.0; 3]);
        // also away from B = N: an arbitrary attitude (the pad case is B = N)
        for c in [Matrix3::identity(), dcm_from_euler321(0.02, -0.03, 1.2)] {
            let inp = stationary(&p, c, Vector3::zeros(), Vector3::zeros());
            let mut a = new_aligner(&p);
            let (_, _, yaw) = euler321_from_dcm(&c);
            a.set_optical_yaw(yaw);
            let mut worst: f64 = 0.0;
            for _ in 0..43_000 {
                a.step(&inp.dtheta, &inp.dv, 1);
                if a.phase() == Phase::Fine {
                    let e = euler_err(&a.snapshot().c_b_n, &c);
                    worst = worst.max(e.iter().fold(0.0, |m, v| m.max(v.abs())));
                }
            }
            assert!(worst < 0.5, "{filter:?}: worst error {worst}″");
            let s = a.snapshot();
            assert!(s.vz_mps.abs() < 1e-6);
            assert!(s.bias_gyro_b_radps.norm() < 1e-4 * DEGPH);
            println!("{filter:?} ideal synthetic, attitude {c:?}: worst error {worst:.2e}″");
        }
    }
}

#[test]
fn coarse_errors_match_the_predictions() {
    let p = params(FilterKind::Pi, [0.0; 3]);
    let bg_b = p.c_s_b * Vector3::new(0.2, -0.4, 0.5) * DEGPH;
    let ba_b = p.c_s_b * Vector3::new(50.0, 50.0, 40.0) * UG;
    let inp = stationary(&p, Matrix3::identity(), bg_b, ba_b);
    let a = run(&p, &inp, 30.0);
    let rep = a.coarse_report().expect("coarse done after 30 s");
    let pred = predict_coarse_errors(&p, &bg_b, &ba_b);
    println!("{rep:?}\n{pred:?}");
    // tilt: the prediction is the exact tilt of the biased specific force
    assert!((rep.roll_rad - pred.roll_err_rad).abs() < 1e-3 * ARCSEC);
    assert!((rep.pitch_rad - pred.pitch_err_rad).abs() < 1e-3 * ARCSEC);
    assert_eq!(rep.yaw_source, YawSource::Optical);
    // gyrocompass: the prediction is first order in the tilt errors (≈ 5e-5 rad), so it
    // holds to ~(5e-5)² rad; 1e-3° is a wide bound on that
    let gc_err = rep.gyrocompass_yaw_rad;
    assert!(
        (gc_err - pred.gyrocompass_yaw_err_rad).abs() < 1e-3 * DEG,
        "{gc_err} vs {pred:?}"
    );
    assert!(gc_err / DEG > 2.0, "about +2.3° (ALGORITHMS.md)");
}

#[test]
fn gyrocompass_azimuth_is_used_when_no_optical_arrives() {
    let p = params(FilterKind::Pi, [0.0; 3]);
    let c = dcm_from_euler321(0.0, 0.0, 40.0 * DEG);
    let inp = stationary(&p, c, Vector3::zeros(), Vector3::zeros());
    let mut a = new_aligner(&p);
    for _ in 0..3000 {
        a.step(&inp.dtheta, &inp.dv, 1);
    }
    let rep = a.coarse_report().unwrap();
    assert_eq!(rep.yaw_source, YawSource::Gyrocompass);
    assert!(
        (rep.gyrocompass_yaw_rad - 40.0 * DEG).abs() < 1e-6,
        "{}",
        rep.gyrocompass_yaw_rad / DEG
    );
}

/// The loop with the bias integrator frozen at 0 is type 1: per axis `ε̇ = b − K1 ε`, so
/// `ε → b/K1`. In three axes the estimate's error δ (Ĉ = exp(δ) C) obeys
/// `δ̇ = −w_ie × δ + C b^B − K1 δ` — the earth-rate removal `exp(−[w T×])` rotates the
/// estimate by the earth rate in N while the gyros measure it in the *estimated* body frame,
/// leaving the coupling `−w × δ` — so `δ = (K1 I + [w×])⁻¹ C b^B`. The coupling changes
/// the uncoupled `b/K1` by `|w|/K1 ≈ 0.17 %` and tilts it slightly across axes.
#[test]
fn bias_integrator_off_settles_at_b_over_k1_with_earth_rate_coupling() {
    let mut p = params(FilterKind::Pi, [0.0; 3]);
    p.bias_integrator = false;
    let bg_b = p.c_s_b * Vector3::new(0.2, -0.4, 0.5) * DEGPH;
    let inp = stationary(&p, Matrix3::identity(), bg_b, Vector3::zeros());
    let a = run(&p, &inp, 430.0);
    let e = euler_err(&a.snapshot().c_b_n, &inp.c_true);
    let b_n = inp.c_true * bg_b;
    let m = Matrix3::identity() * p.k1 + skew(&p.w_ie_n_radps);
    let coupled = m.try_inverse().unwrap() * b_n / ARCSEC;
    let uncoupled = b_n / p.k1 / ARCSEC;
    println!("measured {e:?}\ncoupled {coupled:?}\nuncoupled {uncoupled:?}");
    for i in 0..3 {
        assert!(
            (e[i] - coupled[i]).abs() < 2e-3,
            "axis {i}: {} vs {}",
            e[i],
            coupled[i]
        );
    }
    // the test resolves the coupling: b/K1 alone misses by > 0.01″ on some axis
    let miss = (0..3)
        .map(|i| (e[i] - uncoupled[i]).abs())
        .fold(0.0, f64::max);
    assert!(miss > 0.01, "{miss}");
    // with the integrator on, the same input converges to the truth
    p.bias_integrator = true;
    let a = run(&p, &inp, 430.0);
    let e = euler_err(&a.snapshot().c_b_n, &inp.c_true);
    assert!(e.iter().all(|v| v.abs() < 0.01), "{e:?}");
}

/// Without `exp(−[w_ie T×])` a stationary estimate needs `Δθ − b̂ T = 0`: the bias
/// integrator absorbs `C_N^B w_ie^N` (|w_ie| = 15.04 deg/h) on top of the true bias.
#[test]
fn without_earth_rate_term_the_bias_estimate_absorbs_the_earth_rate() {
    let mut p = params(FilterKind::Pi, [25.0, 50.0, -40.0]);
    p.earth_rate_compensation = false;
    let bg_b = p.c_s_b * Vector3::new(0.2, -0.4, 0.5) * DEGPH;
    let inp = stationary(&p, Matrix3::identity(), bg_b, Vector3::zeros());
    let a = run(&p, &inp, 430.0);
    let s = a.snapshot();
    let absorbed = (s.bias_gyro_b_radps - bg_b) / DEGPH;
    let w_b = inp.c_true.transpose() * p.w_ie_n_radps / DEGPH;
    println!("absorbed {absorbed:?} deg/h, earth rate in B {w_b:?} deg/h");
    assert!(
        (absorbed.norm() - 15.041).abs() < 0.01,
        "{}",
        absorbed.norm()
    );
    assert!((absorbed - w_b).norm() < 0.01);
}

#[test]
fn lost_samples_do_not_change_the_steady_state() {
    let p = params(FilterKind::Pi, [25.0, 50.0, -40.0]);
    let bg_b = p.c_s_b * Vector3::new(0.2, -0.4, 0.5) * DEGPH;
    let ba_b = p.c_s_b * Vector3::new(50.0, 50.0, 40.0) * UG;
    let inp = stationary(&p, Matrix3::identity(), bg_b, ba_b);
    let full = run(&p, &inp, 430.0);
    // every 7th increment spans 3 intervals (2 samples lost before it)
    let mut a = new_aligner(&p);
    a.set_optical_yaw(0.0);
    let mut k = 0u64;
    let mut i = 0u64;
    while k < 43_000 {
        let n = if i % 7 == 6 && k + 3 <= 43_000 { 3 } else { 1 };
        a.step(&(inp.dtheta * n as f64), &(inp.dv * n as f64), n);
        k += n;
        i += 1;
    }
    assert_same_estimate("no loss against with loss", (&full, &a), &inp, 0.01, 1e-4);
    assert_eq!(a.snapshot().intervals_used, 43_000);
}

#[test]
fn restore_resumes_from_the_snapshot() {
    for filter in [FilterKind::Pi, FilterKind::Kf] {
        let p = params(filter, [25.0, 50.0, -40.0]);
        let bg_b = p.c_s_b * Vector3::new(0.2, -0.4, 0.5) * DEGPH;
        let ba_b = p.c_s_b * Vector3::new(50.0, 50.0, 40.0) * UG;
        let inp = stationary(&p, Matrix3::identity(), bg_b, ba_b);
        let mut a = run(&p, &inp, 230.0);
        let snap = a.snapshot();
        let mut b = new_aligner(&p);
        b.restore(&snap).unwrap();
        assert!((b.snapshot().c_b_n - snap.c_b_n).abs().max() < 1e-15);
        for _ in 0..20_000 {
            a.step(&inp.dtheta, &inp.dv, 1);
            b.step(&inp.dtheta, &inp.dv, 1);
        }
        let what = format!("{filter:?}: uninterrupted against restored");
        assert_same_estimate(&what, (&a, &b), &inp, 0.1, 1e-3);
        // a corrupt snapshot is refused, not panicked on
        let mut bad = snap;
        bad.c_b_n[(0, 0)] = f64::NAN;
        assert!(b.restore(&bad).is_err());
        let mut bad = snap;
        bad.c_b_n *= 1.1;
        assert!(b.restore(&bad).is_err());
    }
}

#[test]
fn implausible_increments_are_rejected_without_effect() {
    let p = params(FilterKind::Pi, [0.0; 3]);
    let inp = stationary(&p, Matrix3::identity(), Vector3::zeros(), Vector3::zeros());
    let mut a = run(&p, &inp, 40.0);
    let before = a.snapshot();
    assert!(!a.step(&Vector3::new(f64::NAN, 0.0, 0.0), &inp.dv, 1));
    assert!(!a.step(&inp.dtheta, &Vector3::new(0.0, 0.0, 1.0), 1));
    assert!(!a.step(&Vector3::new(0.5, 0.0, 0.0), &inp.dv, 1));
    // a "gap" of years (a corrupt sequence number) is refused, not integrated
    assert!(!a.step(&inp.dtheta, &inp.dv, u64::MAX));
    assert_eq!(a.snapshot(), before);
}
