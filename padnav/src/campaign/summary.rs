//! Streaming statistics of a campaign in bounded memory: what `stats.json` and the histograms
//! of `montecarlo.html` need, from the runs seen one at a time in index order, twice.
//!
//! Pass 1 counts, sums and takes the extremes of every quantity; pass 2 sums the squared
//! deviations from the pass-1 mean (the two-pass σ: no cancellation, unlike a one-pass
//! Σx² − n·mean²) and fills the histograms, whose bins are fixed after pass 1 (range from
//! the extremes and the theory, √N bins clamped to 8…40). Memory is a fixed set of
//! accumulators and bins whatever the number of runs. A single-machine campaign (its runs in
//! memory) and a merge (its runs streamed from the shards' CSV files, whose floats round-trip
//! exactly) feed the same code in the same order, so they give the same bits.

use super::{
    nees_bound, theory_offsets_arcsec, theory_sigma_arcsec, AxisConsistency, AxisStats,
    CampaignStats, Consistency, DrawSigmas, FlightResult, FlightStats, RunResult, Stat,
};
use padnav_config::Scenario;

/// Two-pass accumulator of one quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Acc {
    n: usize,
    sum: f64,
    max_abs: f64,
    min: f64,
    max: f64,
    mean: f64,
    ss: f64,
}

impl Default for Acc {
    fn default() -> Self {
        Acc {
            n: 0,
            sum: 0.0,
            max_abs: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            mean: f64::NAN,
            ss: 0.0,
        }
    }
}

impl Acc {
    /// Pass 1: one value.
    pub fn push1(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
        self.max_abs = self.max_abs.max(x.abs());
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }
    /// End of pass 1: the mean.
    pub fn end_pass1(&mut self) {
        self.mean = if self.n > 0 {
            self.sum / self.n as f64
        } else {
            f64::NAN
        };
    }
    /// Pass 2: the same value again.
    pub fn push2(&mut self, x: f64) {
        self.ss += (x - self.mean) * (x - self.mean);
    }
    /// Mean, sample σ (N − 1), 3σ and the largest magnitude.
    pub fn stat(&self) -> Stat {
        let sigma = if self.n > 1 {
            (self.ss / (self.n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Stat {
            n: self.n,
            mean: self.mean,
            sigma,
            three_sigma: 3.0 * sigma,
            max_abs: self.max_abs,
        }
    }
}

/// A claimed 1σ against the errors on one axis: the RMS of the claims, the RMS of the
/// errors about zero and their two-pass σ.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct ClaimAcc {
    err: Acc,
    sum_e2: f64,
    sum_c2: f64,
}

impl ClaimAcc {
    fn push1(&mut self, err: f64, claimed_sigma: f64) {
        self.err.push1(err);
        self.sum_e2 += err * err;
        self.sum_c2 += claimed_sigma * claimed_sigma;
    }
    fn push2(&mut self, err: f64) {
        self.err.push2(err);
    }
    fn finish(&self) -> AxisConsistency {
        let n = self.err.n.max(1) as f64;
        let claimed_sigma = (self.sum_c2 / n).sqrt();
        let measured_rms = (self.sum_e2 / n).sqrt();
        let measured_sigma = self.err.stat().sigma;
        AxisConsistency {
            claimed_sigma,
            measured_rms,
            measured_sigma,
            rms_ratio: measured_rms / claimed_sigma,
            sigma_ratio: measured_sigma / claimed_sigma,
        }
    }
}

/// Bins of a [`Quantiles`] between the pass-1 extremes: 70 s of settling spread gives
/// 17 ms bins, below the 0.1 s the table prints.
const QUANTILE_BINS: usize = 4096;

/// Quantiles in bounded memory: pass 1 takes the extremes, pass 2 counts the values in
/// [`QUANTILE_BINS`] fixed bins between them. A quantile is the upper edge of the bin that
/// holds its nearest rank, clamped to the largest value: at most (max − min)/4096 above the
/// exact nearest-rank quantile, never below it.
#[derive(Debug, Clone, Default, PartialEq)]
struct Quantiles {
    acc: Acc,
    counts: Vec<u32>,
}

impl Quantiles {
    fn width(&self) -> f64 {
        (self.acc.max - self.acc.min) / QUANTILE_BINS as f64
    }
    fn end_pass1(&mut self) {
        self.acc.end_pass1();
        self.counts = vec![0; QUANTILE_BINS];
    }
    fn push2(&mut self, x: f64) {
        let w = self.width();
        let i = if w > 0.0 {
            (((x - self.acc.min) / w).floor() as usize).min(QUANTILE_BINS - 1)
        } else {
            0
        };
        if let Some(c) = self.counts.get_mut(i) {
            *c += 1;
        }
    }
    /// Quantile `p` (0–1); NaN when there are no values.
    fn quantile(&self, p: f64) -> f64 {
        let n = self.acc.n;
        if n == 0 {
            return f64::NAN;
        }
        let rank = ((p * n as f64).ceil() as u64).clamp(1, n as u64);
        let mut seen = 0u64;
        for (i, c) in self.counts.iter().enumerate() {
            seen += u64::from(*c);
            if seen >= rank {
                return (self.acc.min + (i + 1) as f64 * self.width()).min(self.acc.max);
            }
        }
        self.acc.max
    }
}

/// A histogram with bins fixed before its values come: `bins` bins of width `w` from `lo`.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    /// Values it describes (scales the theory curve).
    pub n: usize,
    pub lo: f64,
    pub hi: f64,
    pub w: f64,
    pub counts: Vec<usize>,
    /// Gaussian (mean, σ) drawn over the bars, scaled to `n`.
    pub theory: Option<(f64, f64)>,
    pub x_desc: String,
    pub caption: String,
}

impl Histogram {
    /// Bins for `n` values between `min` and `max`, widened to ±3.5σ of the theory: √N bins
    /// (8 to 40).
    pub fn new(
        n: usize,
        min: f64,
        max: f64,
        theory: Option<(f64, f64)>,
        x_desc: &str,
        caption: String,
    ) -> Histogram {
        let (mut lo, mut hi) = (min, max);
        if let Some((m, s)) = theory.filter(|t| t.1 > 0.0) {
            lo = lo.min(m - 3.5 * s);
            hi = hi.max(m + 3.5 * s);
        }
        if !lo.is_finite() || !hi.is_finite() {
            (lo, hi) = (-1.0, 1.0);
        }
        if hi - lo < 1e-12 * (1.0 + lo.abs()) {
            (lo, hi) = (lo - 0.5, hi + 0.5);
        }
        let n = n.max(1);
        let bins = ((n as f64).sqrt().ceil() as usize).clamp(8, 40);
        Histogram {
            n,
            lo,
            hi,
            w: (hi - lo) / bins as f64,
            counts: vec![0; bins],
            theory,
            x_desc: x_desc.to_string(),
            caption,
        }
    }
    /// Count one value (outside the range: the end bins; NaN: the first).
    pub fn add(&mut self, v: f64) {
        let last = self.counts.len() as isize - 1;
        let i = (((v - self.lo) / self.w).floor() as isize).clamp(0, last) as usize;
        self.counts[i] += 1;
    }
}

/// The values of a run that `stats.json` describes, in a fixed order.
const AXIS_Q: usize = 9; // measured, theory, residual × roll, pitch, yaw
const FLIGHT_Q: usize = 10;

fn axis_values(r: &RunResult) -> [f64; AXIS_Q] {
    let (m, t) = (&r.liftoff_err_arcsec, &r.theory_err_arcsec);
    [
        m[0],
        m[1],
        m[2],
        t[0],
        t[1],
        t[2],
        m[0] - t[0],
        m[1] - t[1],
        m[2] - t[2],
    ]
}

/// A flight result's values in the order of `runs.csv` and of the statistics.
pub(super) fn flight_values(f: &FlightResult) -> [f64; FLIGHT_Q] {
    [
        f.pos_ned_m[0],
        f.pos_ned_m[1],
        f.pos_ned_m[2],
        f.pos_m,
        f.vel_ned_mps[0],
        f.vel_ned_mps[1],
        f.vel_ned_mps[2],
        f.vel_mps,
        f.att_total_arcsec,
        f.incl_err_deg,
    ]
}

/// The flight histograms: (index into the flight values, name, unit).
const FLIGHT_PLOTS: [(usize, &str, &str); 9] = [
    (0, "position error N", "m"),
    (1, "position error E", "m"),
    (2, "position error D", "m"),
    (4, "velocity error N", "m/s"),
    (5, "velocity error E", "m/s"),
    (6, "velocity error D", "m/s"),
    (3, "|position error|", "m"),
    (7, "|velocity error|", "m/s"),
    (9, "inclination error", "deg"),
];

const AXES: [&str; 3] = ["roll", "pitch", "yaw"];

/// The histograms of the report page, in page order.
#[derive(Debug, Clone, PartialEq)]
pub struct Histograms {
    /// Liftoff error per axis (with the theory), then the residual per axis.
    pub alignment: Vec<Histogram>,
    /// The flight's (empty for a pad-only campaign).
    pub flight: Vec<Histogram>,
}

/// Which pass a [`Summary`] is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pass {
    One,
    Two,
}

/// The streaming summary of a campaign: feed every run in index order to [`Summary::push`],
/// call [`Summary::second_pass`], feed them again in the same order, then [`Summary::finish`].
#[derive(Debug, Clone)]
pub struct Summary {
    pass: Pass,
    runs: usize,
    /// The 1σ and mean the theory gives per axis (arcsec).
    theory_sigma: [f64; 3],
    theory_mean: [f64; 3],
    axis: [Acc; AXIS_Q],
    flight: [Acc; FLIGHT_Q],
    /// Time of the first flight result seen.
    flight_t_s: Option<f64>,
    hists: Option<Histograms>,
    /// The handoff's claim: NEES sum and count (runs with a covariance), its axes.
    nees_sum: f64,
    nees_n: usize,
    handoff: [ClaimAcc; 3],
    /// The attitude settling times, and the runs not settled by liftoff.
    settling: Quantiles,
    not_settled: usize,
    /// The navigation's claim at separation: position and velocity N, E, D.
    nav_pos: [ClaimAcc; 3],
    nav_vel: [ClaimAcc; 3],
}

impl Summary {
    pub fn new(sc: &Scenario) -> Summary {
        Summary {
            pass: Pass::One,
            runs: 0,
            theory_sigma: theory_sigma_arcsec(sc),
            theory_mean: theory_offsets_arcsec(sc, &sc.imu.accel_bias_ug, 0.0),
            axis: [Acc::default(); AXIS_Q],
            flight: [Acc::default(); FLIGHT_Q],
            flight_t_s: None,
            hists: None,
            nees_sum: 0.0,
            nees_n: 0,
            handoff: [ClaimAcc::default(); 3],
            settling: Quantiles::default(),
            not_settled: 0,
            nav_pos: [ClaimAcc::default(); 3],
            nav_vel: [ClaimAcc::default(); 3],
        }
    }

    /// One run, in index order (either pass).
    pub fn push(&mut self, r: &RunResult) {
        let av = axis_values(r);
        let fv = r.flight.as_ref().map(flight_values);
        match self.pass {
            Pass::One => {
                self.runs += 1;
                for (a, x) in self.axis.iter_mut().zip(av) {
                    a.push1(x);
                }
                if let (Some(fv), Some(f)) = (fv, &r.flight) {
                    self.flight_t_s.get_or_insert(f.t_since_liftoff_s);
                    for (a, x) in self.flight.iter_mut().zip(fv) {
                        a.push1(x);
                    }
                    for k in 0..3 {
                        self.nav_pos[k].push1(f.pos_ned_m[k], f.pos_sigma_ned_m[k]);
                        self.nav_vel[k].push1(f.vel_ned_mps[k], f.vel_sigma_ned_mps[k]);
                    }
                }
                if r.handoff_nees.is_finite() {
                    self.nees_sum += r.handoff_nees;
                    self.nees_n += 1;
                    for k in 0..3 {
                        self.handoff[k]
                            .push1(r.handoff_att_err_arcsec[k], r.handoff_sigma_arcsec[k]);
                    }
                }
                match r.attitude_settling_s {
                    Some(t) => self.settling.acc.push1(t),
                    None => self.not_settled += 1,
                }
            }
            Pass::Two => {
                for (a, x) in self.axis.iter_mut().zip(av) {
                    a.push2(x);
                }
                let h = self.hists.as_mut();
                if let Some(h) = h {
                    for k in 0..3 {
                        h.alignment[k].add(av[k]);
                        h.alignment[3 + k].add(av[6 + k]);
                    }
                    if let Some(fv) = fv {
                        for (hist, (i, _, _)) in h.flight.iter_mut().zip(FLIGHT_PLOTS) {
                            hist.add(fv[i]);
                        }
                    }
                }
                if let Some(fv) = fv {
                    for (a, x) in self.flight.iter_mut().zip(fv) {
                        a.push2(x);
                    }
                }
                if let Some(f) = &r.flight {
                    for k in 0..3 {
                        self.nav_pos[k].push2(f.pos_ned_m[k]);
                        self.nav_vel[k].push2(f.vel_ned_mps[k]);
                    }
                }
                if r.handoff_nees.is_finite() {
                    for k in 0..3 {
                        self.handoff[k].push2(r.handoff_att_err_arcsec[k]);
                    }
                }
                if let Some(t) = r.attitude_settling_s {
                    self.settling.push2(t);
                }
            }
        }
    }

    /// End pass 1: the means, and the histograms' bins from the extremes.
    pub fn second_pass(&mut self) {
        for a in self.axis.iter_mut().chain(self.flight.iter_mut()) {
            a.end_pass1();
        }
        for c in self
            .handoff
            .iter_mut()
            .chain(&mut self.nav_pos)
            .chain(&mut self.nav_vel)
        {
            c.err.end_pass1();
        }
        self.settling.end_pass1();
        let mut alignment = Vec::with_capacity(6);
        for (k, name) in AXES.iter().enumerate() {
            let a = &self.axis[k];
            let (m, s) = (self.theory_mean[k], self.theory_sigma[k]);
            alignment.push(Histogram::new(
                a.n,
                a.min,
                a.max,
                Some((m, s)),
                "arcsec",
                format!(
                    "{name} error at liftoff (arcsec); red: theory N({}, {}²)",
                    crate::report::fmt::unit(m, "arcsec"),
                    crate::report::fmt::unit(s, "arcsec")
                ),
            ));
        }
        for (k, name) in AXES.iter().enumerate() {
            let a = &self.axis[6 + k];
            alignment.push(Histogram::new(
                a.n,
                a.min,
                a.max,
                None,
                "arcsec",
                format!("{name} residual beyond the theoretical offset (arcsec)"),
            ));
        }
        let flight = if self.flight_t_s.is_some() {
            FLIGHT_PLOTS
                .iter()
                .map(|(i, name, unit)| {
                    let a = &self.flight[*i];
                    Histogram::new(
                        a.n,
                        a.min,
                        a.max,
                        None,
                        unit,
                        format!("{name} at separation ({unit})"),
                    )
                })
                .collect()
        } else {
            Vec::new()
        };
        self.hists = Some(Histograms { alignment, flight });
        self.pass = Pass::Two;
    }

    /// Runs seen in pass 1.
    pub fn runs(&self) -> usize {
        self.runs
    }

    /// The statistics and the histograms (after both passes).
    pub fn finish(
        self,
        sc: &Scenario,
        scenario_name: &str,
        seed: u64,
        pad_only: bool,
    ) -> (CampaignStats, Histograms) {
        let mut s = self;
        if s.pass == Pass::One {
            s.second_pass();
        }
        let axis = |k: usize| -> AxisStats {
            let measured = s.axis[k].stat();
            let sig = s.theory_sigma[k];
            AxisStats {
                measured,
                theory: s.axis[3 + k].stat(),
                residual: s.axis[6 + k].stat(),
                theory_sigma: sig,
                theory_mean: s.theory_mean[k],
                sigma_rel_err: if sig > 0.0 {
                    measured.sigma / sig - 1.0
                } else {
                    f64::NAN
                },
            }
        };
        let f = &s.flight;
        let flight = s.flight_t_s.map(|t| FlightStats {
            t_since_liftoff_s: t,
            pos_n_m: f[0].stat(),
            pos_e_m: f[1].stat(),
            pos_d_m: f[2].stat(),
            pos_m: f[3].stat(),
            vel_n_mps: f[4].stat(),
            vel_e_mps: f[5].stat(),
            vel_d_mps: f[6].stat(),
            vel_mps: f[7].stat(),
            att_total_arcsec: f[8].stat(),
            incl_err_deg: f[9].stat(),
        });
        let nav = |c: &[ClaimAcc; 3]| s.flight_t_s.map(|_| c.each_ref().map(ClaimAcc::finish));
        let consistency = Consistency {
            handoff_nees_mean: s.nees_sum / s.nees_n.max(1) as f64,
            handoff_nees_bound: nees_bound(s.nees_n.max(1), 3.0),
            handoff_without_covariance: s.runs - s.nees_n,
            handoff_axes: s.handoff.each_ref().map(ClaimAcc::finish),
            settling_p50_s: s.settling.quantile(0.5),
            settling_p99_s: s.settling.quantile(0.99),
            settling_max_s: if s.settling.acc.n > 0 {
                s.settling.acc.max
            } else {
                f64::NAN
            },
            not_settled: s.not_settled,
            nav_pos_axes: nav(&s.nav_pos),
            nav_vel_axes: nav(&s.nav_vel),
        };
        let mc = &sc.montecarlo;
        let stats = CampaignStats {
            scenario: scenario_name.to_string(),
            filter: crate::pad::filter_name(sc.alignment.filter).to_string(),
            seed,
            runs: s.runs,
            pad_only,
            sigmas: DrawSigmas {
                gyro_bias_sigma_degph: mc.gyro_bias_sigma_degph,
                accel_bias_sigma_ug: mc.accel_bias_sigma_ug,
                initial_error_sigma_arcsec: mc.initial_error_sigma_arcsec,
                optical_azimuth_sigma_arcsec: super::optical_sigma_arcsec(sc),
                sway_direction: mc.sway_direction,
                sway_phase: mc.sway_phase,
                sway_kind: sc.pad.sway.kind,
            },
            roll: axis(0),
            pitch: axis(1),
            yaw: axis(2),
            flight,
            consistency,
        };
        let hists = s.hists.unwrap_or(Histograms {
            alignment: Vec::new(),
            flight: Vec::new(),
        });
        (stats, hists)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_pass_sigma_and_extremes() {
        let xs = [1.0, 2.0, 3.0, -4.0];
        let mut a = Acc::default();
        xs.iter().for_each(|x| a.push1(*x));
        a.end_pass1();
        xs.iter().for_each(|x| a.push2(*x));
        let s = a.stat();
        // mean 0.5; Σ(x − 0.5)² = 0.25 + 2.25 + 6.25 + 20.25 = 29, /3
        assert!((s.mean - 0.5).abs() < 1e-15);
        assert!((s.sigma - (29.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!((a.min, a.max, s.max_abs), (-4.0, 3.0, 4.0));
    }

    #[test]
    fn binned_quantiles_are_within_one_bin_above_the_nearest_rank() {
        // 1…100: nearest rank gives p50 = 50, p99 = 99, p100 = 100; one bin is 99/4096
        let mut q = Quantiles::default();
        (1..=100).for_each(|i| q.acc.push1(f64::from(i)));
        q.end_pass1();
        (1..=100).for_each(|i| q.push2(f64::from(i)));
        let bin = 99.0 / QUANTILE_BINS as f64;
        for (p, exact) in [(0.5, 50.0), (0.99, 99.0), (1.0, 100.0), (0.0, 1.0)] {
            let v = q.quantile(p);
            assert!(v >= exact && v <= exact + bin, "p{p}: {v} against {exact}");
        }
        assert!(Quantiles::default().quantile(0.5).is_nan());
        // one value repeated: every quantile is that value
        let mut q = Quantiles::default();
        (0..5).for_each(|_| q.acc.push1(7.5));
        q.end_pass1();
        (0..5).for_each(|_| q.push2(7.5));
        assert_eq!(q.quantile(0.99), 7.5);
    }

    #[test]
    fn histogram_bins_are_fixed_and_hold_every_value() {
        // 100 values: √100 = 10 bins over [0, 10)
        let mut h = Histogram::new(100, 0.0, 10.0, None, "x", String::new());
        assert_eq!(h.counts.len(), 10);
        for i in 0..100 {
            h.add(i as f64 / 10.0);
        }
        h.add(f64::NAN);
        assert_eq!(h.counts.iter().sum::<usize>(), 101);
        // 0.0…0.9 in the first bin, plus the NaN
        assert_eq!(h.counts[0], 11);
        // 10 000 values: clamped to 40 bins
        assert_eq!(
            Histogram::new(10_000, 0.0, 1.0, None, "x", String::new())
                .counts
                .len(),
            40
        );
    }
}
