//! padnav-flight — the flight software's configuration: what a flight computer knows on the
//! pad — the surveyed site, the IMU's datasheet (pulse weights, noise densities, bias
//! stability, ranges), the theodolite's accuracy, the gains, the countdown plan and the
//! pad-motion envelope an engineer writes down. Nothing of the simulated world is in this
//! crate: not the unit's true errors (`[imu]` biases, scale factors, misalignment, noise), not
//! the sway the simulator plays (`[pad.sway]`), not the truth's physics, not the optical
//! error draw, not the initial-error test perturbation — those are padnav-config's
//! `Scenario`, which composes these types into its TOML sections and extracts a
//! [`FlightSoftware`] from itself (`Scenario::flight_software`).
//!
//! The alignment and navigation crates depend on this crate and never on padnav-config: the
//! crate graph is the boundary (`cargo tree -p padnav-align -e normal`), checked by their
//! `tests/boundary.rs`.

use serde::{Deserialize, Serialize};

/// The simulated unit's true errors must lie within this many datasheet σ (P(|N(0,1)| > 6)
/// = 2e-9: a unit beyond is out of its specification); the flight software's detectors take
/// the same multiple of the datasheet as their bounds (padnav-align `stuck`).
pub const DATASHEET_SIGMAS: f64 = 6.0;

/// Multiple of the flight software's a-priori attitude 1σ (`[alignment.kf]
/// init_attitude_arcsec`) the simulated coarse-result perturbation (`[alignment]
/// initial_error_arcsec`) may reach, and the bound the stuck-gyro budget takes for the
/// attitude error: 6σ (a `[montecarlo]` draw about the paper's 25/50/40″ with 1σ of the same
/// size stays inside 600″ but for a 2e-9 tail; at 600″ the PI loop's bias transient,
/// ≈ 0.46 ω_n x0 = 8.7″/s at its peak, has decayed to 0.17″/s when the stuck monitor starts
/// using the bias estimate, `8/K1` = 182 s into fine alignment).
pub const PRIOR_SIGMAS: f64 = 6.0;

/// `[site]`: pad survey position (WGS-84).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Site {
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub height_m: f64,
}
impl Default for Site {
    fn default() -> Self {
        // Naro Space Center, Goheung (ALGORITHMS.md)
        Site {
            lat_deg: 34.43,
            lon_deg: 127.53,
            height_m: 0.0,
        }
    }
}

/// `[datasheet]`: what the flight software knows of its IMU — the manufacturer's 1σ
/// figures and ranges, not this unit's true errors (those are `[imu]`, the simulated
/// world). Estimators take their a-priori uncertainties and detectors their thresholds from
/// here. Per S axis where the figure is per axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Datasheet {
    /// 1σ turn-on gyro bias per S axis (deg/h).
    pub gyro_bias_sigma_degph: [f64; 3],
    /// 1σ turn-on accelerometer bias per S axis (µg).
    pub accel_bias_sigma_ug: [f64; 3],
    /// Gyro angle random walk (deg/√h).
    pub gyro_arw_deg_per_rthr: f64,
    /// Accelerometer velocity random walk (m/s/√h).
    pub accel_vrw_mps_per_rthr: f64,
    /// 1σ gyro scale-factor error (ppm).
    pub gyro_scale_factor_sigma_ppm: f64,
    /// 1σ accelerometer scale-factor error (ppm).
    pub accel_scale_factor_sigma_ppm: f64,
    /// 1σ misalignment of the sensor triad per axis (arcsec).
    pub misalignment_sigma_arcsec: f64,
    /// Gyro input range (deg/s).
    pub max_rate_dps: f64,
    /// Accelerometer input range (m/s²).
    pub max_accel_mps2: f64,
}
impl Default for Datasheet {
    fn default() -> Self {
        // The paper's error magnitudes taken as the 1σ figures (the `[montecarlo]` campaign
        // draws with the same σ's, so its population is the datasheet's); noise, scale
        // factor and misalignment as the default `[imu]` (none); ranges: the flight
        // plausibility limits, 400 deg/s and 50 g (a launcher's IMU ranges).
        Datasheet {
            gyro_bias_sigma_degph: [0.2, 0.4, 0.5],
            accel_bias_sigma_ug: [50.0, 50.0, 40.0],
            gyro_arw_deg_per_rthr: 0.0,
            accel_vrw_mps_per_rthr: 0.0,
            gyro_scale_factor_sigma_ppm: 0.0,
            accel_scale_factor_sigma_ppm: 0.0,
            misalignment_sigma_arcsec: 0.0,
            max_rate_dps: 400.0,
            max_accel_mps2: 50.0 * 9.806_65,
        }
    }
}

/// Fine alignment filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FilterKind {
    Pi,
    /// The PI loop with its gains scheduled from wide to the paper's (`padnav_align::schedule`).
    #[serde(rename = "pi-scheduled")]
    PiScheduled,
    Kf,
}

/// `[alignment.kf]`: Kalman filter baseline tuning (1σ values).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KalmanTuning {
    /// Initial attitude uncertainty per axis (arcsec).
    pub init_attitude_arcsec: f64,
    /// Initial gyro bias uncertainty (deg/h).
    pub init_gyro_bias_degph: f64,
    /// Initial accel bias uncertainty (µg).
    pub init_accel_bias_ug: f64,
    /// Reference tilt measurement noise (arcsec).
    pub meas_tilt_arcsec: f64,
    /// Reference azimuth measurement noise (arcsec).
    pub meas_yaw_arcsec: f64,
    /// Vertical velocity measurement noise (m/s).
    pub meas_vz_mps: f64,
    /// Process noise: angle random walk (deg/√h) and velocity random walk (m/s/√h) floors.
    pub q_arw_deg_per_rthr: f64,
    pub q_vrw_mps_per_rthr: f64,
}
impl Default for KalmanTuning {
    fn default() -> Self {
        KalmanTuning {
            init_attitude_arcsec: 100.0,
            init_gyro_bias_degph: 1.0,
            init_accel_bias_ug: 100.0,
            meas_tilt_arcsec: 10.0,
            meas_yaw_arcsec: 2.0,
            meas_vz_mps: 0.002,
            q_arw_deg_per_rthr: 0.002,
            q_vrw_mps_per_rthr: 0.001,
        }
    }
}

/// `[navigation]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Navigation {
    /// Two-sample coning and sculling compensation.
    pub coning_sculling: bool,
    /// IMU samples navigation keeps before the handoff arrives (and to catch up after a
    /// restart): 1000 = 10 s at 100 Hz.
    pub history_depth: u32,
}
impl Default for Navigation {
    fn default() -> Self {
        Navigation {
            coning_sculling: true,
            history_depth: 1000,
        }
    }
}

/// `[pad.envelope]`: the pad motion the flight software is designed for, as an engineer
/// writes it down (from the structure's analysis or a previous campaign): the vehicle's
/// largest rocking angle on the pad and the band of its sway frequency. The stuck-gyro
/// detector's budget covers exactly this envelope; the simulated sway (`[pad.sway]`) must
/// lie inside it (`Scenario::validate`), else the detector's false-alarm bound says nothing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PadEnvelope {
    /// Largest rocking-angle amplitude of the vehicle about a horizontal axis (arcsec); 0 =
    /// the vehicle does not rock (it stands still or sways in translation).
    pub rocking_amplitude_arcsec: f64,
    /// Lowest and highest sway frequency (Hz).
    pub sway_frequency_min_hz: f64,
    pub sway_frequency_max_hz: f64,
}
impl Default for PadEnvelope {
    fn default() -> Self {
        // No rocking; the paper's 1 Hz wind sway (Song et al. 2010: 1 cm at 1 Hz).
        PadEnvelope {
            rocking_amplitude_arcsec: 0.0,
            sway_frequency_min_hz: 1.0,
            sway_frequency_max_hz: 1.0,
        }
    }
}

/// The alignment's configuration: gains, filter, windows (`[alignment]` without the
/// simulated world's `initial_error_arcsec`).
#[derive(Debug, Clone, PartialEq)]
pub struct AlignmentConfig {
    pub filter: FilterKind,
    pub lpf_tau_s: f64,
    pub k1: f64,
    pub k2: f64,
    pub k1v: Option<f64>,
    pub k2v: Option<f64>,
    pub tilt_window_s: f64,
    pub bias_integrator: bool,
    pub earth_rate_compensation: bool,
    pub kf: KalmanTuning,
}

/// Everything the flight software (alignment, navigation) is configured with.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightSoftware {
    /// IMU output rate (Hz), datasheet.
    pub imu_rate_hz: f64,
    /// Mounting `C_S^B`, row by row (the vehicle's drawing).
    pub mounting: [[f64; 3]; 3],
    /// Gyro and accelerometer pulse weights (arcsec, m/s), datasheet; 0 = the converter
    /// outputs ideal counts.
    pub gyro_quantum_arcsec: f64,
    pub accel_quantum_mps: f64,
    /// The IMU's datasheet: 1σ error figures and ranges.
    pub datasheet: Datasheet,
    /// Surveyed pad position.
    pub site: Site,
    /// The theodolite's 1σ (arcsec) and its measurement rate (Hz).
    pub optical_sigma_arcsec: f64,
    pub optical_rate_hz: f64,
    /// The countdown plan: coarse alignment length, liftoff and flight length (s).
    pub coarse_duration_s: f64,
    pub pad_duration_s: f64,
    pub flight_duration_s: f64,
    /// The expected pad motion.
    pub envelope: PadEnvelope,
    pub alignment: AlignmentConfig,
    pub navigation: Navigation,
}

impl FlightSoftware {
    /// Sample interval T (s).
    pub fn dt_s(&self) -> f64 {
        1.0 / self.imu_rate_hz
    }
    /// Pad samples (liftoff at this sample index).
    pub fn pad_samples(&self) -> u64 {
        (self.pad_duration_s * self.imu_rate_hz).round() as u64
    }
    /// Coarse-alignment samples.
    pub fn coarse_samples(&self) -> u64 {
        (self.coarse_duration_s * self.imu_rate_hz).round() as u64
    }
    /// Flight samples.
    pub fn flight_samples(&self) -> u64 {
        (self.flight_duration_s * self.imu_rate_hz).round() as u64
    }
}
