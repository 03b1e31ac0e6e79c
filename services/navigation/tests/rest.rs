//! (a) A point at rest on the rotating Earth at 34.43° N stays at rest.
//!
//! Exact increments, derived here: at rest B is fixed in E, so the body turns with the
//! Earth, `ω_ib^B = C_E^B ω_ie^E` (constant), and the accelerometers sense the reaction to
//! gravity (J2 + centrifugal), `f^B = −C_E^B g^E(r)` (constant). Over one interval T:
//! `Δθ^B = C_E^B ω_ie^E T`, `Δv^B = −C_E^B g^E T`, both exact (constant integrands).
//! The mechanization treats them exactly too (Δθ ∥ C_E^B ω_ie, so the Earth-frame rotation
//! cancels the body rotation; the rotation compensation ½Δθ×Δv cancels the half-interval
//! Earth-rotation correction; the coning and sculling cross terms vanish for constant
//! increments), so what remains is rounding: the bounds are the (1 mm, 1e-5 m/s,
//! 0.01″ over the 540 s flight), far above rounding (~1e-9 m per step at 6.4e6 m).

use nalgebra::{Matrix3, Vector3};
use padnav_frames::earth::{c_n_e, geodetic_to_ecef, gravity_e, w_ie_e};
use padnav_frames::rot::{attitude_error, dcm_from_euler321};
use padnav_frames::units::{ARCSEC, DEG, DEGPH, UG};
use padnav_nav::{NavInit, Navigator};

mod common;
use common::{pad, params, T};

/// 540 s flight at 100 Hz (ALGORITHMS.md timeline).
const STEPS: u32 = 54_000;

fn run(
    c_b_n: Matrix3<f64>,
    bias_gyro_b: Vector3<f64>,
    bias_accel_b: Vector3<f64>,
    coning: bool,
) -> (f64, f64, f64, f64) {
    let pad = pad();
    let r0 = geodetic_to_ecef(&pad);
    let c_b_e = c_n_e(pad.lat_rad, pad.lon_rad) * c_b_n;
    let c_e_b = c_b_e.transpose();
    // the sensor output includes the biases the navigator is told about
    let dtheta_b = c_e_b * w_ie_e() * T + bias_gyro_b * T;
    let dv_b = -(c_e_b * gravity_e(&r0)) * T + bias_accel_b * T;

    let p = params(coning);
    let init = NavInit::from_geodetic(
        pad.lat_rad,
        pad.lon_rad,
        pad.h_m,
        &Vector3::zeros(),
        &c_b_n,
        &bias_gyro_b,
        &bias_accel_b,
    );
    let mut nav = Navigator::new(&init, &p);
    let (mut max_r, mut max_v, mut max_att, mut max_h) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..STEPS {
        nav.step(&dtheta_b, &dv_b, 1);
        let s = nav.solution();
        max_r = max_r.max((s.r_e_m - r0).norm());
        max_v = max_v.max(s.v_e_mps.norm());
        max_att = max_att.max(attitude_error(&c_b_e, &s.c_b_e).norm());
        max_h = max_h.max(s.geodetic.h_m.abs());
    }
    let s = nav.solution();
    assert!((s.t_s - 540.0).abs() < 1e-9);
    // geodetic and local-level outputs at the pad
    assert!((s.geodetic.lat_rad - pad.lat_rad).abs() < 1e-12);
    assert!((s.geodetic.lon_rad - pad.lon_rad).abs() < 1e-12);
    assert!(attitude_error(&c_b_n, &s.c_b_n).norm() < 0.01 * ARCSEC);
    assert!(s.v_ned_mps.norm() < 1e-5);
    (max_r, max_v, max_att / ARCSEC, max_h)
}

#[test]
fn rest_on_the_rotating_earth_for_540_s() {
    let cases = [
        // the vehicle on the pad: B = N
        (
            "pad attitude, no bias",
            Matrix3::identity(),
            Vector3::zeros(),
            Vector3::zeros(),
        ),
        // an arbitrary attitude with the paper's bias magnitudes (compensated exactly)
        (
            "tilted, biased",
            dcm_from_euler321(10.0 * DEG, -20.0 * DEG, 170.0 * DEG),
            Vector3::new(0.2, -0.4, 0.5) * DEGPH,
            Vector3::new(50.0, 50.0, 40.0) * UG,
        ),
    ];
    for (name, c_b_n, bg, ba) in cases {
        for coning in [true, false] {
            let (r, v, att, h) = run(c_b_n, bg, ba, coning);
            println!(
                "{name}, coning/sculling {coning}: max |dr| {r:.3e} m, max |v| {v:.3e} m/s, max att {att:.3e} arcsec, max |h| {h:.3e} m"
            );
            assert!(r < 1e-3, "{name}: position {r} m");
            assert!(v < 1e-5, "{name}: velocity {v} m/s");
            assert!(att < 0.01, "{name}: attitude {att} arcsec");
            assert!(h < 1e-3, "{name}: height {h} m");
        }
    }
}
