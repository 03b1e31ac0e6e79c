//! Scenario configuration (INTERFACES.md "Scenario file").
//!
//! Every key has a default, so an empty file is the paper's sway-north pad case followed by
//! the Naro-1-like flight. Unknown keys are errors naming the key; every numeric value is
//! checked against a named range by [`Scenario::validate`]. Units are in the key names;
//! the conversion to SI happens once, in the services' constructors.
//!
//! A [`Scenario`] is the simulated world (the unit's true errors, the sway, the truth's
//! physics, the optical error draw, the coarse-result test perturbation) composed with two
//! configurations that know nothing of it, each in a crate of its own: the flight software's
//! (padnav-flight: datasheet, surveyed site, gains, envelope; [`Scenario::flight_software`])
//! and the run's plan every process shares (padnav-plan: wait strategy, restarts, real-time
//! settings, faults; [`Scenario::run_plan`]). Their types are re-exported here, so a
//! scenario's reader names them all from this crate; the alignment and navigation crates
//! depend on those two crates alone, never on this one.

use serde::{Deserialize, Serialize};
use std::path::Path;

pub mod flight_sw;
pub mod gps;
pub mod ground;
mod montecarlo;
pub mod source;
pub use gps::Gps;
pub use ground::{Time, Uplink};
pub use montecarlo::{MonteCarlo, Spread};
pub use padnav_flight::{
    AlignmentConfig, Datasheet, FilterKind, FlightSoftware, KalmanTuning, Navigation, PadEnvelope,
    Site, DATASHEET_SIGMAS, PRIOR_SIGMAS,
};
use padnav_plan::check_range as range;
pub use padnav_plan::{
    faults, realtime, topic_list, CampaignCase, ConfigError, Fault, FaultKind, FaultParam,
    FaultSpec, FaultTarget, Realtime, RunPlan, SchedPolicy, WaitStrategy,
};
pub use source::{Sensor, SourceKind};

/// Largest scenario file read: 1 MiB (the shipped ones are under 4 kB; a thousand
/// `[[faults]]` entries fit).
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// Largest sway acceleration amplitude `(2πf)²·A` of the simulated pad (m/s²): 0.5 g. A
/// vehicle standing on the pad reads gravity's 1 g reaction; a sway beyond 0.5 g would take
/// the specific force under the alignment's pad floor (padnav-align
/// `PAD_MIN_SPECIFIC_FORCE_MPS2`, 0.5 g) — the vehicle would be falling, not swaying. The
/// paper's 1 cm at 1 Hz is 0.39 m/s²; 1 m at 25 Hz would be 24,674 m/s² (2,516 g).
pub const MAX_SWAY_ACCEL_MPS2: f64 = 0.5 * 9.806_65;

/// The whole scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    pub run: Run,
    /// `[sensor]`: the simulator or a recording.
    pub sensor: Sensor,
    pub site: Site,
    pub imu: Imu,
    pub datasheet: Datasheet,
    pub pad: Pad,
    pub optical: Optical,
    /// `[gps]`: the simulated GPS receiver (the flight test's reference), see [`Gps`].
    pub gps: Gps,
    pub alignment: Alignment,
    pub flight: Flight,
    pub truth: TruthWorld,
    pub navigation: Navigation,
    pub telemetry: Telemetry,
    /// `[time]`: the UTC of the mission's clock (packets' time codes).
    pub time: Time,
    /// `[uplink]`: CCSDS telecommands from the ground.
    pub uplink: Uplink,
    pub montecarlo: MonteCarlo,
    /// `[[faults]]`: faults to inject (none by default), see [`FaultSpec`].
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultSpec>,
    /// `[[campaign]]`: the cases of a fault campaign (`padnav faults campaign`; none: the
    /// standard fault matrix's set), each crossed with the campaign's seeds and fault times.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub campaign: Vec<CampaignCase>,
}

/// `[telemetry]`: the CCSDS space-packet downlink over UDP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Telemetry {
    /// Send the downlink at all.
    pub downlink: bool,
    /// Also send it in fast mode (~2,000× real time, hundreds of thousands of datagrams a
    /// second: more than a ground station ingests and a third of the run's cost).
    pub downlink_fast: bool,
    /// Ground station address (IPv4 or IPv6 literal).
    pub downlink_addr: String,
    /// Ground station UDP port.
    pub downlink_port: u16,
    /// Send every Nth message of a topic (0 = not at all), by topic name; unnamed topics: 1.
    pub decimation: std::collections::BTreeMap<String, u32>,
}
impl Default for Telemetry {
    fn default() -> Self {
        Telemetry {
            downlink: true,
            downlink_fast: false,
            downlink_addr: "127.0.0.1".into(),
            downlink_port: 10015,
            decimation: std::collections::BTreeMap::new(),
        }
    }
}

impl Telemetry {
    /// Decimation per topic in topic-id order (id 1 first).
    pub fn decimation_by_id(&self) -> [u32; padnav_messages::Topic::ALL.len()] {
        padnav_messages::Topic::ALL.map(|t| self.decimation.get(t.name()).copied().unwrap_or(1))
    }
}

/// `[run]`: timeline and seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Run {
    /// Seed of every random draw of the run.
    pub seed: u64,
    /// Coarse alignment duration from power-on (s).
    pub coarse_duration_s: f64,
    /// Pad phase, coarse + fine (s); liftoff at its end.
    pub pad_duration_s: f64,
    /// Flight duration after liftoff (s); 0 = pad only.
    pub flight_duration_s: f64,
    /// How the services wait for their next sample: `event` (sleep on an iceoryx2 event,
    /// woken by the publisher) or `poll` (spin on the subscription, yielding the CPU).
    pub wait: WaitStrategy,
    /// Restart a service that crashes (alignment, navigation, telemetry) from its last
    /// checkpoint, within flightctl's restart budget; off: a crash ends the run (the
    /// recorder's: the flight goes on without it).
    pub restart_crashed: bool,
    /// `[run.realtime]`: scheduling policy, priorities, memory lock and CPUs of the services
    /// in real time (see [`realtime`]).
    pub realtime: Realtime,
}

impl Default for Run {
    fn default() -> Self {
        Run {
            seed: 1,
            coarse_duration_s: 30.0,
            pad_duration_s: 430.0,
            flight_duration_s: 540.0,
            wait: WaitStrategy::Event,
            restart_crashed: false,
            realtime: Realtime::default(),
        }
    }
}

/// `[imu]`: IMU and AF converter. Errors are in S, per axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Imu {
    /// Output rate (Hz).
    pub rate_hz: f64,
    /// `C_S^B`, row by row.
    pub mounting: [[f64; 3]; 3],
    /// Gyro pulse weight (arcsec); 0 = no quantization.
    pub gyro_quantum_arcsec: f64,
    /// Accelerometer pulse weight (m/s); 0 = no quantization.
    pub accel_quantum_mps: f64,
    /// Constant gyro bias in S (deg/h).
    pub gyro_bias_degph: [f64; 3],
    /// Constant accelerometer bias in S (µg, 1 µg = 9.80665e-6 m/s²).
    pub accel_bias_ug: [f64; 3],
    /// Gyro angle random walk (deg/√h).
    pub gyro_arw_deg_per_rthr: f64,
    /// Accelerometer velocity random walk (m/s/√h).
    pub accel_vrw_mps_per_rthr: f64,
    /// Gyro scale-factor error per S axis (ppm).
    pub gyro_scale_factor_ppm: [f64; 3],
    /// Accelerometer scale-factor error per S axis (ppm).
    pub accel_scale_factor_ppm: [f64; 3],
    /// Small misalignment of the sensor triad from the nominal mounting, rotation vector in S (arcsec).
    pub misalignment_arcsec: [f64; 3],
}
impl Default for Imu {
    fn default() -> Self {
        Imu {
            rate_hz: 100.0,
            mounting: [[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]],
            gyro_quantum_arcsec: 2.0,
            accel_quantum_mps: 0.0017,
            gyro_bias_degph: [0.2, -0.4, 0.5],
            accel_bias_ug: [50.0, 50.0, 40.0],
            gyro_arw_deg_per_rthr: 0.0,
            accel_vrw_mps_per_rthr: 0.0,
            gyro_scale_factor_ppm: [0.0; 3],
            accel_scale_factor_ppm: [0.0; 3],
            misalignment_arcsec: [0.0; 3],
        }
    }
}

/// `[pad]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Pad {
    /// The sway the simulator plays (the simulated world).
    pub sway: Sway,
    /// The pad motion the flight software expects (flight configuration).
    pub envelope: PadEnvelope,
}

/// Kind of pad sway.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SwayKind {
    None,
    Translation,
    Rocking,
}

/// Horizontal axis of the sway.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SwayAxis {
    North,
    East,
}

/// `[pad.sway]`: wind-induced motion of the vehicle on the pad.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sway {
    pub kind: SwayKind,
    pub axis: SwayAxis,
    /// Displacement amplitude of the IMU (m).
    pub amplitude_m: f64,
    /// Sway frequency (Hz).
    pub frequency_hz: f64,
    /// Height of the IMU above the rocking pivot (m), rocking only.
    pub pivot_height_m: f64,
    /// Phase of the sway at power-on (deg).
    pub phase_deg: f64,
}
impl Default for Sway {
    fn default() -> Self {
        Sway {
            kind: SwayKind::Translation,
            axis: SwayAxis::North,
            amplitude_m: 0.01,
            frequency_hz: 1.0,
            pivot_height_m: 20.0,
            phase_deg: 0.0,
        }
    }
}

/// `[optical]`: theodolite azimuth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Optical {
    /// 1σ of the measurement error, drawn once per run (arcsec).
    pub azimuth_sigma_arcsec: f64,
    /// Measurement rate on the pad (Hz); each repeats the same surveyed azimuth.
    pub rate_hz: f64,
}
impl Default for Optical {
    fn default() -> Self {
        Optical {
            azimuth_sigma_arcsec: 2.0,
            rate_hz: 1.0,
        }
    }
}

/// `[alignment]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Alignment {
    pub filter: FilterKind,
    /// Roll, pitch, yaw error applied at the start of fine alignment (arcsec).
    pub initial_error_arcsec: [f64; 3],
    /// First-order LPF time constant on the error vector (s); 0 = no filter.
    pub lpf_tau_s: f64,
    /// Attitude loop proportional gain (1/s).
    pub k1: f64,
    /// Attitude loop integral gain (1/s²).
    pub k2: f64,
    /// Vertical-channel gains; default to the attitude loop's (same design).
    pub k1v: Option<f64>,
    pub k2v: Option<f64>,
    /// Sliding window of the reference tilt (s).
    pub tilt_window_s: f64,
    /// Gyro-bias integrator on (off only for studies of the loop).
    pub bias_integrator: bool,
    /// Earth-rate removal in the attitude update (off only to show why it is needed).
    pub earth_rate_compensation: bool,
    pub kf: KalmanTuning,
}
impl Default for Alignment {
    fn default() -> Self {
        Alignment {
            filter: FilterKind::Pi,
            initial_error_arcsec: [25.0, 50.0, -40.0],
            lpf_tau_s: 2.0,
            k1: 0.04397,
            k2: 0.00098651,
            k1v: None,
            k2v: None,
            tilt_window_s: 1.0,
            bias_integrator: true,
            earth_rate_compensation: true,
            kf: KalmanTuning::default(),
        }
    }
}

/// `[flight]`: the Naro-1-like ascent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Flight {
    /// Launch azimuth of the pitch plane (deg from north).
    pub launch_azimuth_deg: f64,
    /// Truth integration rate (Hz), ≥ 1000.
    pub truth_rate_hz: f64,
}
impl Default for Flight {
    fn default() -> Self {
        Flight {
            launch_azimuth_deg: 170.0,
            truth_rate_hz: 1000.0,
        }
    }
}

/// `[truth]`: physics of the simulated world that the flight software does not share (read
/// by the sensor's simulator alone, on the pad and in flight).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TruthWorld {
    /// The Earth's gravity field of the truth.
    pub gravity: TruthGravity,
}

/// `[truth] gravity`: the truth's gravity field. The navigation and the alignment always
/// carry their own WGS-84 J2 model; a truth richer than that model makes the model's error
/// part of every flight error (issue 20).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum TruthGravity {
    /// EGM2008's zonal harmonics to degree 6 (the longitude-independent part of the field).
    #[default]
    #[serde(rename = "egm2008-zonal")]
    Egm2008Zonal,
    /// The navigation's own WGS-84 J2 model: truth and model agree (the mechanization's own
    /// error, the paper's world).
    #[serde(rename = "wgs84-j2")]
    Wgs84J2,
}

impl Scenario {
    /// Parse TOML text; `origin` names the file in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Scenario, ConfigError> {
        let s: Scenario = toml::from_str(text).map_err(|e| ConfigError::Parse {
            origin: origin.to_string(),
            message: e.to_string().trim_end().replace('\n', " | "),
        })?;
        s.validate(origin)?;
        Ok(s)
    }

    /// Read and parse a scenario file (at most [`MAX_SCENARIO_BYTES`]: a scenario is a few
    /// kB of TOML; a larger input, `/dev/zero` or a recording by mistake, is refused before
    /// it is read whole).
    pub fn load(path: &Path) -> Result<Scenario, ConfigError> {
        use std::io::Read;
        let io = |source| ConfigError::Io {
            path: path.display().to_string(),
            source,
        };
        let f = std::fs::File::open(path).map_err(io)?;
        let mut bytes = Vec::new();
        f.take(MAX_SCENARIO_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(io)?;
        if bytes.len() as u64 > MAX_SCENARIO_BYTES {
            return Err(ConfigError::Parse {
                origin: path.display().to_string(),
                message: format!(
                    "larger than {} KiB: not a scenario file",
                    MAX_SCENARIO_BYTES / 1024
                ),
            });
        }
        let text = String::from_utf8(bytes).map_err(|e| ConfigError::Parse {
            origin: path.display().to_string(),
            message: format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        })?;
        let mut sc = Scenario::from_toml(&text, &path.display().to_string())?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
        sc.sensor.resolve_paths(&dir);
        Ok(sc)
    }

    /// Sample interval T (s).
    pub fn dt_s(&self) -> f64 {
        1.0 / self.imu.rate_hz
    }
    /// Number of pad samples (liftoff is the last pad sample's index + 1).
    pub fn pad_samples(&self) -> u64 {
        (self.run.pad_duration_s * self.imu.rate_hz).round() as u64
    }
    /// Number of coarse-alignment samples.
    pub fn coarse_samples(&self) -> u64 {
        (self.run.coarse_duration_s * self.imu.rate_hz).round() as u64
    }
    /// Number of flight samples.
    pub fn flight_samples(&self) -> u64 {
        (self.run.flight_duration_s * self.imu.rate_hz).round() as u64
    }

    /// Check every value against its allowed range.
    pub fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        let o = origin;
        let r = &self.run;
        range(
            o,
            "run.coarse_duration_s",
            r.coarse_duration_s,
            1.0,
            600.0,
            "s",
        )?;
        range(
            o,
            "run.pad_duration_s",
            r.pad_duration_s,
            r.coarse_duration_s + 1.0,
            36_000.0,
            "s (more than coarse_duration_s)",
        )?;
        range(
            o,
            "run.flight_duration_s",
            r.flight_duration_s,
            0.0,
            3_000.0,
            "s",
        )?;
        r.realtime.validate(o, r.wait)?;
        let s = &self.site;
        range(
            o,
            "site.lat_deg",
            s.lat_deg,
            -85.0,
            85.0,
            "deg (gyrocompassing needs |lat| < 85°)",
        )?;
        range(o, "site.lon_deg", s.lon_deg, -180.0, 360.0, "deg")?;
        range(o, "site.height_m", s.height_m, -500.0, 10_000.0, "m")?;
        let i = &self.imu;
        range(o, "imu.rate_hz", i.rate_hz, 50.0, 1000.0, "Hz")?;
        range(
            o,
            "imu.gyro_quantum_arcsec",
            i.gyro_quantum_arcsec,
            0.0,
            100.0,
            "arcsec (0 = no quantization)",
        )?;
        range(
            o,
            "imu.accel_quantum_mps",
            i.accel_quantum_mps,
            0.0,
            0.1,
            "m/s (0 = no quantization)",
        )?;
        for k in 0..3 {
            range(
                o,
                &format!("imu.gyro_bias_degph[{k}]"),
                i.gyro_bias_degph[k],
                -100.0,
                100.0,
                "deg/h",
            )?;
            range(
                o,
                &format!("imu.accel_bias_ug[{k}]"),
                i.accel_bias_ug[k],
                -10_000.0,
                10_000.0,
                "µg",
            )?;
            range(
                o,
                &format!("imu.gyro_scale_factor_ppm[{k}]"),
                i.gyro_scale_factor_ppm[k],
                -10_000.0,
                10_000.0,
                "ppm",
            )?;
            range(
                o,
                &format!("imu.accel_scale_factor_ppm[{k}]"),
                i.accel_scale_factor_ppm[k],
                -10_000.0,
                10_000.0,
                "ppm",
            )?;
            range(
                o,
                &format!("imu.misalignment_arcsec[{k}]"),
                i.misalignment_arcsec[k],
                -3600.0,
                3600.0,
                "arcsec",
            )?;
        }
        range(
            o,
            "imu.gyro_arw_deg_per_rthr",
            i.gyro_arw_deg_per_rthr,
            0.0,
            10.0,
            "deg/√h",
        )?;
        range(
            o,
            "imu.accel_vrw_mps_per_rthr",
            i.accel_vrw_mps_per_rthr,
            0.0,
            10.0,
            "m/s/√h",
        )?;
        check_rotation(o, "imu.mounting", &i.mounting)?;
        let d = &self.datasheet;
        for k in 0..3 {
            range(
                o,
                &format!("datasheet.gyro_bias_sigma_degph[{k}]"),
                d.gyro_bias_sigma_degph[k],
                0.0,
                100.0,
                "deg/h",
            )?;
            range(
                o,
                &format!("datasheet.accel_bias_sigma_ug[{k}]"),
                d.accel_bias_sigma_ug[k],
                0.0,
                10_000.0,
                "µg",
            )?;
        }
        for (key, v, hi, unit) in [
            (
                "datasheet.gyro_arw_deg_per_rthr",
                d.gyro_arw_deg_per_rthr,
                10.0,
                "deg/√h",
            ),
            (
                "datasheet.accel_vrw_mps_per_rthr",
                d.accel_vrw_mps_per_rthr,
                10.0,
                "m/s/√h",
            ),
            (
                "datasheet.gyro_scale_factor_sigma_ppm",
                d.gyro_scale_factor_sigma_ppm,
                10_000.0,
                "ppm",
            ),
            (
                "datasheet.accel_scale_factor_sigma_ppm",
                d.accel_scale_factor_sigma_ppm,
                10_000.0,
                "ppm",
            ),
            (
                "datasheet.misalignment_sigma_arcsec",
                d.misalignment_sigma_arcsec,
                3600.0,
                "arcsec",
            ),
        ] {
            range(o, key, v, 0.0, hi, unit)?;
        }
        range(
            o,
            "datasheet.max_rate_dps",
            d.max_rate_dps,
            1.0,
            10_000.0,
            "deg/s",
        )?;
        range(
            o,
            "datasheet.max_accel_mps2",
            d.max_accel_mps2,
            20.0,
            10_000.0,
            "m/s² (at least 2 g: the pad's 1 g plus margin)",
        )?;
        let w = &self.pad.sway;
        range(o, "pad.sway.amplitude_m", w.amplitude_m, 0.0, 1.0, "m")?;
        range(
            o,
            "pad.sway.frequency_hz",
            w.frequency_hz,
            0.01,
            0.25 * i.rate_hz,
            "Hz (below a quarter of imu.rate_hz)",
        )?;
        range(
            o,
            "pad.sway.pivot_height_m",
            w.pivot_height_m,
            1.0,
            200.0,
            "m",
        )?;
        range(o, "pad.sway.phase_deg", w.phase_deg, -360.0, 360.0, "deg")?;
        self.validate_world_in_envelope(o)?;
        let p = &self.optical;
        range(
            o,
            "optical.azimuth_sigma_arcsec",
            p.azimuth_sigma_arcsec,
            0.0,
            3600.0,
            "arcsec",
        )?;
        range(
            o,
            "optical.rate_hz",
            p.rate_hz,
            0.01,
            i.rate_hz,
            "Hz (at most imu.rate_hz)",
        )?;
        let a = &self.alignment;
        for k in 0..3 {
            range(
                o,
                &format!("alignment.initial_error_arcsec[{k}]"),
                a.initial_error_arcsec[k],
                -36_000.0,
                36_000.0,
                "arcsec",
            )?;
        }
        range(o, "alignment.k1", a.k1, 1e-5, 10.0, "1/s")?;
        range(o, "alignment.k2", a.k2, 0.0, 10.0, "1/s²")?;
        if let Some(v) = a.k1v {
            range(o, "alignment.k1v", v, 1e-5, 10.0, "1/s")?;
        }
        if let Some(v) = a.k2v {
            range(o, "alignment.k2v", v, 0.0, 10.0, "1/s²")?;
        }
        if a.filter == FilterKind::PiScheduled {
            // the schedule ends on these gains and is designed from their bandwidth √K2
            for (key, v) in [
                ("alignment.k2", a.k2),
                ("alignment.k2v", a.k2v.unwrap_or(a.k2)),
            ] {
                if v <= 0.0 {
                    return Err(ConfigError::Range {
                        origin: o.into(),
                        key: key.into(),
                        value: v.to_string(),
                        allowed: "must be > 0 (1/s²) for filter \"pi-scheduled\", whose schedule ends on it".into(),
                    });
                }
            }
        }
        // τs³ + s² + K1 s + K2 is stable only for τ < K1/K2 (ALGORITHMS.md)
        let tau_max = if a.k2 > 0.0 {
            (a.k1 / a.k2).min(100.0)
        } else {
            100.0
        };
        if !(0.0..tau_max).contains(&a.lpf_tau_s) {
            return Err(ConfigError::Range {
                origin: o.into(),
                key: "alignment.lpf_tau_s".into(),
                value: a.lpf_tau_s.to_string(),
                allowed: format!(
                    "s, in [0, {tau_max:.1}) — the loop with the LPF is stable only for τ < K1/K2"
                ),
            });
        }
        range(
            o,
            "alignment.tilt_window_s",
            a.tilt_window_s,
            2.0 / i.rate_hz,
            60.0,
            "s",
        )?;
        let k = &a.kf;
        for (key, v) in [
            ("alignment.kf.init_attitude_arcsec", k.init_attitude_arcsec),
            ("alignment.kf.init_gyro_bias_degph", k.init_gyro_bias_degph),
            ("alignment.kf.init_accel_bias_ug", k.init_accel_bias_ug),
            ("alignment.kf.meas_tilt_arcsec", k.meas_tilt_arcsec),
            ("alignment.kf.meas_yaw_arcsec", k.meas_yaw_arcsec),
            ("alignment.kf.meas_vz_mps", k.meas_vz_mps),
        ] {
            range(o, key, v, 1e-9, 1e6, "(positive)")?;
        }
        range(
            o,
            "alignment.kf.q_arw_deg_per_rthr",
            k.q_arw_deg_per_rthr,
            0.0,
            10.0,
            "deg/√h",
        )?;
        range(
            o,
            "alignment.kf.q_vrw_mps_per_rthr",
            k.q_vrw_mps_per_rthr,
            0.0,
            10.0,
            "m/s/√h",
        )?;
        let f = &self.flight;
        range(
            o,
            "flight.launch_azimuth_deg",
            f.launch_azimuth_deg,
            -360.0,
            360.0,
            "deg",
        )?;
        range(
            o,
            "flight.truth_rate_hz",
            f.truth_rate_hz,
            1000.0,
            100_000.0,
            "Hz (≥ 1 kHz)",
        )?;
        let ratio = f.truth_rate_hz / i.rate_hz;
        if (ratio - ratio.round()).abs() > 1e-9 {
            return Err(ConfigError::Invalid {
                origin: o.into(),
                key: "flight.truth_rate_hz".into(),
                message: format!("must be a whole multiple of imu.rate_hz ({} Hz)", i.rate_hz),
            });
        }
        range(
            o,
            "navigation.history_depth",
            self.navigation.history_depth as f64,
            1.0,
            1_000_000.0,
            "samples",
        )?;
        let t = &self.telemetry;
        if t.downlink_addr.parse::<std::net::IpAddr>().is_err() {
            return Err(ConfigError::Invalid {
                origin: o.into(),
                key: "telemetry.downlink_addr".into(),
                message: format!("`{}` is not an IP address", t.downlink_addr),
            });
        }
        if t.downlink_port == 0 {
            return Err(ConfigError::Range {
                origin: o.into(),
                key: "telemetry.downlink_port".into(),
                value: "0".into(),
                allowed: "must be in [1, 65535]".into(),
            });
        }
        for (name, n) in &t.decimation {
            let key = format!("telemetry.decimation.\"{name}\"");
            if padnav_messages::Topic::from_name(name).is_none() {
                return Err(ConfigError::Invalid {
                    origin: o.into(),
                    key,
                    message: format!("unknown topic; topics are {}", topic_list()),
                });
            }
            range(
                o,
                &key,
                *n as f64,
                0.0,
                1_000_000.0,
                "(every Nth message; 0 = none)",
            )?;
        }
        self.gps.validate(o, i.rate_hz)?;
        self.sensor.validate(o)?;
        if self.sensor.source == SourceKind::File {
            if let Some(i) = self.faults.iter().position(|f| f.target == "imu") {
                return Err(ConfigError::Invalid {
                    origin: o.into(),
                    key: format!("faults[{i}]"),
                    message: format!(
                        "an `imu` fault acts on the simulated IMU model, which a file source (sensor.source = \"file\") does not have; faults on the `{}` topic do apply",
                        padnav_messages::Topic::ImuSamples.name()
                    ),
                });
            }
        }
        self.time.validate(o)?;
        self.uplink.validate(o)?;
        self.montecarlo.validate(o)?;
        faults::validate_faults(&self.faults, o, r.pad_duration_s + r.flight_duration_s)?;
        Ok(())
    }
}

impl Scenario {
    /// The simulated world must be physically plausible and inside what the flight
    /// software was configured for (its datasheet, its pad-motion envelope, its a-priori
    /// attitude uncertainty): the detectors' false-alarm bounds hold only there.
    fn validate_world_in_envelope(&self, o: &str) -> Result<(), ConfigError> {
        let invalid = |key: &str, message: String| ConfigError::Invalid {
            origin: o.into(),
            key: key.into(),
            message,
        };
        let w = &self.pad.sway;
        let e = &self.pad.envelope;
        range(
            o,
            "pad.envelope.rocking_amplitude_arcsec",
            e.rocking_amplitude_arcsec,
            0.0,
            36_000.0,
            "arcsec",
        )?;
        range(
            o,
            "pad.envelope.sway_frequency_min_hz",
            e.sway_frequency_min_hz,
            0.01,
            0.25 * self.imu.rate_hz,
            "Hz (below a quarter of imu.rate_hz)",
        )?;
        range(
            o,
            "pad.envelope.sway_frequency_max_hz",
            e.sway_frequency_max_hz,
            e.sway_frequency_min_hz,
            0.25 * self.imu.rate_hz,
            "Hz (from sway_frequency_min_hz to a quarter of imu.rate_hz)",
        )?;
        if w.kind != SwayKind::None {
            let omega = 2.0 * core::f64::consts::PI * w.frequency_hz;
            let accel = omega * omega * w.amplitude_m;
            if accel > MAX_SWAY_ACCEL_MPS2 {
                return Err(invalid(
                    "pad.sway.amplitude_m",
                    format!(
                        "{} m at {} Hz (pad.sway.frequency_hz) is a sway acceleration (2πf)²·A of {accel:.1} m/s² ({:.1} g), above the {:.2} m/s² (0.5 g) a vehicle standing on its pad can sway with (MAX_SWAY_ACCEL_MPS2)",
                        w.amplitude_m,
                        w.frequency_hz,
                        accel / 9.806_65,
                        MAX_SWAY_ACCEL_MPS2
                    ),
                ));
            }
        }
        if w.kind == SwayKind::Rocking {
            let beta_arcsec =
                w.amplitude_m / w.pivot_height_m * 180.0 * 3600.0 / core::f64::consts::PI;
            if beta_arcsec > e.rocking_amplitude_arcsec {
                return Err(invalid(
                    "pad.sway",
                    format!(
                        "rocking of {beta_arcsec:.1}″ (amplitude_m / pivot_height_m) exceeds the flight software's pad envelope: raise pad.envelope.rocking_amplitude_arcsec (now {}″)",
                        e.rocking_amplitude_arcsec
                    ),
                ));
            }
            if w.frequency_hz < e.sway_frequency_min_hz || w.frequency_hz > e.sway_frequency_max_hz
            {
                return Err(invalid(
                    "pad.sway.frequency_hz",
                    format!(
                        "{} Hz is outside the flight software's pad envelope [{}, {}] Hz (pad.envelope.sway_frequency_min_hz, sway_frequency_max_hz)",
                        w.frequency_hz, e.sway_frequency_min_hz, e.sway_frequency_max_hz
                    ),
                ));
            }
        }
        let i = &self.imu;
        let d = &self.datasheet;
        let n = DATASHEET_SIGMAS;
        for k in 0..3 {
            let bound = n * d.gyro_bias_sigma_degph[k];
            if i.gyro_bias_degph[k].abs() > bound {
                return Err(invalid(
                    &format!("imu.gyro_bias_degph[{k}]"),
                    format!(
                        "{} deg/h is beyond {n}σ of the datasheet (datasheet.gyro_bias_sigma_degph[{k}] = {}: at most {bound} deg/h); the simulated unit would be out of its specification",
                        i.gyro_bias_degph[k], d.gyro_bias_sigma_degph[k]
                    ),
                ));
            }
            let bound = n * d.gyro_scale_factor_sigma_ppm;
            if i.gyro_scale_factor_ppm[k].abs() > bound {
                return Err(invalid(
                    &format!("imu.gyro_scale_factor_ppm[{k}]"),
                    format!(
                        "{} ppm is beyond {n}σ of the datasheet (datasheet.gyro_scale_factor_sigma_ppm = {}: at most {bound} ppm)",
                        i.gyro_scale_factor_ppm[k], d.gyro_scale_factor_sigma_ppm
                    ),
                ));
            }
            let bound = n * d.misalignment_sigma_arcsec;
            if i.misalignment_arcsec[k].abs() > bound {
                return Err(invalid(
                    &format!("imu.misalignment_arcsec[{k}]"),
                    format!(
                        "{}″ is beyond {n}σ of the datasheet (datasheet.misalignment_sigma_arcsec = {}: at most {bound}″)",
                        i.misalignment_arcsec[k], d.misalignment_sigma_arcsec
                    ),
                ));
            }
        }
        if i.gyro_arw_deg_per_rthr > d.gyro_arw_deg_per_rthr {
            return Err(invalid(
                "imu.gyro_arw_deg_per_rthr",
                format!(
                    "{} deg/√h is noisier than the datasheet's {} (datasheet.gyro_arw_deg_per_rthr)",
                    i.gyro_arw_deg_per_rthr, d.gyro_arw_deg_per_rthr
                ),
            ));
        }
        let ie = self.alignment.initial_error_arcsec;
        let norm = (ie[0] * ie[0] + ie[1] * ie[1] + ie[2] * ie[2]).sqrt();
        let bound = PRIOR_SIGMAS * self.alignment.kf.init_attitude_arcsec;
        if norm > bound {
            return Err(invalid(
                "alignment.initial_error_arcsec",
                format!(
                    "|e| = {norm:.1}″ exceeds the flight software's a-priori attitude bound {PRIOR_SIGMAS}σ = {bound}″ (alignment.kf.init_attitude_arcsec = {}); raise that 1σ to simulate a worse coarse alignment",
                    self.alignment.kf.init_attitude_arcsec
                ),
            ));
        }
        Ok(())
    }
}

fn check_rotation(origin: &str, key: &str, m: &[[f64; 3]; 3]) -> Result<(), ConfigError> {
    // Orthonormal with determinant +1 to 1e-9: a proper rotation, row by row.
    let mut worst: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let dot: f64 = (0..3).map(|k| m[i][k] * m[j][k]).sum();
            let want = if i == j { 1.0 } else { 0.0 };
            worst = worst.max((dot - want).abs());
        }
    }
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    if worst > 1e-9 || (det - 1.0).abs() > 1e-9 {
        return Err(ConfigError::Invalid {
            origin: origin.into(),
            key: key.into(),
            message: format!("must be a proper rotation matrix (orthonormal, det +1); got det {det:.6}, orthonormality error {worst:.2e}"),
        });
    }
    Ok(())
}

/// The error, as text, of a scenario `toml` (named `origin`) that must not load (the
/// modules' tests).
#[cfg(test)]
pub(crate) fn load_error(toml: &str, origin: &str) -> String {
    Scenario::from_toml(toml, origin).unwrap_err().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_is_the_default_scenario() {
        let s = Scenario::from_toml("", "test").unwrap();
        assert_eq!(s, Scenario::default());
        assert_eq!(s.pad_samples(), 43_000);
        assert_eq!(s.flight_samples(), 54_000);
    }

    #[test]
    fn unknown_key_names_the_key() {
        let e = Scenario::from_toml("[imu]\ngyro_bias = [0,0,0]\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("gyro_bias"), "{e}");
        assert!(e.contains("x.toml"), "{e}");
        let e = Scenario::from_toml("[nonsense]\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("nonsense"), "{e}");
    }

    #[test]
    fn telemetry_decimation_names_unknown_topics() {
        let e = Scenario::from_toml("[telemetry.decimation]\n\"imu/sample\" = 2\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("imu/sample") && e.contains("unknown topic"),
            "{e}"
        );
        let s =
            Scenario::from_toml("[telemetry.decimation]\n\"nav/state\" = 10\n", "x.toml").unwrap();
        assert_eq!(s.telemetry.decimation_by_id()[5], 10);
        assert_eq!(s.telemetry.decimation_by_id()[0], 1);
    }

    #[test]
    fn out_of_range_names_key_and_range() {
        let e = Scenario::from_toml("[imu]\nrate_hz = 0.0\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("imu.rate_hz") && e.contains("[50, 1000]"), "{e}");
        let e = Scenario::from_toml("[alignment]\nlpf_tau_s = 50.0\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("alignment.lpf_tau_s") && e.contains("44.6"),
            "{e}"
        );
        let e = Scenario::from_toml("[imu]\nmounting = [[1,0,0],[0,1,0],[0,0,-1]]\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("imu.mounting"), "{e}");
        let e = Scenario::from_toml(
            "[alignment]\nfilter = \"pi-scheduled\"\nk2 = 0.0\n",
            "x.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("alignment.k2") && e.contains("pi-scheduled"),
            "{e}"
        );
        let s = Scenario::from_toml("[alignment]\nfilter = \"pi-scheduled\"\n", "x.toml").unwrap();
        assert_eq!(s.alignment.filter, FilterKind::PiScheduled);
        let e = Scenario::from_toml("[pad.sway]\nkind = \"wobble\"\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("wobble"), "{e}");
    }
}

#[cfg(test)]
mod world_tests {
    use super::*;

    fn err(toml: &str) -> String {
        load_error(toml, "x.toml")
    }

    #[test]
    fn implausible_sway_is_refused_naming_the_key() {
        // 1 m at 25 Hz: (2π·25)²·1 = 24,674 m/s² ≈ 2,516 g
        let e = err("[pad.sway]\namplitude_m = 1.0\nfrequency_hz = 25.0\n");
        assert!(
            e.contains("pad.sway.amplitude_m") && e.contains("MAX_SWAY_ACCEL_MPS2"),
            "{e}"
        );
        assert!(e.contains("24674") && e.contains("2516"), "{e}");
        assert!(!e.contains('\n'), "one line: {e}");
        // just under 0.5 g passes: 1 cm at 3.5 Hz is (2π·3.5)²·0.01 = 4.84 m/s²
        Scenario::from_toml("[pad.sway]\namplitude_m = 0.01\nfrequency_hz = 3.5\n", "x").unwrap();
        // just over: 1 cm at 3.6 Hz is 5.12 m/s²
        let e = err("[pad.sway]\namplitude_m = 0.01\nfrequency_hz = 3.6\n");
        assert!(e.contains("pad.sway.amplitude_m"), "{e}");
        // a still pad has no sway acceleration whatever the (unused) amplitude
        Scenario::from_toml(
            "[pad.sway]\nkind = \"none\"\namplitude_m = 1.0\nfrequency_hz = 25.0\n",
            "x",
        )
        .unwrap();
    }

    #[test]
    fn the_world_must_lie_inside_the_flight_softwares_datasheet_and_envelope() {
        // a true gyro bias beyond 6σ of the datasheet (6 × 0.4 = 2.4 deg/h on y)
        let e = err("[imu]\ngyro_bias_degph = [0.2, 2.5, 0.5]\n");
        assert!(
            e.contains("imu.gyro_bias_degph[1]") && e.contains("2.4"),
            "{e}"
        );
        Scenario::from_toml("[imu]\ngyro_bias_degph = [1.2, -2.4, 3.0]\n", "x").unwrap();
        // a larger bias is fine once the datasheet says so
        Scenario::from_toml(
            "[imu]\ngyro_bias_degph = [0, 50, 0]\n[datasheet]\ngyro_bias_sigma_degph = [10, 10, 10]\n",
            "x",
        )
        .unwrap();
        // noisier than the datasheet
        let e = err("[imu]\ngyro_arw_deg_per_rthr = 0.01\n");
        assert!(e.contains("imu.gyro_arw_deg_per_rthr"), "{e}");
        // the coarse-result perturbation beyond 6 × the a-priori 100″
        let e = err("[alignment]\ninitial_error_arcsec = [0, 601, 0]\n");
        assert!(
            e.contains("alignment.initial_error_arcsec") && e.contains("init_attitude_arcsec"),
            "{e}"
        );
        Scenario::from_toml("[alignment]\ninitial_error_arcsec = [0, 600, 0]\n", "x").unwrap();
        Scenario::from_toml(
            "[alignment]\ninitial_error_arcsec = [0, 3600, 0]\n[alignment.kf]\ninit_attitude_arcsec = 600.0\n",
            "x",
        )
        .unwrap();
        // rocking outside the envelope: the default envelope has none
        let e = err("[pad.sway]\nkind = \"rocking\"\n");
        assert!(
            e.contains("pad.envelope.rocking_amplitude_arcsec") && e.contains("103.1"),
            "{e}"
        );
        let rocking =
            "[pad.sway]\nkind = \"rocking\"\n[pad.envelope]\nrocking_amplitude_arcsec = 110.0\n";
        Scenario::from_toml(rocking, "x").unwrap();
        // a rocking frequency inside a wider band passes, one outside it does not
        Scenario::from_toml(
            &rocking.replace(
                "[pad.envelope]",
                "frequency_hz = 1.5\n[pad.envelope]\nsway_frequency_max_hz = 2.0",
            ),
            "x",
        )
        .unwrap();
        let e = err(
            "[pad.sway]\nkind = \"rocking\"\nfrequency_hz = 0.5\n[pad.envelope]\nrocking_amplitude_arcsec = 110.0\n",
        );
        assert!(e.contains("pad.sway.frequency_hz"), "{e}");
    }

    #[test]
    fn the_file_source_needs_its_imu_file_and_has_no_imu_model_to_fault() {
        let e = err("[sensor]\nsource = \"file\"\n");
        assert!(e.contains("sensor.imu_csv"), "{e}");
        let e = err("[sensor]\nimu_csv = \"a.csv\"\n");
        assert!(e.contains("sensor.source"), "{e}");
        let e = err(
            "[sensor]\nsource = \"file\"\nimu_csv = \"a.csv\"\n[[faults]]\ntarget = \"imu\"\nkind = \"stuck\"\nparams = { axis = \"y\", sensor = \"gyro\" }\n",
        );
        assert!(e.contains("faults[0]") && e.contains("file source"), "{e}");
    }

    #[test]
    fn every_shipped_scenario_still_loads() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config");
        let mut n = 0;
        for sub in [dir.clone(), dir.join("scenarios")] {
            for e in std::fs::read_dir(&sub).unwrap() {
                let p = e.unwrap().path();
                if p.extension().is_some_and(|x| x == "toml")
                    && p.file_name().is_some_and(|f| f != "iceoryx2.toml")
                {
                    Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
                    n += 1;
                }
            }
        }
        // the files were found (the count grows with the shipped scenarios)
        assert!(n >= 8, "{n} scenario files under {}", dir.display());
    }

    #[test]
    fn the_flight_software_configuration_carries_no_world_value() {
        // two worlds differing in everything the simulator plays give the same flight
        // configuration
        let a = Scenario::default();
        let mut b = a.clone();
        b.imu.gyro_bias_degph = [0.0; 3];
        b.imu.accel_bias_ug = [1.0; 3];
        b.pad.sway.kind = SwayKind::None;
        b.pad.sway.amplitude_m = 0.02;
        b.alignment.initial_error_arcsec = [0.0; 3];
        b.truth.gravity = TruthGravity::Wgs84J2;
        b.flight.launch_azimuth_deg = 90.0;
        assert_eq!(a.flight_software(), b.flight_software());
        assert_ne!(a.coarse_perturbation_rad(), b.coarse_perturbation_rad());
    }
}
