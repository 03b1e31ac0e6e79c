//! Stuck gyro axis on the pad: each gyro axis must measure the Earth rate resolved in S plus
//! its bias (the vehicle stands still up to the sway); an axis whose summed output over a
//! sliding window departs from that by more than the noise budget is flagged.
//!
//! # What is compared
//!
//! Per increment over `n` nominal intervals (`n·T` seconds) the service computes the
//! expected angle in S, `C_S^Bᵀ (Ĉ_B^Nᵀ w_ie^N + b̂_g^B) n T`, from the fine alignment's
//! attitude and bias estimates (`AlignmentService::on_imu`), and feeds it with the measured
//! increment to [`StuckAxisMonitor::push`]. The monitor sums `measured − expected` per S
//! axis over a sliding window of exactly [`window_samples`] intervals (1 s) and compares
//! each axis with one threshold from the [`StuckBudget`].
//!
//! # Why a sliding 1 s window (and not blocks)
//!
//! The signal is small: a gyro stuck at 0 on the axis along north misses `W_ie cos L` =
//! 12.4″/s at Naro (34.43° N), and the noise floor over a window is dominated by terms that
//! do not shrink with it (the quantization, [`StuckThreshold::quantization_rad`] = 4″). Blocks
//! would need to be ≤ 0.5 s for a ≤ 1 s latency (onset just after a block starts: the next
//! block is the first one wholly stuck), and a 0.5 s block sees 6.2″ of missing rate against
//! a ≥ 6.6″ budget — never detected. A sliding window decides at every sample on the last
//! 1 s: an axis stuck since sample `k0` has its whole window stuck at `k0 + window − 1`, so
//! whatever is detectable over one window is detected within 1 s of the onset (ALGORITHMS.md
//! § "Fine alignment": a 1 s window also nulls a 1 Hz sway, here the rocking one).
//!
//! # Threshold (defaults: 8.45″ over 1 s)
//!
//! `h = margin · (quantization + ARW + bias + sway + Earth-rate projection)`, each a bound on
//! `|Σ measured − Σ expected|` of a healthy axis over the window; see [`StuckThreshold`].
//! The window decides only when it spans exactly its length, so the terms that grow with
//! time are evaluated at that length. Every term comes from the flight software's own
//! configuration (datasheet, gains, pad-motion envelope: [`StuckBudget::from_flight`]); the
//! scenario validation keeps the simulated world inside it (true biases, scale factors and
//! misalignment within 6σ of the datasheet, its noise at most the datasheet's, the
//! rocking inside the envelope, the coarse-result perturbation within 6σ of the a-priori
//! attitude), so the false-alarm bound holds for every scenario the validation accepts.
//!
//! # What cannot be detected
//!
//! - **Stuck at its last rate** on a still pad: the `stuck` fault holds the rate that
//!   reached the converter last, i.e. the true rate plus bias — what a healthy gyro on a
//!   still pad outputs anyway. The only difference is that the white noise (ARW) stops,
//!   and it hides under the 2″ pulse (the default ARW is 0; 0.005 deg/√h would be 0.3″ per
//!   1 s), so no test on the outputs can tell it from a healthy gyro within 1 s. (Under
//!   rocking sway the held rate is a sway rate, up to `A/H·2πf` = 648″/s, and that is
//!   detected: see the integration test.)
//! - **Stuck at any value near the truth**: the healthy residual is the quantization
//!   (< 1 pulse, `q` = 2″) plus the expected rate's error, so a stuck value off the true
//!   rate by `Δw` is never flagged if `|Δw| T + q < h` (`|Δw|` < 6.4 deg/h over the 1 s
//!   window: 1 deg/h over 1 s is 1″), always within 1 s if `|Δw| T > h + q` (> 10.4 deg/h),
//!   and in between only when the converter's phase helps. An output exactly at 0 has no
//!   quantization error (the counts stop), so stuck-at-0 is flagged once the whole window is
//!   stuck if the expected `|ŵ_a| T > h`: on `y_S` (north, `W_ie cos L` = 12.41 deg/h, 12.01
//!   with its bias) with 3.6–4.0″ to spare; on `x_S` (up, `W_ie sin L` = 8.50 deg/h, 8.70
//!   with its bias) by a hair (0.05″ before the bias estimate is used, 0.25″ after); on
//!   `z_S` (west: no Earth rate, 0.5 deg/h of bias) never.
//! - **Anything during coarse alignment** or before the first full window of fine
//!   alignment: `Ĉ_B^N` is unknown while coarse alignment averages (identity before the
//!   first sample, the azimuth possibly not yet measured), so there is no expected rate.
//! - With a rocking sway whose period does not divide the window, the sway term
//!   `2(A/H)|sin(πfT_w)|` (up to 206″ for the default 1 cm at 20 m) swamps the Earth rate
//!   and the monitor only finds gross faults (rails, stuck sway rates).
//!
//! Pure and allocation-free: a fixed ring of [`MAX_WINDOW_SAMPLES`] entries inline.

use padnav_flight::{FlightSoftware, PadEnvelope, DATASHEET_SIGMAS, PRIOR_SIGMAS};
use padnav_frames::earth::W_IE_RADPS;
use padnav_frames::units::{ARCSEC, DEG, DEGPH};

/// Length of the sliding window (s): the 1 s detection limit (a sliding window
/// detects within one window of the onset), also the tilt window that nulls a 1 Hz sway.
pub const WINDOW_S: f64 = 1.0;
/// Ring capacity (increments): 1 s at the highest IMU rate a scenario may set
/// (`imu.rate_hz` ≤ 1000 Hz, padnav-config `Scenario::validate`).
pub const MAX_WINDOW_SAMPLES: usize = 1000;
/// Margin factor on the summed budget: 20 % for what the bounds leave out (coning and
/// sculling of the sim's truth integration, f64 rounding, a bias prior slightly exceeded).
pub const MARGIN: f64 = 1.2;
/// Multiple of the ARW σ over the window: P(|N(0,1)| > 6) = 1.97e-9 per axis and decision,
/// ≤ 1e-3 false alarms per 430 s pad phase (43,000 decisions × 3 axes) from the noise alone.
pub const ARW_SIGMAS: f64 = 6.0;
/// Pulse weight used when a scenario sets `gyro_quantum_arcsec = 0` ("no quantization"):
/// the sim still outputs integer counts of 1e-12 rad (padnav-sensor `IDEAL_GYRO_QUANTUM_RAD`).
const IDEAL_GYRO_QUANTUM_RAD: f64 = 1e-12;
/// √h in √s (a per-√h random-walk coefficient divided by this is per √s).
const SQRT_S_PER_SQRT_H: f64 = 60.0;

/// The window length in nominal intervals: [`WINDOW_S`] of samples at the datasheet's rate,
/// at most [`MAX_WINDOW_SAMPLES`] (100 at the default 100 Hz).
pub fn window_samples(fs: &FlightSoftware) -> u64 {
    let n = (WINDOW_S * fs.imu_rate_hz).round();
    if n.is_finite() && n >= 1.0 {
        (n as u64).min(MAX_WINDOW_SAMPLES as u64)
    } else {
        1
    }
}

/// Bound on the angle the pad sway rotates any gyro axis by over a window of `window_s`
/// (rad), for the flight software's pad-motion envelope (not the simulated sway: the
/// validation keeps that inside the envelope). No rocking (translation or a still pad): 0
/// (the true attitude stays zero, ALGORITHMS.md "Pad motion"). Rocking by
/// `β = β₀ sin(2πft + φ)` about a fixed horizontal axis: the axis sees `β̇` and the window
/// sums it to `β(t) − β(t−T_w) = 2 β₀ sin(πf T_w) cos(2πf(t − T_w/2) + φ)`, so the bound is
/// `2 β₀ max |sin(π f T_w)|` over the envelope's frequency band — zero when the band is one
/// frequency whose periods fill the window.
pub fn sway_angle_bound_rad(envelope: &PadEnvelope, window_s: f64) -> f64 {
    let beta_rad = envelope.rocking_amplitude_arcsec * ARCSEC;
    if beta_rad <= 0.0 {
        return 0.0;
    }
    let pi = core::f64::consts::PI;
    let (lo, hi) = (
        envelope.sway_frequency_min_hz * window_s,
        envelope.sway_frequency_max_hz * window_s,
    );
    // |sin(πx)| is 1 at half-integer x and monotone between: the endpoints, or 1 if the
    // band holds a half-integer
    let mut s = (pi * lo).sin().abs().max((pi * hi).sin().abs());
    if (lo - 0.5).ceil() <= hi - 0.5 {
        s = 1.0;
    }
    2.0 * beta_rad * s
}

/// Intervals of fine alignment after which the expected rate carries the loop's bias
/// estimate: the PI loop's 2 % settling time `4/(ζω_n)` = `8/K1` (182 s with the paper's
/// gains, ALGORITHMS.md), or longer if the initial attitude error the flight software
/// allows for (`attitude_bound_rad`, the budget's) could leave more of a transient there.
/// Before it the expected rate has no bias and the bias term of the budget covers the bias
/// itself (the validation keeps it inside that bound).
///
/// The transient: with the attitude error `e` corrected at `K1 e` and the bias estimate
/// integrating `K2 e` (LPF left out: τ = 2 s ≪ the loop's 200 s period), from `e(0) = x0`
/// and no bias error, `ë + K1 ė + K2 e = 0` gives a bias-estimate error
/// `x0 (ω_n²/ω_d) e^{−ζω_n t} sin ω_d t` (ω_n = √K2, ζ = K1/(2ω_n), ω_d = ω_n√(1−ζ²); its
/// peak is 0.46 ω_n x0 at ζ = 0.7). The wait is long enough for the envelope
/// `x0 ω_n/√(1−ζ²) e^{−ζω_n t}` to fall under half the bias bound (26.4″/s for the default
/// 600″ falls under 1.5″/s after 131 s, inside the 182 s). Gains with ζ ≥ 0.95 (a loop
/// this formula does not describe) or no bias bound never use the estimate. The Kalman
/// baseline settles 2–8 times sooner: the same wait is conservative for it.
pub fn bias_settle_intervals(
    k1_per_s: f64,
    k2_per_s2: f64,
    attitude_bound_rad: f64,
    bias_bound_radps: f64,
    dt_s: f64,
) -> u64 {
    let never = u64::MAX;
    if !(k1_per_s > 0.0 && k2_per_s2 > 0.0 && bias_bound_radps > 0.0 && dt_s > 0.0) {
        return never;
    }
    let wn = k2_per_s2.sqrt();
    let zeta = k1_per_s / (2.0 * wn);
    if zeta >= 0.95 {
        return never;
    }
    let envelope0 = attitude_bound_rad * wn / (1.0 - zeta * zeta).sqrt();
    let half_bound = 0.5 * bias_bound_radps;
    let t_transient = if envelope0 > half_bound {
        (envelope0 / half_bound).ln() / (zeta * wn)
    } else {
        0.0
    };
    let n = ((8.0 / k1_per_s).max(t_transient) / dt_s).ceil();
    if n.is_finite() && n < u64::MAX as f64 {
        n as u64
    } else {
        never
    }
}

/// What the threshold is made of (SI; `from_flight` says where each value comes from).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StuckBudget {
    /// Window length (s).
    pub window_s: f64,
    /// Gyro pulse weight (rad).
    pub gyro_quantum_rad: f64,
    /// Angle random walk (rad/√s).
    pub arw_rad_per_rts: f64,
    /// Bound on the error of the bias used in the expected rate, per S axis (rad/s).
    pub bias_bound_radps: f64,
    /// Bound on the sway-induced angle over the window (rad), [`sway_angle_bound_rad`].
    pub sway_angle_bound_rad: f64,
    /// Earth rate magnitude (rad/s).
    pub earth_rate_radps: f64,
    /// Bound on the error of the direction the Earth rate is resolved along: attitude
    /// estimate error plus the triad's misalignment (rad).
    pub attitude_bound_rad: f64,
    /// Bound on the gyro scale-factor error (relative).
    pub scale_factor_bound: f64,
    /// Margin factor on the sum.
    pub margin: f64,
}

/// The threshold's terms over one window (rad), and their sum with the margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StuckThreshold {
    /// `2 q`: the window's measured angle is the difference of two cumulative counts, each
    /// within one pulse of the true integrated angle (ALGORITHMS.md "IMU and AF converter":
    /// `floor(Θ/q)`, which alone keeps the difference within 1 pulse; ±1 pulse at each end
    /// also covers a converter that rounds or lags by a pulse).
    pub quantization_rad: f64,
    /// `ARW_SIGMAS · ARW · √T_w`: white rate noise summed over the window.
    pub arw_rad: f64,
    /// `bias_bound · T_w`: a bias error integrates linearly over the window.
    pub bias_rad: f64,
    /// The sway-induced angle bound over the window.
    pub sway_rad: f64,
    /// `|w_ie| T_w (δ_att + δ_sf)`: the Earth rate resolved along a direction off by
    /// `δ_att`, with a scale error `δ_sf`, errs by at most `|w_ie| (δ_att + δ_sf)`.
    pub earth_rate_projection_rad: f64,
    /// The margin factor applied to the sum.
    pub margin: f64,
    /// `margin · Σ terms`: the threshold (rad).
    pub total_rad: f64,
}

impl StuckBudget {
    /// The budget over [`window_samples`] intervals from the flight software's own
    /// configuration — its datasheet, its gains and its pad-motion envelope, never the
    /// simulated unit's errors or sway (the validation keeps those inside these bounds):
    /// - quantum: `[imu] gyro_quantum_arcsec`, the datasheet's pulse weight (0 → the sim's
    ///   1e-12 rad counts);
    /// - ARW: `[datasheet] gyro_arw_deg_per_rthr`;
    /// - bias: [`DATASHEET_SIGMAS`] × the largest `[datasheet] gyro_bias_sigma_degph` (the
    ///   expected rate carries no bias estimate until the loop has settled, so the bias
    ///   itself must lie inside this bound; after settling the estimate's error is far
    ///   inside it);
    /// - sway: `[pad.envelope]` through [`sway_angle_bound_rad`];
    /// - attitude: [`PRIOR_SIGMAS`] × `[alignment.kf] init_attitude_arcsec` plus
    ///   [`DATASHEET_SIGMAS`] × √3 × `[datasheet] misalignment_sigma_arcsec`; scale factor:
    ///   [`DATASHEET_SIGMAS`] × `[datasheet] gyro_scale_factor_sigma_ppm`;
    /// - Earth rate: [`W_IE_RADPS`] (WGS-84), margin [`MARGIN`].
    pub fn from_flight(fs: &FlightSoftware) -> StuckBudget {
        let d = &fs.datasheet;
        let kf = &fs.alignment.kf;
        let window_s = window_samples(fs) as f64 * fs.dt_s();
        let q = fs.gyro_quantum_arcsec * ARCSEC;
        let bias_sigma_degph = d
            .gyro_bias_sigma_degph
            .iter()
            .fold(0.0_f64, |a, v| a.max(v.abs()));
        let misalignment_rad =
            DATASHEET_SIGMAS * 3.0_f64.sqrt() * d.misalignment_sigma_arcsec * ARCSEC;
        StuckBudget {
            window_s,
            gyro_quantum_rad: if q > 0.0 { q } else { IDEAL_GYRO_QUANTUM_RAD },
            arw_rad_per_rts: d.gyro_arw_deg_per_rthr * DEG / SQRT_S_PER_SQRT_H,
            bias_bound_radps: DATASHEET_SIGMAS * bias_sigma_degph * DEGPH,
            sway_angle_bound_rad: sway_angle_bound_rad(&fs.envelope, window_s),
            earth_rate_radps: W_IE_RADPS,
            attitude_bound_rad: PRIOR_SIGMAS * kf.init_attitude_arcsec * ARCSEC + misalignment_rad,
            scale_factor_bound: DATASHEET_SIGMAS * d.gyro_scale_factor_sigma_ppm * 1e-6,
            margin: MARGIN,
        }
    }

    /// The threshold's terms and total.
    pub fn threshold(&self) -> StuckThreshold {
        let t = self.window_s;
        let quantization_rad = 2.0 * self.gyro_quantum_rad;
        let arw_rad = ARW_SIGMAS * self.arw_rad_per_rts * t.sqrt();
        let bias_rad = self.bias_bound_radps * t;
        let sway_rad = self.sway_angle_bound_rad;
        let earth_rate_projection_rad =
            self.earth_rate_radps * t * (self.attitude_bound_rad + self.scale_factor_bound);
        let sum = quantization_rad + arw_rad + bias_rad + sway_rad + earth_rate_projection_rad;
        StuckThreshold {
            quantization_rad,
            arw_rad,
            bias_rad,
            sway_rad,
            earth_rate_projection_rad,
            margin: self.margin,
            total_rad: self.margin * sum,
        }
    }
}

/// A gyro axis found stuck.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StuckAxis {
    /// The S axis: 0 = `x_S`, 1 = `y_S`, 2 = `z_S`.
    pub axis: usize,
    /// `Σ measured − Σ expected` of that axis over the last decided window (rad).
    pub residual_rad: f64,
}

/// Sliding-window monitor of the gyro axes against their expected increments.
#[derive(Clone)]
pub struct StuckAxisMonitor {
    window: u64,
    threshold_rad: f64,
    residual: [[f64; 3]; MAX_WINDOW_SAMPLES],
    intervals: [u64; MAX_WINDOW_SAMPLES],
    head: usize,
    len: usize,
    sum: [f64; 3],
    sum_intervals: u64,
    /// Pushes since the sums were last recomputed from the entries.
    since_resum: u64,
    flagged: Option<StuckAxis>,
    /// Intervals in a row whose decisions found every axis within the threshold (flagged).
    healthy_intervals: u64,
    detections: u64,
}

impl core::fmt::Debug for StuckAxisMonitor {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("StuckAxisMonitor")
            .field("window", &self.window)
            .field("threshold_rad", &self.threshold_rad)
            .field("sum", &self.sum)
            .field("sum_intervals", &self.sum_intervals)
            .field("flagged", &self.flagged)
            .field("detections", &self.detections)
            .finish()
    }
}

impl StuckAxisMonitor {
    /// A monitor over `window_samples` nominal intervals (clamped to
    /// `1..=MAX_WINDOW_SAMPLES`) flagging an axis whose window residual exceeds
    /// `threshold_rad` in magnitude.
    pub fn new(window_samples: u64, threshold_rad: f64) -> StuckAxisMonitor {
        StuckAxisMonitor {
            window: window_samples.clamp(1, MAX_WINDOW_SAMPLES as u64),
            threshold_rad,
            residual: [[0.0; 3]; MAX_WINDOW_SAMPLES],
            intervals: [0; MAX_WINDOW_SAMPLES],
            head: 0,
            len: 0,
            sum: [0.0; 3],
            sum_intervals: 0,
            since_resum: 0,
            flagged: None,
            healthy_intervals: 0,
            detections: 0,
        }
    }

    /// The monitor of a flight configuration: [`window_samples`] and the [`StuckBudget`]'s
    /// threshold.
    pub fn from_flight(fs: &FlightSoftware) -> StuckAxisMonitor {
        Self::new(
            window_samples(fs),
            StuckBudget::from_flight(fs).threshold().total_rad,
        )
    }

    /// Window length (nominal intervals).
    pub fn window(&self) -> u64 {
        self.window
    }

    /// Threshold on `|Σ measured − Σ expected|` per axis (rad).
    pub fn threshold_rad(&self) -> f64 {
        self.threshold_rad
    }

    /// The axis flagged now, if any (with the residual of the last decided window).
    pub fn flagged(&self) -> Option<StuckAxis> {
        self.flagged
    }

    /// Onsets found (healthy → stuck) since construction.
    pub fn detections(&self) -> u64 {
        self.detections
    }

    /// `Σ measured − Σ expected` per S axis (rad) when the window spans exactly its
    /// length (the monitor decides on this), else `None`.
    pub fn window_residual_rad(&self) -> Option<[f64; 3]> {
        (self.sum_intervals == self.window).then_some(self.sum)
    }

    /// Empty the window (nothing decided until it has refilled); the flag stays.
    fn clear_window(&mut self) {
        self.head = 0;
        self.len = 0;
        self.sum = [0.0; 3];
        self.sum_intervals = 0;
        self.since_resum = 0;
        self.healthy_intervals = 0;
    }

    /// Start over (a restored or restarted alignment): the window and the flag are cleared;
    /// the detection count stays.
    pub fn reset(&mut self) {
        self.clear_window();
        self.flagged = None;
    }

    #[inline]
    fn pop_oldest(&mut self) {
        let r = self.residual[self.head];
        for (s, v) in self.sum.iter_mut().zip(r) {
            *s -= v;
        }
        self.sum_intervals -= self.intervals[self.head];
        self.head += 1;
        if self.head == MAX_WINDOW_SAMPLES {
            self.head = 0;
        }
        self.len -= 1;
    }

    /// Recompute the running sums from the entries (once per window: the running sum's
    /// rounding never accumulates).
    fn resum(&mut self) {
        let mut sum = [0.0; 3];
        let mut idx = self.head;
        for _ in 0..self.len {
            for (s, v) in sum.iter_mut().zip(self.residual[idx]) {
                *s += v;
            }
            idx += 1;
            if idx == MAX_WINDOW_SAMPLES {
                idx = 0;
            }
        }
        self.sum = sum;
        self.since_resum = 0;
    }

    /// One increment: the measured angle in S (rad, the differenced counts), the expected
    /// one (rad) and the nominal intervals it spans (after lost samples more than 1; 0 is
    /// taken as 1). Returns the flagged axis, if any, after this increment.
    ///
    /// The window holds the newest increments spanning at most its length and decides only
    /// when they span it exactly (after a multi-interval increment that happens again
    /// within the increment's own length). An increment longer than the window, or with a
    /// non-finite value, empties the window. An axis is flagged at the first decision with
    /// `|residual| > threshold` (the axis with the largest one); the flag drops after a
    /// full window of decisions with every axis within the threshold.
    pub fn push(
        &mut self,
        measured_dtheta_s_rad: [f64; 3],
        expected_dtheta_s_rad: [f64; 3],
        intervals: u64,
    ) -> Option<StuckAxis> {
        let n = intervals.max(1);
        let finite = measured_dtheta_s_rad
            .iter()
            .chain(&expected_dtheta_s_rad)
            .all(|v| v.is_finite());
        if n > self.window || !finite {
            self.clear_window();
            return self.flagged;
        }
        while self.len > 0
            && (self.len == MAX_WINDOW_SAMPLES || self.sum_intervals + n > self.window)
        {
            self.pop_oldest();
        }
        let mut idx = self.head + self.len;
        if idx >= MAX_WINDOW_SAMPLES {
            idx -= MAX_WINDOW_SAMPLES;
        }
        let mut r = [0.0; 3];
        for i in 0..3 {
            r[i] = measured_dtheta_s_rad[i] - expected_dtheta_s_rad[i];
            self.sum[i] += r[i];
        }
        self.residual[idx] = r;
        self.intervals[idx] = n;
        self.len += 1;
        self.sum_intervals += n;
        self.since_resum += 1;
        if self.since_resum >= self.window {
            self.resum();
        }
        if self.sum_intervals == self.window {
            self.decide(n);
        }
        self.flagged
    }

    #[inline]
    fn decide(&mut self, n: u64) {
        let mut axis = 0;
        for i in 1..3 {
            if self.sum[i].abs() > self.sum[axis].abs() {
                axis = i;
            }
        }
        // the sums are finite: non-finite inputs never enter the window
        let exceeds = self.sum[axis].abs() > self.threshold_rad;
        match &mut self.flagged {
            None if exceeds => {
                self.flagged = Some(StuckAxis {
                    axis,
                    residual_rad: self.sum[axis],
                });
                self.detections += 1;
                self.healthy_intervals = 0;
            }
            None => {}
            Some(f) if exceeds => {
                *f = StuckAxis {
                    axis,
                    residual_rad: self.sum[axis],
                };
                self.healthy_intervals = 0;
            }
            Some(f) => {
                f.residual_rad = self.sum[f.axis];
                self.healthy_intervals += n;
                if self.healthy_intervals >= self.window {
                    self.flagged = None;
                    self.healthy_intervals = 0;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use padnav_config::Scenario;

    const Q: f64 = 2.0 * ARCSEC;
    const DT: f64 = 0.01;

    /// splitmix64: a small seeded generator for the tests (no dev-dependency needed).
    struct Rng(u64);
    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        /// Uniform in [0, 1).
        fn uniform(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }
        /// Standard normal (Box–Muller).
        fn normal(&mut self) -> f64 {
            let u1 = 1.0 - self.uniform();
            let u2 = self.uniform();
            (-2.0 * u1.ln()).sqrt() * (core::f64::consts::TAU * u2).cos()
        }
    }

    /// The AF converter of ALGORITHMS.md on one axis: cumulative `floor(Θ/q)`.
    struct Converter {
        theta: f64,
        counts: i64,
    }
    impl Converter {
        fn new(theta0: f64) -> Self {
            Converter {
                theta: theta0,
                counts: (theta0 / Q).floor() as i64,
            }
        }
        /// Add the true increment; return the measured (differenced) one.
        fn push(&mut self, d: f64) -> f64 {
            self.theta += d;
            let c = (self.theta / Q).floor() as i64;
            let m = (c - self.counts) as f64 * Q;
            self.counts = c;
            m
        }
    }

    fn default_budget() -> StuckBudget {
        let mut sc = Scenario::default();
        sc.run.flight_duration_s = 0.0;
        StuckBudget::from_flight(&sc.flight_software())
    }

    /// A monitor of 100-sample windows at the default budget's threshold.
    fn default_monitor() -> StuckAxisMonitor {
        StuckAxisMonitor::new(100, default_budget().threshold().total_rad)
    }

    #[test]
    fn default_threshold_terms_follow_the_datasheet() {
        let b = default_budget();
        let t = b.threshold();
        assert!((b.window_s - 1.0).abs() < 1e-12, "{}", b.window_s);
        // ±1 pulse of 2″ at each end
        assert!((t.quantization_rad / ARCSEC - 4.0).abs() < 1e-12);
        // the default gyro has no white noise
        assert_eq!(t.arw_rad, 0.0);
        // 6σ of the datasheet's largest 0.5 deg/h over 1 s: 1 deg/h is 1″ per second
        assert!((t.bias_rad / ARCSEC - 3.0).abs() < 1e-12);
        // translation sway does not rotate the vehicle
        assert_eq!(t.sway_rad, 0.0);
        // 7.292115e-5 rad/s × 6 × 100″ × 1 s
        let er = 7.292_115e-5 * 600.0 * ARCSEC / ARCSEC;
        assert!((t.earth_rate_projection_rad / ARCSEC - er).abs() < 1e-12);
        let total = 1.2 * (4.0 + 3.0 + er);
        assert!(
            (t.total_rad / ARCSEC - total).abs() < 1e-9,
            "{}",
            t.total_rad / ARCSEC
        );
    }

    #[test]
    fn arw_and_sway_terms() {
        let mut sc = Scenario::default();
        // 0.06 deg/√h = 1e-3 deg/√s = 3.6″/√s: 6σ over 1 s is 21.6″
        sc.datasheet.gyro_arw_deg_per_rthr = 0.06;
        let t = StuckBudget::from_flight(&sc.flight_software()).threshold();
        assert!(
            (t.arw_rad / ARCSEC - 21.6).abs() < 1e-9,
            "{}",
            t.arw_rad / ARCSEC
        );
        // an envelope of β = 5e-4 rad of rocking (1 cm at 20 m)
        let beta_arcsec = 5e-4 / ARCSEC;
        let env = |lo: f64, hi: f64| PadEnvelope {
            rocking_amplitude_arcsec: beta_arcsec,
            sway_frequency_min_hz: lo,
            sway_frequency_max_hz: hi,
        };
        // a 1 s window holds one whole 1 Hz period: the sway sums to zero
        assert!(sway_angle_bound_rad(&env(1.0, 1.0), 1.0) < 1e-15);
        // half a period: the full peak-to-peak swing 2β
        assert!((sway_angle_bound_rad(&env(0.5, 0.5), 1.0) - 1e-3).abs() < 1e-15);
        // a quarter period: 2β sin(π/4)
        let expect = 1e-3 * core::f64::consts::FRAC_1_SQRT_2;
        assert!((sway_angle_bound_rad(&env(0.25, 0.25), 1.0) - expect).abs() < 1e-15);
        // a band: the largest |sin(πfT)| over it, 1 when it holds a half-integer fT
        assert!((sway_angle_bound_rad(&env(0.9, 1.6), 1.0) - 1e-3).abs() < 1e-15);
        let expect = 2.0 * 5e-4 * (core::f64::consts::PI * 0.9).sin();
        assert!((sway_angle_bound_rad(&env(0.9, 1.05), 1.0) - expect).abs() < 1e-15);
        // no rocking in the envelope: nothing
        let mut still = env(0.5, 0.5);
        still.rocking_amplitude_arcsec = 0.0;
        assert_eq!(sway_angle_bound_rad(&still, 1.0), 0.0);
    }

    #[test]
    fn the_bias_wait_covers_the_initial_error_transient() {
        let b = default_budget();
        let (k1, k2, dt): (f64, f64, f64) = (0.04397, 0.00098651, 0.01);
        let wn = k2.sqrt();
        let zeta = k1 / (2.0 * wn);
        let envelope =
            |x0: f64, t: f64| x0 * wn / (1.0 - zeta * zeta).sqrt() * (-zeta * wn * t).exp();
        // the paper's gains: 8/K1 = 181.9 s; the 600″ transient is under half the bias bound
        // (1.5″/s) before then
        let n = bias_settle_intervals(k1, k2, b.attitude_bound_rad, b.bias_bound_radps, dt);
        assert_eq!(n, (8.0 / k1 / dt).ceil() as u64);
        assert!(envelope(b.attitude_bound_rad, n as f64 * dt) < 0.5 * b.bias_bound_radps);
        // ten times the attitude bound: the wait grows until the envelope is under it
        let x0 = 10.0 * b.attitude_bound_rad;
        let n = bias_settle_intervals(k1, k2, x0, b.bias_bound_radps, dt);
        let t = n as f64 * dt;
        assert!(t > 181.9, "{t}");
        assert!(envelope(x0, t) <= 0.5 * b.bias_bound_radps);
        assert!(envelope(x0, t - 0.02) > 0.5 * b.bias_bound_radps);
        // no bias bound, an overdamped loop: the estimate is never used
        assert_eq!(bias_settle_intervals(k1, k2, x0, 0.0, dt), u64::MAX);
        assert_eq!(bias_settle_intervals(1.0, k2, x0, 1.0, dt), u64::MAX);
    }

    /// Drive `m` with one axis rate (rad/s) through the converter; `stuck_from`: from this
    /// sample on the true increment reaching the converter is `stuck_rate · T` instead.
    /// Returns the sample of the first flag.
    fn run_axis(
        m: &mut StuckAxisMonitor,
        rate: f64,
        expected_rate: f64,
        samples: u64,
        stuck_from: u64,
        stuck_rate: f64,
    ) -> Option<u64> {
        let mut conv = Converter::new(0.37 * Q);
        for k in 0..samples {
            let w = if k >= stuck_from { stuck_rate } else { rate };
            let meas = conv.push(w * DT);
            if m.push([0.0, meas, 0.0], [0.0, expected_rate * DT, 0.0], 1)
                .is_some()
            {
                return Some(k);
            }
        }
        None
    }

    #[test]
    fn stuck_at_zero_is_found_within_the_latency_bound() {
        let b = default_budget();
        let h = b.threshold().total_rad;
        // y_S on the default pad: W_ie cos L − 0.4 deg/h, the bias known exactly
        let rate = W_IE_RADPS * (34.43_f64).to_radians().cos() - 0.4 * DEGPH;
        let onset = 500;
        // the window residual after j stuck samples is −j·T·rate + e, |e| < q (counts
        // differenced at the window ends): flagged by j = ⌊(h + q)/(rate T)⌋ + 1 ≤ 100
        let j_max = ((h + Q) / (rate * DT)).floor() as u64 + 1;
        assert!(j_max <= 100, "{j_max}");
        for phase in 0..20 {
            let mut m = StuckAxisMonitor::new(100, h);
            let at = run_axis(&mut m, rate, rate, onset + 300 + phase, onset + phase, 0.0)
                .expect("stuck axis found");
            let j = at - (onset + phase) + 1;
            assert!(j <= j_max, "phase {phase}: {j} > {j_max} samples");
            let f = m.flagged().unwrap();
            assert_eq!(f.axis, 1);
            assert!(f.residual_rad < -h, "{}", f.residual_rad / ARCSEC);
            assert_eq!(m.detections(), 1);
        }
    }

    #[test]
    fn offsets_just_inside_the_budget_pass_and_just_outside_are_found() {
        let h = default_budget().threshold().total_rad;
        let rate = 10.0 * DEGPH;
        // with exact expected rate the healthy residual is the quantization alone, < q:
        // an offset with |offset|·T + q < h is never flagged, one with |offset|·T > h + q
        // always within one window
        let inside = (h - Q) * 0.99 / 1.0;
        let outside = (h + Q) * 1.01 / 1.0;
        for (off, found) in [
            (inside, false),
            (-inside, false),
            (outside, true),
            (-outside, true),
        ] {
            let mut m = StuckAxisMonitor::new(100, h);
            let at = run_axis(&mut m, rate, rate, 5000, 1000, rate + off);
            assert_eq!(at.is_some(), found, "offset {}″/s", off / ARCSEC);
            if let Some(k) = at {
                assert!(k - 1000 < 100, "{k}");
            }
        }
    }

    /// 10,000 windows of healthy data at the edge of the budget: every axis with the
    /// budget's whole bias error (sign per axis), 0.06 deg/√h ARW, a random rate and
    /// converter phase; no flag.
    ///
    /// False-alarm bound: the healthy residual is `e_q + δb·T + N`, `|e_q| < q`, `|δb|T` =
    /// the bias term, N ~ N(0, σ²) with σ = ARW √T. The threshold leaves N at least
    /// `1.2·(2q + 6σ + bias) − q − bias > 6σ`, so each of the 3 × 10⁶ decisions (every sample
    /// of 10⁴ windows, 3 axes) exceeds with P < 1.97e-9: P(any) < 6e-3.
    #[test]
    fn no_false_alarm_over_ten_thousand_noisy_windows() {
        let mut sc = Scenario::default();
        sc.datasheet.gyro_arw_deg_per_rthr = 0.06;
        let budget = StuckBudget::from_flight(&sc.flight_software());
        let h = budget.threshold().total_rad;
        let sigma_step = budget.arw_rad_per_rts * DT.sqrt();
        let mut rng = Rng(0x5eed_5eed);
        let mut m = StuckAxisMonitor::new(100, h);
        let mut conv = [0; 3].map(|_| Converter::new(rng.uniform() * Q));
        let rate = [0; 3].map(|_| (rng.uniform() - 0.5) * 30.0 * DEGPH);
        let sign = [1.0, -1.0, 1.0];
        let mut worst: f64 = 0.0;
        let mut decisions = 0u64;
        for _ in 0..10_000 * 100 {
            let mut meas = [0.0; 3];
            let mut exp = [0.0; 3];
            for i in 0..3 {
                let truth = (rate[i] + sign[i] * budget.bias_bound_radps) * DT;
                meas[i] = conv[i].push(truth + sigma_step * rng.normal());
                exp[i] = rate[i] * DT;
            }
            assert_eq!(m.push(meas, exp, 1), None);
            if let Some(r) = m.window_residual_rad() {
                decisions += 1;
                worst = r.iter().fold(worst, |a, v| a.max(v.abs()));
            }
        }
        assert_eq!(m.detections(), 0);
        assert!(decisions > 999_000);
        assert!(worst < h, "{} ≥ {}", worst / ARCSEC, h / ARCSEC);
    }

    #[test]
    fn multi_interval_increments_count_their_intervals() {
        let rate = 12.0 * DEGPH;
        let mut m = default_monitor();
        let mut conv = Converter::new(0.5 * Q);
        let mut k = 0u64;
        // healthy, with a lost-sample increment of 7 intervals every 50
        while k < 2000 {
            let n = if k % 50 == 49 { 7 } else { 1 };
            let meas = conv.push(rate * DT * n as f64);
            assert_eq!(
                m.push([0.0, meas, 0.0], [0.0, rate * DT * n as f64, 0.0], n),
                None
            );
            if let Some(r) = m.window_residual_rad() {
                // the window's residual is the quantization alone, < 1 pulse (this rate
                // puts the converter's phase exactly on a pulse edge at times: 1 pulse to
                // within the f64 rounding of the sums)
                assert!(r[1].abs() < Q * (1.0 + 1e-9), "{}", r[1] / ARCSEC);
            }
            k += n;
        }
        // an increment longer than the window empties it: nothing decided until refilled
        let meas = conv.push(rate * DT * 150.0);
        m.push([0.0, meas, 0.0], [0.0, rate * DT * 150.0, 0.0], 150);
        assert_eq!(m.window_residual_rad(), None);
        for _ in 0..99 {
            let meas = conv.push(rate * DT);
            m.push([0.0, meas, 0.0], [0.0, rate * DT, 0.0], 1);
            assert_eq!(m.window_residual_rad(), None);
        }
        let meas = conv.push(rate * DT);
        m.push([0.0, meas, 0.0], [0.0, rate * DT, 0.0], 1);
        assert!(m.window_residual_rad().is_some());
        // a stuck axis across a 5-interval gap: the increment's 5 intervals of missing rate
        // count, found within one window all the same
        let mut found = None;
        for j in 0..100u64 {
            let n = if j == 10 { 5 } else { 1 };
            let meas = conv.push(0.0);
            if m.push([0.0, meas, 0.0], [0.0, rate * DT * n as f64, 0.0], n)
                .is_some()
            {
                found = Some(j);
                break;
            }
        }
        assert!(found.is_some());
        // a non-finite value empties the window and changes nothing else
        let f = m.flagged();
        m.push([f64::NAN, 0.0, 0.0], [0.0; 3], 1);
        assert_eq!(m.window_residual_rad(), None);
        assert_eq!(m.flagged(), f);
    }

    #[test]
    fn the_flag_clears_after_a_full_healthy_window() {
        let rate = 12.0 * DEGPH;
        let mut m = default_monitor();
        let mut conv = Converter::new(0.2 * Q);
        let mut first = None;
        let mut cleared = None;
        // healthy 0..300, stuck at 0 over 300..600, healthy again from 600
        for k in 0..1200u64 {
            let w = if (300..600).contains(&k) { 0.0 } else { rate };
            let meas = conv.push(w * DT);
            let f = m.push([0.0, meas, 0.0], [0.0, rate * DT, 0.0], 1);
            if f.is_some() && first.is_none() {
                first = Some(k);
            }
            if f.is_none() && first.is_some() && cleared.is_none() {
                cleared = Some(k);
            }
        }
        assert!(first.unwrap() < 400);
        // the stuck samples leave the window by 699; a full window of healthy decisions
        // later the flag drops: by 799
        let c = cleared.expect("flag cleared");
        assert!((600..=799).contains(&c), "{c}");
        assert_eq!(m.detections(), 1);
        assert_eq!(m.flagged(), None);
    }
}
