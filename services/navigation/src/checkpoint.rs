//! The navigation's checkpoint: what a restarted navigation process resumes from (written by
//! the node shell every second in flight when the scenario restarts the service; see
//! `padnav_runtime::restart`). Plain numbers in SI, JSON on disk.

use crate::covariance::{Mat15, NavCovariance, NoiseDensities};
use crate::{NavCounters, NavSnapshot, ServiceSnapshot};
use nalgebra::{Matrix3, Vector3};
use padnav_messages::ImuSample;

/// Why a checkpoint cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("checkpoint field `{0}` is malformed")]
    Malformed(&'static str),
}

/// [`ServiceSnapshot`] as plain numbers.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NavCheckpoint {
    /// Position in ECEF (m).
    pub r_e_m: [f64; 3],
    /// Earth-relative velocity in ECEF (m/s).
    pub v_e_mps: [f64; 3],
    /// `C_B^E`, row-major.
    pub c_b_e: [[f64; 3]; 3],
    pub bias_gyro_b_radps: [f64; 3],
    pub bias_accel_b_mps2: [f64; 3],
    /// Bias-compensated increments of the previous step (coning/sculling terms).
    pub prev_dtheta_b_rad: [f64; 3],
    pub prev_dv_b_mps: [f64; 3],
    pub prev_intervals: u64,
    pub intervals_total: u64,
    /// The last IMU sample integrated (its bytes, `#[repr(C)]`): the count reference.
    pub last_sample: Vec<u8>,
    pub handoff_seq: u64,
    pub first_integrated_seq: Option<u64>,
    pub counters: NavCounters,
    pub next_out_seq: u64,
    pub degraded: bool,
    /// The error covariance (absent: not known; a checkpoint of before it resumes with the
    /// 1σ unknown).
    #[serde(default)]
    pub covariance: Option<CovarianceCheckpoint>,
}

/// [`NavCovariance`] as plain numbers.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CovarianceCheckpoint {
    /// The 15 × 15 covariance, row-major.
    pub p: Vec<f64>,
    /// What the next propagation has accumulated: specific-force increment in E (m/s),
    /// time (s), nominal intervals.
    pub pending_dv_e_mps: [f64; 3],
    pub pending_t_s: f64,
    pub pending_intervals: u64,
    /// The white noises it grows with (rad/√s, m/s/√s).
    pub arw_rad_per_rts: f64,
    pub vrw_mps_per_rts: f64,
}

fn rows(c: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [c[(0, 0)], c[(0, 1)], c[(0, 2)]],
        [c[(1, 0)], c[(1, 1)], c[(1, 2)]],
        [c[(2, 0)], c[(2, 1)], c[(2, 2)]],
    ]
}

impl NavCheckpoint {
    pub fn new(s: &ServiceSnapshot) -> Self {
        let n = &s.nav;
        NavCheckpoint {
            r_e_m: n.r_e_m.into(),
            v_e_mps: n.v_e_mps.into(),
            c_b_e: rows(&n.c_b_e),
            bias_gyro_b_radps: n.bias_gyro_b_radps.into(),
            bias_accel_b_mps2: n.bias_accel_b_mps2.into(),
            prev_dtheta_b_rad: n.prev_dtheta_b_rad.into(),
            prev_dv_b_mps: n.prev_dv_b_mps.into(),
            prev_intervals: n.prev_intervals,
            intervals_total: n.intervals_total,
            last_sample: bytemuck::bytes_of(&s.last_sample).to_vec(),
            handoff_seq: s.handoff_seq,
            first_integrated_seq: s.first_integrated_seq,
            counters: s.counters,
            next_out_seq: s.next_out_seq,
            degraded: s.degraded,
            covariance: s.covariance.as_ref().map(|c| {
                let (dv, t, n) = c.pending();
                let (p, noise) = (c.matrix(), c.noise());
                CovarianceCheckpoint {
                    p: (0..225).map(|k| p[(k / 15, k % 15)]).collect(),
                    pending_dv_e_mps: dv.into(),
                    pending_t_s: t,
                    pending_intervals: n,
                    arw_rad_per_rts: noise.arw_rad_per_rts,
                    vrw_mps_per_rts: noise.vrw_mps_per_rts,
                }
            }),
        }
    }

    pub fn snapshot(&self) -> Result<ServiceSnapshot, CheckpointError> {
        let last_sample: ImuSample = bytemuck::try_pod_read_unaligned(&self.last_sample)
            .map_err(|_| CheckpointError::Malformed("last_sample"))?;
        let finite = self
            .r_e_m
            .iter()
            .chain(&self.v_e_mps)
            .chain(self.c_b_e.iter().flatten())
            .all(|v| v.is_finite());
        if !finite {
            return Err(CheckpointError::Malformed("r_e_m / v_e_mps / c_b_e"));
        }
        let covariance = match &self.covariance {
            None => None,
            Some(k) => {
                let ok = k.p.len() == 225
                    && k.p.iter().all(|v| v.is_finite())
                    && k.pending_dv_e_mps.iter().all(|v| v.is_finite())
                    && k.pending_t_s.is_finite()
                    && k.arw_rad_per_rts.is_finite()
                    && k.vrw_mps_per_rts.is_finite();
                if !ok {
                    return Err(CheckpointError::Malformed("covariance"));
                }
                let mut c = NavCovariance::from_matrix(
                    &Mat15::from_fn(|i, j| k.p[i * 15 + j]),
                    NoiseDensities {
                        arw_rad_per_rts: k.arw_rad_per_rts,
                        vrw_mps_per_rts: k.vrw_mps_per_rts,
                    },
                );
                c.set_pending(
                    Vector3::from(k.pending_dv_e_mps),
                    k.pending_t_s,
                    k.pending_intervals,
                );
                Some(c)
            }
        };
        let c = &self.c_b_e;
        Ok(ServiceSnapshot {
            nav: NavSnapshot {
                r_e_m: Vector3::from(self.r_e_m),
                v_e_mps: Vector3::from(self.v_e_mps),
                c_b_e: Matrix3::from_fn(|i, j| c[i][j]),
                bias_gyro_b_radps: Vector3::from(self.bias_gyro_b_radps),
                bias_accel_b_mps2: Vector3::from(self.bias_accel_b_mps2),
                prev_dtheta_b_rad: Vector3::from(self.prev_dtheta_b_rad),
                prev_dv_b_mps: Vector3::from(self.prev_dv_b_mps),
                prev_intervals: self.prev_intervals,
                intervals_total: self.intervals_total,
            },
            last_sample,
            handoff_seq: self.handoff_seq,
            first_integrated_seq: self.first_integrated_seq,
            counters: self.counters,
            next_out_seq: self.next_out_seq,
            degraded: self.degraded,
            covariance,
        })
    }
}
