//! Tests of the ascent truth generator, each independent of navigation.
//!
//! (a) closed-form checks of the integrator: a hovering point on the rotating Earth, the Jacobi
//!     integral of a J2 and of an EGM2008-zonal free coast (each with the test's own
//!     potential), a point-mass coast against Kepler's equation;
//! (b) the IMU increments against the truth (per-interval rotation vector, whole-flight
//!     reconstruction with the test's own integrator), the attitude against its closed form;
//! (c) the Naro-1 timeline and trajectory targets; the orbit at separation is printed
//!     (`cargo test -p padnav-sensor --test ascent -- --nocapture`).

use nalgebra::{Matrix3, Vector3};
use padnav_config::Flight;
use padnav_frames::earth::{
    c_n_e, ecef_to_geodetic, geodetic_to_ecef, gravity_e, Geodetic, A_M, GM_M3PS2, J2, W_IE_RADPS,
};
use padnav_frames::rot::{attitude_error, vee_antisym};
use padnav_frames::units::{DEG, G0_MPS2};
use padnav_sensor::ascent::{
    Ascent, AscentProfile, FlightEventKind, FlightPhase, GravityModel, ThrustStage,
};
use padnav_sensor::gravity::{Field, EGM2008_A_M, EGM2008_CBAR_N0, EGM2008_GM_M3PS2};
use padnav_sensor::truth::{TrueSample, TruthState};

/// IMU interval (s) — ALGORITHMS.md 100 Hz.
const T_S: f64 = 0.01;
/// Mission time of liftoff in the default scenario (s): pad phase 430 s.
const T_LIFTOFF_S: f64 = 430.0;
/// Unit roundoff of f64.
const EPS: f64 = f64::EPSILON / 2.0;

fn site() -> Geodetic {
    // Naro Space Center (ALGORITHMS.md)
    Geodetic {
        lat_rad: 34.43 * DEG,
        lon_rad: 127.53 * DEG,
        h_m: 0.0,
    }
}

/// The truth's default gravity (`[truth] gravity = "egm2008-zonal"`).
const TRUTH_GRAVITY: GravityModel = GravityModel::Egm2008Zonal;

/// The vehicle at rest on the pad, B = N.
fn pad_liftoff() -> TruthState {
    let s = site();
    let r = geodetic_to_ecef(&s);
    TruthState {
        t_s: T_LIFTOFF_S,
        r_e_m: r,
        v_e_mps: Vector3::zeros(),
        a_e_mps2: Vector3::zeros(),
        c_b_e: c_n_e(s.lat_rad, s.lon_rad),
        f_b_mps2: Vector3::new(0.0, 0.0, -Field::new(TRUTH_GRAVITY).gravity_e(&r).norm()),
    }
}

fn naro1() -> Ascent {
    Ascent::new(
        &Flight::default(),
        TRUTH_GRAVITY,
        &site(),
        T_S,
        &pad_liftoff(),
    )
}

/// The whole 540 s flight, one sample per IMU interval.
fn fly_naro1() -> (Ascent, Vec<TrueSample>) {
    let mut a = naro1();
    let n = (540.0 / T_S).round() as usize;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        out.push(a.step());
    }
    (a, out)
}

fn rz(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// ECEF → inertial (ECI frame coinciding with ECEF at liftoff), position and velocity.
fn to_inertial(r_e: &Vector3<f64>, v_e: &Vector3<f64>, t: f64) -> (Vector3<f64>, Vector3<f64>) {
    let c = rz(W_IE_RADPS * t);
    let w = Vector3::new(0.0, 0.0, W_IE_RADPS);
    (c * r_e, c * (v_e + w.cross(r_e)))
}

/// Two-body orbital elements.
#[derive(Debug)]
struct Elements {
    a_m: f64,
    e: f64,
    i_rad: f64,
    raan_rad: f64,
    perigee_alt_m: f64,
    apogee_alt_m: f64,
}

fn elements(r: &Vector3<f64>, v: &Vector3<f64>) -> Elements {
    let mu = GM_M3PS2;
    let h = r.cross(v);
    let rn = r.norm();
    let e_vec = v.cross(&h) / mu - r / rn;
    let energy = 0.5 * v.norm_squared() - mu / rn;
    let a = -mu / (2.0 * energy);
    let e = e_vec.norm();
    let node = Vector3::z().cross(&h);
    Elements {
        a_m: a,
        e,
        i_rad: (h.z / h.norm()).acos(),
        raan_rad: node.y.atan2(node.x),
        // altitudes above the equatorial radius, the usual convention for "300 × 1500 km"
        perigee_alt_m: a * (1.0 - e) - A_M,
        apogee_alt_m: a * (1.0 + e) - A_M,
    }
}

/// Kepler two-body propagation by `dt` (elliptic), Lagrange f and g with the change of
/// eccentric anomaly from Kepler's equation (Newton iteration).
fn kepler(r0: &Vector3<f64>, v0: &Vector3<f64>, dt: f64) -> Vector3<f64> {
    let mu = GM_M3PS2;
    let r0n = r0.norm();
    let a = 1.0 / (2.0 / r0n - v0.norm_squared() / mu);
    let n = (mu / (a * a * a)).sqrt();
    let sig = r0.dot(v0) / (mu * a).sqrt();
    let k = 1.0 - r0n / a;
    // n dt = ΔE + σ (1 − cos ΔE) − k sin ΔE
    let m = n * dt;
    let mut de = m;
    for _ in 0..50 {
        let f = de + sig * (1.0 - de.cos()) - k * de.sin() - m;
        let fp = 1.0 + sig * de.sin() - k * de.cos();
        let step = f / fp;
        de -= step;
        if step.abs() < 1e-15 {
            break;
        }
    }
    let f = 1.0 - a / r0n * (1.0 - de.cos());
    let g = dt - (de - de.sin()) / n;
    r0 * f + v0 * g
}

/// The J2 gravitational potential, written out: `U = GM/r [1 − (J2/2)(a/r)²(3 z²/r² − 1)]`.
fn u_j2(r: &Vector3<f64>) -> f64 {
    let rn = r.norm();
    let s2 = r.z * r.z / (rn * rn);
    GM_M3PS2 / rn * (1.0 - 0.5 * J2 * (A_M / rn).powi(2) * (3.0 * s2 - 1.0))
}

/// Legendre polynomial `P_n(s)` and its derivative, n = 2..=6, written out.
fn legendre(n: usize, s: f64) -> (f64, f64) {
    let s2 = s * s;
    match n {
        2 => ((3.0 * s2 - 1.0) / 2.0, 3.0 * s),
        3 => ((5.0 * s2 - 3.0) * s / 2.0, (15.0 * s2 - 3.0) / 2.0),
        4 => (
            (35.0 * s2 * s2 - 30.0 * s2 + 3.0) / 8.0,
            (35.0 * s2 - 15.0) * s / 2.0,
        ),
        5 => (
            (63.0 * s2 * s2 - 70.0 * s2 + 15.0) * s / 8.0,
            (315.0 * s2 * s2 - 210.0 * s2 + 15.0) / 8.0,
        ),
        6 => (
            (231.0 * s2 * s2 * s2 - 315.0 * s2 * s2 + 105.0 * s2 - 5.0) / 16.0,
            (1386.0 * s2 * s2 - 1260.0 * s2 + 210.0) * s / 16.0,
        ),
        _ => unreachable!("degrees 2..=6"),
    }
}

/// `J_n` of the EGM2008 zonal field, `−√(2n+1) C̄n0`.
fn j_egm(n: usize) -> f64 {
    -((2 * n + 1) as f64).sqrt() * EGM2008_CBAR_N0[n - 2]
}

/// The test's own zonal potential `U = GM/r [1 − Σ_{n=2}^{6} J_n (a/r)^n P_n(z/r)]` (EGM2008).
fn u_zonal(r: &Vector3<f64>) -> f64 {
    let rn = r.norm();
    let s = r.z / rn;
    let sum: f64 = (2..=6)
        .map(|n| j_egm(n) * (EGM2008_A_M / rn).powi(n as i32) * legendre(n, s).0)
        .sum();
    EGM2008_GM_M3PS2 / rn * (1.0 - sum)
}

/// Its gradient by the chain rule, term by term:
/// `∇(r^{−(n+1)} P_n(z/r)) = −(n+1) r^{−(n+3)} P_n r + r^{−(n+1)} P_n' (e_z/r − z r/r³)`.
fn gravitation_zonal_test(r: &Vector3<f64>) -> Vector3<f64> {
    let rn = r.norm();
    let s = r.z / rn;
    let ds = Vector3::z() / rn - r * (r.z / rn.powi(3));
    let mut g = -r * (EGM2008_GM_M3PS2 / rn.powi(3));
    for n in 2..=6 {
        let k = -EGM2008_GM_M3PS2 * j_egm(n) * EGM2008_A_M.powi(n as i32);
        let (p, dp) = legendre(n, s);
        g += (r * (-((n + 1) as f64) * rn.powi(-(n as i32) - 3) * p)
            + ds * (rn.powi(-(n as i32) - 1) * dp))
            * k;
    }
    g
}

/// The test's own gravitation of the truth's default field.
fn gravitation_test(r: &Vector3<f64>) -> Vector3<f64> {
    gravitation_zonal_test(r)
}

/// Jacobi integral in the rotating frame for the potential `u`.
fn jacobi(u: fn(&Vector3<f64>) -> f64, r: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    0.5 * v.norm_squared() - u(r) - 0.5 * W_IE_RADPS * W_IE_RADPS * (r.x * r.x + r.y * r.y)
}

/// Rotation vector of a DCM (log map).
fn rotation_vector(c: &Matrix3<f64>) -> Vector3<f64> {
    let v = vee_antisym(c);
    let s = v.norm();
    let cth = 0.5 * (c.trace() - 1.0);
    let th = s.atan2(cth);
    if s < 1e-300 {
        v
    } else {
        v * (th / s)
    }
}

/// An orbit-like initial state 300 km above the pad: inertial speed 7.9 km/s, azimuth 170°,
/// flight-path angle 2° (perigee ~−60 km for a point mass — irrelevant over the arc).
fn orbit_state() -> (Vector3<f64>, Vector3<f64>) {
    let s = Geodetic {
        h_m: 300e3,
        ..site()
    };
    let r = geodetic_to_ecef(&s);
    let c = c_n_e(s.lat_rad, s.lon_rad);
    let (az, fpa, v) = (170.0 * DEG, 2.0 * DEG, 7900.0);
    let v_n = Vector3::new(
        v * fpa.cos() * az.cos(),
        v * fpa.cos() * az.sin(),
        -v * fpa.sin(),
    );
    let v_i = c * v_n;
    let v_e = v_i - Vector3::new(0.0, 0.0, W_IE_RADPS).cross(&r);
    (r, v_e)
}

fn coast_from(r: Vector3<f64>, v: Vector3<f64>, gravity: GravityModel) -> Ascent {
    let s = site();
    let lo = TruthState {
        t_s: 0.0,
        r_e_m: r,
        v_e_mps: v,
        a_e_mps2: Vector3::zeros(),
        c_b_e: c_n_e(s.lat_rad, s.lon_rad),
        f_b_mps2: Vector3::zeros(),
    };
    Ascent::with_profile(AscentProfile::coast(), gravity, &s, T_S, 1000.0, &lo)
}

// ---------------------------------------------------------------------------------------------
// (a) closed-form checks of the integrator
// ---------------------------------------------------------------------------------------------

/// A vehicle hovering on the rotating Earth: nose along −g, constant thrust |g|. In ECEF the
/// exact solution is rest: v = 0, r = r0, C_B^E constant, `dθ = C_E^B ω_ie T`,
/// `dv = (0, 0, −|g| T)`. Any error in the centrifugal term, the Coriolis term or the
/// increments' Earth-rate term would show at its full size (centrifugal ≈ 0.028 m/s² → 140 m
/// in 100 s; Earth rate 7.3e-5 rad/s per second of error).
#[test]
fn hover_on_the_rotating_earth_stays_at_rest() {
    let s = site();
    let r0 = geodetic_to_ecef(&s);
    let g = gravity_e(&r0);
    let z_b = g.normalize();
    let north = c_n_e(s.lat_rad, s.lon_rad).column(0).into_owned();
    let x_b = (north - z_b * north.dot(&z_b)).normalize();
    let y_b = z_b.cross(&x_b);
    let c_b_e = Matrix3::from_columns(&[x_b, y_b, z_b]);
    let mut p = AscentProfile::coast();
    p.stage1 = ThrustStage {
        t_ignition_s: 0.0,
        t_cutoff_s: 1e9,
        start_accel_mps2: g.norm(),
        buildup_s: 0.0,
        tailoff_s: 0.0,
        accel0_mps2: g.norm(),
        exhaust_velocity_mps: f64::INFINITY,
        accel_max_mps2: g.norm(),
        blend_mps2: 0.0,
    };
    let lo = TruthState {
        t_s: 0.0,
        r_e_m: r0,
        v_e_mps: Vector3::zeros(),
        a_e_mps2: Vector3::zeros(),
        c_b_e,
        f_b_mps2: Vector3::zeros(),
    };
    let mut a = Ascent::with_profile(p, GravityModel::J2, &s, T_S, 1000.0, &lo);
    let w_ie = Vector3::new(0.0, 0.0, W_IE_RADPS);
    let dth_expect = c_b_e.transpose() * w_ie * T_S;
    let (mut max_dr, mut max_dv, mut max_dth, mut max_du, mut max_att) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..10_000 {
        let smp = a.step();
        max_dr = max_dr.max((smp.truth.r_e_m - r0).norm());
        max_dv = max_dv.max(smp.truth.v_e_mps.norm());
        max_dth = max_dth.max((smp.dtheta_b_rad - dth_expect).norm());
        max_du = max_du.max((smp.dv_b_mps - Vector3::new(0.0, 0.0, -g.norm() * T_S)).norm());
        max_att = max_att.max(attitude_error(&c_b_e, &smp.truth.c_b_e).norm());
    }
    println!(
        "hover 100 s: |Δr| {max_dr:.2e} m, |v| {max_dv:.2e} m/s, |Δdθ| {max_dth:.2e} rad, \
         |Δdv| {max_du:.2e} m/s, attitude {max_att:.2e} rad"
    );
    // The only forcing left is roundoff: the nose built from a unit quaternion is along −g to
    // a few ε, so the residual acceleration is ≲ 10 ε |g| ≈ 1e-14 m/s², i.e. |v| ≲ 1e-12 m/s and
    // |Δr| ≲ 1e-10 m over 100 s. Bounds: 100× those.
    assert!(max_dv < 1e-10, "velocity {max_dv:e} m/s");
    assert!(max_dr < 1e-8, "position {max_dr:e} m");
    // ∫ of a constant: 10 RK4 substeps of a few-ε sums each
    assert!(max_dth < 1e-18, "dθ error {max_dth:e} rad");
    assert!(
        max_du < 100.0 * EPS * g.norm() * T_S,
        "dv error {max_du:e} m/s"
    );
    assert!(max_att < 1e-13, "attitude drift {max_att:e} rad");
}

/// A free coast under a static field conserves the Jacobi integral
/// `J = ½|v_e|² − U(r) − ½ω²(x² + y²)` exactly (Coriolis does no work): the J2 field and the
/// truth's EGM2008 zonal field, each against the test's own potential (the zonal one checks
/// the field's recursion against explicit Legendre polynomials: a wrong term would move J by
/// ~|δg|·Δr ≈ 1e-5 m/s² · 1e7 m = 1e2 m²/s² over this arc).
#[test]
fn free_coasts_conserve_the_jacobi_integral() {
    for (gravity, u, name) in [
        (GravityModel::J2, u_j2 as fn(&Vector3<f64>) -> f64, "J2"),
        (GravityModel::Egm2008Zonal, u_zonal, "EGM2008 zonal"),
    ] {
        let (r, v) = orbit_state();
        let mut a = coast_from(r, v, gravity);
        let j0 = jacobi(u, &r, &v);
        let n = 200_000; // 2000 s, a third of an orbit, 2e6 RK4 substeps
        let mut max_dj = 0.0f64;
        let mut max_h = 0.0f64;
        for _ in 0..n {
            let s = a.step();
            max_dj = max_dj.max((jacobi(u, &s.truth.r_e_m, &s.truth.v_e_mps) - j0).abs());
            max_h = max_h.max(ecef_to_geodetic(&s.truth.r_e_m).h_m);
        }
        // Truncation: RK4's energy error per step is O((n h)^5)|J| with n h ≈ 1.2e-6 — nil.
        // Roundoff: each substep rounds r (|r| ≈ 6.7e6 m) and v (≈ 7.6e3 m/s) to half an ulp;
        // the energy error per step is about |g|·ε|r| + |v|·ε|v| ≈ 1.3e-8 m²/s² and unbiased,
        // so it walks as √N: √2e6 · 1.3e-8 ≈ 1.9e-5 m²/s². Bound: 10σ. (A centrifugal term off
        // by its own size would move J by ~ω²ρ·Δρ ≈ 1e3 m²/s² over this arc.)
        let sigma = (2.0e6f64).sqrt() * (9.0 * EPS * 6.7e6 + EPS * 7.6e3 * 7.6e3);
        println!(
            "Jacobi ({name}): J0 = {j0:.6e} m²/s², max |ΔJ| = {max_dj:.3e} m²/s² (bound {:.1e}), max h {:.0} km",
            10.0 * sigma,
            max_h / 1e3
        );
        assert!(max_dj < 10.0 * sigma, "{name}: Jacobi drift {max_dj:e}");
    }
}

/// With J2 off, the coast is a Kepler orbit: propagate it in closed form in the inertial frame
/// and rotate into ECEF. Tests the Coriolis and centrifugal terms together (the Jacobi test
/// cannot see the Coriolis term).
#[test]
fn point_mass_coast_matches_kepler() {
    let (r, v) = orbit_state();
    let (r_i0, v_i0) = to_inertial(&r, &v, 0.0);
    let mut a = coast_from(r, v, GravityModel::PointMass);
    let mut max_err = 0.0f64;
    for k in 1..=200_000u32 {
        let s = a.step();
        if k % 100 == 0 {
            let t = k as f64 * T_S;
            let r_e = rz(W_IE_RADPS * t).transpose() * kepler(&r_i0, &v_i0, t);
            max_err = max_err.max((s.truth.r_e_m - r_e).norm());
        }
    }
    // Truncation nil (as above). Roundoff: velocity half-ulps (≈ 4.5e-13 m/s) walk to
    // √2e6 · 4.5e-13 ≈ 6e-10 m/s, i.e. ~1e-6 m after 2000 s, and the energy walk
    // (1.9e-5 m²/s², relative 7e-13) drifts the along-track phase by 1.5·7e-13·n t·r ≈ 1.6e-5 m.
    // Bound 1 mm (≈ 50× the estimate). A Coriolis term off by 1 % would give ~2 km here.
    println!("Kepler: max |r − r_kepler| over 2000 s = {max_err:.3e} m");
    assert!(max_err < 1e-3, "Kepler error {max_err:e} m");
}

// ---------------------------------------------------------------------------------------------
// (b) IMU increments and attitude against the truth
// ---------------------------------------------------------------------------------------------

/// The integrated attitude follows its closed form `C_B^E(0) R_z(ψ) R_y(θ)`.
#[test]
fn attitude_follows_the_closed_form_program() {
    let mut a = naro1();
    let mut max_err = 0.0f64;
    let mut max_orth = 0.0f64;
    for k in 1..=54_000u32 {
        let s = a.step();
        let t = k as f64 * T_S;
        max_err = max_err.max(attitude_error(&a.program_c_b_e(t), &s.truth.c_b_e).norm());
        max_orth = max_orth.max(
            (s.truth.c_b_e.transpose() * s.truth.c_b_e - Matrix3::identity())
                .abs()
                .max(),
        );
    }
    // RK4 on q with body rates ≤ 0.035 rad/s: local error ~ (ωh)^5 ≈ 5e-23 — nil; roundoff of
    // the quaternion update and normalization walks as √N ε ≈ √5.4e5 · 1.1e-16 ≈ 8e-14 rad.
    // Bound 1e-11 rad (100×).
    println!("attitude vs closed form: max {max_err:.3e} rad, orthonormality {max_orth:.1e}");
    assert!(max_err < 1e-11, "attitude error {max_err:e} rad");
    assert!(max_orth < 1e-14);
}

/// Each interval's `dθ` equals the rotation vector of the body relative to inertial space over
/// the interval, up to the coning term `½∫θ×ω dt ≈ T³/12 (ω × ω̇)`.
#[test]
fn gyro_increments_match_the_attitude_change_per_interval() {
    let (_, samples) = fly_naro1();
    let lo = pad_liftoff();
    let c_b_i = |c_b_e: &Matrix3<f64>, k: usize| rz(W_IE_RADPS * k as f64 * T_S) * c_b_e;
    let mut prev = c_b_i(&lo.c_b_e, 0);
    let mut max_excess = f64::NEG_INFINITY;
    let mut max_diff = 0.0f64;
    for k in 1..samples.len() - 1 {
        let cur = c_b_i(&samples[k - 1].truth.c_b_e, k);
        let phi = rotation_vector(&(prev.transpose() * cur));
        let dth = samples[k - 1].dtheta_b_rad;
        // ω and ω̇ from the increments themselves
        let w = dth / T_S;
        let wdot = (samples[k].dtheta_b_rad - samples[k.saturating_sub(2)].dtheta_b_rad)
            / (2.0 * T_S * T_S);
        let coning = T_S.powi(3) / 12.0 * w.norm() * wdot.norm();
        // roundoff of the log map of a product of two truth DCMs (entries good to a few ε)
        let roundoff = 50.0 * EPS;
        let diff = (phi - dth).norm();
        max_diff = max_diff.max(diff);
        max_excess = max_excess.max(diff - (2.0 * coning + roundoff));
        prev = cur;
    }
    println!(
        "per-interval |φ − dθ|: max {max_diff:.3e} rad; worst margin to the bound {:.3e} rad",
        -max_excess
    );
    assert!(
        max_excess <= 0.0,
        "dθ inconsistent with the attitude by {max_excess:e} rad"
    );
}

/// Strapdown reconstruction by the test's own high-order method: ω(t) and f(t) as derivatives
/// of cubic interpolants of the cumulative increments, RK4 at the IMU rate on the quaternion,
/// velocity and position with the test's own gravity (the truth's zonal field), centrifugal
/// and Coriolis terms.
#[test]
fn imu_increments_reconstruct_the_flight() {
    let (_, samples) = fly_naro1();
    let lo = pad_liftoff();
    let n = samples.len();
    let mut th = vec![Vector3::zeros(); n + 1];
    let mut u = vec![Vector3::zeros(); n + 1];
    for k in 1..=n {
        th[k] = th[k - 1] + samples[k - 1].dtheta_b_rad;
        u[k] = u[k - 1] + samples[k - 1].dv_b_mps;
    }
    // derivative at t of the cubic through nodes j0..j0+3
    let dcubic = |y: &[Vector3<f64>], j0: usize, t: f64| -> Vector3<f64> {
        let s = t / T_S - j0 as f64;
        let d0 = -((s - 2.0) * (s - 3.0) + (s - 1.0) * (s - 3.0) + (s - 1.0) * (s - 2.0)) / 6.0;
        let d1 = ((s - 2.0) * (s - 3.0) + s * (s - 3.0) + s * (s - 2.0)) / 2.0;
        let d2 = -((s - 1.0) * (s - 3.0) + s * (s - 3.0) + s * (s - 1.0)) / 2.0;
        let d3 = ((s - 1.0) * (s - 2.0) + s * (s - 2.0) + s * (s - 1.0)) / 6.0;
        (y[j0] * d0 + y[j0 + 1] * d1 + y[j0 + 2] * d2 + y[j0 + 3] * d3) / T_S
    };
    let w_ie = Vector3::new(0.0, 0.0, W_IE_RADPS);
    // state: C_B^E (as a DCM, re-orthonormalized by the exact kinematics' RK4), v, r
    #[derive(Clone, Copy)]
    struct X {
        c: Matrix3<f64>,
        v: Vector3<f64>,
        r: Vector3<f64>,
    }
    let skew = |a: &Vector3<f64>| Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0);
    let f = |x: &X, w_ib: &Vector3<f64>, f_b: &Vector3<f64>| -> X {
        let w2 = W_IE_RADPS * W_IE_RADPS;
        X {
            c: x.c * skew(w_ib) - skew(&w_ie) * x.c,
            v: x.c * f_b + gravitation_test(&x.r) + Vector3::new(w2 * x.r.x, w2 * x.r.y, 0.0)
                - 2.0 * w_ie.cross(&x.v),
            r: x.v,
        }
    };
    let add = |x: &X, d: &X, h: f64| X {
        c: x.c + d.c * h,
        v: x.v + d.v * h,
        r: x.r + d.r * h,
    };
    let mut x = X {
        c: lo.c_b_e,
        v: lo.v_e_mps,
        r: lo.r_e_m,
    };
    let (mut e_att, mut e_v, mut e_r) = (0.0f64, 0.0f64, 0.0f64);
    let mut at_cutoff = (0.0, 0.0, 0.0);
    for (k, smp) in samples.iter().enumerate() {
        let j0 = k.saturating_sub(1).min(n - 3);
        let (ta, tm, tb) = (k as f64 * T_S, (k as f64 + 0.5) * T_S, (k + 1) as f64 * T_S);
        let (wa, wm, wb) = (
            dcubic(&th, j0, ta),
            dcubic(&th, j0, tm),
            dcubic(&th, j0, tb),
        );
        let (fa, fm, fb) = (dcubic(&u, j0, ta), dcubic(&u, j0, tm), dcubic(&u, j0, tb));
        let k1 = f(&x, &wa, &fa);
        let k2 = f(&add(&x, &k1, 0.5 * T_S), &wm, &fm);
        let k3 = f(&add(&x, &k2, 0.5 * T_S), &wm, &fm);
        let k4 = f(&add(&x, &k3, T_S), &wb, &fb);
        x = X {
            c: x.c + (k1.c + (k2.c + k3.c) * 2.0 + k4.c) * (T_S / 6.0),
            v: x.v + (k1.v + (k2.v + k3.v) * 2.0 + k4.v) * (T_S / 6.0),
            r: x.r + (k1.r + (k2.r + k3.r) * 2.0 + k4.r) * (T_S / 6.0),
        };
        // polar-decomposition step keeps C orthonormal (RK4 on the DCM drifts at O(h^5))
        x.c = x.c * 1.5 - x.c * x.c.transpose() * x.c * 0.5;
        let t = &smp.truth;
        let ea = attitude_error(&t.c_b_e, &x.c).norm();
        let ev = (t.v_e_mps - x.v).norm();
        let er = (t.r_e_m - x.r).norm();
        e_att = e_att.max(ea);
        e_v = e_v.max(ev);
        e_r = e_r.max(er);
        if k + 1 == 22_900 {
            at_cutoff = (ea, ev, er);
        }
    }
    println!(
        "reconstruction from the increments over 540 s: max attitude {e_att:.3e} rad, velocity \
         {e_v:.3e} m/s, position {e_r:.3e} m (at cutoff {:.1e} rad, {:.1e} m/s, {:.1e} m)",
        at_cutoff.0, at_cutoff.1, at_cutoff.2
    );
    // Error budget of the reconstruction (not of the truth):
    // - truncation: the interpolants integrate exactly to the increments over every interval
    //   (Simpson is exact on a cubic), so only the intra-interval shape of ω and f is
    //   approximate: the cubic's derivative error is ≈ T³|ω‴|/12 ≈ 3e-10 rad/s on the roll
    //   ramps (smoothstep: ω‴ = 12 q_c/r³ ≈ 3.4e-3 rad/s⁴) and ≲ T²·[ω″]/24 ≈ 4e-9 rad/s next
    //   to each ramp edge; it reaches the attitude only through non-commutativity,
    //   ≈ |δω|·|ω|·T² ≲ 1e-15 rad per interval. For f the thrust ramps ([f″] ≤ 1.3e3 m/s⁴ →
    //   shape error ≲ 6e-3 m/s² for 0.02 s at ≤ 6 ramp edges, rotated by ≤ ωT ≈ 2e-4 rad) give
    //   < 1e-9 m/s; RK4 at 10 ms on gravity and Coriolis: (nT)⁴ ≈ 1e-22 relative, nil.
    // - roundoff dominates, and it is correlated (a near-constant increment added 54 000 times
    //   to a cumulative sum rounds the same way): worst case N·½ulp — attitude
    //   5.4e4 · ½ulp(2 rad) ≈ 1.2e-11 rad; velocity 5.4e4 · ½ulp(1e4 m/s) ≈ 5e-8 m/s plus
    //   attitude × Δv ≈ 1.2e-11 · 1e4 ≈ 1.2e-7 m/s; position ≈ velocity error × 540 s ≈ 1e-4 m.
    // Bounds ≈ 5–10× those worst cases. (A missing Earth-rate term would show as 4e-2 rad;
    // increments shifted by one truth substep as ω·h ≈ 3e-5 rad and a·h ≈ 0.05 m/s.)
    assert!(e_att < 1e-10, "attitude reconstruction {e_att:e} rad");
    assert!(e_v < 1e-6, "velocity reconstruction {e_v:e} m/s");
    assert!(e_r < 1e-3, "position reconstruction {e_r:e} m");
}

/// The TruthState fields agree with each other: `a_e = C_B^E f^B + g − 2ω×v` (the test's own
/// gravity), `a_e` ≈ the central difference of `v_e`, `f_b` along the nose, times exact.
#[test]
fn truth_fields_are_consistent() {
    let (_, samples) = fly_naro1();
    let w_ie = Vector3::new(0.0, 0.0, W_IE_RADPS);
    let (mut e_model, mut e_fd_excess, mut e_lat) = (0.0f64, 0.0f64, 0.0f64);
    for k in 1..samples.len() - 1 {
        let t = &samples[k].truth;
        assert_eq!(t.t_s, T_LIFTOFF_S + (k + 1) as f64 * T_S);
        let w2 = W_IE_RADPS * W_IE_RADPS;
        let a = t.c_b_e * t.f_b_mps2
            + gravitation_test(&t.r_e_m)
            + Vector3::new(w2 * t.r_e_m.x, w2 * t.r_e_m.y, 0.0)
            - 2.0 * w_ie.cross(&t.v_e_mps);
        e_model = e_model.max((a - t.a_e_mps2).norm());
        let fd = (samples[k + 1].truth.v_e_mps - samples[k - 1].truth.v_e_mps) / (2.0 * T_S);
        // central-difference error T²/6 |a''|; a'' from the second differences of a_e around k
        // (×2: a'' jumps at ramp edges, where the local estimate averages both sides)
        let d2 = |j: usize| {
            (samples[j + 1].truth.a_e_mps2 - samples[j].truth.a_e_mps2 * 2.0
                + samples[j - 1].truth.a_e_mps2)
                .norm()
                / (T_S * T_S)
        };
        let a2 = d2(k)
            .max(if k > 1 { d2(k - 1) } else { 0.0 })
            .max(if k + 2 < samples.len() {
                d2(k + 1)
            } else {
                0.0
            });
        // roundoff of the difference: ulp(|v| ≈ 8 km/s) / 2T ≈ 1e-10 m/s²
        e_fd_excess = e_fd_excess.max((fd - t.a_e_mps2).norm() - 2.0 * T_S * T_S / 6.0 * a2 - 1e-9);
        e_lat = e_lat.max(t.f_b_mps2.x.abs().max(t.f_b_mps2.y.abs()));
    }
    println!("a_e vs own model {e_model:.2e} m/s²; central-difference excess {e_fd_excess:.2e}");
    // two zonal formulas (recursion and identity; explicit polynomials and the chain rule)
    // agree to ~10 ε |g|; a wrong degree-3…6 term would differ by ≥ 1e-7 m/s²
    assert!(e_model < 1e-12, "a_e vs model {e_model:e}");
    assert!(e_fd_excess <= 0.0, "a_e vs d v_e/dt {e_fd_excess:e}");
    assert_eq!(
        e_lat, 0.0,
        "specific force must be along the nose (no drag or lift)"
    );
}

// ---------------------------------------------------------------------------------------------
// (c) Naro-1 timeline and trajectory targets
// ---------------------------------------------------------------------------------------------

/// Ground distance (m) between the sub-vehicle point and the pad, on a sphere of the mean
/// radius 6371.0 km (IUGG); the public "downrange" figures do not say which definition they use.
fn downrange_m(r: &Vector3<f64>, r0: &Vector3<f64>) -> f64 {
    6_371_000.0 * r.normalize().dot(&r0.normalize()).clamp(-1.0, 1.0).acos()
}

#[test]
fn timeline_and_orbit_meet_the_naro1_targets() {
    let (a, samples) = fly_naro1();
    let r0 = pad_liftoff().r_e_m;
    // events: the ALGORITHMS.md timeline
    let ev = a.events();
    let expect = [
        (FlightEventKind::Stage1Cutoff, 229.0),
        (FlightEventKind::Stage1Separation, 232.0),
        (FlightEventKind::KickIgnition, 395.0),
        (FlightEventKind::KickBurnout, 453.0),
        (FlightEventKind::SatelliteSeparation, 540.0),
    ];
    assert_eq!(ev.len(), expect.len());
    for (e, (kind, t)) in ev.iter().zip(expect) {
        assert_eq!(e.kind, kind);
        assert_eq!(e.t_since_liftoff_s, t);
    }
    assert_eq!(a.phase(), FlightPhase::Done);

    // phases in order, switching at the program's times, and thrust only in the burns
    let mut b = naro1();
    let mut seq = vec![(b.phase(), 0.0)];
    let mut thrust_bad = Vec::new();
    for k in 1..=54_000u32 {
        let s = b.step();
        let t = k as f64 * T_S;
        if b.phase() != seq.last().map(|p| p.0).unwrap_or(FlightPhase::Done) {
            seq.push((b.phase(), t));
        }
        let burning = t < 229.0 - 1e-9 || (t > 395.0 + 1e-9 && t < 453.0 - 1e-9);
        if burning != (s.truth.f_b_mps2.norm() > 0.0) {
            thrust_bad.push(t);
        }
    }
    let phases: Vec<FlightPhase> = seq.iter().map(|p| p.0).collect();
    use FlightPhase::*;
    assert_eq!(
        phases,
        [
            VerticalRise,
            RollProgram,
            VerticalRise,
            PitchOver,
            Stage1Burn,
            Coast1,
            KickBurn,
            Coast2,
            Done
        ]
    );
    let times: Vec<f64> = seq.iter().map(|p| p.1).collect();
    for (got, want) in times
        .iter()
        .zip([0.0, 5.0, 15.0, 20.0, 30.0, 229.0, 395.0, 453.0, 540.0])
    {
        assert!(
            (got - want).abs() < 1e-6,
            "phase switch at {got} s, expected {want} s"
        );
    }
    assert!(
        thrust_bad.is_empty(),
        "thrust on/off wrong at {:?}",
        &thrust_bad[..thrust_bad.len().min(5)]
    );

    // trajectory targets (ALGORITHMS.md; tolerances: the brief's ±30 km and ±3°, ±25 % on the
    // "~900 m" vertical rise, ±10 % on downrange whose public definition is unknown)
    let at = |t: f64| &samples[(t / T_S).round() as usize - 1].truth;
    let h = |t: f64| ecef_to_geodetic(&at(t).r_e_m).h_m;
    let h20 = h(20.0);
    let (h229, dr229) = (h(229.0), downrange_m(&at(229.0).r_e_m, &r0));
    let h395 = h(395.0);
    let sep = at(540.0);
    let (ri, vi) = to_inertial(&sep.r_e_m, &sep.v_e_mps, 540.0);
    let el = elements(&ri, &vi);
    let v229 = at(229.0).v_e_mps;
    let g229 = ecef_to_geodetic(&at(229.0).r_e_m);
    let v229_n = c_n_e(g229.lat_rad, g229.lon_rad).transpose() * v229;
    println!("vertical rise: h(20 s) = {h20:.0} m (target ~900 m)");
    println!(
        "stage-1 cutoff 229 s: h {:.1} km (193), downrange {:.1} km (303), v_up {:.0} m/s, \
         v_horiz {:.0} m/s",
        h229 / 1e3,
        dr229 / 1e3,
        -v229_n.z,
        (v229_n.x.powi(2) + v229_n.y.powi(2)).sqrt()
    );
    println!(
        "kick ignition 395 s: h {:.1} km (~303); burnout 453 s: h {:.1} km; separation 540 s: h {:.1} km, downrange {:.0} km",
        h395 / 1e3,
        h(453.0) / 1e3,
        h(540.0) / 1e3,
        downrange_m(&sep.r_e_m, &r0) / 1e3
    );
    println!(
        "orbit at separation (two-body, osculating): a {:.1} km, e {:.5}, i {:.3}°, RAAN {:.3}° \
         (from ECEF x at liftoff), perigee {:.1} km, apogee {:.1} km (target 300 × 1500, 80°)",
        el.a_m / 1e3,
        el.e,
        el.i_rad / DEG,
        el.raan_rad / DEG,
        el.perigee_alt_m / 1e3,
        el.apogee_alt_m / 1e3
    );
    assert!((h20 - 900.0).abs() < 225.0, "h(20 s) = {h20} m");
    assert!((h229 - 193e3).abs() < 30e3, "cutoff altitude {h229} m");
    assert!((dr229 - 303e3).abs() < 30e3, "cutoff downrange {dr229} m");
    assert!((h395 - 303e3).abs() < 30e3, "ignition altitude {h395} m");
    assert!(
        (el.i_rad / DEG - 80.0).abs() < 3.0,
        "inclination {}°",
        el.i_rad / DEG
    );
    // perigee against the mission's 300 km target (ALGORITHMS.md: 300 × 1500 km). The kick
    // burn is near-horizontal (the coast re-orientation holds the nose ~6° below the local
    // horizontal against the residual climb), so the orbit's low point is where the burn
    // happened: the perigee radius lies within the radii the burn spans (ignition to
    // burnout, ±5 km) and, through the timeline's "ignition at ~303 km", the perigee within
    // 10 km of the target
    // (radii, as the perigee altitude is counted from the equatorial radius)
    let (r395, r453) = (at(395.0).r_e_m.norm(), at(453.0).r_e_m.norm());
    let r_perigee = el.a_m * (1.0 - el.e);
    println!(
        "perigee radius {:.1} km; the burn from {:.1} to {:.1} km",
        r_perigee / 1e3,
        r395 / 1e3,
        r453 / 1e3
    );
    assert!(
        (el.perigee_alt_m - 300e3).abs() < 10e3,
        "perigee {} m vs the 300 km target",
        el.perigee_alt_m
    );
    assert!(
        r_perigee > r395.min(r453) - 5e3 && r_perigee < r395.max(r453) + 5e3,
        "perigee radius {r_perigee} m outside the burn's {r395}–{r453} m"
    );
    assert!(
        (el.apogee_alt_m - 1500e3).abs() < 300e3,
        "apogee {} m",
        el.apogee_alt_m
    );
    // cos i = cos L sin Az (ALGORITHMS.md) with the inertial azimuth: Earth rotation adds
    // ~380 m/s east, so the 170° Earth-relative program gives a smaller inertial azimuth
    // than 170° seen from the south — printed for the record, not asserted
    println!(
        "cos L sin(170°) gives i = {:.2}° (Earth-relative azimuth, no Earth rotation)",
        ((34.43 * DEG).cos() * (170.0 * DEG).sin()).acos() / DEG
    );
}

/// Accelerations and body rates stay realistic and continuous.
#[test]
fn accelerations_and_rates_are_realistic_and_continuous() {
    let (a, samples) = fly_naro1();
    let p = a.profile().clone();
    let (mut s1_max, mut k_max, mut k_min_full) = (0.0f64, 0.0f64, f64::INFINITY);
    let (mut w_max, mut wdot_max, mut fdot_max) = (0.0f64, 0.0f64, 0.0f64);
    let w_ie = W_IE_RADPS;
    for k in 1..samples.len() {
        let t = (k + 1) as f64 * T_S;
        let f = samples[k].truth.f_b_mps2.norm();
        if t <= 229.0 {
            s1_max = s1_max.max(f);
        }
        if (395.0..=453.0).contains(&t) {
            k_max = k_max.max(f);
            if t > 395.0 + p.kick.buildup_s && t < 453.0 - p.kick.tailoff_s {
                k_min_full = k_min_full.min(f);
            }
        }
        // rates from the increments (Earth rate ≤ 7.3e-5 rad/s included)
        let w = samples[k].dtheta_b_rad / T_S;
        w_max = w_max.max(w.norm() - w_ie);
        wdot_max = wdot_max
            .max((samples[k].dtheta_b_rad - samples[k - 1].dtheta_b_rad).norm() / (T_S * T_S));
        fdot_max =
            fdot_max.max((samples[k].dv_b_mps - samples[k - 1].dv_b_mps).norm() / (T_S * T_S));
    }
    println!(
        "stage-1 max {:.2} g; kick {:.2}–{:.2} g at full thrust; max body rate {:.3}°/s, \
         max angular accel {:.4} rad/s², max d|f|/dt {:.1} m/s³",
        s1_max / G0_MPS2,
        k_min_full / G0_MPS2,
        k_max / G0_MPS2,
        w_max / DEG,
        wdot_max,
        fdot_max
    );
    assert!(s1_max <= 6.0 * G0_MPS2, "stage-1 acceleration {s1_max}");
    assert!(
        k_max <= 5.0 * G0_MPS2 + 1e-9,
        "kick acceleration max {k_max}"
    );
    assert!(
        k_min_full >= 3.0 * G0_MPS2,
        "kick acceleration min {k_min_full}"
    );
    // attitude programs of launchers run at a few °/s at most
    assert!(w_max < 3.0 * DEG, "body rate {w_max}");
    // no steps in the rate: the largest designed angular acceleration is the roll program's
    // 1.5 q_c / ramp = 1.5 · (10°/5 s) / 5 s ≈ 0.0105 rad/s²; a rate step of even 0.01°/s in one
    // sample would show as 0.017 rad/s² here
    assert!(wdot_max < 0.015, "angular acceleration {wdot_max}");
    // no steps in the thrust: the steepest designed slope is the stage-1 shutdown,
    // 1.5 · 5.6 g / 0.5 s ≈ 165 m/s³ (smoothstep); a step would be ≥ a/T ≈ 5e3 m/s³
    let shutdown = 1.5 * p.stage1.accel_max_mps2 / p.stage1.tailoff_s;
    assert!(
        fdot_max < 1.05 * shutdown,
        "thrust slope {fdot_max} m/s³ vs {shutdown}"
    );
}

/// Liftoff from a swaying pad: the generator starts from the given state (non-zero velocity)
/// and the specific force is continuous in magnitude (thrust = weight at release).
#[test]
fn liftoff_is_continuous_with_the_pad() {
    let mut lo = pad_liftoff();
    // 1 cm, 1 Hz sway north at a velocity maximum: 2π·0.01 m/s
    lo.v_e_mps = c_n_e(site().lat_rad, site().lon_rad) * Vector3::new(0.0628, 0.0, 0.0);
    let mut a = Ascent::new(&Flight::default(), TRUTH_GRAVITY, &site(), T_S, &lo);
    assert_eq!(a.truth().r_e_m, lo.r_e_m);
    assert_eq!(a.truth().v_e_mps, lo.v_e_mps);
    assert_eq!(a.truth().t_s, lo.t_s);
    let s = a.step();
    let g = Field::new(TRUTH_GRAVITY).gravity_e(&lo.r_e_m).norm();
    // the first interval's mean specific force: weight plus the start of the smoothstep
    // build-up, (a0 − g)·(T/1 s)² ≈ 4e-4 m/s² above g
    let f_mean = s.dv_b_mps.norm() / T_S;
    assert!(
        f_mean >= g && f_mean - g < 1e-3,
        "first-interval specific force {f_mean} vs weight {g}"
    );
    // the sway velocity carries on
    let moved = s.truth.r_e_m - lo.r_e_m;
    assert!((moved.dot(&lo.v_e_mps.normalize()) - 0.0628 * T_S).abs() < 1e-5);
    assert_eq!(s.truth.t_s, lo.t_s + T_S);
}

/// Release timing of the whole flight (not an assertion; run with --release --nocapture).
#[test]
fn whole_flight_timing_report() {
    let mut a = naro1();
    let t0 = std::time::Instant::now();
    let mut acc = 0.0;
    for _ in 0..54_000 {
        acc += a.step().dv_b_mps.z;
    }
    let el = t0.elapsed();
    println!(
        "whole 540 s flight, truth at {} Hz: {:.1} ms ({:.0} ns per 10 ms sample; Σdv_z {acc:.1} m/s)",
        a.substeps_per_sample() as f64 / T_S,
        el.as_secs_f64() * 1e3,
        el.as_secs_f64() * 1e9 / 54_000.0
    );
}
