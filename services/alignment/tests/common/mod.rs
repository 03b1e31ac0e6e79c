//! Shared harness of the integration tests: the sensor simulation driving the alignment
//! service through its messages, and the figures the issue asks for.
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};
use padnav_align::{
    expected_unobservable_offsets, predict_coarse_errors, AlignParams, AlignmentService,
    CoarsePrediction, CoarseReport, FilterKind,
};
use padnav_config::{Scenario, SwayAxis, SwayKind};
use padnav_frames::earth::c_n_e;
use padnav_frames::rot::{euler321_from_dcm, wrap_pi};
use padnav_frames::units::{ARCSEC, DEGPH, UG};
use padnav_messages::{AlignHandoff, AlignState};
use padnav_sensor::SensorSim;

/// Paper scenario, pad only.
pub fn paper(kind: SwayKind, axis: SwayAxis, filter: FilterKind) -> Scenario {
    let mut s = Scenario::default();
    s.pad.sway.kind = kind;
    s.pad.sway.axis = axis;
    if kind == SwayKind::Rocking {
        // the flight software's envelope of config/scenarios/rocking.toml (1 cm at 20 m
        // rocks 103″ at 1 Hz)
        s.pad.envelope.rocking_amplitude_arcsec = 110.0;
    }
    s.run.flight_duration_s = 0.0;
    s.alignment.filter = filter;
    s
}

/// The three paper cases (label, scenario).
pub fn paper_cases(filter: FilterKind) -> Vec<(&'static str, Scenario)> {
    vec![
        (
            "sway north",
            paper(SwayKind::Translation, SwayAxis::North, filter),
        ),
        (
            "sway east",
            paper(SwayKind::Translation, SwayAxis::East, filter),
        ),
        ("no sway", paper(SwayKind::None, SwayAxis::North, filter)),
    ]
}

/// Everything recorded over one pad phase.
pub struct PadRun {
    pub params: AlignParams,
    /// Time since the start of fine alignment (s), one entry per fine sample.
    pub t: Vec<f64>,
    /// Attitude error, estimated − true, roll/pitch/yaw (arcsec).
    pub err: Vec<[f64; 3]>,
    /// Gyro bias estimate − truth, B (deg/h).
    pub bg_err: Vec<[f64; 3]>,
    /// Vertical accel bias estimate − the vertical bias the pad can observe (µg): the
    /// accelerometer's own plus the alignment's gravity-model error, see `gravity_model_error_ug`.
    pub bav_err: Vec<f64>,
    /// V̂z (m/s).
    pub vz: Vec<f64>,
    pub optical_err_arcsec: f64,
    pub coarse: CoarseReport,
    pub prediction: CoarsePrediction,
    /// Coarse estimate errors (roll, pitch, optical yaw, gyrocompass yaw), arcsec, vs truth.
    pub coarse_err: [f64; 4],
    /// Predicted unobservable roll/pitch offsets (arcsec), from the accelerometer biases alone.
    pub offsets: (f64, f64),
    /// Roll/pitch shift (arcsec) from the truth's plumb line against the alignment's model
    /// gravity direction (0 when the truth's field is the model's), see [`deflection_arcsec`].
    pub deflection: (f64, f64),
    /// `g_model,D (1 − |g_true|/|g_model|)` ≈ `g_model,D − g_true,D` at the pad (µg): what a
    /// still pad's vertical channel cannot tell
    /// from an accelerometer bias, so the vertical bias estimate carries it (0 when the
    /// truth's field is the model's).
    pub gravity_model_error_ug: f64,
    pub handoff: AlignHandoff,
    pub last_state: AlignState,
    pub states: u64,
    pub samples: u64,
}

/// The tilt error the truth's gravity direction leaves against the model's, roll and pitch
/// (arcsec, estimated − true, B = N on the pad): the alignment levels the estimate so that
/// the measured specific force, which lies along the true plumb line `ĝ_t`, is antiparallel
/// to its model `ĝ_m`, i.e. it turns the estimate by `ε = ĝ_t × ĝ_m`; for `ĝ_m = e_D` and
/// `ĝ_t = e_D + (δg_N, δg_E, 0)/g` that is roll `+δg_E/g`, pitch `−δg_N/g`.
pub fn deflection_arcsec(g_true_n: &Vector3<f64>, g_model_n: &Vector3<f64>) -> (f64, f64) {
    let e = g_true_n.normalize().cross(&g_model_n.normalize());
    (e.x / ARCSEC, e.y / ARCSEC)
}

/// Euler errors (estimated − true), roll/pitch/yaw in arcsec.
pub fn euler_err(c_est: &Matrix3<f64>, c_true: &Matrix3<f64>) -> [f64; 3] {
    let (r, p, y) = euler321_from_dcm(c_est);
    let (rt, pt, yt) = euler321_from_dcm(c_true);
    [
        (r - rt) / ARCSEC,
        (p - pt) / ARCSEC,
        wrap_pi(y - yt) / ARCSEC,
    ]
}

/// The alignment service as the simulated chain starts it: from the flight software of
/// `sc`, with the scenario's test perturbation of the coarse result.
pub fn service(sc: &Scenario) -> AlignmentService {
    AlignmentService::new(&sc.flight_software())
        .with_coarse_perturbation_for_test(sc.coarse_perturbation_rad())
}

/// Run the pad phase of `sc` through the service.
pub fn run_pad(sc: &Scenario) -> PadRun {
    let mut sim = SensorSim::new(sc).expect("scenario");
    let mut svc = service(sc);
    let params = svc.params().clone();
    let site = sim.site();
    let c_e_n = c_n_e(site.lat_rad, site.lon_rad).transpose();
    let c_s_b = sim.c_s_b();
    let bg_true = c_s_b * sim.model().bias_gyro_s_radps;
    let ba_true = c_s_b * sim.model().bias_accel_s_mps2;
    let optical_err = sim.optical_error_rad();
    let n_pad = sc.pad_samples();
    // the truth's gravity at the pad against the alignment's model (pad.rs, sensor): the
    // estimate turns the measured specific force (|g_true|) onto the model's direction, so its
    // vertical channel reads f̂_z = −|g_true| ĝ_m,D against the model's g_m,D
    let g_true_n = sim.pad_gravity_n();
    let g_m = params.g_n_mps2;
    let gravity_model_error = g_m.z * (1.0 - g_true_n.norm() / g_m.norm());
    let mut out = PadRun {
        params: params.clone(),
        t: Vec::new(),
        err: Vec::new(),
        bg_err: Vec::new(),
        bav_err: Vec::new(),
        vz: Vec::new(),
        optical_err_arcsec: optical_err / ARCSEC,
        coarse: dummy_report(),
        prediction: predict_coarse_errors(&params, &bg_true, &ba_true),
        coarse_err: [0.0; 4],
        offsets: {
            let (r, p) = expected_unobservable_offsets(
                &c_s_b,
                &sim.model().bias_accel_s_mps2,
                params.g_mps2(),
            );
            (r / ARCSEC, p / ARCSEC)
        },
        deflection: deflection_arcsec(&g_true_n, &params.g_n_mps2),
        gravity_model_error_ug: gravity_model_error / UG,
        handoff: AlignHandoff::default(),
        last_state: AlignState::default(),
        states: 0,
        samples: 0,
    };
    let mut fine_start: Option<f64> = None;
    let mut coarse_seen = false;
    while let Some(o) = sim.next_sample() {
        if o.imu.header.seq > n_pad {
            break;
        }
        if let Some(opt) = &o.optical {
            svc.on_optical(opt);
        }
        out.samples += 1;
        let Some(st) = svc.on_imu(&o.imu) else {
            continue;
        };
        out.states += 1;
        out.last_state = st;
        let c_true = c_e_n * o.truth.c_b_e;
        if st.phase == 1 {
            let t = o.truth.t_s;
            // the sample that completes coarse alignment starts fine alignment (t = 0)
            let t0 = *fine_start.get_or_insert(t);
            if !coarse_seen {
                coarse_seen = true;
                let rep = svc.aligner().coarse_report().expect("coarse report");
                let (rt, pt, yt) = euler321_from_dcm(&c_true);
                out.coarse = rep;
                out.coarse_err = [
                    (rep.roll_rad - rt) / ARCSEC,
                    (rep.pitch_rad - pt) / ARCSEC,
                    wrap_pi(rep.optical_yaw_rad.unwrap_or(f64::NAN) - yt) / ARCSEC,
                    wrap_pi(rep.gyrocompass_yaw_rad - yt) / ARCSEC,
                ];
            }
            let c_est = Matrix3::from_fn(|i, j| st.c_b_n[i][j]);
            out.t.push(t - t0);
            out.err.push(euler_err(&c_est, &c_true));
            let bg = (Vector3::from(st.bias_gyro_b_radps) - bg_true) / DEGPH;
            out.bg_err.push([bg.x, bg.y, bg.z]);
            let bav_true = (c_true * ba_true).z + gravity_model_error;
            out.bav_err
                .push((st.bias_accel_vertical_mps2 - bav_true) / UG);
            out.vz.push(st.vz_mps);
        }
    }
    out.handoff = svc.handoff(1);
    out
}

fn dummy_report() -> CoarseReport {
    CoarseReport {
        roll_rad: f64::NAN,
        pitch_rad: f64::NAN,
        optical_yaw_rad: None,
        gyrocompass_yaw_rad: f64::NAN,
        yaw_source: padnav_align::YawSource::Optical,
        mean_specific_force_b_mps2: Vector3::zeros(),
        mean_rate_b_radps: Vector3::zeros(),
        intervals: 0,
    }
}

impl PadRun {
    /// Indices with `lo ≤ t ≤ hi`.
    fn idx(&self, lo: f64, hi: f64) -> impl Iterator<Item = usize> + '_ {
        (0..self.t.len()).filter(move |&i| self.t[i] >= lo - 1e-9 && self.t[i] <= hi + 1e-9)
    }
    /// Mean attitude error per axis over [lo, hi] (arcsec).
    pub fn mean_err(&self, lo: f64, hi: f64) -> [f64; 3] {
        let mut s = [0.0; 3];
        let mut n = 0.0;
        for i in self.idx(lo, hi) {
            for (k, v) in s.iter_mut().enumerate() {
                *v += self.err[i][k];
            }
            n += 1.0;
        }
        s.map(|v| v / n)
    }
    /// Standard deviation of the attitude error per axis over [lo, hi] (arcsec).
    pub fn std_err(&self, lo: f64, hi: f64) -> [f64; 3] {
        let m = self.mean_err(lo, hi);
        let mut s = [0.0; 3];
        let mut n = 0.0;
        for i in self.idx(lo, hi) {
            for k in 0..3 {
                s[k] += (self.err[i][k] - m[k]).powi(2);
            }
            n += 1.0;
        }
        s.map(|v| (v / n).sqrt())
    }
    /// Final attitude error.
    pub fn final_err(&self) -> [f64; 3] {
        *self.err.last().expect("fine samples")
    }
    /// Largest |err − final| per axis over t ≥ from (arcsec).
    pub fn max_dev_from_final(&self, from: f64) -> f64 {
        let f = self.final_err();
        self.idx(from, f64::INFINITY)
            .map(|i| {
                (0..3)
                    .map(|k| (self.err[i][k] - f[k]).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    }
    /// First time after which every axis of the attitude error stays within `band` of its final value.
    pub fn attitude_settling(&self, band: f64) -> f64 {
        let f = self.final_err();
        let last_out = (0..self.t.len())
            .rev()
            .find(|&i| (0..3).any(|k| (self.err[i][k] - f[k]).abs() > band));
        last_out.map_or(0.0, |i| self.t[i])
    }
    /// First time after which every gyro bias error stays below `band` (deg/h).
    pub fn gyro_bias_settling(&self, band: f64) -> f64 {
        let last_out = (0..self.t.len())
            .rev()
            .find(|&i| self.bg_err[i].iter().any(|v| v.abs() > band));
        last_out.map_or(0.0, |i| self.t[i])
    }
    /// Largest |gyro bias error| over t ≥ from (deg/h).
    pub fn max_bg_err(&self, from: f64) -> f64 {
        self.idx(from, f64::INFINITY)
            .map(|i| self.bg_err[i].iter().fold(0.0, |m: f64, v| m.max(v.abs())))
            .fold(0.0, f64::max)
    }
    /// Largest |vertical accel bias error| over [lo, hi] (µg).
    pub fn max_bav_err(&self, lo: f64, hi: f64) -> f64 {
        self.idx(lo, hi)
            .map(|i| self.bav_err[i].abs())
            .fold(0.0, f64::max)
    }
    /// First time after which |vertical accel bias error| stays below `band` (µg).
    pub fn bav_settling(&self, band: f64) -> f64 {
        let last_out = (0..self.t.len())
            .rev()
            .find(|&i| self.bav_err[i].abs() > band);
        last_out.map_or(0.0, |i| self.t[i])
    }
    /// Largest |V̂z| over t ≥ from (m/s).
    pub fn max_vz(&self, from: f64) -> f64 {
        self.idx(from, f64::INFINITY)
            .map(|i| self.vz[i].abs())
            .fold(0.0, f64::max)
    }
    /// First time after which |V̂z| stays below `band` (m/s).
    pub fn vz_settling(&self, band: f64) -> f64 {
        let last_out = (0..self.t.len()).rev().find(|&i| self.vz[i].abs() > band);
        last_out.map_or(0.0, |i| self.t[i])
    }
    /// Last time of the run (s after fine start).
    pub fn t_end(&self) -> f64 {
        *self.t.last().expect("fine samples")
    }
}
