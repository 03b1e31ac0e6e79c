//! The flight-test view of a recording (the paper's Figs. 13–20): what can be judged
//! without truth. On the pad, the alignment's own states — V̂z, the vertical accelerometer
//! bias estimate, the *filtered residuals* e_f (the LPF's output, taken as the alignment
//! error), the gyro bias estimates; in flight, INS − GPS per quantity (altitude, speed
//! relative to the Earth, vertical and horizontal flight-path angles) at every GPS fix, with
//! the GPS's own 1σ of that quantity. Where the truth exists the same instants give
//! INS − truth and GPS − truth beside them, and the true alignment error at liftoff beside
//! the residual.
//!
//! A fix is compared with the navigation state of its sample (`header.sample_seq`, at or
//! before the fix time), carried to the fix time with the state's velocity; fixes are
//! refused (counted) when they have no fix, are not finite, when their ECEF and geodetic
//! positions disagree by more than [`CONSISTENCY_M`] (a field changed in transit: a
//! `spike` or `nan` fault re-seals the CRC), or when their fix time does not advance (a
//! stale, frozen receiver). The CRC failures and gaps are the accounting's.
//!
//! Memory is bounded: the series are decimated [`Line`]s, the fixes wait for their
//! navigation state in a bounded queue, the navigation states in a fixed ring.

use super::line::Line;
use nalgebra::{Matrix3, Vector3};
use padnav_frames::earth::{c_n_e, ecef_to_geodetic, geodetic_to_ecef, Geodetic};
use padnav_frames::rot::{attitude_error, wrap_pi};
use padnav_frames::units::{ARCSEC, DEG, DEGPH, UG};
use padnav_messages::status::{AlignPhase, GpsFixQuality};
use padnav_messages::{AlignHandoff, AlignState, GpsFix, NavState, Truth};
use serde::Serialize;

/// A fix whose ECEF position and geodetic position (converted) differ by more than this is
/// refused as inconsistent: 1 m, ten thousand times the conversion's own error (< 0.1 mm),
/// far below any GPS error a test or a figure resolves.
pub const CONSISTENCY_M: f64 = 1.0;
/// The flight-path angles are compared only where the GPS's own 1σ of the angle is at most
/// this (1°, a speed above 57 σ_v): at the liftoff's few m/s the direction of a 0.1 m/s
/// noisy velocity means nothing.
pub const MAX_ANGLE_SIGMA_DEG: f64 = 1.0;
/// The residual's mean is taken over this long before liftoff: 10 s, five LPF time
/// constants (τ = 2 s) and ten windows of the reference tilt (1 s), while the loop's own
/// time constant (1/ζω_n = 45 s) keeps the estimate nearly still; the mean takes out the
/// reference's quantization noise (one 1.7 mm/s pulse over the 1 s window is 36″ of tilt).
pub const RESIDUAL_MEAN_S: f64 = 10.0;
/// Navigation states kept for the fixes recorded before their state (the recorder drains
/// the sensor's fix before the navigation's state of its sample in fast mode).
const NAV_RING: usize = 8192;
/// Fixes waiting for their navigation state; older ones are given up (counted unmatched).
const PENDING: usize = 1024;

/// The four compared quantities, in the order of the figures (17–20): name, unit, the
/// unit's key suffix (`summary.json`).
pub const QUANTITIES: [(&str, &str, &str); 4] = [
    ("altitude", "m", "m"),
    ("speed", "m/s", "mps"),
    ("vertical_flight_path_angle", "deg", "deg"),
    ("horizontal_flight_path_angle", "deg", "deg"),
];

/// RMS and largest magnitude of a difference over the compared fixes.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Stat {
    pub n: u64,
    pub rms: f64,
    pub max_abs: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Acc {
    n: u64,
    sum_sq: f64,
    max_abs: f64,
}
impl Acc {
    fn push(&mut self, x: f64) {
        if x.is_finite() {
            self.n += 1;
            self.sum_sq += x * x;
            self.max_abs = self.max_abs.max(x.abs());
        }
    }
    fn stat(&self) -> Option<Stat> {
        (self.n > 0).then(|| Stat {
            n: self.n,
            rms: (self.sum_sq / self.n as f64).sqrt(),
            max_abs: self.max_abs,
        })
    }
}

/// One quantity's comparison over the flight.
#[derive(Debug, Clone)]
pub struct Quantity {
    /// INS − GPS at each compared fix, against time since liftoff (s).
    pub ins_minus_gps: Line,
    /// The GPS's own 1σ of the quantity at each fix.
    pub gps_sigma: Line,
    /// INS − truth at the same instants (empty without truth).
    pub ins_minus_truth: Line,
    d_gps: Acc,
    d_truth: Acc,
    gps_err: Acc,
    sigma_sq: Acc,
    /// (GPS − truth) / GPS 1σ at each fix.
    gps_err_norm: Acc,
    /// Change of GPS − truth from one fix to the next (consecutive epochs only).
    gps_err_step: Acc,
    last_gps_err: Option<(i64, f64)>,
    /// Largest |GPS − truth| / GPS 1σ over the fixes.
    pub max_gps_error_sigmas: f64,
}

impl Quantity {
    fn new(k0: u64, k1: u64) -> Quantity {
        Quantity {
            ins_minus_gps: Line::new(k0, k1),
            gps_sigma: Line::new(k0, k1),
            ins_minus_truth: Line::new(k0, k1),
            d_gps: Acc::default(),
            d_truth: Acc::default(),
            gps_err: Acc::default(),
            sigma_sq: Acc::default(),
            gps_err_norm: Acc::default(),
            gps_err_step: Acc::default(),
            last_gps_err: None,
            max_gps_error_sigmas: 0.0,
        }
    }
    /// RMS and max of INS − GPS.
    pub fn ins_minus_gps_stat(&self) -> Option<Stat> {
        self.d_gps.stat()
    }
    /// RMS and max of INS − truth at the fixes (none without truth).
    pub fn ins_minus_truth_stat(&self) -> Option<Stat> {
        self.d_truth.stat()
    }
    /// RMS and max of GPS − truth: the GPS's own error (none without truth).
    pub fn gps_error_stat(&self) -> Option<Stat> {
        self.gps_err.stat()
    }
    /// RMS and max of (GPS − truth) / GPS 1σ (≈ 1 for a receiver whose 1σ is right).
    pub fn gps_error_normalized_stat(&self) -> Option<Stat> {
        self.gps_err_norm.stat()
    }
    /// RMS and max of the change of GPS − truth between consecutive fixes.
    pub fn gps_error_step_stat(&self) -> Option<Stat> {
        self.gps_err_step.stat()
    }
    /// RMS of the GPS's claimed 1σ over the compared fixes.
    pub fn gps_sigma_rms(&self) -> Option<f64> {
        self.sigma_sq.stat().map(|s| s.rms)
    }
}

/// What the receiver's messages were: fixes, and every refusal by its reason.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct GpsTally {
    /// Intact `gps/fix` messages recorded (CRC good).
    pub messages: u64,
    /// With a 3-D fix, accepted.
    pub fixes: u64,
    /// No fix (an outage).
    pub no_fix: u64,
    /// Refused: a non-finite value.
    pub non_finite: u64,
    /// Refused: ECEF and geodetic positions disagree by more than [`CONSISTENCY_M`].
    pub inconsistent: u64,
    /// Refused: the fix time does not advance (a repeated or frozen fix).
    pub stale: u64,
    /// Accepted fixes in flight compared with the navigation state of their sample.
    pub compared: u64,
    /// Accepted fixes in flight whose navigation state was not recorded.
    pub unmatched: u64,
}

/// The flight-test series and metrics of a run.
#[derive(Debug, Clone)]
pub struct FlightTest {
    /// Fig. 13: V̂z on the pad (mm/s), with 1 s means; against time since power-on (s).
    pub vz_mmps: Line,
    /// Fig. 14: the vertical accelerometer bias estimate (µg).
    pub vertical_bias_ug: Line,
    /// Fig. 15: the filtered residuals e_f about N, E, D (arcsec), with 1 s means.
    pub residual_arcsec: [Line; 3],
    /// Fig. 16: the gyro bias estimates in S (deg/h).
    pub bias_gyro_s_degph: [Line; 3],
    /// The last fine-alignment state (the residual at liftoff is its e_f).
    pub last_fine: Option<AlignState>,
    /// Figs. 17–20, in [`QUANTITIES`] order.
    pub quantities: [Quantity; 4],
    pub tally: GpsTally,
    c_s_b: Matrix3<f64>,
    liftoff_sample: u64,
    dt_s: f64,
    last_fix_ns: Option<i64>,
    /// The fixes' period (ns), a step between consecutive fixes at most this.
    fix_period_ns: i64,
    /// Σ e_f and the states summed over the last [`RESIDUAL_MEAN_S`] before liftoff.
    residual_sum: Vector3<f64>,
    residual_n: u64,
    nav_ring: Vec<Option<NavState>>,
    pending: std::collections::VecDeque<GpsFix>,
}

/// The INS's or the GPS's or the truth's four quantities from a position's height and an
/// Earth-relative velocity in NED.
fn quantities(h_m: f64, v_ned: &Vector3<f64>) -> [f64; 4] {
    let vh = v_ned.x.hypot(v_ned.y);
    [
        h_m,
        v_ned.norm(),
        (-v_ned.z).atan2(vh) / DEG,
        v_ned.y.atan2(v_ned.x) / DEG,
    ]
}

/// The GPS's 1σ of the four quantities from its NED position and velocity 1σ (first
/// order): height σ_D; speed `√Σ(v_i/|v|)²σ_i²`; vertical angle γ = atan2(−v_D, v_H),
/// `σ_γ² = (v_H² σ_D² + v_D² (v_N² σ_N² + v_E² σ_E²)/v_H²)/|v|⁴`; horizontal angle
/// ψ = atan2(v_E, v_N), `σ_ψ² = (v_N² σ_E² + v_E² σ_N²)/v_H⁴`.
pub fn gps_sigmas(m: &GpsFix) -> [f64; 4] {
    let v = Vector3::from(m.v_ned_mps);
    let s = m.vel_sigma_ned_mps;
    let v2 = v.norm_squared();
    let vh2 = v.x * v.x + v.y * v.y;
    let speed =
        ((v.x * v.x * s[0] * s[0] + v.y * v.y * s[1] * s[1] + v.z * v.z * s[2] * s[2]) / v2).sqrt();
    let gamma = ((vh2 * s[2] * s[2]
        + v.z * v.z * (v.x * v.x * s[0] * s[0] + v.y * v.y * s[1] * s[1]) / vh2)
        / (v2 * v2))
        .sqrt();
    let psi = ((v.x * v.x * s[1] * s[1] + v.y * v.y * s[0] * s[0]) / (vh2 * vh2)).sqrt();
    [m.pos_sigma_ned_m[2], speed, gamma / DEG, psi / DEG]
}

impl FlightTest {
    /// Series over the pad's fine alignment `fine0..=liftoff` and the flight
    /// `liftoff+1..=end`; `c_s_b` the mounting (biases shown in S, as Figs. 9–10).
    pub fn new(
        fine0: u64,
        liftoff: u64,
        end: u64,
        dt_s: f64,
        c_s_b: Matrix3<f64>,
        gps_rate_hz: f64,
    ) -> FlightTest {
        let second = (1.0 / dt_s).round().max(1.0) as u64;
        let q = || Quantity::new(liftoff + 1, end);
        FlightTest {
            vz_mmps: Line::with_mean(fine0, liftoff, second),
            vertical_bias_ug: Line::new(fine0, liftoff),
            residual_arcsec: [0, 1, 2].map(|_| Line::with_mean(fine0, liftoff, second)),
            bias_gyro_s_degph: [0, 1, 2].map(|_| Line::new(fine0, liftoff)),
            last_fine: None,
            quantities: [q(), q(), q(), q()],
            tally: GpsTally::default(),
            c_s_b,
            liftoff_sample: liftoff,
            dt_s,
            last_fix_ns: None,
            fix_period_ns: (1e9 / gps_rate_hz).round() as i64,
            residual_sum: Vector3::zeros(),
            residual_n: 0,
            nav_ring: vec![None; NAV_RING],
            pending: std::collections::VecDeque::new(),
        }
    }

    /// An alignment state (every one, truth or not).
    pub fn push_align(&mut self, st: &AlignState) {
        if st.phase != AlignPhase::Fine as u32 {
            return;
        }
        let k = st.header.sample_seq;
        let t = k as f64 * self.dt_s;
        self.vz_mmps.push(k, t, st.vz_mps * 1e3);
        self.vertical_bias_ug
            .push(k, t, st.bias_accel_vertical_mps2 / UG);
        let bg_s = self.c_s_b.transpose() * Vector3::from(st.bias_gyro_b_radps) / DEGPH;
        for i in 0..3 {
            self.residual_arcsec[i].push(k, t, st.err_filtered_rad[i] / ARCSEC);
            self.bias_gyro_s_degph[i].push(k, t, bg_s[i]);
        }
        let window = (RESIDUAL_MEAN_S / self.dt_s).round() as u64;
        if k <= self.liftoff_sample && k + window > self.liftoff_sample {
            self.residual_sum += Vector3::from(st.err_filtered_rad);
            self.residual_n += 1;
        }
        if self.last_fine.is_none_or(|l| l.header.sample_seq <= k) {
            self.last_fine = Some(*st);
        }
    }

    /// A navigation state (first time seen); `truth_at` finds the truth of a sample.
    pub fn push_nav(&mut self, n: &NavState, truth_at: &dyn Fn(u64) -> Option<Truth>) {
        let k = n.header.sample_seq;
        self.nav_ring[(k % NAV_RING as u64) as usize] = Some(*n);
        while let Some(i) = self.pending.iter().position(|f| f.header.sample_seq == k) {
            if let Some(f) = self.pending.remove(i) {
                self.compare(&f, n, truth_at(k).as_ref());
            }
        }
        // fixes whose state can no longer come (their sample is well behind)
        while self
            .pending
            .front()
            .is_some_and(|f| f.header.sample_seq + NAV_RING as u64 / 2 < k)
        {
            self.pending.pop_front();
            self.tally.unmatched += 1;
        }
    }

    /// A GPS fix (CRC good).
    pub fn push_gps(&mut self, m: &GpsFix, truth_at: &dyn Fn(u64) -> Option<Truth>) {
        let t = &mut self.tally;
        t.messages += 1;
        if m.quality != GpsFixQuality::Fix3d as u32 {
            t.no_fix += 1;
            return;
        }
        let finite = m
            .r_e_m
            .iter()
            .chain(&m.v_e_mps)
            .chain(&m.v_ned_mps)
            .all(|x| x.is_finite())
            && [m.lat_rad, m.lon_rad, m.h_m].iter().all(|x| x.is_finite())
            && m.pos_sigma_ned_m
                .iter()
                .chain(&m.vel_sigma_ned_mps)
                .all(|x| x.is_finite());
        if !finite {
            t.non_finite += 1;
            return;
        }
        let back = geodetic_to_ecef(&Geodetic {
            lat_rad: m.lat_rad,
            lon_rad: m.lon_rad,
            h_m: m.h_m,
        });
        if (back - Vector3::from(m.r_e_m)).norm() > CONSISTENCY_M {
            t.inconsistent += 1;
            return;
        }
        if self.last_fix_ns.is_some_and(|l| m.t_fix_ns <= l) {
            t.stale += 1;
            return;
        }
        self.last_fix_ns = Some(m.t_fix_ns);
        t.fixes += 1;
        let k = m.header.sample_seq;
        if k <= self.liftoff_sample {
            return;
        }
        match self.nav_ring[(k % NAV_RING as u64) as usize].filter(|n| n.header.sample_seq == k) {
            Some(n) => self.compare(m, &n, truth_at(k).as_ref()),
            None => {
                if self.pending.len() == PENDING {
                    self.pending.pop_front();
                    self.tally.unmatched += 1;
                }
                self.pending.push_back(*m);
            }
        }
    }

    /// A fix against the navigation state of its sample (and the truth there, if any).
    fn compare(&mut self, m: &GpsFix, n: &NavState, truth: Option<&Truth>) {
        self.tally.compared += 1;
        let k = m.header.sample_seq;
        let x = (k as f64 - self.liftoff_sample as f64) * self.dt_s;
        // the state carried to the fix time (0 s in the simulation: fixes on the grid)
        let dt = (m.t_fix_ns - n.header.t_sample_ns) as f64 * 1e-9;
        let v_ins = Vector3::from(n.v_ned_mps);
        let ins = quantities(n.h_m - v_ins.z * dt, &v_ins);
        let gps = quantities(m.h_m, &Vector3::from(m.v_ned_mps));
        let sig = gps_sigmas(m);
        let tru = truth.map(|t| quantities(t.h_m, &Vector3::from(t.v_ned_mps)));
        for (i, q) in self.quantities.iter_mut().enumerate() {
            if i >= 2 && sig[i] > MAX_ANGLE_SIGMA_DEG {
                continue;
            }
            let d = |a: f64, b: f64| {
                if i == 3 {
                    wrap_pi((a - b) * DEG) / DEG
                } else {
                    a - b
                }
            };
            let dg = d(ins[i], gps[i]);
            q.ins_minus_gps.push(k, x, dg);
            q.gps_sigma.push(k, x, sig[i]);
            q.d_gps.push(dg);
            q.sigma_sq.push(sig[i]);
            if let Some(tr) = tru {
                let dt = d(ins[i], tr[i]);
                let ge = d(gps[i], tr[i]);
                q.ins_minus_truth.push(k, x, dt);
                q.d_truth.push(dt);
                q.gps_err.push(ge);
                if sig[i] > 0.0 {
                    q.max_gps_error_sigmas = q.max_gps_error_sigmas.max(ge.abs() / sig[i]);
                    q.gps_err_norm.push(ge / sig[i]);
                }
                if let Some((t0, e0)) = q.last_gps_err {
                    if m.t_fix_ns - t0 <= self.fix_period_ns {
                        q.gps_err_step.push(ge - e0);
                    }
                }
                q.last_gps_err = Some((m.t_fix_ns, ge));
            }
        }
    }

    /// What remains unmatched at the end is counted.
    pub fn finish(&mut self) {
        self.tally.unmatched += self.pending.len() as u64;
        self.pending.clear();
    }

    /// The mean of the filtered residual e_f over the last [`RESIDUAL_MEAN_S`] before
    /// liftoff, about N, E, D (arcsec).
    pub fn residual_mean_before_liftoff_arcsec(&self) -> Option<[f64; 3]> {
        (self.residual_n > 0).then(|| {
            let m = self.residual_sum / self.residual_n as f64 / ARCSEC;
            [m.x, m.y, m.z]
        })
    }

    /// The filtered residual e_f about N, E, D at liftoff (arcsec): the last fine state's,
    /// when it is not after the handoff.
    pub fn residual_at_liftoff_arcsec(&self, h: Option<&AlignHandoff>) -> Option<[f64; 3]> {
        let s = self.last_fine?;
        if h.is_some_and(|h| s.header.sample_seq > h.header.sample_seq) {
            return None;
        }
        Some(s.err_filtered_rad.map(|e| e / ARCSEC))
    }
}

/// The true alignment error at liftoff in the residual's convention (the small rotation
/// from the estimate to the truth, about N, E, D, arcsec): `C_true ≈ (I + [e×]) Ĉ`.
pub fn true_alignment_error_arcsec(h: &AlignHandoff, t: &Truth) -> [f64; 3] {
    let r = Vector3::from(t.r_e_m);
    let g = ecef_to_geodetic(&r);
    let c_e_n = c_n_e(g.lat_rad, g.lon_rad).transpose();
    let c_true = c_e_n * Matrix3::from_fn(|i, j| t.c_b_e[i][j]);
    let c_est = Matrix3::from_fn(|i, j| h.c_b_n[i][j]);
    let e = attitude_error(&c_true, &c_est) / ARCSEC;
    [e.x, e.y, e.z]
}
