//! padnav-align: pad alignment of the strapdown INS (ALGORITHMS.md "Coarse alignment",
//! "Fine alignment: PI loop", "Fine alignment: Kalman filter baseline").
//!
//! | | |
//! |---|---|
//! | subscribes | `imu/samples` ([`ImuSample`], 100 Hz, cumulative counts in S), `optical/azimuth` ([`OpticalAzimuth`]) |
//! | publishes | `align/state` ([`AlignState`], every accepted IMU sample), `align/handoff` ([`AlignHandoff`], once at liftoff) |
//! | counts | accepted / missing / gaps / duplicate / out-of-order / corrupt IMU samples (the shared [`ImuDecoder`]), implausible increments, optical accepted / rejected, stuck gyro axes found ([`stuck`]) |
//! | reports | [`CoarseReport`] with [`CoarsePrediction`]; [`observability::analyze`]; [`gains::design`] / [`gains::analyze`] |
//!
//! Layers: [`Aligner`] is the pure estimator on increments in B (coarse → fine, PI or KF);
//! [`AlignmentService`] adapts it to messages (decoding, S→B, sequence numbers, CRC). Both
//! are allocation-free per sample; neither does I/O or reads a clock.
//!
//! Conventions: `c_b_n` is `C_B^N` (N = NED at the pad), errors are estimated − true,
//! attitude error vector `e` with `C_ref ≈ (I + [e×]) Ĉ`.

pub mod aligner;
pub mod checkpoint;
pub mod coarse;
pub mod covariance;
mod errdyn;
pub mod gains;
mod kf;
pub mod node;
pub mod observability;
pub mod params;
mod reference;
pub mod schedule;
pub mod shell;
pub mod stuck;

/// The alignment's own account of its handoff in the run folder (`alignment.json`),
/// written at its end: independent of the recorder.
pub const HANDOFF_FILE: &str = "alignment.json";

pub use aligner::{
    AlignSnapshot, Aligner, Phase, Pulses, Quality, RestoreError, Uncertainty, MAX_STEP_S,
    PAD_MAX_RATE_RADPS, PAD_MAX_SPECIFIC_FORCE_MPS2, PAD_MIN_SPECIFIC_FORCE_MPS2,
};
pub use coarse::{
    expected_unobservable_offsets, predict_coarse_errors, CoarsePrediction, CoarseReport, YawSource,
};
pub use kf::KF_STATES;
pub use params::{AlignParams, FilterKind, KfParams};
pub use stuck::{StuckAxis, StuckAxisMonitor, StuckBudget, StuckThreshold};

use nalgebra::{Matrix3, Vector3};
use padnav_flight::FlightSoftware;
use padnav_messages::imu::{ImuCounters, ImuDecoder, ImuIntake};
use padnav_messages::status::{self, AlignPhase};
use padnav_messages::{AlignHandoff, AlignState, ImuSample, Message, OpticalAzimuth};

/// Counters of the service.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ServiceCounters {
    /// The IMU decoder's counts (accepted, missing, gaps, duplicates, out of order, corrupt).
    pub imu: ImuCounters,
    /// Increments rejected by the pad plausibility limits (non-finite, spikes).
    pub implausible: u64,
    pub optical_accepted: u64,
    /// Optical messages with a bad CRC or a non-finite azimuth.
    pub optical_rejected: u64,
    /// `align/state` messages produced.
    pub states_published: u64,
    /// Onsets of a stuck gyro axis found in fine alignment ([`stuck`]).
    pub stuck_detections: u64,
}

/// The alignment service's message-level logic (what the process shell and in-process
/// runners call).
#[derive(Debug, Clone)]
pub struct AlignmentService {
    params: AlignParams,
    aligner: Aligner,
    decoder: ImuDecoder,
    c_s_b: Matrix3<f64>,
    seq: u64,
    last_sample_seq: u64,
    last_t_sample_ns: i64,
    /// The last consumed IMU sample (its counts go into the handoff).
    last_sample: ImuSample,
    implausible: u64,
    optical_accepted: u64,
    optical_rejected: u64,
    resumed: bool,
    imu_fault: bool,
    /// Stuck gyro axis monitor (fine alignment); a flagged axis sets IMU_FAULT.
    stuck: StuckAxisMonitor,
    /// Bias (S, rad/s) the expected rate uses while an axis is (or was just) flagged: the
    /// loop's integrator would otherwise absorb the stuck axis's missing rate at K2 and the
    /// flag drop by itself. Released once the live bias is back within the budget of it.
    stuck_bias_hold_s: Option<Vector3<f64>>,
    stuck_bias_bound_radps: f64,
    stuck_settle_intervals: u64,
    /// The pulse weights of the last accepted IMU sample (the covariance's quantization).
    pulses: Pulses,
}

impl AlignmentService {
    /// The service of a flight configuration (the datasheet, the site, the gains: never
    /// the simulated world).
    pub fn new(fs: &FlightSoftware) -> AlignmentService {
        let params = AlignParams::from_flight(fs);
        let budget = StuckBudget::from_flight(fs);
        let pulses = Pulses {
            gyro_quantum_rad: params.gyro_quantum_rad,
            accel_quantum_mps: params.accel_quantum_mps,
        };
        AlignmentService {
            stuck: StuckAxisMonitor::from_flight(fs),
            stuck_bias_hold_s: None,
            stuck_bias_bound_radps: budget.bias_bound_radps,
            stuck_settle_intervals: stuck::bias_settle_intervals(
                params.k1,
                params.k2,
                budget.attitude_bound_rad,
                budget.bias_bound_radps,
                params.dt_s,
            ),
            aligner: Aligner::new(&params),
            c_s_b: params.c_s_b,
            params,
            decoder: ImuDecoder::new(),
            seq: 0,
            last_sample_seq: 0,
            last_t_sample_ns: 0,
            last_sample: ImuSample::default(),
            implausible: 0,
            optical_accepted: 0,
            optical_rejected: 0,
            resumed: false,
            imu_fault: false,
            pulses,
        }
    }

    /// **Test mode of the simulated chain** (see
    /// [`Aligner::set_coarse_perturbation_for_test`]): the world's perturbation of the
    /// coarse result, roll, pitch, yaw (rad).
    pub fn with_coarse_perturbation_for_test(mut self, roll_pitch_yaw_rad: [f64; 3]) -> Self {
        self.aligner
            .set_coarse_perturbation_for_test(roll_pitch_yaw_rad);
        self
    }

    pub fn params(&self) -> &AlignParams {
        &self.params
    }

    pub fn aligner(&self) -> &Aligner {
        &self.aligner
    }

    /// The uncertainty of the current estimate with the IMU's own pulse weights (`None`
    /// during coarse alignment).
    pub fn uncertainty(&self) -> Option<Uncertainty> {
        self.aligner.uncertainty(&self.pulses)
    }

    /// An optical azimuth measurement; rejected (and counted) if its CRC or value is bad.
    pub fn on_optical(&mut self, m: &OpticalAzimuth) {
        if m.crc_ok() && self.aligner.set_optical(m.yaw_rad, m.sigma_rad) {
            self.optical_accepted += 1;
        } else {
            self.optical_rejected += 1;
        }
    }

    /// One IMU sample. Returns the sealed `align/state` for every accepted sample (the first
    /// one included: it sets the count reference), `None` for a corrupt, duplicate,
    /// out-of-order or implausible one.
    pub fn on_imu(&mut self, s: &ImuSample) -> Option<AlignState> {
        let dt_s = self.params.dt_s;
        let intake = self.decoder.push_checked(s, |dth, dv, n| {
            let span_s = n as f64 * dt_s;
            let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            let f = norm(dv) / span_s;
            // written so that NaN fails
            norm(dth) <= PAD_MAX_RATE_RADPS * span_s
                && (PAD_MIN_SPECIFIC_FORCE_MPS2..=PAD_MAX_SPECIFIC_FORCE_MPS2).contains(&f)
        });
        match intake {
            ImuIntake::First => {}
            ImuIntake::Step {
                dtheta_s_rad,
                dv_s_mps,
                intervals,
            } => {
                let dtheta_b = self.c_s_b * Vector3::from(dtheta_s_rad);
                let dv_b = self.c_s_b * Vector3::from(dv_s_mps);
                // with the estimate at the start of the interval; fine alignment only
                let expected = self.expected_dtheta_s(intervals);
                if !self.aligner.step(&dtheta_b, &dv_b, intervals) {
                    self.implausible += 1;
                    return None;
                }
                if let Some((expected_s, bias_s)) = expected {
                    self.watch_stuck(dtheta_s_rad, expected_s, bias_s, intervals);
                }
            }
            // while the input is flagged faulty, a refused sample still publishes the held
            // state with IMU_FAULT, so the flag shows at the sample rate
            ImuIntake::Implausible if self.imu_fault => return Some(self.state()),
            ImuIntake::Duplicate
            | ImuIntake::OutOfOrder
            | ImuIntake::Corrupt
            | ImuIntake::NonFinite
            | ImuIntake::Implausible => return None,
        }
        self.last_sample_seq = s.header.seq;
        self.last_t_sample_ns = s.header.t_sample_ns;
        // the decoder has checked the pulse weights (finite, > 0)
        self.pulses = Pulses {
            gyro_quantum_rad: s.gyro_quantum_rad,
            accel_quantum_mps: s.accel_quantum_mps,
        };
        self.last_sample = *s;
        Some(self.state())
    }

    /// The gyro increment in S expected over `intervals` on a still pad,
    /// `C_S^Bᵀ (Ĉ_B^Nᵀ w_ie^N + b̂_g^B) n T`, and the bias (S) in it; `None` outside fine
    /// alignment (during coarse alignment `Ĉ_B^N` is not known yet). The bias is the loop's
    /// estimate once it has settled, zero before (the budget's bias term covers the bias),
    /// or the one held since an axis was flagged.
    fn expected_dtheta_s(&mut self, intervals: u64) -> Option<([f64; 3], Vector3<f64>)> {
        if self.aligner.phase() != Phase::Fine {
            return None;
        }
        let snap = self.aligner.snapshot();
        let live_s = if snap.fine_intervals >= self.stuck_settle_intervals {
            self.c_s_b.tr_mul(&snap.bias_gyro_b_radps)
        } else {
            Vector3::zeros()
        };
        let bias_s = match self.stuck_bias_hold_s {
            Some(h)
                if self.stuck.flagged().is_some()
                    || (live_s - h).amax() > self.stuck_bias_bound_radps =>
            {
                h
            }
            _ => {
                self.stuck_bias_hold_s = None;
                live_s
            }
        };
        let w_b = snap.c_b_n.tr_mul(&self.params.w_ie_n_radps);
        let w_s = self.c_s_b.tr_mul(&w_b) + bias_s;
        let span_s = intervals.max(1) as f64 * self.params.dt_s;
        Some(((w_s * span_s).into(), bias_s))
    }

    fn watch_stuck(
        &mut self,
        measured_s: [f64; 3],
        expected_s: [f64; 3],
        bias_s: Vector3<f64>,
        intervals: u64,
    ) {
        if self.stuck.push(measured_s, expected_s, intervals).is_some()
            && self.stuck_bias_hold_s.is_none()
        {
            self.stuck_bias_hold_s = Some(bias_s);
        }
    }

    /// The gyro axis found stuck now (S axis and window residual), if any; while one is,
    /// the states carry [`status::IMU_FAULT`].
    pub fn stuck_axis(&self) -> Option<StuckAxis> {
        self.stuck.flagged()
    }

    /// The stuck-axis monitor (window, threshold, current residuals).
    pub fn stuck_monitor(&self) -> &StuckAxisMonitor {
        &self.stuck
    }

    fn rejected(&self) -> u64 {
        let c = self.decoder.counters();
        c.corrupt + c.duplicates + c.out_of_order + c.nonfinite + c.implausible + self.implausible
    }

    /// Flag the IMU input faulty (a frozen stream, found by the shell's monitor): later
    /// states carry [`status::IMU_FAULT`] until it is cleared.
    pub fn set_imu_fault(&mut self, on: bool) {
        self.imu_fault = on;
    }

    fn status_bits(&self) -> u32 {
        let mut st = status::VALID;
        if self.resumed {
            st |= status::RESUMED;
        }
        if self.imu_fault || self.stuck.flagged().is_some() {
            st |= status::IMU_FAULT;
        }
        if self.optical_accepted == 0 && !self.resumed && self.aligner.phase() == Phase::Fine {
            // no theodolite reading ever arrived: the azimuth is the gyrocompass's (coarse
            // alignment's fallback, tens of arcmin instead of the theodolite's 2″)
            st |= status::AZIMUTH_GYROCOMPASS;
        }
        st
    }

    fn state(&mut self) -> AlignState {
        let snap = self.aligner.snapshot();
        let (r, p, y) = padnav_frames::rot::euler321_from_dcm(&snap.c_b_n);
        let mut m = AlignState {
            phase: match snap.phase {
                Phase::Coarse => AlignPhase::Coarse as u32,
                Phase::Fine => AlignPhase::Fine as u32,
            },
            filter: filter_code(snap.filter),
            c_b_n: rows(&snap.c_b_n),
            rpy_rad: [r, p, y],
            bias_gyro_b_radps: snap.bias_gyro_b_radps.into(),
            bias_accel_b_mps2: snap.bias_accel_b_mps2.into(),
            bias_accel_vertical_mps2: snap.bias_accel_vertical_mps2,
            vz_mps: snap.vz_mps,
            err_filtered_rad: snap.err_filtered_rad.into(),
            samples_used: snap.samples_used,
            samples_rejected: self.rejected(),
            ..Default::default()
        };
        m.header.seq = self.seq;
        m.header.sample_seq = self.last_sample_seq;
        m.header.t_sample_ns = self.last_t_sample_ns;
        m.header.status = self.status_bits();
        m.seal();
        self.seq += 1;
        m
    }

    /// The frozen state at the last consumed sample, for navigation. `liftoff_source`:
    /// 1 = commanded by the sequencer, 2 = detected from the accelerometers. Status VALID
    /// once fine alignment runs, DEGRADED (not VALID) if liftoff comes during coarse.
    pub fn handoff(&self, liftoff_source: u32) -> AlignHandoff {
        let snap = self.aligner.snapshot();
        let q = self.aligner.quality(&self.pulses);
        let mut h = AlignHandoff {
            filter: filter_code(snap.filter),
            liftoff_source,
            c_b_n: rows(&snap.c_b_n),
            bias_gyro_b_radps: snap.bias_gyro_b_radps.into(),
            bias_accel_b_mps2: snap.bias_accel_b_mps2.into(),
            bias_accel_vertical_mps2: snap.bias_accel_vertical_mps2,
            lat_rad: self.params.lat_rad,
            lon_rad: self.params.lon_rad,
            h_m: self.params.h_m,
            tilt_sigma_rad: q.tilt_sigma_rad,
            yaw_sigma_rad: q.yaw_sigma_rad,
            vz_mps: snap.vz_mps,
            residual_rad: q.residual_rad,
            // the counts of the handoff's own sample: the navigation's reference
            imu_gyro_counts: self.last_sample.gyro_counts,
            imu_accel_counts: self.last_sample.accel_counts,
            imu_gyro_quantum_rad: self.last_sample.gyro_quantum_rad,
            imu_accel_quantum_mps: self.last_sample.accel_quantum_mps,
            ..Default::default()
        };
        if let Some(u) = self.aligner.uncertainty(&self.pulses) {
            let block = |i: usize, j: usize| {
                let b = u.p.fixed_view::<3, 3>(i, j);
                [0, 1, 2].map(|r| [b[(r, 0)], b[(r, 1)], b[(r, 2)]])
            };
            h.p_att_rad2 = block(0, 0);
            h.p_att_bg_rad2ps = block(0, 3);
            h.p_bg_rad2ps2 = block(3, 3);
            h.p_att_ba_radmps2 = block(0, 6);
            h.p_bg_ba_radmps3 = block(3, 6);
            h.p_ba_m2ps4 = block(6, 6);
        }
        h.header.seq = 0;
        h.header.sample_seq = self.last_sample_seq;
        h.header.t_sample_ns = self.last_t_sample_ns;
        h.header.status = match snap.phase {
            Phase::Fine => self.status_bits() | status::IN_FLIGHT,
            Phase::Coarse => {
                (self.status_bits() & !status::VALID) | status::DEGRADED | status::IN_FLIGHT
            }
        };
        h.seal();
        h
    }

    pub fn snapshot(&self) -> AlignSnapshot {
        self.aligner.snapshot()
    }

    /// Resume from a saved state (restart); later states carry the RESUMED bit.
    pub fn restore(&mut self, s: &AlignSnapshot) -> Result<(), RestoreError> {
        self.aligner.restore(s)?;
        self.stuck.reset();
        self.stuck_bias_hold_s = None;
        self.resumed = true;
        Ok(())
    }

    /// Resume a restarted service: the estimator from `snap`, the count reference from
    /// `last` (the sample `snap` is valid at), the next state's sequence number `next_seq`.
    pub fn resume(
        &mut self,
        snap: &AlignSnapshot,
        last: &ImuSample,
        next_seq: u64,
    ) -> Result<(), RestoreError> {
        self.restore(snap)?;
        self.decoder = ImuDecoder::starting_at(last);
        self.last_sample_seq = last.header.seq;
        self.last_t_sample_ns = last.header.t_sample_ns;
        self.last_sample = *last;
        self.seq = next_seq;
        Ok(())
    }

    /// The last IMU sample integrated (the count reference), once there is one.
    pub fn last_imu(&self) -> Option<&ImuSample> {
        self.decoder.last()
    }

    /// `header.seq` of the next `align/state`.
    pub fn next_state_seq(&self) -> u64 {
        self.seq
    }

    pub fn counters(&self) -> ServiceCounters {
        ServiceCounters {
            imu: self.decoder.counters(),
            implausible: self.implausible,
            optical_accepted: self.optical_accepted,
            optical_rejected: self.optical_rejected,
            states_published: self.seq,
            stuck_detections: self.stuck.detections(),
        }
    }
}

fn filter_code(f: FilterKind) -> u32 {
    match f {
        FilterKind::Pi => status::FilterId::Pi as u32,
        FilterKind::Kf => status::FilterId::Kf as u32,
        FilterKind::PiScheduled => status::FilterId::PiScheduled as u32,
    }
}

fn rows(c: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [c[(0, 0)], c[(0, 1)], c[(0, 2)]],
        [c[(1, 0)], c[(1, 1)], c[(1, 2)]],
        [c[(2, 0)], c[(2, 1)], c[(2, 2)]],
    ]
}
