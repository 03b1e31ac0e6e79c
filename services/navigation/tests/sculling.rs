//! (c) Classical sculling, with and without the two-sample sculling compensation.
//!
//! Truth, closed form in E: the IMU on the pad vibrates in yaw and sideways at once,
//! - attitude `C_B^E(t) = exp([θ0 sin(Ωt) u ×]) C_N^E` — an angular oscillation about
//!   `u`, the direction of gravity at the pad (so the 1 g reaction stays fixed in B);
//! - position `r(t) = r0 + D sin(Ωt) e_h`, `e_h` horizontal ⟂ u: acceleration
//!   `−A sin(Ωt) e_h`, `A = DΩ²`, in phase with the angle (the sculling condition).
//!
//! Sensor increments are the exact integrals of the closed-form rates
//! `ω_ib^B = C_E^B ω_ie^E + θ0 Ω cos(Ωt) C_E^N u` and `f^B = C_E^B (r̈ + 2ω_ie × ṙ − g^E(r))`
//! (ECEF dynamics, g = J2 gravitation + centrifugal), evaluated by 8-point Gauss–Legendre
//! quadrature per interval (exact to degree 15; the integrands are analytic with ΩT = 0.31,
//! so the quadrature error is ~1e-16 relative). No dynamics is integrated here: the true
//! velocity at whole vibration periods is `DΩ e_h`.
//!
//! Theory (first order in θ0; Savage 1998 part 2; Ignagni 1998): the true velocity has no
//! drift, but a plain `C(k−1)(Δv + ½Δθ×Δv)` misses the in-interval product `∫ α × f dτ`;
//! averaged over the vibration phase (`x = ΩT`) the velocity error drifts along `u × e_h` at
//! `(A θ0 / 2)(1 − sin x / x)`; the two-sample term `1/12(Δθ_{k−1}×Δv_k + Δv_{k−1}×Δθ_k)`
//! supplies `A θ0 sin²(x/2) sin x / (3x)` of it (the ½Δθ_k×Δv_k term averages to zero for
//! in-phase motion). Neglected: relative O(θ0²) ≈ 3e-4 of the uncompensated rate, ≈ 1.6 % of
//! the compensated one — hence the tolerances 1 % and 5 %.

use nalgebra::{Matrix3, Vector3};
use padnav_frames::earth::{c_n_e, geodetic_to_ecef, gravity_e, w_ie_e};
use padnav_frames::rot::exp_so3;
use padnav_frames::units::DEG;
use std::f64::consts::TAU;

mod common;
use common::{exact_navigator, pad, Drift, T};

/// Angular vibration amplitude (rad).
const THETA0: f64 = 1.0 * DEG;
/// Vibration frequency: 5 Hz.
const OMEGA: f64 = TAU * 5.0;
/// Linear acceleration amplitude (m/s²): ~1 g of sideways vibration (D ≈ 1 cm).
const A: f64 = 10.0;
/// 10 s = 50 periods.
const STEPS: usize = 1000;

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on the Legendre recurrence).
fn gauss_legendre<const N: usize>() -> ([f64; N], [f64; N]) {
    let (mut x, mut w) = ([0.0; N], [0.0; N]);
    for i in 0..N {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (N as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=N {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * z * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            dp = N as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

struct Truth {
    r0: Vector3<f64>,
    c0: Matrix3<f64>,
    u: Vector3<f64>,
    e_h: Vector3<f64>,
    d_m: f64,
}

impl Truth {
    fn new() -> Truth {
        let pad = pad();
        let r0 = geodetic_to_ecef(&pad);
        let c0 = c_n_e(pad.lat_rad, pad.lon_rad);
        let u = gravity_e(&r0).normalize();
        let east = c0.column(1).into_owned();
        let e_h = (east - east.dot(&u) * u).normalize();
        Truth {
            r0,
            c0,
            u,
            e_h,
            d_m: A / (OMEGA * OMEGA),
        }
    }
    fn c_b_e(&self, t: f64) -> Matrix3<f64> {
        exp_so3(&(THETA0 * (OMEGA * t).sin() * self.u)) * self.c0
    }
    fn r(&self, t: f64) -> Vector3<f64> {
        self.r0 + self.d_m * (OMEGA * t).sin() * self.e_h
    }
    fn v(&self, t: f64) -> Vector3<f64> {
        self.d_m * OMEGA * (OMEGA * t).cos() * self.e_h
    }
    fn a(&self, t: f64) -> Vector3<f64> {
        -self.d_m * OMEGA * OMEGA * (OMEGA * t).sin() * self.e_h
    }
    fn w_ib_b(&self, t: f64) -> Vector3<f64> {
        let c_e_b = self.c_b_e(t).transpose();
        c_e_b * w_ie_e() + THETA0 * OMEGA * (OMEGA * t).cos() * (self.c0.transpose() * self.u)
    }
    fn f_b(&self, t: f64) -> Vector3<f64> {
        let f_e = self.a(t) + 2.0 * w_ie_e().cross(&self.v(t)) - gravity_e(&self.r(t));
        self.c_b_e(t).transpose() * f_e
    }
}

/// Velocity error along `u × e_h` (m/s) at each step.
fn run(sculling: bool) -> Vec<f64> {
    let tr = Truth::new();
    let (gx, gw) = gauss_legendre::<8>();
    let mut nav = exact_navigator(tr.r(0.0), tr.v(0.0), tr.c_b_e(0.0), sculling);
    let dir = tr.u.cross(&tr.e_h);
    let mut out = vec![0.0];
    for k in 1..=STEPS {
        let (t0, t1) = ((k - 1) as f64 * T, k as f64 * T);
        let (mut dth, mut dv) = (Vector3::zeros(), Vector3::zeros());
        for (xi, wi) in gx.iter().zip(gw.iter()) {
            let t = 0.5 * (t0 + t1) + 0.5 * T * xi;
            dth += 0.5 * T * wi * tr.w_ib_b(t);
            dv += 0.5 * T * wi * tr.f_b(t);
        }
        nav.step(&dth, &dv, 1);
        out.push((nav.v_e_mps() - tr.v(t1)).dot(&dir));
    }
    out
}

#[test]
fn quadrature_is_exact_for_polynomials_of_degree_15() {
    let (x, w) = gauss_legendre::<8>();
    for deg in 0..=15i32 {
        let got: f64 = x.iter().zip(w.iter()).map(|(x, w)| w * x.powi(deg)).sum();
        let want = if deg % 2 == 0 {
            2.0 / f64::from(deg + 1)
        } else {
            0.0
        };
        assert!((got - want).abs() < 1e-14, "degree {deg}: {got} vs {want}");
    }
}

#[test]
fn sculling_compensation_removes_the_sculling_drift() {
    let x = OMEGA * T;
    let rate_unc_theory = 0.5 * A * THETA0 * (1.0 - x.sin() / x);
    let rate_comp_theory =
        rate_unc_theory - A * THETA0 * (0.5 * x).sin().powi(2) * x.sin() / (3.0 * x);

    let d = Drift::of(run);
    let (rate_unc, rate_comp) = d.rates();
    println!(
        "sculling θ0 = 1°, A = {A} m/s², 5 Hz, T = 10 ms, 10 s: velocity error without compensation {:.3} mm/s (drift {:.4e} m/s², theory {:.4e}), with {:.4} mm/s (drift {:.4e} m/s², theory {:.4e})",
        d.unc[STEPS] * 1e3,
        rate_unc,
        rate_unc_theory,
        d.comp[STEPS] * 1e3,
        rate_comp,
        rate_comp_theory
    );
    d.assert_follows(rate_unc_theory, rate_comp_theory);
}
