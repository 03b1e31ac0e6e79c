//! (b) Classical coning, with and without the two-sample coning compensation.
//!
//! Motion (defined relative to inertial space, in a frame R = the pad's NED at t = 0):
//! `C_B^R(t) = Q(t) = R_x(Ωt) R_y(α) R_x(−Ωt)` — a rotation by the half-angle α about an
//! axis that turns in the y-z plane at Ω; the body x axis sweeps a cone of half-angle α
//! about R's x axis. From `QᵀQ̇ = [ω×]`: `ω_ib^B = Ω (Qᵀx̂ − x̂)
//! = Ω [cos α − 1, −sin α sin Ωt, sin α cos Ωt]`, so over (t0, t1] exactly
//! `Δθ = [Ω(cos α − 1)(t1 − t0), sin α (cos Ωt1 − cos Ωt0), sin α (sin Ωt1 − sin Ωt0)]`.
//! In E: `C_B^E(t) = R_z(−W_ie t) C_R^E Q(t)` (exact truth), which the mechanization's
//! `exp(−[ω_ie T×]) C exp([φ×])` reproduces exactly when φ is the exact rotation vector of
//! `Q(t0)ᵀ Q(t1)` — so the only error left is the rotation vector's.
//!
//! Theory (Bortz equation to second order, `φ ≈ Δθ + ½∫ α(τ) × ω(τ) dτ`, α the angle
//! accumulated in the interval; Savage 1998 part 1; Ignagni 1990): with `x = ΩT`,
//! - the component along the body x axis of the term a plain `exp(Δθ)` misses is
//!   `δ_unc = ½ sin²α (x − sin x)` per interval (the lateral components average out);
//! - the two-sample term `1/12 Δθ_{k−1} × Δθ_k` supplies `(1/3) sin²α sin²(x/2) sin x`,
//!   so `δ_comp = ½ sin²α [(x − sin x) − ⅔ sin²(x/2) sin x]` (leading term `sin²α x⁵/60`);
//! - the body x axis stays within α of the cone axis, whose mean is `cos α` of it: the
//!   attitude error drifts along the cone axis at `δ cos α / T`.
//!   Neglected: relative O(α²) ≈ 3e-4 of δ_unc, i.e. ≈ 1.6 % of δ_comp at these values —
//!   the tolerances below (1 % and 5 %) are those of the theory.

use nalgebra::{Matrix3, Vector3};
use padnav_frames::earth::{c_n_e, geodetic_to_ecef, W_IE_RADPS};
use padnav_frames::rot::{attitude_error, exp_so3};
use padnav_frames::units::{ARCSEC, DEG};
use std::f64::consts::TAU;

mod common;
use common::{exact_navigator, pad, Drift, T};

/// Cone half-angle (rad).
const ALPHA: f64 = 1.0 * DEG;
/// Cone frequency: 5 Hz, a structural vibration well inside the 50 Hz Nyquist band.
const OMEGA: f64 = TAU * 5.0;
/// 10 s = 50 cone periods.
const STEPS: usize = 1000;

fn q(t: f64) -> Matrix3<f64> {
    exp_so3(&Vector3::new(OMEGA * t, 0.0, 0.0))
        * exp_so3(&Vector3::new(0.0, ALPHA, 0.0))
        * exp_so3(&Vector3::new(-OMEGA * t, 0.0, 0.0))
}

fn dtheta(t0: f64, t1: f64) -> Vector3<f64> {
    let (s, c) = ALPHA.sin_cos();
    Vector3::new(
        OMEGA * (c - 1.0) * (t1 - t0),
        s * ((OMEGA * t1).cos() - (OMEGA * t0).cos()),
        s * ((OMEGA * t1).sin() - (OMEGA * t0).sin()),
    )
}

fn earth_rot(t: f64) -> Matrix3<f64> {
    exp_so3(&Vector3::new(0.0, 0.0, -W_IE_RADPS * t))
}

/// Returns the attitude error along the cone axis (rad) at each step.
fn run(coning: bool) -> Vec<f64> {
    let pad = pad();
    let c_r_e = c_n_e(pad.lat_rad, pad.lon_rad);
    let truth = |t: f64| earth_rot(t) * c_r_e * q(t);
    let mut nav = exact_navigator(geodetic_to_ecef(&pad), Vector3::zeros(), truth(0.0), coning);
    let mut out = Vec::with_capacity(STEPS + 1);
    out.push(0.0);
    for k in 1..=STEPS {
        let (t0, t1) = ((k - 1) as f64 * T, k as f64 * T);
        // attitude only: the velocity channel is not looked at here
        nav.step(&dtheta(t0, t1), &Vector3::zeros(), 1);
        let e = attitude_error(&truth(t1), &nav.c_b_e());
        let axis = earth_rot(t1) * c_r_e * Vector3::x();
        out.push(e.dot(&axis));
    }
    out
}

#[test]
fn exact_increments_match_the_truth_to_first_order() {
    // sanity of the derivation: vee(Q(t0)ᵀQ(t1)) and Δθ differ only by the coning term
    // (second order, ≤ ½|Δθ|² ≈ 1.5e-5 here), never by a sign or a factor
    let (t0, t1) = (0.123, 0.123 + T);
    let rel = q(t0).transpose() * q(t1);
    let phi = padnav_frames::rot::vee_antisym(&rel);
    let d = dtheta(t0, t1);
    assert!(
        (phi - d).norm() < 0.5 * d.norm_squared(),
        "{phi:?} vs {d:?}"
    );
}

#[test]
fn coning_compensation_removes_the_coning_drift() {
    let x = OMEGA * T;
    let s2 = ALPHA.sin().powi(2);
    let delta_unc = 0.5 * s2 * (x - x.sin());
    let delta_comp = 0.5 * s2 * ((x - x.sin()) - 2.0 / 3.0 * (0.5 * x).sin().powi(2) * x.sin());
    let rate_unc_theory = delta_unc * ALPHA.cos() / T;
    let rate_comp_theory = delta_comp * ALPHA.cos() / T;

    // slope over whole cone periods (1 s … 10 s), free of the start-up step
    let d = Drift::of(run);
    let (rate_unc, rate_comp) = d.rates();
    println!(
        "coning α = 1°, 5 Hz, T = 10 ms, 10 s: error without compensation {:.2}″ (drift {:.4}″/s, theory {:.4}″/s), with {:.3}″ (drift {:.5}″/s, theory {:.5}″/s)",
        d.unc[STEPS] / ARCSEC,
        rate_unc / ARCSEC,
        rate_unc_theory / ARCSEC,
        d.comp[STEPS] / ARCSEC,
        rate_comp / ARCSEC,
        rate_comp_theory / ARCSEC
    );
    // the error the compensation removes: ≈ 50× here (theory δ_unc/δ_comp)
    d.assert_follows(rate_unc_theory, rate_comp_theory);
}
