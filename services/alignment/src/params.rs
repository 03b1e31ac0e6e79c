//! Alignment parameters in SI, converted once from the flight software's configuration
//! ([`FlightSoftware`]: its units are in its key names; from here on everything is rad, s,
//! m/s, m/s²). Nothing of the simulated world reaches the alignment.

use crate::schedule::{AxisModel, Gains, ScheduleDesign};
use nalgebra::{Matrix3, Vector3};
pub use padnav_flight::FilterKind;
use padnav_flight::FlightSoftware;
use padnav_frames::earth::{gravity_n, w_ie_n, Geodetic};
use padnav_frames::units::{ARCSEC, DEG, DEGPH, UG};

/// √h expressed in √s: a random-walk coefficient per √h divided by this is per √s.
const SQRT_S_PER_SQRT_H: f64 = 60.0;

/// Kalman-filter baseline tuning (1σ values, SI), from `[alignment.kf]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KfParams {
    /// Initial attitude uncertainty per axis (rad).
    pub init_attitude_rad: f64,
    /// Initial gyro bias uncertainty per axis (rad/s).
    pub init_gyro_bias_radps: f64,
    /// Initial accelerometer bias uncertainty per axis (m/s²).
    pub init_accel_bias_mps2: f64,
    /// Reference tilt measurement noise per sample (rad).
    pub meas_tilt_rad: f64,
    /// Reference azimuth measurement noise per sample (rad).
    pub meas_yaw_rad: f64,
    /// Vertical velocity (zero-velocity) measurement noise per sample (m/s).
    pub meas_vz_mps: f64,
    /// Attitude process noise: angle random walk (rad/√s).
    pub q_arw_rad_per_rts: f64,
    /// Vertical velocity process noise: velocity random walk (m/s/√s).
    pub q_vrw_mps_per_rts: f64,
    /// Samples over which one reference tilt is independent of the previous one (the tilt
    /// window length): the sliding window shares all but one sample with its predecessor,
    /// so the filter weights each sample's tilt as `meas_tilt² · N` — the information of one
    /// independent measurement per window.
    pub tilt_correlation_samples: u64,
    /// Likewise for the azimuth: one independent optical measurement per optical interval.
    pub yaw_correlation_samples: u64,
}

/// The IMU's datasheet (1σ, SI, per S axis): what the flight software knows of its sensor
/// errors — the a-priori uncertainties of the estimators and their handoff covariances. Read
/// from `[datasheet]`, never from the simulated unit's `[imu]` errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSigmas {
    /// Turn-on gyro bias 1σ per S axis (rad/s).
    pub gyro_bias_s_radps: Vector3<f64>,
    /// Turn-on accelerometer bias 1σ per S axis (m/s²).
    pub accel_bias_s_mps2: Vector3<f64>,
    /// Angle random walk (rad/√s).
    pub arw_rad_per_rts: f64,
    /// Velocity random walk (m/s/√s).
    pub vrw_mps_per_rts: f64,
}

impl ImuSigmas {
    /// Covariance of a per-S-axis independent 1σ vector resolved in B: `C_S^B diag(σ²) C_S^Bᵀ`.
    pub fn cov_b(c_s_b: &Matrix3<f64>, sigma_s: &Vector3<f64>) -> Matrix3<f64> {
        c_s_b * Matrix3::from_diagonal(&sigma_s.component_mul(sigma_s)) * c_s_b.transpose()
    }
}

/// Everything the alignment needs, in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignParams {
    /// Nominal sample interval T (s).
    pub dt_s: f64,
    /// Coarse alignment length (sample intervals).
    pub coarse_samples: u64,
    /// Attitude loop gains K1 (1/s), K2 (1/s²).
    pub k1: f64,
    pub k2: f64,
    /// Vertical channel gains K1v (1/s), K2v (1/s²); default to K1, K2.
    pub k1v: f64,
    pub k2v: f64,
    /// Time constant of the first-order LPF on the error vector (s); 0 = no filter.
    pub lpf_tau_s: f64,
    /// Sliding tilt window (sample intervals).
    pub tilt_window_samples: u64,
    /// Mounting `C_S^B`.
    pub c_s_b: Matrix3<f64>,
    /// Pad survey position (WGS-84 geodetic).
    pub lat_rad: f64,
    pub lon_rad: f64,
    pub h_m: f64,
    /// Local gravity in N at the pad (m/s²), from the shared WGS-84 J2 model. Its small north
    /// component (the model's deflection from the ellipsoid normal, ≈ 0.45″ at Naro) is
    /// taken into account by the reference attitude.
    pub g_n_mps2: Vector3<f64>,
    /// Earth rate in N (rad/s).
    pub w_ie_n_radps: Vector3<f64>,
    /// Fine alignment filter.
    pub filter: FilterKind,
    /// Gyro-bias integrator of the PI loop on (PI only: the KF always estimates the bias).
    pub bias_integrator: bool,
    /// Earth-rate removal in the attitude update on (PI and KF mechanization).
    pub earth_rate_compensation: bool,
    /// Kalman filter tuning.
    pub kf: KfParams,
    /// Gyro and accelerometer pulse weights (rad, m/s): informational, for predictions.
    pub gyro_quantum_rad: f64,
    pub accel_quantum_mps: f64,
    /// 1σ of the optical azimuth (rad), informational (quality figures).
    pub optical_sigma_rad: f64,
    /// The IMU datasheet's 1σ figures.
    pub datasheet: ImuSigmas,
}

impl AlignParams {
    /// Convert a (validated) flight configuration to SI alignment parameters.
    pub fn from_flight(s: &FlightSoftware) -> AlignParams {
        let a = &s.alignment;
        let m = &s.mounting;
        let site = Geodetic {
            lat_rad: s.site.lat_deg * DEG,
            lon_rad: s.site.lon_deg * DEG,
            h_m: s.site.height_m,
        };
        let k = &a.kf;
        AlignParams {
            dt_s: s.dt_s(),
            coarse_samples: s.coarse_samples().max(1),
            k1: a.k1,
            k2: a.k2,
            k1v: a.k1v.unwrap_or(a.k1),
            k2v: a.k2v.unwrap_or(a.k2),
            lpf_tau_s: a.lpf_tau_s,
            tilt_window_samples: ((a.tilt_window_s * s.imu_rate_hz).round() as u64).max(1),
            c_s_b: Matrix3::new(
                m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
            ),
            lat_rad: site.lat_rad,
            lon_rad: site.lon_rad,
            h_m: site.h_m,
            g_n_mps2: gravity_n(&site),
            w_ie_n_radps: w_ie_n(site.lat_rad),
            filter: a.filter,
            bias_integrator: a.bias_integrator,
            earth_rate_compensation: a.earth_rate_compensation,
            kf: KfParams {
                init_attitude_rad: k.init_attitude_arcsec * ARCSEC,
                init_gyro_bias_radps: k.init_gyro_bias_degph * DEGPH,
                init_accel_bias_mps2: k.init_accel_bias_ug * UG,
                meas_tilt_rad: k.meas_tilt_arcsec * ARCSEC,
                meas_yaw_rad: k.meas_yaw_arcsec * ARCSEC,
                meas_vz_mps: k.meas_vz_mps,
                q_arw_rad_per_rts: k.q_arw_deg_per_rthr * DEG / SQRT_S_PER_SQRT_H,
                q_vrw_mps_per_rts: k.q_vrw_mps_per_rthr / SQRT_S_PER_SQRT_H,
                tilt_correlation_samples: ((a.tilt_window_s * s.imu_rate_hz).round() as u64).max(1),
                yaw_correlation_samples: ((s.imu_rate_hz / s.optical_rate_hz).round() as u64)
                    .max(1),
            },
            gyro_quantum_rad: s.gyro_quantum_arcsec * ARCSEC,
            accel_quantum_mps: s.accel_quantum_mps,
            optical_sigma_rad: s.optical_sigma_arcsec * ARCSEC,
            datasheet: {
                let d = &s.datasheet;
                ImuSigmas {
                    gyro_bias_s_radps: Vector3::from(d.gyro_bias_sigma_degph) * DEGPH,
                    accel_bias_s_mps2: Vector3::from(d.accel_bias_sigma_ug) * UG,
                    arw_rad_per_rts: d.gyro_arw_deg_per_rthr * DEG / SQRT_S_PER_SQRT_H,
                    vrw_mps_per_rts: d.accel_vrw_mps_per_rthr / SQRT_S_PER_SQRT_H,
                }
            },
        }
    }

    /// What the scheduled PI's gains are designed from ([`crate::schedule`]): the Kalman
    /// baseline's error model (`[alignment.kf]`: the attitude prior at fine start, the
    /// reference tilt's noise with its correlation, the zero-velocity measurement's noise),
    /// the datasheet's bias 1σ's and random walks, the paper's gains and τ. One attitude
    /// schedule serves the three axes: the largest gyro-bias 1σ of the three (on the pad,
    /// B = N, the N axes carry the S axes' biases through the mounting).
    pub fn schedule_design(&self) -> ScheduleDesign {
        let d = &self.datasheet;
        let bg_b = ImuSigmas::cov_b(&self.c_s_b, &d.gyro_bias_s_radps);
        let ba_b = ImuSigmas::cov_b(&self.c_s_b, &d.accel_bias_s_mps2);
        let k = &self.kf;
        ScheduleDesign {
            end: Gains {
                k1: self.k1,
                k2: self.k2,
                k1v: self.k1v,
                k2v: self.k2v,
            },
            lpf_tau_s: self.lpf_tau_s,
            dt_s: self.dt_s,
            attitude: AxisModel {
                prior_state: k.init_attitude_rad,
                prior_bias: bg_b.diagonal().max().sqrt(),
                meas_var: k.meas_tilt_rad.powi(2) * k.tilt_correlation_samples as f64,
                q_state: d.arw_rad_per_rts.powi(2),
            },
            vertical: AxisModel {
                prior_state: k.meas_vz_mps,
                // the down axis of B on the pad
                prior_bias: ba_b[(2, 2)].sqrt(),
                meas_var: k.meas_vz_mps.powi(2),
                q_state: d.vrw_mps_per_rts.powi(2),
            },
        }
    }

    /// Magnitude of local gravity (m/s²).
    pub fn g_mps2(&self) -> f64 {
        self.g_n_mps2.norm()
    }

    /// `C_B^S` (the transpose of the mounting).
    pub fn c_b_s(&self) -> Matrix3<f64> {
        self.c_s_b.transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scenario_converts_to_si() {
        let p = AlignParams::from_flight(&padnav_config::Scenario::default().flight_software());
        assert!((p.dt_s - 0.01).abs() < 1e-15);
        assert_eq!(p.coarse_samples, 3000);
        assert_eq!(p.tilt_window_samples, 100);
        assert_eq!((p.k1v, p.k2v), (p.k1, p.k2));
        // Local gravity at 34.43° N near 9.797 m/s² (ALGORITHMS.md "local g is 9.797").
        assert!((p.g_mps2() - 9.797).abs() < 5e-4, "{}", p.g_mps2());
        // x_S = -z_B: C_S^B maps x_S to -z_B.
        assert_eq!(p.c_s_b * Vector3::x(), -Vector3::z());
    }
}
