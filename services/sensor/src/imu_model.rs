//! IMU error model (in S) and the AF converter's cumulative quantization.

use nalgebra::{Matrix3, Vector3};
use padnav_config::Imu;
use padnav_frames::rot::exp_so3;
use padnav_frames::units::{ARCSEC, DEG, DEGPH, UG};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Resolution used when a scenario sets a quantum to 0 ("no quantization"): 1e-12 rad
/// (2e-7 arcsec) and 1e-12 m/s, below the f64 resolution of the accumulated quantities,
/// while the sample still carries cumulative integer counts.
pub const IDEAL_GYRO_QUANTUM_RAD: f64 = 1e-12;
/// See [`IDEAL_GYRO_QUANTUM_RAD`].
pub const IDEAL_ACCEL_QUANTUM_MPS: f64 = 1e-12;

/// One axis of the AF converter: it accumulates the true increment continuously and outputs
/// the cumulative pulse count `floor(Θ/q)`. The accumulator is held as integer counts plus a
/// residual in `[0, q)`, so no precision is lost over a long run and the quantization error
/// never accumulates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CumulativeQuantizer {
    q: f64,
    counts: i64,
    residual: f64,
}

impl CumulativeQuantizer {
    /// A converter with pulse weight `q` (> 0), at zero.
    pub fn new(q: f64) -> Self {
        CumulativeQuantizer {
            q,
            counts: 0,
            residual: 0.0,
        }
    }
    /// Pulse weight.
    pub fn quantum(&self) -> f64 {
        self.q
    }
    /// Accumulate the increment `d` and return the cumulative count.
    #[inline]
    pub fn push(&mut self, d: f64) -> i64 {
        self.residual += d;
        let n = (self.residual / self.q).floor();
        self.counts += n as i64;
        self.residual -= n * self.q;
        // Guard the rounding edge so the residual stays in [0, q).
        if self.residual >= self.q {
            self.counts += 1;
            self.residual -= self.q;
        } else if self.residual < 0.0 {
            self.counts -= 1;
            self.residual += self.q;
        }
        self.counts
    }
    /// Current cumulative count.
    pub fn counts(&self) -> i64 {
        self.counts
    }
    /// The accumulated quantity not yet output (in `[0, q)`).
    pub fn residual(&self) -> f64 {
        self.residual
    }
}

/// Sensor errors in S: `Δθ̃ = (I + SF_g) M (C_B^S Δθ) + b_g T + ARW noise`, likewise for Δv.
#[derive(Debug, Clone)]
pub struct ImuErrorModel {
    /// `C_B^S` = (`C_S^B`)ᵀ, the nominal mounting.
    c_b_s: Matrix3<f64>,
    /// Misalignment of the triad from nominal, `exp([m×])`.
    misalign: Matrix3<f64>,
    sf_gyro: Vector3<f64>,
    sf_accel: Vector3<f64>,
    /// Gyro bias in S (rad/s).
    pub bias_gyro_s_radps: Vector3<f64>,
    /// Accelerometer bias in S (m/s²).
    pub bias_accel_s_mps2: Vector3<f64>,
    /// Angle random walk (rad/√s).
    arw_rad_per_rts: f64,
    /// Velocity random walk (m/s/√s).
    vrw_mps_per_rts: f64,
    rng: ChaCha8Rng,
}

impl ImuErrorModel {
    /// From the `[imu]` section; `seed` drives the noise.
    pub fn new(imu: &Imu, seed: u64) -> Self {
        let c_s_b = Matrix3::from_fn(|i, j| imu.mounting[i][j]);
        let m = Vector3::from(imu.misalignment_arcsec) * ARCSEC;
        ImuErrorModel {
            c_b_s: c_s_b.transpose(),
            misalign: exp_so3(&m),
            sf_gyro: Vector3::from(imu.gyro_scale_factor_ppm) * 1e-6,
            sf_accel: Vector3::from(imu.accel_scale_factor_ppm) * 1e-6,
            bias_gyro_s_radps: Vector3::from(imu.gyro_bias_degph) * DEGPH,
            bias_accel_s_mps2: Vector3::from(imu.accel_bias_ug) * UG,
            // deg/√h → rad/√s: DEG / 60
            arw_rad_per_rts: imu.gyro_arw_deg_per_rthr * DEG / 60.0,
            // m/s/√h → m/s/√s: 1/60
            vrw_mps_per_rts: imu.accel_vrw_mps_per_rthr / 60.0,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// Nominal `C_B^S`.
    pub fn c_b_s(&self) -> &Matrix3<f64> {
        &self.c_b_s
    }

    /// Add a gyro bias step (rad/s, S) — sensor-level fault.
    pub fn add_gyro_bias_step(&mut self, step_s_radps: &Vector3<f64>) {
        self.bias_gyro_s_radps += step_s_radps;
    }

    /// Measured increments in S from true increments in B over `dt_s`.
    pub fn measure(
        &mut self,
        dtheta_b_rad: &Vector3<f64>,
        dv_b_mps: &Vector3<f64>,
        dt_s: f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let mut dth = self.misalign * (self.c_b_s * dtheta_b_rad);
        let mut dv = self.misalign * (self.c_b_s * dv_b_mps);
        dth += dth.component_mul(&self.sf_gyro) + self.bias_gyro_s_radps * dt_s;
        dv += dv.component_mul(&self.sf_accel) + self.bias_accel_s_mps2 * dt_s;
        if self.arw_rad_per_rts > 0.0 {
            let s = self.arw_rad_per_rts * dt_s.sqrt();
            for i in 0..3 {
                let n: f64 = StandardNormal.sample(&mut self.rng);
                dth[i] += s * n;
            }
        }
        if self.vrw_mps_per_rts > 0.0 {
            let s = self.vrw_mps_per_rts * dt_s.sqrt();
            for i in 0..3 {
                let n: f64 = StandardNormal.sample(&mut self.rng);
                dv[i] += s * n;
            }
        }
        (dth, dv)
    }
}

/// The AF converter's pulse weights (rad, m/s) of `imu`: its datasheet's quanta, 0 = ideal
/// ([`IDEAL_GYRO_QUANTUM_RAD`], [`IDEAL_ACCEL_QUANTUM_MPS`]).
pub fn quanta(imu: &Imu) -> (f64, f64) {
    let qg = if imu.gyro_quantum_arcsec > 0.0 {
        imu.gyro_quantum_arcsec * ARCSEC
    } else {
        IDEAL_GYRO_QUANTUM_RAD
    };
    let qa = if imu.accel_quantum_mps > 0.0 {
        imu.accel_quantum_mps
    } else {
        IDEAL_ACCEL_QUANTUM_MPS
    };
    (qg, qa)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// An arbitrary rate history: per-sample increments from a thousandth of a quantum to ten
    /// thousand quanta, either sign, mixed in one record (slow drift, fast slews, reversals).
    fn increments() -> impl Strategy<Value = Vec<f64>> {
        proptest::collection::vec(
            prop_oneof![-1e-3f64..1e-3, -2.0f64..2.0, -50.0f64..50.0, -1e4f64..1e4],
            1..400,
        )
    }

    proptest! {
        /// The AF converter's two properties (ALGORITHMS.md "IMU and AF converter"), for any
        /// rate history:
        /// - error bound: at every sample the output `counts·q` is the true integrated
        ///   quantity Θ floored, `0 ≤ Θ − counts·q < q` (up to the f64 rounding of the sums);
        /// - no loss: over any span of samples, with any samples lost in between, the
        ///   difference of the two counts received at its ends, times `q`, is the true
        ///   increment over the whole span within one quantum — the error does not grow with
        ///   the span or with the number lost (a per-sample quantizer would lose up to one
        ///   quantum per sample).
        #[test]
        fn quantizer_error_is_bounded_and_nothing_is_lost(
            incs in increments(),
            lost in proptest::collection::vec(any::<bool>(), 400),
        ) {
            let q = 2.0 * ARCSEC;
            let mut qz = CumulativeQuantizer::new(q);
            // the rounding of the two running sums (the test's Θ, the converter's residual):
            // at most ε per addition of each increment's size
            let tol = 1e-9 * q + f64::EPSILON * incs.iter().map(|d| d.abs() * q).sum::<f64>();
            // (true Θ, counts) at every sample, Θ summed the way the converter sees it
            let mut theta = 0.0;
            let mut received = vec![(0.0, 0i64)];
            for (k, d) in incs.iter().enumerate() {
                theta += d * q;
                let c = qz.push(d * q);
                let err = theta - c as f64 * q;
                prop_assert!(
                    (-tol..q + tol).contains(&err),
                    "sample {k}: Θ − counts·q = {} q", err / q
                );
                if !lost[k] || k + 1 == incs.len() {
                    received.push((theta, c));
                }
            }
            for w in received.windows(2) {
                let ((t0, c0), (t1, c1)) = (w[0], w[1]);
                let span_err = (t1 - t0) - (c1 - c0) as f64 * q;
                prop_assert!(span_err.abs() < q + 2.0 * tol, "span error {} q", span_err / q);
            }
        }
    }

    #[test]
    fn error_model_applies_mounting_and_bias() {
        let imu = Imu::default();
        let mut m = ImuErrorModel::new(&imu, 1);
        // a pure x_B increment appears on y_S for the default mounting (y_S = x_B)
        let (dth, dv) = m.measure(
            &Vector3::new(1e-3, 0.0, 0.0),
            &Vector3::new(0.0, 0.0, -0.1),
            0.01,
        );
        let bias_g = imu.gyro_bias_degph.map(|b| b * DEGPH * 0.01);
        assert!((dth.y - 1e-3 - bias_g[1]).abs() < 1e-15);
        assert!((dth.x - bias_g[0]).abs() < 1e-15);
        // −z_B (up) is +x_S: −0.1 m/s along z_B reads +0.1 on x_S
        assert!((dv.x - 0.1 - imu.accel_bias_ug[0] * UG * 0.01).abs() < 1e-15);
    }
}
