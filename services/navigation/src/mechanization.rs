//! Earth-fixed (ECEF) strapdown mechanization at the IMU rate.
//!
//! Per increment `k` over `t = n·T` (n nominal intervals, 1 unless samples were lost), with
//! bias-compensated increments in B, `Δθ = Δθ̃ − b̂_g t`, `Δv = Δṽ − b̂_a t`
//! (Savage, *Strapdown Analytics*, 2nd ed., ch. 7; Titterton & Weston, 2nd ed., §11.2):
//!
//! 1. rotation vector with two-sample (previous-interval) coning compensation
//!    `φ = Δθ_k + 1/12 Δθ_{k−1} × Δθ_k`;
//! 2. specific-force increment in B(k−1) with rotation and sculling compensation
//!    `Δv_sf = Δv_k + ½ Δθ_k × Δv_k + 1/12 (Δθ_{k−1} × Δv_k + Δv_{k−1} × Δθ_k)`;
//!    the 1/12 cross terms assume equal consecutive intervals and are skipped when either
//!    increment spans a gap (n ≠ 1);
//! 3. attitude `C_B^E(k) = exp(−[ω_ie^E t ×]) · C_B^E(k−1) · exp([φ ×])`, re-orthonormalized
//!    every [`ORTHONORMALIZE_INTERVALS`] intervals (both factors are rotations to rounding);
//! 4. specific force to E with the half-interval Earth-rotation correction
//!    `Δv_sf^E = (I − ½[ω_ie^E t ×]) C_B^E(k−1) Δv_sf`;
//! 5. velocity `v(k) = v(k−1) + Δv_sf^E + (g^E(r_mid) − 2 ω_ie^E × v_mid) t`, gravity (J2 +
//!    centrifugal) at the extrapolated mid-interval position `r_mid = r(k−1) + ½ v(k−1) t`,
//!    Coriolis at the predicted mid-interval velocity
//!    `v_mid = v(k−1) + ½ (Δv_sf^E + (g − 2 ω_ie^E × v(k−1)) t)`;
//! 6. position, trapezoidal: `r(k) = r(k−1) + ½ (v(k−1) + v(k)) t`.
//!
//! All fixed-size nalgebra types: nothing allocates.

use crate::params::{NavInit, NavParams};
use nalgebra::{Matrix3, Vector3};
use padnav_frames::earth::{
    asin_fdlibm, atan2_fdlibm, c_e_n_from_trig, ecef_to_geodetic_bowring_trig, gravity_e, Geodetic,
    W_IE_RADPS,
};
use padnav_frames::rot::{exp_so3, orthonormalize};

/// Two-sample coning coefficient, previous-interval form — Savage 1998, "Strapdown inertial
/// navigation integration algorithm design, part 1" (JGCD 21(1)); Ignagni 1990 (JGCD 13(2)).
const CONING_COEF: f64 = 1.0 / 12.0;
/// Two-sample sculling coefficient, the velocity dual of the coning one — Savage 1998,
/// "… part 2: velocity and position algorithms" (JGCD 21(2)); Ignagni 1998 (Navigation 45(2)).
const SCULLING_COEF: f64 = 1.0 / 12.0;

/// Navigation output at the current sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavSolution {
    /// Time since the initial state (s).
    pub t_s: f64,
    /// Position in ECEF (m).
    pub r_e_m: Vector3<f64>,
    /// Earth-relative velocity in ECEF (m/s).
    pub v_e_mps: Vector3<f64>,
    /// `C_B^E`.
    pub c_b_e: Matrix3<f64>,
    /// WGS-84 geodetic position.
    pub geodetic: Geodetic,
    /// Earth-relative velocity in the local NED frame at the current position (m/s).
    pub v_ned_mps: Vector3<f64>,
    /// `C_B^N`, N the local NED frame at the current position.
    pub c_b_n: Matrix3<f64>,
    /// 3-2-1 Euler angles of B in the local NED: roll, pitch, yaw (rad).
    pub rpy_rad: Vector3<f64>,
}

/// The whole state of a [`Navigator`]: enough to resume bit for bit after a restart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavSnapshot {
    pub r_e_m: Vector3<f64>,
    pub v_e_mps: Vector3<f64>,
    pub c_b_e: Matrix3<f64>,
    pub bias_gyro_b_radps: Vector3<f64>,
    pub bias_accel_b_mps2: Vector3<f64>,
    /// Bias-compensated increments of the previous step (for the coning/sculling terms).
    pub prev_dtheta_b_rad: Vector3<f64>,
    pub prev_dv_b_mps: Vector3<f64>,
    /// Intervals spanned by the previous step; 0 = no previous step.
    pub prev_intervals: u64,
    /// Nominal intervals integrated since the initial state.
    pub intervals_total: u64,
}

/// Nominal intervals between re-orthonormalizations of `C_B^E`. Each update multiplies by
/// two rotations that are orthonormal to rounding, so `CᵀC − I` grows by ~1e-16 a step
/// (rounding, not truncation): 10 steps keep it below 3e-15, where a correction every step
/// holds 4e-16, and save the correction's ~100 flops on nine steps of ten.
const ORTHONORMALIZE_INTERVALS: u64 = 10;

/// Earth-fixed strapdown navigator.
#[derive(Debug, Clone)]
pub struct Navigator {
    dt_s: f64,
    coning_sculling: bool,
    /// cos, sin of the Earth rotation angle over one nominal interval.
    earth_cs1: (f64, f64),
    s: NavSnapshot,
}

/// `exp(−[W_ie a ẑ ×]) · m` for the Earth rotation angle `a` with `(cos a, sin a) = (c, s)`:
/// the rotation about z mixes only the first two rows.
#[inline]
fn rot_z_neg_mul(c: f64, s: f64, m: &Matrix3<f64>) -> Matrix3<f64> {
    let mut out = *m;
    for j in 0..3 {
        let (a, b) = (m[(0, j)], m[(1, j)]);
        out[(0, j)] = c * a + s * b;
        out[(1, j)] = -s * a + c * b;
    }
    out
}

/// Rotation-vector exponential `exp([φ×])`. Below 0.05 rad per step (286 °/s at 100 Hz)
/// the Rodrigues coefficients come from their Taylor series to θ⁸, whose
/// truncation (θ¹⁰/11! ≈ 2.4e-21 at 0.05 rad) is far below rounding; above, the shared
/// closed form. Same function as `padnav_frames::rot::exp_so3`, without its sin/cos/sqrt.
#[inline]
fn exp_rotvec(phi: &Vector3<f64>) -> Matrix3<f64> {
    let th2 = phi.norm_squared();
    if th2 >= EXP_SERIES_MAX_TH2 {
        return exp_so3(phi);
    }
    // sin θ/θ and (1 − cos θ)/θ², Horner in θ² with the ratios of successive Taylor terms
    // as reciprocal constants (a division each would put eight in the chain)
    const A: [f64; 4] = [1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0, 1.0 / 72.0];
    const B: [f64; 4] = [1.0 / 12.0, 1.0 / 30.0, 1.0 / 56.0, 1.0 / 90.0];
    let a = 1.0 - th2 * A[0] * (1.0 - th2 * A[1] * (1.0 - th2 * A[2] * (1.0 - th2 * A[3])));
    let b = 0.5 * (1.0 - th2 * B[0] * (1.0 - th2 * B[1] * (1.0 - th2 * B[2] * (1.0 - th2 * B[3]))));
    // I + a[φ×] + b[φ×]², with [φ×]² = φφᵀ − θ² I
    let (x, y, z) = (phi.x, phi.y, phi.z);
    let d = 1.0 - b * th2;
    Matrix3::new(
        d + b * x * x,
        b * x * y - a * z,
        b * x * z + a * y,
        b * x * y + a * z,
        d + b * y * y,
        b * y * z - a * x,
        b * x * z - a * y,
        b * y * z + a * x,
        d + b * z * z,
    )
}

/// 3-2-1 Euler angles `(roll, pitch, yaw)` (rad) of `C_B^N`: `padnav_frames::rot::euler321_from_dcm`
/// with the inlined [`atan2_fdlibm`] and [`asin_fdlibm`] (each ≤ 1 ulp from libm's) in place of
/// three libm calls.
#[inline]
fn euler321(c_b_n: &Matrix3<f64>) -> (f64, f64, f64) {
    let roll = atan2_fdlibm(c_b_n[(2, 1)], c_b_n[(2, 2)]);
    let pitch = asin_fdlibm((-c_b_n[(2, 0)]).clamp(-1.0, 1.0));
    let yaw = atan2_fdlibm(c_b_n[(1, 0)], c_b_n[(0, 0)]);
    (roll, pitch, yaw)
}

/// θ² bound of the series branch of [`exp_rotvec`]: θ = 0.05 rad.
const EXP_SERIES_MAX_TH2: f64 = 0.05 * 0.05;

/// Coriolis acceleration term `2 ω_ie^E × v` (m/s²), ω_ie along z.
#[inline]
fn coriolis_e(v: &Vector3<f64>) -> Vector3<f64> {
    2.0 * W_IE_RADPS * Vector3::new(-v.y, v.x, 0.0)
}

impl Navigator {
    /// A navigator at the initial state.
    pub fn new(init: &NavInit, p: &NavParams) -> Navigator {
        let (s1, c1) = (W_IE_RADPS * p.dt_s).sin_cos();
        Navigator {
            dt_s: p.dt_s,
            coning_sculling: p.coning_sculling,
            earth_cs1: (c1, s1),
            s: NavSnapshot {
                r_e_m: init.r_e_m,
                v_e_mps: init.v_e_mps,
                c_b_e: init.c_b_e,
                bias_gyro_b_radps: init.bias_gyro_b_radps,
                bias_accel_b_mps2: init.bias_accel_b_mps2,
                prev_dtheta_b_rad: Vector3::zeros(),
                prev_dv_b_mps: Vector3::zeros(),
                prev_intervals: 0,
                intervals_total: 0,
            },
        }
    }

    /// A navigator resumed from a snapshot.
    pub fn from_snapshot(snap: &NavSnapshot, p: &NavParams) -> Navigator {
        let mut n = Navigator::new(
            &NavInit {
                r_e_m: snap.r_e_m,
                v_e_mps: snap.v_e_mps,
                c_b_e: snap.c_b_e,
                bias_gyro_b_radps: snap.bias_gyro_b_radps,
                bias_accel_b_mps2: snap.bias_accel_b_mps2,
            },
            p,
        );
        n.restore(snap);
        n
    }

    /// The full state.
    #[inline]
    pub fn snapshot(&self) -> NavSnapshot {
        self.s
    }

    /// Replace the full state.
    #[inline]
    pub fn restore(&mut self, snap: &NavSnapshot) {
        self.s = *snap;
    }

    /// Position in ECEF (m).
    #[inline]
    pub fn r_e_m(&self) -> Vector3<f64> {
        self.s.r_e_m
    }
    /// Earth-relative velocity in ECEF (m/s).
    #[inline]
    pub fn v_e_mps(&self) -> Vector3<f64> {
        self.s.v_e_mps
    }
    /// `C_B^E`.
    #[inline]
    pub fn c_b_e(&self) -> Matrix3<f64> {
        self.s.c_b_e
    }
    /// Time since the initial state (s): integrated intervals × T.
    #[inline]
    pub fn t_s(&self) -> f64 {
        self.s.intervals_total as f64 * self.dt_s
    }

    /// One update with the increments in B over `intervals` nominal intervals (0 is taken
    /// as 1: the decoder never yields it, and dropping the increment would lose its angle).
    /// The increments must be finite: `NavigationService` rejects implausible ones first.
    pub fn step(&mut self, dtheta_b_rad: &Vector3<f64>, dv_b_mps: &Vector3<f64>, intervals: u64) {
        let n = intervals.max(1);
        let t = n as f64 * self.dt_s;
        let s = &mut self.s;

        // bias compensation
        let dth = dtheta_b_rad - s.bias_gyro_b_radps * t;
        let dv = dv_b_mps - s.bias_accel_b_mps2 * t;

        // coning, rotation and sculling compensation
        let mut phi = dth;
        let mut dv_sf = dv + 0.5 * dth.cross(&dv);
        if self.coning_sculling && n == 1 && s.prev_intervals == 1 {
            let (pth, pdv) = (s.prev_dtheta_b_rad, s.prev_dv_b_mps);
            phi += CONING_COEF * pth.cross(&dth);
            dv_sf += SCULLING_COEF * (pth.cross(&dv) + pdv.cross(&dth));
        }

        // specific force to E with the half-interval Earth-rotation correction
        // ω_ie^E t × Δv with ω_ie along z: (−ω t Δv_y, ω t Δv_x, 0)
        let half_wt = 0.5 * W_IE_RADPS * t;
        let dv_b_e = s.c_b_e * dv_sf;
        let dv_sf_e = Vector3::new(
            dv_b_e.x + half_wt * dv_b_e.y,
            dv_b_e.y - half_wt * dv_b_e.x,
            dv_b_e.z,
        );

        // attitude: Earth-frame rotation on the left, body rotation on the right
        let (c, sn) = if n == 1 {
            self.earth_cs1
        } else {
            let (sa, ca) = (W_IE_RADPS * t).sin_cos();
            (ca, sa)
        };
        let c_new = rot_z_neg_mul(c, sn, &(s.c_b_e * exp_rotvec(&phi)));
        let total = s.intervals_total + n;
        s.c_b_e =
            if total / ORTHONORMALIZE_INTERVALS != s.intervals_total / ORTHONORMALIZE_INTERVALS {
                orthonormalize(&c_new)
            } else {
                c_new
            };

        // velocity: gravity at the extrapolated mid-interval position, Coriolis at the
        // predicted mid-interval velocity
        // (the predictor keeps the Coriolis term: at 8 km/s it is 1.2 m/s², and leaving it
        // out of v_mid costs 2.4e-4 m/s over a 540 s ascent)
        let v0 = s.v_e_mps;
        let g = gravity_e(&(s.r_e_m + (0.5 * t) * v0));
        let coriolis0 = coriolis_e(&v0);
        let v_mid = v0 + 0.5 * (dv_sf_e + (g - coriolis0) * t);
        let v1 = v0 + dv_sf_e + (g - coriolis_e(&v_mid)) * t;

        // position, trapezoidal
        s.r_e_m += (0.5 * t) * (v0 + v1);
        s.v_e_mps = v1;

        s.prev_dtheta_b_rad = dth;
        s.prev_dv_b_mps = dv;
        s.prev_intervals = n;
        s.intervals_total += n;
    }

    /// The solution with geodetic position, NED velocity, `C_B^N` and 3-2-1 Euler angles.
    /// Geodetic by the one-pass Bowring conversion (exact to rounding over the flight
    /// envelope), the angles by the inlined fdlibm `atan2`/`asin` (≤ 1 ulp from libm's): 600
    /// instructions where the exact closed form and libm calls took 1,140 (BENCHMARKS.md).
    pub fn solution(&self) -> NavSolution {
        let s = &self.s;
        let (geodetic, trig) = ecef_to_geodetic_bowring_trig(&s.r_e_m);
        let c_en = c_e_n_from_trig(&trig);
        let c_b_n = c_en * s.c_b_e;
        let (roll, pitch, yaw) = euler321(&c_b_n);
        NavSolution {
            t_s: self.t_s(),
            r_e_m: s.r_e_m,
            v_e_mps: s.v_e_mps,
            c_b_e: s.c_b_e,
            geodetic,
            v_ned_mps: c_en * s.v_e_mps,
            c_b_n,
            rpy_rad: Vector3::new(roll, pitch, yaw),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use padnav_frames::rot::skew;

    /// A start at latitude 0.6 rad, longitude 2.2 rad, height `h_m`, moving at `v_ned_mps`,
    /// the body level and north-pointing (C_B^N = I), with these (gyro, accelerometer) biases.
    fn level_start(
        h_m: f64,
        v_ned_mps: &Vector3<f64>,
        (bias_gyro_b_radps, bias_accel_b_mps2): (&Vector3<f64>, &Vector3<f64>),
    ) -> NavInit {
        let c_b_n = Matrix3::identity();
        NavInit::from_geodetic(
            0.6,
            2.2,
            h_m,
            v_ned_mps,
            &c_b_n,
            bias_gyro_b_radps,
            bias_accel_b_mps2,
        )
    }

    /// 100 Hz, sensor frame = body frame, coning/sculling on, a 10-sample history.
    fn params_100hz() -> NavParams {
        NavParams {
            dt_s: 0.01,
            c_s_b: Matrix3::identity(),
            coning_sculling: true,
            history_depth: 10,
        }
    }

    #[test]
    fn rot_z_neg_mul_is_exp_of_minus_earth_rate() {
        let a = 0.3;
        let m = Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0);
        let want = exp_so3(&Vector3::new(0.0, 0.0, -a)) * m;
        let got = rot_z_neg_mul(a.cos(), a.sin(), &m);
        assert!((want - got).norm() < 1e-14);
        // and exp(−[w×]) is the transpose of exp([w×]), the sense of E relative to I
        let w = Vector3::new(0.0, 0.0, a);
        assert!((exp_so3(&-w) - exp_so3(&w).transpose()).norm() < 1e-15);
        assert!((skew(&w) + skew(&-w)).norm() == 0.0);
    }

    #[test]
    fn series_exponential_matches_the_shared_closed_form() {
        for phi in [
            Vector3::new(1e-9, -2e-9, 3e-9),
            Vector3::new(1.7e-4, 2e-6, -3e-5),
            Vector3::new(0.02, -0.03, 0.025),
            Vector3::new(0.0288, 0.0288, 0.0288), // just below the 0.05 rad switch
            Vector3::new(0.3, -0.2, 0.1),
        ] {
            let d = (exp_rotvec(&phi) - exp_so3(&phi)).abs().max();
            assert!(d < 4e-16, "{phi:?}: {d:e}");
        }
    }

    /// With the correction every `ORTHONORMALIZE_INTERVALS` steps, `C_B^E` stays orthonormal
    /// through a 540 s tumbling flight: each step's two 3×3 products round each entry by at
    /// most ~4 ε, so ten steps stay below 10 · 4 ε ≈ 9e-15 above the corrected level (≤ 4e-16).
    #[test]
    fn attitude_stays_orthonormal_between_corrections() {
        let p = params_100hz();
        let z = Vector3::zeros();
        let init = level_start(0.0, &z, (&z, &z));
        let mut nav = Navigator::new(&init, &p);
        let mut worst: f64 = 0.0;
        for k in 0..54_000u32 {
            let x = f64::from(k) * 0.01;
            // ~20 °/s tumbling about all axes with 5 Hz vibration, 2.5 g thrust
            let th = Vector3::new(
                3e-3 * (5.0 * x).cos(),
                1.7e-4 + 2e-3 * (3.0 * x).sin(),
                1e-3 * (31.4 * x).cos(),
            );
            let dv = Vector3::new(0.002 * (31.4 * x).sin(), 0.0, -0.25);
            nav.step(&th, &dv, if k % 1000 == 999 { 3 } else { 1 });
            let c = nav.c_b_e();
            worst = worst.max((c.transpose() * c - Matrix3::identity()).abs().max());
        }
        assert!(worst < 1e-14, "orthonormality error {worst:e}");
    }

    #[test]
    fn snapshot_restore_resumes_bit_for_bit() {
        let p = params_100hz();
        let bias_gyro_b_radps = Vector3::new(1e-6, 0.0, -1e-6);
        let bias_accel_b_mps2 = Vector3::new(0.0, 1e-4, 0.0);
        let init = level_start(
            100.0,
            &Vector3::new(10.0, -5.0, 1.0),
            (&bias_gyro_b_radps, &bias_accel_b_mps2),
        );
        let mut a = Navigator::new(&init, &p);
        let inc = |k: u32| {
            let x = f64::from(k) * 0.37;
            (
                Vector3::new(1e-3 * x.sin(), 2e-4 * x.cos(), 5e-4),
                Vector3::new(0.1 * x.cos(), -0.05, -0.098 + 0.01 * x.sin()),
            )
        };
        for k in 0..50 {
            let (th, dv) = inc(k);
            a.step(&th, &dv, 1);
        }
        let snap = a.snapshot();
        let mut b = Navigator::from_snapshot(&snap, &p);
        for k in 50..120 {
            let (th, dv) = inc(k);
            let n = if k == 70 { 3 } else { 1 };
            a.step(&th, &dv, n);
            b.step(&th, &dv, n);
        }
        assert_eq!(a.snapshot(), b.snapshot());
        assert_eq!(a.solution(), b.solution());
    }
}
