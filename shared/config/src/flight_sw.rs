//! The flight software's configuration: what a flight computer knows on the pad — the
//! surveyed site, the IMU's datasheet (pulse weights, noise densities, bias stability,
//! ranges), the theodolite's accuracy, the gains, the countdown plan and the pad-motion
//! envelope an engineer writes down. Nothing of the simulated world is here: not the unit's
//! true errors (`[imu]` biases, scale factors, misalignment, noise), not the sway the
//! simulator plays (`[pad.sway]`), not the optical error draw, not the initial-error test
//! perturbation. The alignment and navigation services are built from a [`FlightSoftware`]
//! alone ([`crate::Scenario::flight_software`] extracts it).

use crate::{Datasheet, FilterKind, KalmanTuning, Navigation, Site};
use serde::{Deserialize, Serialize};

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

impl crate::Scenario {
    /// The flight software's part of the scenario (see [`FlightSoftware`]).
    pub fn flight_software(&self) -> FlightSoftware {
        let a = &self.alignment;
        FlightSoftware {
            imu_rate_hz: self.imu.rate_hz,
            mounting: self.imu.mounting,
            gyro_quantum_arcsec: self.imu.gyro_quantum_arcsec,
            accel_quantum_mps: self.imu.accel_quantum_mps,
            datasheet: self.datasheet.clone(),
            site: self.site.clone(),
            optical_sigma_arcsec: self.optical.azimuth_sigma_arcsec,
            optical_rate_hz: self.optical.rate_hz,
            coarse_duration_s: self.run.coarse_duration_s,
            pad_duration_s: self.run.pad_duration_s,
            flight_duration_s: self.run.flight_duration_s,
            envelope: self.pad.envelope.clone(),
            alignment: AlignmentConfig {
                filter: a.filter,
                lpf_tau_s: a.lpf_tau_s,
                k1: a.k1,
                k2: a.k2,
                k1v: a.k1v,
                k2v: a.k2v,
                tilt_window_s: a.tilt_window_s,
                bias_integrator: a.bias_integrator,
                earth_rate_compensation: a.earth_rate_compensation,
                kf: a.kf.clone(),
            },
            navigation: self.navigation.clone(),
        }
    }

    /// The simulated world's test perturbation of the coarse alignment result: roll, pitch,
    /// yaw added to what coarse alignment hands fine alignment (rad), from `[alignment]
    /// initial_error_arcsec` (the paper's simulation case). Not flight configuration: the
    /// simulated chain applies it through the alignment's named test hook.
    pub fn coarse_perturbation_rad(&self) -> [f64; 3] {
        let arcsec = core::f64::consts::PI / (180.0 * 3600.0);
        self.alignment.initial_error_arcsec.map(|e| e * arcsec)
    }
}
