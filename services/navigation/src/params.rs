//! Configuration of the navigation ([`NavParams`]), its initial state ([`NavInit`]) and the
//! named limits of the service.

use nalgebra::{Matrix3, Vector3};
use padnav_flight::FlightSoftware;
use padnav_frames::earth::{c_n_e, geodetic_to_ecef, Geodetic};
use padnav_messages::AlignHandoff;

/// Default depth of the pre-handoff IMU ring (samples): 10 s at 100 Hz. The handoff is
/// published at liftoff, one sample after its own IMU sample; 10 s covers any plausible
/// delay of the alignment process (restart included) at 80 kB of memory.
pub const DEFAULT_HISTORY_DEPTH: usize = 1000;

/// Plausibility limit on the mean body rate over one increment (rad/s): 400 °/s, the full
/// range of a launch-vehicle-class strapdown gyro; a larger increment is a corrupted count.
pub const MAX_BODY_RATE_RADPS: f64 = 400.0 * std::f64::consts::PI / 180.0;

/// Plausibility limit on the mean specific force over one increment (m/s²): 50 g (standard
/// gravity 9.80665 m/s², CGPM 1901), the range of a launch-vehicle accelerometer.
pub const MAX_SPECIFIC_FORCE_MPS2: f64 = 50.0 * padnav_frames::units::G0_MPS2;

/// After this many consecutive implausible samples the decoder re-references at the latest
/// sample (the jump is then a step in the counts, not a spike; the increment is lost and the
/// service flags DEGRADED). 10 samples = 0.1 s, longer than any single-message fault.
pub const MAX_CONSECUTIVE_IMPLAUSIBLE: u32 = 10;

/// Tolerance on `‖CᵀC − I‖` of the handoff attitude: the alignment re-orthonormalizes every
/// sample (≈ 1e-15); 1e-9 rejects garbage while accepting any honest rounding.
pub const HANDOFF_ORTHONORMALITY_TOL: f64 = 1e-9;

/// Navigation parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavParams {
    /// Nominal IMU sample interval T (s).
    pub dt_s: f64,
    /// IMU mounting `C_S^B` (S → B).
    pub c_s_b: Matrix3<f64>,
    /// Two-sample coning and sculling cross terms (Savage). The first-order rotation
    /// compensation `½ Δθ × Δv` is part of the velocity transform and always applied.
    pub coning_sculling: bool,
    /// Capacity of the pre-handoff IMU ring (samples).
    pub history_depth: usize,
}

impl NavParams {
    /// From the flight software's configuration: the IMU rate and mounting,
    /// `navigation.coning_sculling`, `navigation.history_depth` (default
    /// [`DEFAULT_HISTORY_DEPTH`]).
    pub fn from_flight(s: &FlightSoftware) -> NavParams {
        let m = &s.mounting;
        NavParams {
            dt_s: s.dt_s(),
            c_s_b: Matrix3::new(
                m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
            ),
            coning_sculling: s.navigation.coning_sculling,
            history_depth: s.navigation.history_depth as usize,
        }
    }
}

/// Initial state of the mechanization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavInit {
    /// Position in ECEF (m).
    pub r_e_m: Vector3<f64>,
    /// Earth-relative velocity in ECEF (m/s).
    pub v_e_mps: Vector3<f64>,
    /// Attitude `C_B^E`.
    pub c_b_e: Matrix3<f64>,
    /// Gyro bias in B (rad/s), subtracted from every increment.
    pub bias_gyro_b_radps: Vector3<f64>,
    /// Accelerometer bias in B (m/s²), subtracted from every increment.
    pub bias_accel_b_mps2: Vector3<f64>,
}

impl NavInit {
    /// From a geodetic position, NED velocity and `C_B^N` at that position.
    pub fn from_geodetic(
        lat_rad: f64,
        lon_rad: f64,
        h_m: f64,
        v_ned_mps: &Vector3<f64>,
        c_b_n: &Matrix3<f64>,
        bias_gyro_b_radps: &Vector3<f64>,
        bias_accel_b_mps2: &Vector3<f64>,
    ) -> NavInit {
        let c_ne = c_n_e(lat_rad, lon_rad);
        NavInit {
            r_e_m: geodetic_to_ecef(&Geodetic {
                lat_rad,
                lon_rad,
                h_m,
            }),
            v_e_mps: c_ne * v_ned_mps,
            c_b_e: c_ne * c_b_n,
            bias_gyro_b_radps: *bias_gyro_b_radps,
            bias_accel_b_mps2: *bias_accel_b_mps2,
        }
    }

    /// From the alignment handoff: the pad survey position, zero Earth-relative velocity,
    /// `C_B^E = C_N^E(pad) · Ĉ_B^N`, the gyro bias in B and the accelerometer bias in B
    /// (`bias_accel_b_mps2`: the vertical estimate projected on B, horizontal parts 0).
    /// Validation of the contents is the caller's (see `NavigationService::on_handoff`).
    pub fn from_handoff(h: &AlignHandoff) -> NavInit {
        NavInit::from_geodetic(
            h.lat_rad,
            h.lon_rad,
            h.h_m,
            &Vector3::zeros(),
            &mat_from_rows(&h.c_b_n),
            &Vector3::from(h.bias_gyro_b_radps),
            &Vector3::from(h.bias_accel_b_mps2),
        )
    }
}

/// Row-major `[[f64; 3]; 3]` → matrix.
#[inline]
pub fn mat_from_rows(m: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::new(
        m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
    )
}

/// Matrix → row-major `[[f64; 3]; 3]`.
#[inline]
pub fn rows_from_mat(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}
