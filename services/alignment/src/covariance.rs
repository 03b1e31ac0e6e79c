//! The handoff covariance: how good the alignment is at liftoff, honestly.
//!
//! Errors are estimated − true: the attitude `ε` in N, `Ĉ = (I + [ε×]) C`; the gyro and
//! accelerometer bias errors `δb_g = b̂_g − b_g`, `δb_a = b̂_a − b_a` in B. The handoff
//! carries the 9×9 covariance of `[ε, δb_g, δb_a]`.
//!
//! ## Three parts
//!
//! Every fine alignment here — PI, scheduled PI, Kalman — steers the estimate onto its
//! *reference*: the level of the accelerometers' specific force and the theodolite's azimuth.
//! Its error is therefore the sum of
//!
//! 1. **its error relative to the reference**, what the filter can see and reduce: for the
//!    Kalman filter its own covariance `P` (the filter's model treats the reference as the
//!    truth plus white noise, so `P` is exactly that); for the PI loops the covariance of
//!    their linear error dynamics ([`LoopCovariance`]) from the prior at fine start;
//! 2. **the reference's own errors**, constants no pad alignment can observe, each counted
//!    once with its 1σ:
//!    - the horizontal accelerometer biases tilt the reference by
//!      `r_h = (1/g) [e_D×] Ĉ b_a` (ALGORITHMS.md: 8.26″ roll, 10.32″ pitch for the paper's
//!      biases), from the datasheet's bias 1σ; the same biases are the unobserved part of
//!      `δb_a`, so tilt and accelerometer bias errors are fully correlated — on the pad
//!      their specific-force errors cancel, `ε × f^N − Ĉ δb_a = 0` horizontally, which is
//!      what the navigation needs to know;
//!    - the theodolite's error `η` on the azimuth, with the σ the optical message carries.
//!      The theodolite reads the same surveyed azimuth every second, with one error drawn
//!      once: repeated readings add no information about it (the Kalman filter's own `P`
//!      treats them as independent and would claim σ_yaw ≈ 0.5″ against the real 2″);
//!    - the estimate follows these offsets by its sensitivity `s` (1 once settled), and the
//!      gyro-bias integrator absorbs the Earth rate they misproject, `δb_g^N = ε × w_ie^N`
//!      (7e-4 deg/h per 10″: small, and kept).
//!
//!    Adding them to part 1 is the Schmidt "consider" treatment of the two unobservable
//!    constants: exact when the reference's errors are independent of what the filter
//!    estimates, which holds to `(σ_ref/σ_prior)²` (2″ against a 100″ prior: 0.04 %);
//! 3. **the gyro pulse quantization** of the estimate itself: the attitude integrates
//!    quantized increments, so it carries each gyro channel's count residual, uniform over
//!    one pulse weight — `q_g²/12` per S axis (0.577″ for 2″ pulses), faster than any
//!    loop here follows (a pulse every 0.16–4 s against a loop period of 20–200 s). It is
//!    what sets the steady 1σ of every filter (0.58–0.60″ measured).
//!
//! What is left out, with its size: the reference tilt's own accelerometer quantization
//! reaches the loop as the difference of two count residuals 1 s apart, whose spectrum
//! vanishes at low frequency; through the paper's loop it leaves ≈ 0.02″ (1σ) and through the
//! widest scheduled loop ≈ 0.1″, both below 1 % of the tilt variance. The Earth-rate coupling
//! between axes inside the loop (0.17 % of the loop's response, tests/synthetic.rs).
//!
//! ## The PI loops' covariance: offline, along the schedule
//!
//! The PI loops' error dynamics are linear, with gains that depend only on the fine-interval
//! count (the schedule), never on the data; so the covariance's whole history is fixed at
//! construction. [`LoopCovariance`] runs the error dynamics once there and keeps, every
//! 100 intervals, the transition from the fine-start prior, the sensitivity to the reference
//! offsets and the covariance the white noises (ARW, VRW, the vertical channel's velocity
//! quantization) build up. At the handoff it completes the ≤ 99 intervals since the last
//! entry (exact, a few µs, once). Propagating per step instead would cost ~100 ns at every
//! sample — more than the loop itself — for a figure needed once.

use crate::errdyn::{attitude_step, mul, mul_v, sandwich, vertical_step, I3, M3};
use crate::params::{AlignParams, ImuSigmas};
use crate::schedule::{GainSchedule, Gains};
use nalgebra::{Matrix3, SMatrix, Vector3};
use padnav_frames::rot::skew;

/// The handoff's error state: `[ε^N, δb_g^B, δb_a^B]`.
pub type Mat9 = SMatrix<f64, 9, 9>;
/// The relative error state: `[ε_rel^N, δb_rel^N, ν]`, ν the vertical accelerometer bias error.
pub type Mat7 = SMatrix<f64, 7, 7>;

/// Intervals between kept entries of the loop covariance (1 s at 100 Hz).
const ENTRY_INTERVALS: u64 = 100;
/// The loop covariance stops growing its table once the schedule has ended and what is left
/// of the prior at fine start is below these (1σ): 1e-10 rad (2e-5″) of attitude or
/// filtered error, 1e-14 rad/s (2e-9 deg/h) of gyro bias, 1e-12 m/s² (0.1 ng) of vertical
/// accelerometer bias: a millionth of the smallest figure the handoff reports.
const DECAYED_ATT_RAD: f64 = 1e-10;
const DECAYED_BIAS_RADPS: f64 = 1e-14;
const DECAYED_BAV_MPS2: f64 = 1e-12;
/// Longest loop-covariance table (s of fine alignment): 3,000 s is 70 time constants of the
/// paper's loop; a loop slower than that keeps its last entry.
const MAX_TABLE_S: f64 = 3000.0;

/// The loop's linear-error quantities after some number of fine intervals.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LoopEntry {
    /// Attitude transition from the fine-start state, sensitivity to the reference offset,
    /// covariance from the angle random walk (rad², per axis).
    phi_a: M3,
    s_a: [f64; 3],
    q_arw: M3,
    /// Vertical transition, covariance per unit residual variance (ρ), covariance from the
    /// velocity random walk.
    phi_v: M3,
    q_rho: M3,
    q_vrw: M3,
}

impl LoopEntry {
    fn start() -> LoopEntry {
        LoopEntry {
            phi_a: I3,
            // ε'(0) = δ0 + r: the estimate starts on the reference's offset (the coarse
            // alignment uses the same accelerometers and the same theodolite)
            s_a: [1.0, 0.0, 0.0],
            q_arw: [[0.0; 3]; 3],
            phi_v: I3,
            q_rho: [[0.0; 3]; 3],
            q_vrw: [[0.0; 3]; 3],
        }
    }

    /// A segment's own entry: identity transitions, no sensitivity, no noise (to compose).
    fn identity() -> LoopEntry {
        LoopEntry {
            s_a: [0.0; 3],
            ..LoopEntry::start()
        }
    }

    /// This entry followed by the segment `later` (an entry stepped from [`LoopEntry::identity`]).
    fn then(&self, later: &LoopEntry) -> LoopEntry {
        let s = mul_v(&later.phi_a, &self.s_a);
        let add = |a: M3, b: &M3| {
            let mut c = a;
            for i in 0..3 {
                for j in 0..3 {
                    c[i][j] += b[i][j];
                }
            }
            c
        };
        LoopEntry {
            phi_a: mul(&later.phi_a, &self.phi_a),
            s_a: [0, 1, 2].map(|i| s[i] + later.s_a[i]),
            q_arw: add(sandwich(&later.phi_a, &self.q_arw), &later.q_arw),
            phi_v: mul(&later.phi_v, &self.phi_v),
            q_rho: add(sandwich(&later.phi_v, &self.q_rho), &later.q_rho),
            q_vrw: add(sandwich(&later.phi_v, &self.q_vrw), &later.q_vrw),
        }
    }

    fn step(&mut self, g: &Gains, alpha: f64, dt: f64, arw2_dt: f64, vrw2_dt: f64) {
        let (a, u) = attitude_step(g, alpha, dt);
        self.phi_a = mul(&a, &self.phi_a);
        let s = mul_v(&a, &self.s_a);
        self.s_a = [s[0] + u[0], s[1] + u[1], s[2] + u[2]];
        self.q_arw = sandwich(&a, &self.q_arw);
        self.q_arw[0][0] += arw2_dt;
        let (v, w) = vertical_step(g, dt);
        self.phi_v = mul(&v, &self.phi_v);
        let mut q = sandwich(&v, &self.q_rho);
        for i in 0..3 {
            for j in 0..3 {
                q[i][j] += w[i] * w[j];
            }
        }
        self.q_rho = q;
        self.q_vrw = sandwich(&v, &self.q_vrw);
        self.q_vrw[0][0] += vrw2_dt;
    }
}

/// The PI loops' error covariance along their gain schedule (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct LoopCovariance {
    /// Entry j: after `j · ENTRY_INTERVALS` fine intervals (entry 0: fine start).
    table: Vec<LoopEntry>,
    alpha: f64,
    dt: f64,
    arw2_dt: f64,
    vrw2_dt: f64,
    /// Prior at fine start: attitude 1σ per axis relative to the reference (rad), gyro bias
    /// covariance in B (rad²/s²), vertical accelerometer bias variance (m²/s⁴).
    prior_att_rad: f64,
    prior_bg_b: Matrix3<f64>,
    prior_bav: f64,
}

impl LoopCovariance {
    /// Run the error dynamics of the loop `schedule` once (allocates the table, here only).
    pub fn new(p: &AlignParams, schedule: &GainSchedule) -> LoopCovariance {
        let dt = p.dt_s;
        let alpha = if p.lpf_tau_s > 0.0 {
            1.0 - (-dt / p.lpf_tau_s).exp()
        } else {
            1.0
        };
        let d = &p.datasheet;
        let (arw2_dt, vrw2_dt) = (
            d.arw_rad_per_rts.powi(2) * dt,
            d.vrw_mps_per_rts.powi(2) * dt,
        );
        let ba_b = ImuSigmas::cov_b(&p.c_s_b, &d.accel_bias_s_mps2);
        let bg_b = ImuSigmas::cov_b(&p.c_s_b, &d.gyro_bias_s_radps);
        let (s_att, s_bg, s_bav) = (
            p.kf.init_attitude_rad,
            bg_b.diagonal().max().sqrt(),
            ba_b[(2, 2)].sqrt(),
        );
        let decayed = |e: &LoopEntry| {
            let left = |row: &[f64; 3]| row[0].abs() * s_att + row[1].abs() * s_bg;
            let f = &e.phi_a;
            left(&f[0]) < DECAYED_ATT_RAD
                && left(&f[2]) < DECAYED_ATT_RAD
                && left(&f[1]) < DECAYED_BIAS_RADPS
                && e.phi_v[1][1].abs() * s_bav < DECAYED_BAV_MPS2
        };
        let n_max = (MAX_TABLE_S / (ENTRY_INTERVALS as f64 * dt)).ceil() as usize;
        let mut table = Vec::with_capacity(n_max.min(1024));
        let mut e = LoopEntry::start();
        table.push(e);
        let mut k = 0u64;
        // past the schedule the gains are constant: one entry's span as one operator
        let mut span: Option<LoopEntry> = None;
        while table.len() < n_max {
            if k >= schedule.len() as u64 {
                let op = span.get_or_insert_with(|| {
                    let mut op = LoopEntry::identity();
                    for _ in 0..ENTRY_INTERVALS {
                        op.step(&schedule.end(), alpha, dt, arw2_dt, vrw2_dt);
                    }
                    op
                });
                e = e.then(op);
                k += ENTRY_INTERVALS;
            } else {
                for _ in 0..ENTRY_INTERVALS {
                    e.step(&schedule.at(k), alpha, dt, arw2_dt, vrw2_dt);
                    k += 1;
                }
            }
            table.push(e);
            if k as usize >= schedule.len() && decayed(&e) {
                break;
            }
        }
        table.shrink_to_fit();
        LoopCovariance {
            table,
            alpha,
            dt,
            arw2_dt,
            vrw2_dt,
            prior_att_rad: p.kf.init_attitude_rad,
            prior_bg_b: bg_b,
            // the down axis of B on the pad
            prior_bav: ba_b[(2, 2)],
        }
    }

    /// The entry after `k` fine intervals: the last kept one at or before k, advanced to k.
    fn entry(&self, schedule: &GainSchedule, k: u64) -> LoopEntry {
        let j = (k / ENTRY_INTERVALS) as usize;
        match self.table.get(j) {
            Some(e0) => {
                let mut e = *e0;
                for i in (j as u64 * ENTRY_INTERVALS)..k {
                    e.step(
                        &schedule.at(i),
                        self.alpha,
                        self.dt,
                        self.arw2_dt,
                        self.vrw2_dt,
                    );
                }
                e
            }
            // beyond the table the loop has converged: its last entry
            None => *self.table.last().unwrap_or(&LoopEntry::start()),
        }
    }

    /// The relative covariance (`[ε_rel^N, δb_rel^N, ν]`) and the attitude's and bias's
    /// sensitivities to the reference offsets, after `k` fine intervals, with the estimate's
    /// attitude `c_b_n` and the vertical channel's velocity pulse weight `q_v_mps`.
    pub fn relative(
        &self,
        schedule: &GainSchedule,
        k: u64,
        c_b_n: &Matrix3<f64>,
        q_v_mps: f64,
    ) -> (Mat7, f64, f64) {
        let e = self.entry(schedule, k);
        let s0 = self.prior_att_rad.powi(2);
        let pb = c_b_n * self.prior_bg_b * c_b_n.transpose();
        let f = &e.phi_a;
        let i3 = Matrix3::identity();
        // x_i = Φ [δ0_i, δb0_i, 0]: δ0 i.i.d. per axis, δb0 = −b^N with the full covariance
        let p_ee = i3 * (f[0][0] * f[0][0] * s0 + e.q_arw[0][0]) + pb * (f[0][1] * f[0][1]);
        let p_eb = i3 * (f[0][0] * f[1][0] * s0 + e.q_arw[0][1]) + pb * (f[0][1] * f[1][1]);
        let p_bb = i3 * (f[1][0] * f[1][0] * s0 + e.q_arw[1][1]) + pb * (f[1][1] * f[1][1]);
        // vertical: prior diag(0, σ_bav², σ_ρ²) through Φ_v, plus the residuals and VRW
        let rho2 = q_v_mps * q_v_mps / 12.0;
        let v = &e.phi_v;
        let nu2 = v[1][1] * v[1][1] * self.prior_bav
            + v[1][2] * v[1][2] * rho2
            + e.q_rho[1][1] * rho2
            + e.q_vrw[1][1];
        let mut p = Mat7::zeros();
        p.fixed_view_mut::<3, 3>(0, 0).copy_from(&p_ee);
        p.fixed_view_mut::<3, 3>(0, 3).copy_from(&p_eb);
        p.fixed_view_mut::<3, 3>(3, 0).copy_from(&p_eb.transpose());
        p.fixed_view_mut::<3, 3>(3, 3).copy_from(&p_bb);
        p[(6, 6)] = nu2;
        (p, e.s_a[0], e.s_a[1])
    }

    /// Entries kept (tests, reports).
    pub fn len(&self) -> usize {
        self.table.len()
    }

    /// Whether the table is empty (never: it holds fine start at least).
    pub fn is_empty(&self) -> bool {
        self.table.is_empty()
    }
}

/// The reference's errors and the quantization, what [`compose`] adds to the relative part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceErrors {
    /// Accelerometer bias covariance in B (m²/s⁴), from the datasheet.
    pub p_ba_b: Matrix3<f64>,
    /// The theodolite's 1σ (rad), from its message.
    pub optical_sigma_rad: f64,
    /// Gyro pulse weight (rad), from the IMU samples.
    pub gyro_quantum_rad: f64,
    /// Local gravity magnitude (m/s²), Earth rate in N (rad/s).
    pub g_mps2: f64,
    pub w_ie_n_radps: Vector3<f64>,
}

/// The handoff covariance of `[ε^N, δb_g^B, δb_a^B]` from the relative part `p_rel`
/// (`[ε_rel^N, δb_rel^N, ν]`), the sensitivities `s_att`, `s_bias` of the attitude and bias
/// estimates to the reference offsets, and the reference's errors (module docs, parts 1–3).
pub fn compose(
    c_b_n: &Matrix3<f64>,
    p_rel: &Mat7,
    s_att: f64,
    s_bias: f64,
    r: &ReferenceErrors,
) -> Mat9 {
    let c = c_b_n;
    let ct = c.transpose();
    let e_d = Vector3::z();
    let ed_x = skew(&e_d);
    let w_x = skew(&r.w_ie_n_radps);
    // tilt of the reference per accelerometer bias (B → N): r_h = (1/g) [e_D×] Ĉ b_a
    let m = ed_x * c / r.g_mps2;
    // the bias estimate's response to a reference offset r (N): s_bias r − s_att [w×] r
    let to_bias = ct * (Matrix3::identity() * s_bias - w_x * s_att);
    let mut l_rel = SMatrix::<f64, 9, 7>::zeros();
    l_rel
        .fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    l_rel.fixed_view_mut::<3, 3>(3, 3).copy_from(&ct);
    l_rel.fixed_view_mut::<3, 1>(6, 6).copy_from(&(ct * e_d));
    let mut l_ba = SMatrix::<f64, 9, 3>::zeros();
    l_ba.fixed_view_mut::<3, 3>(0, 0).copy_from(&(m * s_att));
    l_ba.fixed_view_mut::<3, 3>(3, 0).copy_from(&(to_bias * m));
    // the unobserved (horizontal in N) part of the accelerometer bias: δb_a = −Π_h Ĉ b_a
    let pi_h = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0));
    l_ba.fixed_view_mut::<3, 3>(6, 0)
        .copy_from(&(-(ct * pi_h * c)));
    let mut l_eta = SMatrix::<f64, 9, 1>::zeros();
    l_eta.fixed_view_mut::<3, 1>(0, 0).copy_from(&(e_d * s_att));
    l_eta
        .fixed_view_mut::<3, 1>(3, 0)
        .copy_from(&(to_bias * e_d));
    // C_S^N diag(q²/12) C_S^Nᵀ: the same pulse weight on every axis makes it isotropic
    let p_q = Matrix3::identity() * (r.gyro_quantum_rad * r.gyro_quantum_rad / 12.0);
    let mut p = l_rel * p_rel * l_rel.transpose()
        + l_ba * r.p_ba_b * l_ba.transpose()
        + l_eta * l_eta.transpose() * r.optical_sigma_rad.powi(2);
    let mut pa = p.fixed_view_mut::<3, 3>(0, 0);
    pa += p_q;
    // exactly symmetric
    (p + p.transpose()) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schedule::Gains;

    fn gains() -> Gains {
        Gains {
            k1: 0.04397,
            k2: 0.00098651,
            k1v: 0.04397,
            k2v: 0.00098651,
        }
    }

    #[test]
    fn the_attitude_step_is_the_loops_second_order_dynamics() {
        // Without the LPF (α = 1) the step is ε'' = ε' − T δb + K1 T (r − ε'),
        // δb' = δb − K2 T (r − ε'): for r = 0 the characteristic polynomial of the 2×2 part is
        // z² − (2 − K1 T − K2 T²) z + (1 − K1 T), the forward-Euler image of s² + K1 s + K2.
        let g = gains();
        let dt = 0.01;
        let (a, _) = attitude_step(&g, 1.0, dt);
        let tr = a[0][0] + a[1][1];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        assert!((tr - (2.0 - g.k1 * dt - g.k2 * dt * dt)).abs() < 1e-15);
        assert!((det - (1.0 - g.k1 * dt)).abs() < 1e-15);
    }

    #[test]
    fn a_span_composed_as_one_operator_equals_its_steps() {
        let g = gains();
        let alpha = 1.0 - (-0.01f64 / 2.0).exp();
        let mut a = LoopEntry::start();
        for _ in 0..250 {
            a.step(&g, alpha, 0.01, 1e-12, 1e-8);
        }
        let mut b = a;
        let mut op = LoopEntry::identity();
        for _ in 0..100 {
            b.step(&g, alpha, 0.01, 1e-12, 1e-8);
            op.step(&g, alpha, 0.01, 1e-12, 1e-8);
        }
        let c = a.then(&op);
        let d = |x: &M3, y: &M3| {
            x.iter()
                .flatten()
                .zip(y.iter().flatten())
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max)
        };
        // to rounding: the composition is exact algebra
        assert!(d(&b.phi_a, &c.phi_a) < 1e-14 && d(&b.q_rho, &c.q_rho) < 1e-13);
        let rel =
            |x: &M3, y: &M3| d(x, y) / x.iter().flatten().fold(0.0, |m: f64, v| m.max(v.abs()));
        assert!(
            rel(&b.q_arw, &c.q_arw) < 1e-13,
            "{:e}",
            rel(&b.q_arw, &c.q_arw)
        );
        assert!(
            rel(&b.q_vrw, &c.q_vrw) < 1e-13,
            "{:e}",
            rel(&b.q_vrw, &c.q_vrw)
        );
        assert!((0..3).all(|i| (b.s_a[i] - c.s_a[i]).abs() < 1e-14));
    }

    #[test]
    fn a_settled_loop_follows_the_reference_and_forgets_the_prior() {
        let mut e = LoopEntry::start();
        let g = gains();
        let alpha = 1.0 - (-0.01f64 / 2.0).exp();
        for _ in 0..60_000 {
            e.step(&g, alpha, 0.01, 0.0, 0.0);
        }
        // DC gain 1 from the reference to the estimate, 0 to the bias (type-2 loop), after
        // 600 s of the paper's loop (decay e^(−ζω_n t) = 1e-6 with ζω_n = 0.023/s)
        assert!(
            (e.s_a[0] - 1.0).abs() < 1e-5 && e.s_a[1].abs() < 1e-8,
            "{:?}",
            e.s_a
        );
        // what is left of a 100″ attitude prior and a 0.5 deg/h bias prior, in rad
        let left = e.phi_a[0][0].abs() * 4.8e-4 + e.phi_a[0][1].abs() * 2.4e-6;
        assert!(left < 1e-9, "{left:e}");
    }

    #[test]
    fn the_vertical_channel_reaches_the_velocity_quantization_floor() {
        // |V̂z| carries the count residual: var(V̂z) → q²/12 (plus the small loop share)
        let mut e = LoopEntry::start();
        let g = gains();
        for _ in 0..60_000 {
            e.step(&g, 1.0, 0.01, 0.0, 0.0);
        }
        // per unit residual variance: with u = V̂ + ρ, u' = (1 − K1v T) u + K1v T ρ is the
        // residual low-passed (variance K1v T/2 ≪ 1), so V̂ = u − ρ has variance 1 + O(K1v T)
        assert!((e.q_rho[0][0] - 1.0).abs() < 0.01, "{}", e.q_rho[0][0]);
    }
}
