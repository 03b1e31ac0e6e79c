//! What the closed-form mechanization tests share: the pad, a navigator started from an
//! exact state with ideal sensors, and the drift of an error series.

// Each test binary compiles this module on its own and uses only part of it.
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};
use padnav_frames::earth::Geodetic;
use padnav_frames::units::DEG;
use padnav_nav::{NavInit, NavParams, Navigator};

/// Sample period (s): the IMU's 100 Hz output (ALGORITHMS.md, IMU and AF converter).
pub const T: f64 = 0.01;

/// The launch pad at sea level: 34.43° N, 127.53° E (ALGORITHMS.md, the Naro-1 site).
pub fn pad() -> Geodetic {
    Geodetic {
        lat_rad: 34.43 * DEG,
        lon_rad: 127.53 * DEG,
        h_m: 0.0,
    }
}

/// The mechanization's parameters at `T`: sensor axes = body axes, no history, coning and
/// sculling compensation on or off.
pub fn params(coning_sculling: bool) -> NavParams {
    NavParams {
        dt_s: T,
        c_s_b: Matrix3::identity(),
        coning_sculling,
        history_depth: 1,
    }
}

/// A navigator started at the exact state (`r_e_m`, `v_e_mps`, `c_b_e`) with zero bias
/// estimates.
pub fn exact_navigator(
    r_e_m: Vector3<f64>,
    v_e_mps: Vector3<f64>,
    c_b_e: Matrix3<f64>,
    coning_sculling: bool,
) -> Navigator {
    let init = NavInit {
        r_e_m,
        v_e_mps,
        c_b_e,
        bias_gyro_b_radps: Vector3::zeros(),
        bias_accel_b_mps2: Vector3::zeros(),
    };
    Navigator::new(&init, &params(coning_sculling))
}

/// An error series without and with the two-sample compensation, one value a step, the
/// first at t = 0.
pub struct Drift {
    pub unc: Vec<f64>,
    pub comp: Vec<f64>,
}

impl Drift {
    /// `run(false)` and `run(true)`.
    pub fn of(run: impl Fn(bool) -> Vec<f64>) -> Drift {
        Drift {
            unc: run(false),
            comp: run(true),
        }
    }

    /// The drift rates (per s) without and with the compensation over whole vibration
    /// periods, 1 s to the end, free of the start-up step.
    pub fn rates(&self) -> (f64, f64) {
        let (k0, k1) = (100, self.unc.len() - 1);
        let span = (k1 - k0) as f64 * T;
        let rate_unc = (self.unc[k1] - self.unc[k0]) / span;
        let rate_comp = (self.comp[k1] - self.comp[k0]) / span;
        (rate_unc, rate_comp)
    }

    /// Both drift rates follow the theory (1 % without the compensation, 5 % with it), and
    /// the compensation removes more than 20× of the error.
    pub fn assert_follows(&self, rate_unc_theory: f64, rate_comp_theory: f64) {
        let (rate_unc, rate_comp) = self.rates();
        assert!(
            ((rate_unc - rate_unc_theory) / rate_unc_theory).abs() < 0.01,
            "uncompensated drift {rate_unc:e} vs theory {rate_unc_theory:e}"
        );
        assert!(
            ((rate_comp - rate_comp_theory) / rate_comp_theory).abs() < 0.05,
            "compensated drift {rate_comp:e} vs theory {rate_comp_theory:e}"
        );
        let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(max_abs(&self.unc) > 20.0 * max_abs(&self.comp));
    }
}
