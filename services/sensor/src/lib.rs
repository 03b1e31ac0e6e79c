//! padnav-sensor — the 100 Hz clock master.
//!
//! Face of the service (what the process shell wires to the bus):
//! - publishes `imu/samples` ([`ImuSample`], cumulative AF-converter counts, 100 Hz),
//!   `optical/azimuth` ([`OpticalAzimuth`], on the pad), `sim/truth` ([`Truth`], sim only),
//!   `gps/fix` ([`GpsFix`], the simulated receiver of `[gps]`, [`gps`]; not used by the
//!   navigation);
//! - `sim` source: pad truth with sway ([`pad`]), then the Naro-1-like ascent ([`ascent`]),
//!   both in the truth's own gravity field ([`gravity`]: `[truth] gravity`, EGM2008 zonal by
//!   default, richer than the navigation's J2), through the IMU error model and quantization
//!   ([`imu_model`]);
//! - `replay` source: a user's recorded IMU increments ([`replay`]).
//!
//! Sample numbering: sample `k` is at mission time `t_k = k·T` (T = 1/rate) and carries the
//! counts accumulated over `(0, t_k]`. Sample 0 is the power-on reference (all counts 0).
//! Pad samples are `1..=n_pad`; the liftoff is at sample `n_pad` (end of the pad phase), and
//! flight samples are `n_pad+1 ..= n_pad+n_flight`.

pub mod ascent;
pub mod file;
pub mod gps;
pub mod gravity;
pub mod imu_model;
pub mod node;
pub mod pad;
pub mod replay;
pub mod shell;
pub mod truth;

use imu_model::{CumulativeQuantizer, ImuErrorModel};
use nalgebra::{Matrix3, Vector3};
use padnav_config::Scenario;
use padnav_frames::earth::{c_n_e, ecef_to_geodetic, Geodetic};
use padnav_frames::rot::euler321_from_dcm;
use padnav_frames::units::{ARCSEC, DEG};
use padnav_messages::{status, GpsFix, Header, ImuSample, Message, OpticalAzimuth, Truth};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use truth::{TrueSample, TruthState};

/// Errors of the sensor service.
#[derive(Debug, thiserror::Error)]
pub enum SensorError {
    #[error("scenario: {0}")]
    Scenario(String),
    #[error(transparent)]
    Replay(#[from] replay::ReplayError),
}

/// Flight phase of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimPhase {
    PowerOn,
    Pad,
    Flight,
}

/// One sample of the simulation.
#[derive(Debug, Clone, Copy)]
pub struct SimOutput {
    pub imu: ImuSample,
    pub optical: Option<OpticalAzimuth>,
    /// The GPS fix published at this sample (`[gps]`), if one is due.
    pub gps: Option<GpsFix>,
    pub truth: TruthState,
    pub true_sample: TrueSample,
    pub phase: SimPhase,
}

/// Seed-stream separation so each random quantity has its own stream.
const STREAM_NOISE: u64 = 0x9e37_79b9_7f4a_7c15;
const STREAM_OPTICAL: u64 = 0xd1b5_4a32_d192_ed03;

/// The sim source: truth → IMU error model → quantization, sample by sample.
pub struct SensorSim {
    dt_s: f64,
    dt_ns: i64,
    n_pad: u64,
    n_total: u64,
    k: u64,
    site: Geodetic,
    c_s_b: Matrix3<f64>,
    pad: pad::PadTruth,
    flight: Option<ascent::Ascent>,
    flight_cfg: padnav_config::Flight,
    /// The truth's gravity field (pad and flight).
    gravity: gravity::GravityModel,
    model: ImuErrorModel,
    qg: [CumulativeQuantizer; 3],
    qa: [CumulativeQuantizer; 3],
    optical_every: u64,
    optical_err_rad: f64,
    optical_sigma_rad: f64,
    optical_seq: u64,
    last_truth: TruthState,
    /// Sensor-level faults of the scenario (`imu` targets), applied to the measured
    /// increments before quantization.
    imu_faults: padnav_faults::ImuFaults,
    /// The simulated GPS receiver (`[gps] enabled`).
    gps: Option<gps::GpsSim>,
}

impl SensorSim {
    pub fn new(sc: &Scenario) -> Result<SensorSim, SensorError> {
        sc.validate("scenario")
            .map_err(|e| SensorError::Scenario(e.to_string()))?;
        let dt_s = sc.dt_s();
        let site = Geodetic {
            lat_rad: sc.site.lat_deg * DEG,
            lon_rad: sc.site.lon_deg * DEG,
            h_m: sc.site.height_m,
        };
        let (qg, qa) = imu_model::quanta(&sc.imu);
        let mut rng = ChaCha8Rng::seed_from_u64(sc.run.seed ^ STREAM_OPTICAL);
        let n: f64 = StandardNormal.sample(&mut rng);
        let optical_sigma_rad = sc.optical.azimuth_sigma_arcsec * ARCSEC;
        let gravity = gravity::GravityModel::from(sc.truth.gravity);
        let pad = pad::PadTruth::new(site, &sc.pad.sway, gravity, dt_s);
        let last_truth = pad.truth_at(0.0);
        let imu_faults = padnav_faults::ImuFaults::new(&sc.faults)
            .map_err(|e| SensorError::Scenario(e.to_string()))?;
        Ok(SensorSim {
            gps: sc
                .gps
                .enabled
                .then(|| gps::GpsSim::new(&sc.gps, sc.imu.rate_hz, sc.run.seed)),
            imu_faults,
            dt_s,
            dt_ns: (1e9 / sc.imu.rate_hz).round() as i64,
            n_pad: sc.pad_samples(),
            n_total: sc.pad_samples() + sc.flight_samples(),
            k: 0,
            site,
            c_s_b: Matrix3::from_fn(|i, j| sc.imu.mounting[i][j]),
            pad,
            flight: None,
            flight_cfg: sc.flight.clone(),
            gravity,
            model: ImuErrorModel::new(&sc.imu, sc.run.seed ^ STREAM_NOISE),
            qg: [CumulativeQuantizer::new(qg); 3],
            qa: [CumulativeQuantizer::new(qa); 3],
            optical_every: ((sc.imu.rate_hz / sc.optical.rate_hz).round() as u64).max(1),
            optical_err_rad: n * optical_sigma_rad,
            optical_sigma_rad,
            optical_seq: 0,
            last_truth,
        })
    }

    /// The run's theodolite error (rad): measured − true yaw.
    pub fn optical_error_rad(&self) -> f64 {
        self.optical_err_rad
    }
    /// Nominal mounting `C_S^B`.
    pub fn c_s_b(&self) -> Matrix3<f64> {
        self.c_s_b
    }
    /// The truth's gravity field (pad and flight).
    pub fn gravity_model(&self) -> gravity::GravityModel {
        self.gravity
    }
    /// The truth's gravity at the pad, in N (m/s²).
    pub fn pad_gravity_n(&self) -> Vector3<f64> {
        *self.pad.gravity_n()
    }
    /// The pad survey point.
    pub fn site(&self) -> Geodetic {
        self.site
    }
    /// The IMU error model (its true biases, for reports and tests).
    pub fn model(&self) -> &ImuErrorModel {
        &self.model
    }
    /// The IMU error model, mutable (sensor-level faults).
    pub fn model_mut(&mut self) -> &mut ImuErrorModel {
        &mut self.model
    }
    /// What the sensor-level faults did so far.
    pub fn imu_fault_report(&self) -> Vec<padnav_faults::FaultReport> {
        self.imu_faults.report()
    }
    /// Switch sensor-level fault `index` on or off (a command); `false` if it is not one.
    pub fn set_imu_fault(&mut self, index: usize, on: bool) -> bool {
        self.imu_faults.set_enabled(index, on)
    }
    /// The simulated GPS receiver, if `[gps] enabled`.
    pub fn gps(&self) -> Option<&gps::GpsSim> {
        self.gps.as_ref()
    }
    /// The ascent generator, once the flight has started.
    pub fn ascent(&self) -> Option<&ascent::Ascent> {
        self.flight.as_ref()
    }
    /// Index of the liftoff sample (the last pad sample).
    pub fn liftoff_sample(&self) -> u64 {
        self.n_pad
    }
    /// A countdown hold (`None`: the pad phase goes on until armed again) or resume (liftoff
    /// at sample `Some(k)`, the flight's length unchanged). Refused (`false`) once the next
    /// sample is past the liftoff now armed, or for a liftoff already past.
    pub fn set_liftoff(&mut self, at: Option<u64>) -> bool {
        let flight = self.n_total - self.n_pad;
        // held: the liftoff moves beyond any run (u64::MAX / 2 leaves room for the flight)
        let at = at.unwrap_or(u64::MAX / 2);
        if self.k > self.n_pad || at < self.k {
            return false;
        }
        self.n_pad = at;
        self.n_total = at.saturating_add(flight);
        true
    }
    /// Index of the last sample.
    pub fn last_sample(&self) -> u64 {
        self.n_total
    }
    /// Sample interval (s).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The next sample, or `None` after the last one.
    pub fn next_sample(&mut self) -> Option<SimOutput> {
        let k = self.k;
        if k > self.n_total {
            return None;
        }
        self.k += 1;
        let (true_sample, phase) = if k == 0 {
            let t = self.pad.truth_at(0.0);
            (
                TrueSample {
                    dtheta_b_rad: Vector3::zeros(),
                    dv_b_mps: Vector3::zeros(),
                    truth: t,
                },
                SimPhase::PowerOn,
            )
        } else if k <= self.n_pad {
            (self.pad.step(), SimPhase::Pad)
        } else {
            if self.flight.is_none() {
                self.flight = Some(ascent::Ascent::new(
                    &self.flight_cfg,
                    self.gravity,
                    &self.site,
                    self.dt_s,
                    &self.last_truth,
                ));
            }
            let f = self.flight.as_mut().expect("created above");
            (f.step(), SimPhase::Flight)
        };
        self.last_truth = true_sample.truth;
        let mut imu = ImuSample::default();
        let mut fault_bits = 0;
        if k > 0 {
            let (dth_s, dv_s) =
                self.model
                    .measure(&true_sample.dtheta_b_rad, &true_sample.dv_b_mps, self.dt_s);
            let mut dth = [dth_s.x, dth_s.y, dth_s.z];
            let mut dv = [dv_s.x, dv_s.y, dv_s.z];
            if !self.imu_faults.is_empty() {
                fault_bits =
                    self.imu_faults
                        .apply(k as f64 * self.dt_s, self.dt_s, &mut dth, &mut dv);
            }
            for i in 0..3 {
                imu.gyro_counts[i] = self.qg[i].push(dth[i]);
                imu.accel_counts[i] = self.qa[i].push(dv[i]);
            }
        }
        imu.gyro_quantum_rad = self.qg[0].quantum();
        imu.accel_quantum_mps = self.qa[0].quantum();
        imu.header = self.header(k, k);
        if phase == SimPhase::Flight {
            imu.header.status |= status::IN_FLIGHT;
        }
        imu.header.status |= fault_bits;
        imu.seal();
        let optical = if phase != SimPhase::Flight && k.is_multiple_of(self.optical_every) {
            let (_, _, yaw) = euler321_from_dcm(
                &(c_n_e(self.site.lat_rad, self.site.lon_rad).transpose()
                    * true_sample.truth.c_b_e),
            );
            let mut m = OpticalAzimuth {
                header: self.header(self.optical_seq, k),
                yaw_rad: yaw + self.optical_err_rad,
                sigma_rad: self.optical_sigma_rad,
            };
            self.optical_seq += 1;
            m.seal();
            Some(m)
        } else {
            None
        };
        let gps = match self.gps.as_mut() {
            Some(g) => g.step(k, &true_sample.truth),
            None => None,
        };
        Some(SimOutput {
            imu,
            optical,
            gps,
            truth: true_sample.truth,
            true_sample,
            phase,
        })
    }

    fn header(&self, seq: u64, sample_seq: u64) -> Header {
        Header::valid(seq, sample_seq, sample_seq as i64 * self.dt_ns)
    }
}

/// The `sim/truth` message of a truth state at IMU sample `k` (seq = k).
pub fn truth_message(t: &TruthState, k: u64, t_sample_ns: i64) -> Truth {
    let g = ecef_to_geodetic(&t.r_e_m);
    let c_e_n = c_n_e(g.lat_rad, g.lon_rad).transpose();
    let v_ned = c_e_n * t.v_e_mps;
    let (r, p, y) = euler321_from_dcm(&(c_e_n * t.c_b_e));
    let mut m = Truth {
        header: Header::valid(k, k, t_sample_ns),
        r_e_m: t.r_e_m.into(),
        v_e_mps: t.v_e_mps.into(),
        c_b_e: rows(&t.c_b_e),
        lat_rad: g.lat_rad,
        lon_rad: g.lon_rad,
        h_m: g.h_m,
        v_ned_mps: v_ned.into(),
        rpy_rad: [r, p, y],
        f_b_mps2: t.f_b_mps2.into(),
    };
    m.seal();
    m
}

/// Row-major array of a matrix.
pub fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}
