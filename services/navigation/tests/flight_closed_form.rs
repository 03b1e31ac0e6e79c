//! A 540 s flight-like trajectory with a closed-form truth, ideal sensors and a perfect
//! initial state: the mechanization's own error at flight speeds (Coriolis, J2 gravity
//! varying with position over 2000 km, large attitude change), independent of the simulator.
//!
//! Truth in E: constant acceleration `a` from the pad at rest, `r(t) = r0 + ½ a t²`
//! (8.1 km/s and 2190 km at 540 s, 1890 km up); attitude turning at a constant rate
//! relative to E, `C_B^E(t) = C_B^E(0) exp([ω_eb^B t ×])` (108° of pitch, 27° of yaw).
//! Sensor increments are the exact integrals (8-point Gauss–Legendre per interval, exact
//! to degree 15 for these analytic integrands) of `ω_ib^B = ω_eb^B + C_E^B ω_ie^E` and
//! `f^B = C_E^B (r̈ + 2 ω_ie × ṙ − g^E(r))`. Bounds: the issue's "mechanization's own
//! error" at separation, 1 m, 0.01 m/s, 1″, and the algorithm's truncation (below).

use nalgebra::Vector3;
use padnav_frames::earth::{c_n_e, geodetic_to_ecef, gravity_e, w_ie_e};
use padnav_frames::rot::{attitude_error, dcm_from_euler321, exp_so3};
use padnav_frames::units::{ARCSEC, DEG};

mod common;
use common::{exact_navigator, pad, T};

const STEPS: usize = 54_000;

/// 8-point Gauss–Legendre nodes and weights on [−1, 1] (Abramowitz & Stegun, table 25.4).
const GL_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GL_W: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

fn integrate(t0: f64, f: impl Fn(f64) -> Vector3<f64>) -> Vector3<f64> {
    let mid = t0 + 0.5 * T;
    let mut s = Vector3::zeros();
    for (x, w) in GL_X.iter().zip(GL_W.iter()) {
        s += *w * (f(mid - 0.5 * T * x) + f(mid + 0.5 * T * x));
    }
    0.5 * T * s
}

#[test]
fn closed_form_ascent_is_followed_to_the_mechanization_error() {
    // the 8-point rule integrates t^15 exactly
    let p15 = integrate(0.0, |t| Vector3::new(t.powi(15), t.powi(14), 1.0));
    assert!((p15.x - T.powi(16) / 16.0).abs() < 1e-14 * T.powi(16));
    assert!((p15.z - T).abs() < 1e-17);

    let pad = pad();
    let r0 = geodetic_to_ecef(&pad);
    let c_ne = c_n_e(pad.lat_rad, pad.lon_rad);
    // 15 m/s² toward azimuth 170°, 60° above the horizon
    let (el, az) = (60.0 * DEG, 170.0 * DEG);
    let a_e = c_ne * (15.0 * Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), -el.sin()));
    let c0 = c_ne * dcm_from_euler321(0.0, 0.0, az);
    let w_eb_b = Vector3::new(0.0, 0.2 * DEG, 0.05 * DEG);

    let r = |t: f64| r0 + 0.5 * t * t * a_e;
    let v = |t: f64| t * a_e;
    let c_b_e = |t: f64| c0 * exp_so3(&(w_eb_b * t));
    let w_ib_b = |t: f64| w_eb_b + c_b_e(t).transpose() * w_ie_e();
    let f_b =
        |t: f64| c_b_e(t).transpose() * (a_e + 2.0 * w_ie_e().cross(&v(t)) - gravity_e(&r(t)));

    let mut nav = exact_navigator(r(0.0), v(0.0), c_b_e(0.0), true);
    let (mut max_r, mut max_v, mut max_att) = (0.0f64, 0.0f64, 0.0f64);
    for k in 1..=STEPS {
        let t0 = (k - 1) as f64 * T;
        nav.step(&integrate(t0, w_ib_b), &integrate(t0, f_b), 1);
        let t1 = k as f64 * T;
        max_r = max_r.max((nav.r_e_m() - r(t1)).norm());
        max_v = max_v.max((nav.v_e_mps() - v(t1)).norm());
        max_att = max_att.max(attitude_error(&c_b_e(t1), &nav.c_b_e()).norm());
    }
    let t_end = STEPS as f64 * T;
    let sol = nav.solution();
    println!(
        "closed-form ascent, 540 s (|v| {:.0} m/s, h {:.0} km): max |dr| {:.3e} m, max |dv| {:.3e} m/s, max attitude {:.3e}″",
        v(t_end).norm(),
        sol.geodetic.h_m / 1e3,
        max_r,
        max_v,
        max_att / ARCSEC
    );
    assert!(max_r < 1.0, "position {max_r} m");
    assert!(max_v < 0.01, "velocity {max_v} m/s");
    assert!(max_att < 1.0 * ARCSEC, "attitude {}″", max_att / ARCSEC);

    // Tighter, from the algorithm: for a steady rotation ω and specific force f the
    // two-sample velocity update misses (1/6)|ω|²T³|f⊥| per step (Taylor series of
    // ∫exp([ωτ×])f dτ against Δv + ½Δθ×Δv + 1/12(…)), i.e. (1/6)|ω|²T²|f| t over the
    // flight; gravity at the extrapolated mid-interval position (⅛aT² off, gradient
    // 2g/R) and the midpoint rule add < 1e-6 m/s. Position: the integral, ≤ ½ δv t.
    let w_max = (w_eb_b.norm() + w_ie_e().norm()).powi(2);
    let f_max = (0..=540)
        .map(|s| f_b(f64::from(s)).norm())
        .fold(0.0, f64::max);
    let bound_v = w_max * T * T * f_max * t_end / 6.0 + 1e-6;
    println!(
        "  theory bound {bound_v:.2e} m/s, {:.2e} m",
        0.5 * bound_v * t_end
    );
    assert!(max_v < bound_v, "velocity {max_v:e} m/s vs {bound_v:e}");
    assert!(max_r < 0.5 * bound_v * t_end, "position {max_r:e} m");
}
