//! The gain schedule of the scheduled PI fine alignment (`[alignment] filter =
//! "pi-scheduled"`): the paper's loop, started wide and narrowed to the paper's gains along
//! the gain history of a Kalman filter on the same error model.
//!
//! ## Derivation
//!
//! *The Kalman filter of one axis is a PI loop.* Per N axis the pad error model
//! (ALGORITHMS.md "Error model") is an angle driven by a constant gyro-bias error and
//! measured against the reference: `ε̇ = −δb`, `δḃ = 0`, `y = ε + v` (v white, spectral
//! density r). Its Kalman–Bucy filter `x̂̇ = F x̂ + K (y − H x̂)` has exactly the structure of
//! the PI loop — `ε̂̇ = … + K1 (y − ε̂)`, `b̂̇ = −K2 (y − ε̂)` — with `K1 = P_εε / r` and
//! `K2 = −P_εb / r`: the loop *is* the filter when its gains follow the filter's covariance.
//! The vertical channel is the same model on `δV_z` and the vertical accelerometer bias.
//!
//! *The shape of that gain history.* With no process noise (the biases are random
//! constants) and a prior the data soon outweigh, `P(t)⁻¹` is the information of the
//! measurements over `[0, t]`. With `ε(s) = ε(t) + δb (t − s)` it is
//! `(1/r) ∫₀ᵗ [1, t−s]ᵀ [1, t−s] ds = (1/r) [[t, t²/2], [t²/2, t³/3]]`, whose inverse is
//! `P = r [[4/t, −6/t²], [−6/t², 12/t³]]` (recursive least squares for a line): `K1 = 4/t`,
//! `K2 = 6/t²` whatever r, a frozen-time loop `s² + K1 s + K2` with `ω_n = √6/t` and
//! `ζ = 2/√6 = 0.82`. The bandwidth halves each time the time since fine start doubles: the
//! loop narrows as the error it can still remove shrinks, which is why the Kalman filter
//! settles 2–8 times sooner than the fixed loop. Before that the prior shapes the gains:
//! with the attitude known to `σ_ε0` and the bias to `σ_b0` only, the first measurements go
//! into the attitude (`K1` large, `K2` small: heavily damped) until the bias's share
//! `σ_b0 t` of the angle error shows — a large initial attitude error is not mistaken for a
//! bias.
//!
//! *Where it ends: the paper's loop.* A Kalman filter with a bias instability `q_b` has a
//! steady state, `K2∞ = √(q_b/r)`, `K1∞ = √(2 K2∞ + q_ε/r)` (the Kalman–Bucy algebraic
//! Riccati equation). Taking `q_b = r ω_f⁴`, ω_f the natural frequency of the paper's loop
//! (with its LPF: 0.03296 rad/s), puts that steady state at the paper's bandwidth with
//! `ζ = 1/√2` (for `q_ε = 0`), 1.3 % from the paper loop's own 0.698. The schedule is the
//! transient of that filter; once its gains are steady it hands over to the paper's gains
//! exactly — where both are within [`END_TOLERANCE`] of the steady values for good (135 s
//! after fine start for the paper's case; the step there is 5 % in K1, 4 % in K2, with the
//! loop long settled) — so the steady state, and the sway and quantization rejection, are
//! the paper's.
//!
//! *The LPF, compensated at every bandwidth, and in the filter's covariance.* The error
//! reaches the attitude loop through the first-order LPF (τ = 2 s). For a frozen pair
//! `s² + K1 s + K2` the compensated gains `K1' = τ(K2 + K1 p)`, `K2' = τ p K2`,
//! `p = 1/τ − K1` (ALGORITHMS.md step 3 with `2ζω_n = K1`, `ω_n² = K2`, real or complex
//! roots) make the loop with the LPF exactly `τ (s + p)(s² + K1 s + K2)`. The pair settles
//! as designed only while the LPF's own mode is at least as fast as the pair's fastest pole
//! (decay `d`: `K1/2` for a complex pair, the larger root for real ones): `p ≥ d`. Where the
//! Kalman gains ask for more (the first seconds, `K1 ≫ 1/τ`), both poles are scaled down
//! together, `(K1, K2) → (λK1, λ²K2)`, `λ = 1/(τ(K1 + d))`: the fastest loop of the Kalman
//! filter's pole pattern that the LPF allows. A loop so held back removes the initial error
//! more slowly than the filter would, so the filter's covariance must be the loop's: the
//! design filter ([`LoopKalman`]) propagates the covariance of the loop actually run — angle,
//! bias and LPF state, with the gains it chose and the reference noise through the LPF — and
//! takes each interval's gains from it. Its first ~12 s are then proportional only (K2 ≈ 0:
//! while the loop's own covariance says the attitude error is still large, the bias is not
//! learnt from it), which is what keeps a large initial error out of the bias estimate
//! (measured: a two-state filter's gains run through the cap settle the paper's case in
//! 38.5 s against 27.1 s, and run 202 of the pad campaign, 181″ of pitch error, in 86 s
//! against 53 s, its z_S bias estimate first driven to −0.84 deg/h against a true +0.79).
//! The vertical channel has
//! no LPF: its two-state filter's gains are the loop's, held to the discrete loop's limit
//! `K1v T ≤ 1`.
//!
//! Inputs, all flight knowledge: the Kalman baseline's error model (`[alignment.kf]`: the
//! attitude prior at fine start, the reference tilt's noise per sample and its correlation,
//! the zero-velocity measurement's noise), the IMU datasheet (gyro and vertical
//! accelerometer bias 1σ, ARW, VRW), the paper's gains and τ. One attitude schedule serves
//! the three axes (the tilt reference's noise, the noisier; the largest gyro-bias 1σ). The
//! gains are a table per fine interval, built once at construction (13,537 intervals, 433 kB,
//! for the paper's case); a step reads one entry: no inversion, no allocation, no Riccati
//! equation in the 100 Hz path.

use crate::errdyn::{attitude_step, sandwich, M3};
pub use crate::gains::Gains;
use crate::gains::{analyze, GainError};

/// Both scheduled gains within this fraction of their steady state for good: the schedule
/// hands over to the paper's gains (135 s after fine start for the paper's case, about
/// three time constants `1/(ζω_f)` = 44 s past the least-squares phase's end at
/// `√6/ω_f` = 74 s).
pub const END_TOLERANCE: f64 = 0.01;

/// Longest schedule (s of fine alignment): beyond it the end gains take over whatever the
/// filter's convergence. Ten natural periods of the paper's loop would be 2,000 s; a
/// schedule that needs 600 s has a prior or noise out of all proportion.
const MAX_SCHEDULE_S: f64 = 600.0;

/// The single-axis error model one channel's Kalman filter is designed on (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisModel {
    /// 1σ of the angle (rad) or vertical velocity (m/s) error at fine start.
    pub prior_state: f64,
    /// 1σ of the gyro bias (rad/s) or vertical accelerometer bias (m/s²).
    pub prior_bias: f64,
    /// Measurement variance per sample (rad² or m²/s²), correlation included.
    pub meas_var: f64,
    /// White noise on the state (ARW², rad²/s, or VRW², m²/s³).
    pub q_state: f64,
}

/// What the schedule is designed from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScheduleDesign {
    /// The end (the paper's) gains, attitude and vertical.
    pub end: Gains,
    /// LPF time constant τ (s); 0 = no LPF.
    pub lpf_tau_s: f64,
    /// Sample interval T (s).
    pub dt_s: f64,
    /// The attitude channels' and the vertical channel's error models.
    pub attitude: AxisModel,
    pub vertical: AxisModel,
}

/// The design's figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScheduleFigures {
    /// Widest natural frequency `√K2` the attitude schedule reaches (rad/s), and when (s).
    pub wn_peak_radps: f64,
    pub t_peak_s: f64,
    /// Natural frequency of the end (the paper's) loop's pair, with its LPF (rad/s).
    pub wn_end_radps: f64,
    /// Time after fine start at which the schedule hands over to the end gains (s).
    pub t_end_s: f64,
    /// The end gains over the compensated steady-state gains, attitude K1 and K2 (the
    /// handover step).
    pub end_step_k1: f64,
    pub end_step_k2: f64,
}

/// A gain schedule: per-interval gains from the start of fine alignment, then the end gains.
#[derive(Debug, Clone, PartialEq)]
pub struct GainSchedule {
    table: Vec<Gains>,
    end: Gains,
    figures: Option<ScheduleFigures>,
}

/// One channel's discrete Kalman filter on `[state, bias]`, `x_{k+1} = [[1, −T], [0, 1]] x_k`,
/// `z = state + v`: covariance `[[a, c], [c, d]]`.
#[derive(Debug, Clone, Copy)]
struct Riccati {
    a: f64,
    c: f64,
    d: f64,
    r: f64,
    q_state_dt: f64,
    q_bias_dt: f64,
    dt: f64,
}

impl Riccati {
    fn new(m: &AxisModel, wn_end: f64, dt: f64) -> Riccati {
        // q_b = r ω_f⁴ with r = R T the measurement's spectral density: the steady state's
        // K2∞ = √(q_b/r) = ω_f²
        let r_c = m.meas_var * dt;
        Riccati {
            a: m.prior_state * m.prior_state,
            c: 0.0,
            d: m.prior_bias * m.prior_bias,
            r: m.meas_var,
            q_state_dt: m.q_state * dt,
            q_bias_dt: r_c * wn_end.powi(4) * dt,
            dt,
        }
    }

    /// Predict one interval; the Kalman gains of its update as loop gains (1/s, 1/s²),
    /// `K1 = K_x/T`, `K2 = −K_b/T`.
    fn predict(&mut self) -> (f64, f64) {
        let t = self.dt;
        let a = self.a - 2.0 * self.c * t + self.d * t * t + self.q_state_dt;
        let c = self.c - self.d * t;
        self.d += self.q_bias_dt;
        (self.a, self.c) = (a, c);
        let s = a + self.r;
        (a / s / t, -c / s / t)
    }

    /// Update with the loop gains actually used (Joseph form, any gains):
    /// `P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ`, `K = T (K1, −K2)`.
    fn update(&mut self, (k1, k2): (f64, f64)) {
        let (kx, kb) = (k1 * self.dt, -k2 * self.dt);
        let (a, c, d, r) = (self.a, self.c, self.d, self.r);
        let ix = 1.0 - kx;
        self.a = ix * ix * a + kx * kx * r;
        self.c = ix * (c - kb * a) + kx * kb * r;
        self.d = d - 2.0 * kb * c + kb * kb * a + kb * kb * r;
    }

    /// The Kalman filter's own step: predict, update with its optimal gains.
    #[cfg(test)]
    fn step(&mut self) -> (f64, f64) {
        let g = self.predict();
        self.update(g);
        g
    }

    /// The continuous steady state `K2∞ = √(q_b/r)`, `K1∞ = √(2K2∞ + q_x/r)`.
    fn steady(&self) -> (f64, f64) {
        let r_c = self.r * self.dt;
        let k2 = (self.q_bias_dt / self.dt / r_c).sqrt();
        let k1 = (2.0 * k2 + self.q_state_dt / self.dt / r_c).sqrt();
        (k1, k2)
    }
}

/// The attitude channel's design filter: the covariance of the loop actually run — angle,
/// bias, LPF state `[ε', δb, e_f]`, [`attitude_step`] with the gains it chose — and, at each
/// interval, the Kalman gains that covariance asks for, `K1 = P_εε/(S T)`,
/// `K2 = −P_bε/(S T)`, `S = P_εε + R`.
#[derive(Debug, Clone, Copy)]
struct LoopKalman {
    p: M3,
    r: f64,
    q_state_dt: f64,
    q_bias_dt: f64,
    alpha: f64,
    dt: f64,
}

impl LoopKalman {
    fn new(m: &AxisModel, wn_end: f64, alpha: f64, dt: f64) -> LoopKalman {
        let r_c = m.meas_var * dt;
        let mut p = [[0.0; 3]; 3];
        p[0][0] = m.prior_state * m.prior_state;
        p[1][1] = m.prior_bias * m.prior_bias;
        LoopKalman {
            p,
            r: m.meas_var,
            q_state_dt: m.q_state * dt,
            // q_b = r ω_f⁴: the steady state's K2∞ = √(q_b/r) = ω_f² (two-state form)
            q_bias_dt: r_c * wn_end.powi(4) * dt,
            alpha,
            dt,
        }
    }

    fn gains(&self) -> (f64, f64) {
        let s = self.p[0][0] + self.r;
        (self.p[0][0] / s / self.dt, -self.p[1][0] / s / self.dt)
    }

    /// One interval of the loop with gains `g`: `P ← A P Aᵀ + u uᵀ R + Q`.
    fn advance(&mut self, g: &Gains) {
        let (a, u) = attitude_step(g, self.alpha, self.dt);
        let mut p = sandwich(&a, &self.p);
        for (i, row) in p.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v += u[i] * u[j] * self.r;
            }
        }
        p[0][0] += self.q_state_dt;
        p[1][1] += self.q_bias_dt;
        self.p = p;
    }
}

/// Intervals over which the attitude gains must change by less than [`STEADY_CHANGE`] to be
/// steady (1 s at 100 Hz).
const STEADY_INTERVALS: usize = 100;
/// Relative change of both attitude gains over [`STEADY_INTERVALS`] below which they have
/// reached their steady state (1e-5: a hundredth of the handover tolerance per second).
const STEADY_CHANGE: f64 = 1e-5;

/// Whether the last gains changed by less than [`STEADY_CHANGE`] over `span` intervals.
fn settled(g: &[(f64, f64)], span: usize) -> bool {
    if g.len() <= span {
        return false;
    }
    let (a, b) = (g[g.len() - 1], g[g.len() - 1 - span]);
    ((a.0 - b.0) / a.0).abs() < STEADY_CHANGE && ((a.1 - b.1) / a.1).abs() < STEADY_CHANGE
}

/// The first interval from which every gain stays within [`END_TOLERANCE`] of `steady`.
fn handover(g: &[(f64, f64)], steady: (f64, f64)) -> usize {
    let near = |k: &(f64, f64)| {
        (k.0 / steady.0 - 1.0).abs() <= END_TOLERANCE
            && (k.1 / steady.1 - 1.0).abs() <= END_TOLERANCE
    };
    g.iter().rposition(|k| !near(k)).map_or(0, |i| i + 1)
}

impl GainSchedule {
    /// The paper's loop: the same gains at every interval.
    pub fn constant(g: Gains) -> GainSchedule {
        GainSchedule {
            table: Vec::new(),
            end: g,
            figures: None,
        }
    }

    /// The schedule derived above.
    pub fn design(d: &ScheduleDesign) -> Result<GainSchedule, GainError> {
        let e = &d.end;
        for (name, v) in [
            ("k1", e.k1),
            ("k2", e.k2),
            ("k1v", e.k1v),
            ("k2v", e.k2v),
            ("dt", d.dt_s),
            ("attitude prior", d.attitude.prior_state),
            ("attitude measurement variance", d.attitude.meas_var),
            ("vertical measurement variance", d.vertical.meas_var),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(GainError::NotPositive { name, value: v });
            }
        }
        let tau = d.lpf_tau_s;
        if !(tau.is_finite() && tau >= 0.0) {
            return Err(GainError::BadTau { tau_s: tau });
        }
        // the end loop's natural frequency: of the closed-loop pair with its LPF (the
        // compensation of that pair is the paper's loop itself), of √K2v for the vertical
        let rep = analyze(e.k1, e.k2, tau)?;
        let wn_f = match rep.complex_pair() {
            Some(p) if tau > 0.0 => p.wn_radps,
            _ => rep.wn_radps,
        };
        let wn_vf = e.k2v.sqrt();
        let n_max = (MAX_SCHEDULE_S / d.dt_s).ceil() as usize;
        let alpha = if tau > 0.0 {
            1.0 - (-d.dt_s / tau).exp()
        } else {
            1.0
        };
        // attitude: the Kalman gains of the loop's own covariance, capped and compensated
        let mut att = LoopKalman::new(&d.attitude, wn_f, alpha, d.dt_s);
        let mut att_gains = Vec::with_capacity(n_max);
        let (mut wn_peak, mut t_peak) = (0.0f64, 0.0);
        while att_gains.len() < n_max {
            let ka = att.gains();
            let pair = capped(ka.0, ka.1, tau);
            let (k1, k2) = compensated(pair, tau);
            if pair.1.sqrt() > wn_peak {
                wn_peak = pair.1.sqrt();
                t_peak = (att_gains.len() + 1) as f64 * d.dt_s;
            }
            att.advance(&Gains {
                k1,
                k2,
                k1v: 0.0,
                k2v: 0.0,
            });
            att_gains.push((k1, k2));
            if settled(&att_gains, STEADY_INTERVALS) {
                break;
            }
        }
        // vertical: the two-state Kalman filter (no LPF), its steady state in closed form
        let mut ver = Riccati::new(&d.vertical, wn_vf, d.dt_s);
        let (v1, v2) = ver.steady();
        let mut ver_gains = Vec::with_capacity(n_max);
        while ver_gains.len() < n_max {
            let kv = ver.predict();
            // the discrete loop's limit K1v T ≤ 1 scales both poles
            let lam = (1.0 / (kv.0 * d.dt_s)).min(1.0);
            let pv = (lam * kv.0, lam * lam * kv.1);
            ver.update(pv);
            ver_gains.push(pv);
            if (pv.0 / v1 - 1.0).abs() <= END_TOLERANCE && (pv.1 / v2 - 1.0).abs() <= END_TOLERANCE
            {
                break;
            }
        }
        // each channel hands over where its gains are within END_TOLERANCE of their steady
        // state for good
        let steady_a = *att_gains.last().unwrap_or(&(e.k1, e.k2));
        let n_att = handover(&att_gains, steady_a);
        let n_ver = ver_gains.len();
        let n = n_att.max(n_ver);
        let table: Vec<Gains> = (0..n)
            .map(|k| {
                let (k1, k2) = if k < n_att {
                    att_gains[k]
                } else {
                    (e.k1, e.k2)
                };
                let (k1v, k2v) = if k < n_ver {
                    ver_gains[k]
                } else {
                    (e.k1v, e.k2v)
                };
                Gains { k1, k2, k1v, k2v }
            })
            .collect();
        let figures = ScheduleFigures {
            wn_peak_radps: wn_peak,
            t_peak_s: t_peak,
            wn_end_radps: wn_f,
            t_end_s: n as f64 * d.dt_s,
            end_step_k1: e.k1 / steady_a.0,
            end_step_k2: e.k2 / steady_a.1,
        };
        Ok(GainSchedule {
            table,
            end: *e,
            figures: Some(figures),
        })
    }

    /// The gains of fine interval `k` (0 = the first interval of fine alignment).
    #[inline]
    pub fn at(&self, k: u64) -> Gains {
        match usize::try_from(k).ok().and_then(|i| self.table.get(i)) {
            Some(g) => *g,
            None => self.end,
        }
    }

    /// Intervals until the end gains (0 for the paper's loop).
    pub fn len(&self) -> usize {
        self.table.len()
    }

    /// Whether the schedule is the constant paper loop.
    pub fn is_empty(&self) -> bool {
        self.table.is_empty()
    }

    /// The end gains.
    pub fn end(&self) -> Gains {
        self.end
    }

    /// The design figures (`None` for a constant loop).
    pub fn figures(&self) -> Option<ScheduleFigures> {
        self.figures
    }
}

/// The pair `s² + K1 s + K2` scaled (both poles by the same λ ≤ 1) so that the LPF's
/// compensated pole `p = 1/τ − K1` is at least as fast as the pair's fastest pole.
#[inline]
pub fn capped(k1: f64, k2: f64, tau: f64) -> (f64, f64) {
    if tau <= 0.0 {
        return (k1, k2);
    }
    let disc = k1 * k1 - 4.0 * k2;
    // fastest decay of the pair: K1/2 (complex), the larger root (real)
    let d = if disc > 0.0 {
        0.5 * (k1 + disc.sqrt())
    } else {
        0.5 * k1
    };
    let lam = (1.0 / (tau * (k1 + d))).min(1.0);
    (lam * k1, lam * lam * k2)
}

/// The τ-compensated gains that make the loop with LPF τ equal to `τ(s + p)(s² + K1 s + K2)`:
/// `p = 1/τ − K1`, `K1' = τ(K2 + K1 p)`, `K2' = τ p K2` (ALGORITHMS.md step 3 with
/// `2ζω_n = K1`, `ω_n² = K2`); without an LPF the pair itself.
#[inline]
pub fn compensated((k1, k2): (f64, f64), tau: f64) -> (f64, f64) {
    if tau > 0.0 {
        let p = 1.0 / tau - k1;
        (tau * (k2 + k1 * p), tau * p * k2)
    } else {
        (k1, k2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ARCSEC: f64 = std::f64::consts::PI / 648_000.0;
    const DEGPH: f64 = std::f64::consts::PI / 180.0 / 3600.0;

    fn paper() -> ScheduleDesign {
        ScheduleDesign {
            end: Gains {
                k1: 0.04397,
                k2: 0.00098651,
                k1v: 0.04397,
                k2v: 0.00098651,
            },
            lpf_tau_s: 2.0,
            dt_s: 0.01,
            attitude: AxisModel {
                prior_state: 100.0 * ARCSEC,
                prior_bias: 0.5 * DEGPH,
                meas_var: (10.0 * ARCSEC).powi(2) * 100.0,
                q_state: 0.0,
            },
            vertical: AxisModel {
                prior_state: 0.002,
                prior_bias: 50.0 * 9.806_65e-6,
                meas_var: 0.002f64.powi(2),
                q_state: 0.0,
            },
        }
    }

    #[test]
    fn the_riccati_gains_follow_least_squares_then_settle_on_the_paper_bandwidth() {
        let d = paper();
        // closed forms: least squares K1 = 4/t, K2 = 6/t² once the data outweigh the prior
        // (t ≫ (3r/σ_b²)^(1/3) ≈ 9 s) and before the steady state (t ≪ √6/ω_f = 78 s)
        let weak = AxisModel {
            prior_state: 1.0,
            prior_bias: 1.0,
            ..d.attitude
        };
        let mut r = Riccati::new(&weak, 1e-9, d.dt_s);
        let mut g = (0.0, 0.0);
        for _ in 0..4000 {
            g = r.step();
        }
        // to O(T/t) from the discrete sampling
        assert!((g.0 * 40.0 / 4.0 - 1.0).abs() < 1e-3, "K1(40 s) = {}", g.0);
        assert!(
            (g.1 * 1600.0 / 6.0 - 1.0).abs() < 1e-3,
            "K2(40 s) = {}",
            g.1
        );
        // with q_b = r ω_f⁴ the steady state is ω_f, ζ = 1/√2
        let mut r = Riccati::new(&d.attitude, d.end.k2.sqrt(), d.dt_s);
        for _ in 0..60_000 {
            g = r.step();
        }
        let (s1, s2) = r.steady();
        assert!((s2 / d.end.k2 - 1.0).abs() < 1e-12);
        assert!((s1 / (2.0 * d.end.k2).sqrt() - 1.0).abs() < 1e-12);
        // the discrete recursion converges on the continuous steady state (to O(ω T))
        assert!(
            (g.0 / s1 - 1.0).abs() < 2e-3 && (g.1 / s2 - 1.0).abs() < 2e-3,
            "{g:?}"
        );
    }

    #[test]
    fn every_scheduled_loop_is_stable_with_its_lpf_and_ends_on_the_papers_gains() {
        let d = paper();
        let s = GainSchedule::design(&d).unwrap();
        let f = s.figures().unwrap();
        println!("{f:?}, {} intervals", s.len());
        let tau = d.lpf_tau_s;
        for k in (0..s.len() as u64).step_by(37) {
            let g = s.at(k);
            assert!(
                g.k1 > 0.0 && g.k2 >= 0.0 && g.k1v > 0.0 && g.k2v >= 0.0,
                "k {k}: {g:?}"
            );
            // τs³ + s² + K1' s + K2': every root in the left half plane (a root at 0 while
            // K2' = 0: the bias integrator idle), from the companion matrix
            let (a2, a1, a0) = (1.0 / tau, g.k1 / tau, g.k2 / tau);
            let c = nalgebra::Matrix3::new(-a2, -a1, -a0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
            for r in c.complex_eigenvalues().iter() {
                assert!(r.re < 1e-12, "k {k}: root {r}");
            }
            // the discrete vertical loop: K1v T ≤ 1
            assert!(g.k1v * d.dt_s <= 1.0 + 1e-12);
        }
        // it ends on the paper's gains, exactly
        assert_eq!(s.at(s.len() as u64), d.end);
        assert_eq!(s.at(u64::MAX), d.end);
        // the handover steps from the loop filter's steady state to the paper's gains
        // (the two-state filter's ζ = 1/√2 against the paper loop's 0.698, and the LPF):
        // a few per cent, at a time the loop has long settled
        assert!((f.end_step_k1 - 1.0).abs() < 0.08, "{}", f.end_step_k1);
        assert!((f.end_step_k2 - 1.0).abs() < 0.08, "{}", f.end_step_k2);
        assert!(f.t_end_s > 60.0 && f.t_end_s < 200.0, "{}", f.t_end_s);
    }

    #[test]
    fn compensation_of_a_pair_is_the_loop_with_the_lpf() {
        // τ(s + p)(s² + K1 s + K2) expanded has s² coefficient 1 and the compensated gains
        for (k1, k2, tau) in [(0.1, 0.004, 2.0), (0.3, 0.002, 1.0), (0.05, 0.0009, 2.0)] {
            let (c1, c2) = compensated((k1, k2), tau);
            let p = 1.0 / tau - k1;
            assert!((tau * (p + k1) - 1.0).abs() < 1e-15);
            assert!((tau * (k2 + k1 * p) - c1).abs() < 1e-15);
            assert!((tau * p * k2 - c2).abs() < 1e-15);
        }
        // and capping leaves a loop inside the cap untouched
        assert_eq!(capped(0.1, 0.004, 2.0), (0.1, 0.004));
        let (c1, _) = capped(1.0, 0.001, 2.0);
        assert!(c1 < 0.5);
    }
}
