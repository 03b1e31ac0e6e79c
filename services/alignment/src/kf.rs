//! Kalman-filter baseline (ALGORITHMS.md "Fine alignment: Kalman filter baseline"): a
//! discrete error-state filter on the 10-state pad model with closed-loop feedback.
//!
//! States (indices): `0` δV_z (estimate − true, m/s); `1..4` γ^N, the small rotation from
//! the estimate to the truth, `C ≈ (I + [γ×]) Ĉ` (rad); `4..7` δb_g^B = b_g − b̂_g (rad/s);
//! `7..10` δb_a^B = b_a − b̂_a (m/s²). Continuous model (derived in the module tests):
//! `δV̇_z = Ĉ(3,:) δb_a`, `γ̇ = −w_ie^N × γ − Ĉ δb_g`, `ḃ = 0`.
//!
//! Discretization, chosen for cost: `Φ = I + F T` (the neglected `F²T²/2` terms are
//! `(W_ie T)² ≈ 5e-13` relative), applied sparsely as `P + AP + (AP)ᵀ + APAᵀ` with
//! `A = F T` (only rows 0..4 of `A` are non-zero); `Q = diag(q_v, q_γ, q_γ, q_γ, 0…) T`.
//! Measurements `z = [V̂_z − 0, e]` with `H = [I_4 0]` and diagonal `R`, processed as four
//! sequential scalar updates (exactly equivalent to the batch update for diagonal `R`), each
//! a symmetric rank-one downdate `P ← P − u uᵀ`, `u = P_{:,i}/√s`, which keeps `P` exactly
//! symmetric. Every sample, no allocation. The brief suggested nalgebra's `SMatrix`; a plain
//! `[[f64; 10]; 10]` measured faster here (whole-row loops, no index arithmetic).
//!
//! The attitude measurement is the reference error `e` passed through the PI loop's own
//! first-order LPF (ALGORITHMS.md step 3, `α = 1 − exp(−T/τ)`, `[alignment] lpf_tau_s`), so
//! the two estimators see the same input ([`Kf::filtered_attitude_error`]). The 1 s tilt
//! window nulls a 1 Hz sway but not another frequency: 1.5 cm at 0.8 Hz leaves a window-mean
//! tilt ripple of `A(2πf)² · sinc(πfT_w) / g` ≈ 1,900″ at 0.8 Hz, which an unfiltered KF takes
//! as measurement (issue 20: its steady roll then sat 1.5″ from the PI loop's and wandered by
//! ±5″). The LPF divides that ripple by `√(1 + (2πfτ)²)` ≈ 10. Because the filter runs
//! closed loop, the LPF's state is kept relative to the current estimate: every feedback
//! `Ĉ ← exp([γ̂×]) Ĉ` lowers every past error by γ̂, so the state is shifted by −γ̂ too
//! ([`Kf::follow_feedback`]); the measurement is then the current error plus the filtered
//! reference noise, lagged only by what the true error does within τ (`τ·|γ̇|` ≈ 0.04″ for
//! 0.02 deg/h of bias error) — no loop-delay pole as in the PI loop's `τs³ + s² + K1 s + K2`.
//! The LPF runs from the first full tilt window of coarse alignment, on the reference itself
//! (there is no estimate yet; B holds still on the pad), and at fine start its state becomes
//! the error of that filtered reference against the estimate ([`Kf::start_attitude_filter`]):
//! starting it on one raw sample would put up to the whole ripple (1,900″ in the case above)
//! into the first, highest-gain updates — measured, the steady roll then sat 5.3″ off — and
//! starting it from zero would feed them a 2 s ramp instead of the initial error (0.5″ off).
//! A unity-DC-gain LPF leaves the low-frequency noise density, which is what `R·T` stands
//! for, unchanged, so `R` is not rescaled.

use crate::params::KfParams;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Number of error states.
pub const KF_STATES: usize = 10;
/// Index of the first attitude state.
const IG: usize = 1;
/// Index of the first gyro-bias state.
const IBG: usize = 4;
/// Index of the first accel-bias state.
const IBA: usize = 7;

pub(crate) type Mat10 = SMatrix<f64, KF_STATES, KF_STATES>;
pub(crate) type Vec10 = SVector<f64, KF_STATES>;

/// Covariance and noise of the baseline filter. `P` is a plain row-major array so the
/// fixed-size loops below compile without bounds checks and vectorize along rows.
#[derive(Debug, Clone)]
pub(crate) struct Kf {
    p: [[f64; KF_STATES]; KF_STATES],
    /// Measurement variances: V_z, tilt (N, E), yaw (D).
    r: [f64; 4],
    /// Process noise spectral densities: V_z, attitude.
    q_v: f64,
    q_att: f64,
    p0: [f64; KF_STATES],
    /// LPF state of the attitude measurement, relative to the current estimate (rad, N);
    /// `None` until the first reference error of this fine alignment.
    e_f: Option<Vector3<f64>>,
    /// The same LPF on the tilt window's summed Δv during coarse alignment (m/s, B).
    dv_ref_f: Option<Vector3<f64>>,
}

fn diag(d: &[f64; KF_STATES]) -> [[f64; KF_STATES]; KF_STATES] {
    let mut p = [[0.0; KF_STATES]; KF_STATES];
    for i in 0..KF_STATES {
        p[i][i] = d[i];
    }
    p
}

impl Kf {
    pub(crate) fn new(k: &KfParams) -> Self {
        let a = k.init_attitude_rad.powi(2);
        let g = k.init_gyro_bias_radps.powi(2);
        let b = k.init_accel_bias_mps2.powi(2);
        // V̂_z starts at the known pad value 0: its uncertainty is the measurement's.
        let v = k.meas_vz_mps.powi(2);
        let p0 = [v, a, a, a, g, g, g, b, b, b];
        Kf {
            p: diag(&p0),
            r: [
                k.meas_vz_mps.powi(2),
                k.meas_tilt_rad.powi(2) * k.tilt_correlation_samples as f64,
                k.meas_tilt_rad.powi(2) * k.tilt_correlation_samples as f64,
                k.meas_yaw_rad.powi(2) * k.yaw_correlation_samples as f64,
            ],
            q_v: k.q_vrw_mps_per_rts.powi(2),
            q_att: k.q_arw_rad_per_rts.powi(2),
            p0,
            e_f: None,
            dv_ref_f: None,
        }
    }

    /// Back to the initial covariance (start of fine alignment); the measurement LPF restarts.
    pub(crate) fn reset(&mut self) {
        self.p = diag(&self.p0);
        self.e_f = None;
    }

    /// Covariance from a diagonal (restore after a restart; correlations are rebuilt by
    /// the filter within its own time constants). The measurement LPF restarts on the first
    /// reference error after the restore (the tilt window refills first).
    pub(crate) fn set_diagonal(&mut self, d: &[f64; KF_STATES]) {
        self.p = diag(d);
        self.e_f = None;
    }

    /// The attitude measurement of this sample: the reference error `e` (rad, N) through the
    /// first-order LPF `e_f ← e_f + α (e − e_f)` (the PI loop's step 3; `alpha` = 1 passes `e`
    /// through). Without a started filter (a coarse phase shorter than the tilt window, a
    /// restore) the first error starts it.
    #[inline]
    pub(crate) fn filtered_attitude_error(&mut self, e: &Vector3<f64>, alpha: f64) -> Vector3<f64> {
        let f = match self.e_f {
            Some(f) => f + (e - f) * alpha,
            None => *e,
        };
        self.e_f = Some(f);
        f
    }

    /// Coarse alignment, every sample with a full tilt window: the same LPF on the window's
    /// summed specific force in B (`dv_window_b_mps`), so the measurement filter has its
    /// state at fine start ([`Kf::start_attitude_filter`]) instead of starting on one raw
    /// sample or from zero. (On the pad B holds still to within the sway, so filtering the
    /// reference itself is filtering the error against a fixed estimate.)
    #[inline]
    pub(crate) fn prefilter_reference(&mut self, dv_window_b_mps: &Vector3<f64>, alpha: f64) {
        self.dv_ref_f = Some(match self.dv_ref_f {
            Some(f) => f + (dv_window_b_mps - f) * alpha,
            None => *dv_window_b_mps,
        });
    }

    /// The coarse phase's filtered window sum of Δv (m/s, B), if the window ever filled.
    pub(crate) fn prefiltered_reference(&self) -> Option<Vector3<f64>> {
        self.dv_ref_f
    }

    /// Start the measurement LPF at fine start on `e0_rad`, the error between the reference
    /// built from [`Kf::prefiltered_reference`] and the estimate.
    pub(crate) fn start_attitude_filter(&mut self, e0_rad: &Vector3<f64>) {
        self.e_f = Some(*e0_rad);
    }

    /// Keep the LPF state relative to the estimate after the feedback `Ĉ ← exp([γ̂×]) Ĉ`:
    /// every error it holds is lowered by `γ̂` (to first order; the second-order remainder
    /// `|e_f||γ̂|` is below 1e-7 rad even in the first corrections).
    #[inline]
    pub(crate) fn follow_feedback(&mut self, gamma_rad: &Vector3<f64>) {
        if let Some(f) = &mut self.e_f {
            *f -= gamma_rad;
        }
    }

    pub(crate) fn diagonal(&self) -> [f64; KF_STATES] {
        let mut d = [0.0; KF_STATES];
        for (i, v) in d.iter_mut().enumerate() {
            *v = self.p[i][i];
        }
        d
    }

    /// One covariance entry.
    #[inline]
    pub(crate) fn p(&self, i: usize, j: usize) -> f64 {
        self.p[i][j]
    }

    /// The covariance as a matrix (tests, reports).
    #[allow(dead_code)]
    pub(crate) fn p_matrix(&self) -> Mat10 {
        Mat10::from_fn(|i, j| self.p[i][j])
    }

    /// `P ← Φ P Φᵀ + Q T` with `Φ = I + A`, `A = F T` for attitude `c` (C_B^N), earth rate
    /// `w` (N) and interval `dt`.
    #[inline]
    pub(crate) fn propagate(&mut self, c: &Matrix3<f64>, w: &Vector3<f64>, dt: f64) {
        let p = &mut self.p;
        // Non-zero blocks of A: A[0, 7..10] = T c3; A[1..4, 1..4] = −T [w×]; A[1..4, 4..7] = −T Ĉ.
        let c3 = [c[(2, 0)] * dt, c[(2, 1)] * dt, c[(2, 2)] * dt];
        // −T[w×] rows: [0, w_z, −w_y], [−w_z, 0, w_x], [w_y, −w_x, 0] (times T)
        let (wx, wy, wz) = (w.x * dt, w.y * dt, w.z * dt);
        let aw = [[0.0, wz, -wy], [-wz, 0.0, wx], [wy, -wx, 0.0]];
        let mut ac = [[0.0; 3]; 3];
        for (i, row) in ac.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = -c[(i, j)] * dt;
            }
        }
        // AP (rows 0..4, all 10 columns), from the old P, row by row.
        let mut ap = [[0.0; KF_STATES]; 4];
        for k in 0..KF_STATES {
            ap[0][k] = c3[0] * p[IBA][k] + c3[1] * p[IBA + 1][k] + c3[2] * p[IBA + 2][k];
        }
        for i in 0..3 {
            for k in 0..KF_STATES {
                ap[1 + i][k] = aw[i][0] * p[IG][k]
                    + aw[i][1] * p[IG + 1][k]
                    + aw[i][2] * p[IG + 2][k]
                    + ac[i][0] * p[IBG][k]
                    + ac[i][1] * p[IBG + 1][k]
                    + ac[i][2] * p[IBG + 2][k];
            }
        }
        // (AP)Aᵀ: a 4×4 block.
        let mut apa = [[0.0; 4]; 4];
        for (row, r) in apa.iter_mut().zip(ap.iter()) {
            row[0] = r[IBA] * c3[0] + r[IBA + 1] * c3[1] + r[IBA + 2] * c3[2];
            for i in 0..3 {
                row[1 + i] = r[IG] * aw[i][0]
                    + r[IG + 1] * aw[i][1]
                    + r[IG + 2] * aw[i][2]
                    + r[IBG] * ac[i][0]
                    + r[IBG + 1] * ac[i][1]
                    + r[IBG + 2] * ac[i][2];
            }
        }
        for a in 0..4 {
            for b in a..4 {
                let v = p[a][b] + ap[a][b] + ap[b][a] + apa[a][b];
                p[a][b] = v;
                p[b][a] = v;
            }
            for k in 4..KF_STATES {
                let v = p[a][k] + ap[a][k];
                p[a][k] = v;
                p[k][a] = v;
            }
        }
        p[0][0] += self.q_v * dt;
        for (i, row) in p.iter_mut().enumerate().skip(IG).take(3) {
            row[i] += self.q_att * dt;
        }
    }

    /// Scalar update of measurement `i` (`H = e_iᵀ`) with value `z`, accumulating the state
    /// correction in `x`. The downdate `P ← P − u uᵀ` with `u = P_{:,i}/√s` is exactly
    /// symmetric (`u_a u_b = u_b u_a` in IEEE arithmetic) and runs over whole rows.
    #[inline]
    pub(crate) fn update(&mut self, i: usize, z: f64, x: &mut Vec10) {
        let p = &mut self.p;
        let s = p[i][i] + self.r[i];
        if !(s > 0.0 && s.is_finite()) {
            return;
        }
        let inv_s = 1.0 / s;
        let inv_rs = inv_s.sqrt();
        let col = p[i];
        let innov = (z - x[i]) * inv_s;
        let mut u = [0.0; KF_STATES];
        for k in 0..KF_STATES {
            x[k] += col[k] * innov;
            u[k] = col[k] * inv_rs;
        }
        for (row, ua) in p.iter_mut().zip(u.iter()) {
            for (v, ub) in row.iter_mut().zip(u.iter()) {
                *v -= ua * ub;
            }
        }
    }
}

/// Index helpers for the feedback of a correction `x`.
#[inline]
pub(crate) fn split(x: &Vec10) -> (f64, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    (
        x[0],
        Vector3::new(x[IG], x[IG + 1], x[IG + 2]),
        Vector3::new(x[IBG], x[IBG + 1], x[IBG + 2]),
        Vector3::new(x[IBA], x[IBA + 1], x[IBA + 2]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observability::f_matrix;
    use padnav_frames::earth::w_ie_n;
    use padnav_frames::rot::dcm_from_euler321;

    fn params() -> KfParams {
        KfParams {
            init_attitude_rad: 1e-4,
            init_gyro_bias_radps: 5e-6,
            init_accel_bias_mps2: 1e-3,
            meas_tilt_rad: 5e-5,
            meas_yaw_rad: 1e-5,
            meas_vz_mps: 2e-3,
            q_arw_rad_per_rts: 1e-6,
            q_vrw_mps_per_rts: 1e-5,
            tilt_correlation_samples: 100,
            yaw_correlation_samples: 100,
        }
    }

    /// Make `kf`'s P dense and symmetric positive definite: P + M Mᵀ, M's entries from `m`;
    /// returns it.
    fn densify(kf: &mut Kf, m: impl FnMut(usize, usize) -> f64) -> Mat10 {
        let m = Mat10::from_fn(m);
        let p = kf.p_matrix() + m * m.transpose();
        kf.p = std::array::from_fn(|i| std::array::from_fn(|j| p[(i, j)]));
        p
    }

    #[test]
    fn sparse_propagation_equals_dense_phi_p_phit() {
        let mut kf = Kf::new(&params());
        let p_old = densify(&mut kf, |i, j| ((i * 7 + j * 3) % 11) as f64 * 1e-7);
        let c = dcm_from_euler321(0.3, -0.2, 1.1);
        let w = w_ie_n(0.6);
        let dt = 0.01;
        kf.propagate(&c, &w, dt);
        let phi = Mat10::identity() + f_matrix(&c, &w) * dt;
        let mut q = Mat10::zeros();
        q[(0, 0)] = kf.q_v * dt;
        for i in 1..4 {
            q[(i, i)] = kf.q_att * dt;
        }
        let dense = phi * p_old * phi.transpose() + q;
        // agreement to rounding: a few ulps of the largest entry
        let err = (dense - kf.p_matrix()).abs().max() / dense.abs().max();
        assert!(err < 1e-14, "{err:e}");
    }

    #[test]
    fn sequential_scalar_updates_equal_the_batch_update() {
        let mut kf = Kf::new(&params());
        let p = densify(&mut kf, |i, j| ((i * 5 + j * 2) % 7) as f64 * 1e-6);
        let z = [1e-3, 2e-5, -3e-5, 1e-5];
        let mut x = Vec10::zeros();
        for (i, zi) in z.iter().enumerate() {
            kf.update(i, *zi, &mut x);
        }
        // batch: K = P Hᵀ (H P Hᵀ + R)⁻¹, P' = (I − K H) P
        let h = SMatrix::<f64, 4, KF_STATES>::from_fn(|i, j| if i == j { 1.0 } else { 0.0 });
        let r = SMatrix::<f64, 4, 4>::from_diagonal(&SVector::<f64, 4>::from_column_slice(&kf.r));
        let s = h * p * h.transpose() + r;
        let k = p * h.transpose() * s.try_inverse().unwrap();
        let xb = k * SVector::<f64, 4>::from_column_slice(&z);
        let pb = (Mat10::identity() - k * h) * p;
        assert!((xb - x).abs().max() < 1e-15);
        assert!((pb - kf.p_matrix()).abs().max() < 1e-18);
        // exactly symmetric
        let pm = kf.p_matrix();
        assert_eq!(pm, pm.transpose());
    }
}
