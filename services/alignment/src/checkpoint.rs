//! The alignment's checkpoint: what a restarted alignment process resumes from (written by
//! the node shell every second when the scenario restarts the service; see
//! `padnav_runtime::restart`). Plain numbers in SI, JSON on disk.

use crate::{AlignSnapshot, Phase, KF_STATES};
use nalgebra::{Matrix3, Vector3};
use padnav_flight::FilterKind;
use padnav_messages::ImuSample;

/// Why a checkpoint cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("checkpoint field `{0}` is malformed")]
    Malformed(&'static str),
}

/// The estimator's state at a sample, the IMU sample it is valid at, and the node's
/// sequence state.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AlignCheckpoint {
    /// `coarse` or `fine`.
    pub phase: String,
    /// `pi` or `kf`.
    pub filter: String,
    /// `C_B^N`, row-major.
    pub c_b_n: [[f64; 3]; 3],
    pub bias_gyro_b_radps: [f64; 3],
    pub bias_accel_b_mps2: [f64; 3],
    pub bias_accel_vertical_mps2: f64,
    pub vz_mps: f64,
    pub err_filtered_rad: [f64; 3],
    pub samples_used: u64,
    pub intervals_used: u64,
    pub fine_intervals: u64,
    pub yaw_ref_rad: Option<f64>,
    pub reference_ready: bool,
    pub kf_p_diag: Option<Vec<f64>>,
    /// The last IMU sample integrated (its bytes, `#[repr(C)]`): the count reference.
    pub last_sample: Vec<u8>,
    /// `header.seq` of the next `align/state`.
    pub next_state_seq: u64,
    /// The liftoff sample the sequencer armed.
    pub liftoff_sample: u64,
}

impl AlignCheckpoint {
    pub fn new(s: &AlignSnapshot, last: &ImuSample, next_state_seq: u64, liftoff: u64) -> Self {
        let m = |c: &Matrix3<f64>| {
            [
                [c[(0, 0)], c[(0, 1)], c[(0, 2)]],
                [c[(1, 0)], c[(1, 1)], c[(1, 2)]],
                [c[(2, 0)], c[(2, 1)], c[(2, 2)]],
            ]
        };
        AlignCheckpoint {
            phase: match s.phase {
                Phase::Coarse => "coarse",
                Phase::Fine => "fine",
            }
            .into(),
            filter: match s.filter {
                FilterKind::Pi => "pi",
                FilterKind::PiScheduled => "pi-scheduled",
                FilterKind::Kf => "kf",
            }
            .into(),
            c_b_n: m(&s.c_b_n),
            bias_gyro_b_radps: s.bias_gyro_b_radps.into(),
            bias_accel_b_mps2: s.bias_accel_b_mps2.into(),
            bias_accel_vertical_mps2: s.bias_accel_vertical_mps2,
            vz_mps: s.vz_mps,
            err_filtered_rad: s.err_filtered_rad.into(),
            samples_used: s.samples_used,
            intervals_used: s.intervals_used,
            fine_intervals: s.fine_intervals,
            yaw_ref_rad: s.yaw_ref_rad,
            reference_ready: s.reference_ready,
            kf_p_diag: s.kf_p_diag.map(|d| d.to_vec()),
            last_sample: bytemuck::bytes_of(last).to_vec(),
            next_state_seq,
            liftoff_sample: liftoff,
        }
    }

    /// The snapshot and the count-reference sample.
    pub fn snapshot(&self) -> Result<(AlignSnapshot, ImuSample), CheckpointError> {
        let phase = match self.phase.as_str() {
            "coarse" => Phase::Coarse,
            "fine" => Phase::Fine,
            _ => return Err(CheckpointError::Malformed("phase")),
        };
        let filter = match self.filter.as_str() {
            "pi" => FilterKind::Pi,
            "pi-scheduled" => FilterKind::PiScheduled,
            "kf" => FilterKind::Kf,
            _ => return Err(CheckpointError::Malformed("filter")),
        };
        let kf_p_diag = match &self.kf_p_diag {
            None => None,
            Some(v) => Some(
                <[f64; KF_STATES]>::try_from(v.as_slice())
                    .map_err(|_| CheckpointError::Malformed("kf_p_diag"))?,
            ),
        };
        let last: ImuSample = bytemuck::try_pod_read_unaligned(&self.last_sample)
            .map_err(|_| CheckpointError::Malformed("last_sample"))?;
        let c = &self.c_b_n;
        Ok((
            AlignSnapshot {
                phase,
                filter,
                c_b_n: Matrix3::from_fn(|i, j| c[i][j]),
                bias_gyro_b_radps: Vector3::from(self.bias_gyro_b_radps),
                bias_accel_b_mps2: Vector3::from(self.bias_accel_b_mps2),
                bias_accel_vertical_mps2: self.bias_accel_vertical_mps2,
                vz_mps: self.vz_mps,
                err_filtered_rad: Vector3::from(self.err_filtered_rad),
                samples_used: self.samples_used,
                intervals_used: self.intervals_used,
                fine_intervals: self.fine_intervals,
                yaw_ref_rad: self.yaw_ref_rad,
                reference_ready: self.reference_ready,
                kf_p_diag,
            },
            last,
        ))
    }
}
