//! The scenario's two configurations that know nothing of the simulated world, extracted
//! from it: the flight software's ([`FlightSoftware`], padnav-flight: what a flight
//! computer knows on the pad) and the run's plan ([`RunPlan`], padnav-plan: what every
//! process of the run shares). The alignment and navigation services are built from these
//! alone; the world keeps the rest — the unit's true errors (`[imu]` biases, scale factors,
//! misalignment, noise), the sway the simulator plays (`[pad.sway]`), the optical error draw
//! and the initial-error test perturbation ([`crate::Scenario::coarse_perturbation_rad`]).

use padnav_flight::{AlignmentConfig, FlightSoftware};
use padnav_plan::RunPlan;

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

    /// The run's plan (see [`RunPlan`]): `[run]` seed, wait, restart_crashed and realtime,
    /// and the `[[faults]]` entries.
    pub fn run_plan(&self) -> RunPlan {
        RunPlan {
            seed: self.run.seed,
            wait: self.run.wait,
            restart_crashed: self.run.restart_crashed,
            realtime: self.run.realtime,
            faults: self.faults.clone(),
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
