//! The Monte Carlo campaign engine: run `i` draws a perturbed [`Scenario`] from a ChaCha20
//! stream of (campaign seed, `i`) and runs the plain-loop pipeline
//! ([`run_mission`] with the alignment's own handoff, no per-sample rows) on it.
//!
//! Each run depends only on the base scenario, the campaign seed and its index, and the
//! results are kept in index order, so a campaign gives the same numbers, bit for bit,
//! whatever the thread count or the order in which the runs finish. Statistics are computed
//! afterwards, in index order, on one thread.
//!
//! What a run draws (1σ values from `[montecarlo]`, see `padnav_config::MonteCarlo`):
//! gyro and accelerometer biases per S axis and the initial attitude error at fine start
//! (Gaussian about the scenario's values), the sway direction (N, E, S, W) and phase
//! (uniform), and its own `[run] seed`, from which the sensor draws the run's theodolite
//! error (σ from `[montecarlo]` or `[optical]`) and its noise realization (the `[imu]`
//! ARW/VRW levels).

pub mod faults;
pub mod merge;
pub mod output;
pub mod rows;
pub mod shard;
pub mod summary;

use crate::chain::plain::{run_mission, HandoffSource};
use crate::compare::{attitude_error_vector, euler_error_arcsec, nav_error};
use crate::flight::flight_errors;
use anyhow::{Context, Result};
use nalgebra::{Matrix3, Vector3};
use padnav_align::params::AlignParams;
use padnav_config::{Scenario, Spread, SwayAxis, SwayKind};
use padnav_frames::earth::{c_n_e, ecef_to_geodetic};
use padnav_frames::units::{ARCSEC, UG};
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::Serialize;
use summary::{Histograms, Summary};

/// The kind of a Monte Carlo campaign's shards.
pub const KIND: &str = "montecarlo";

/// What run `i` drew, in edge units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunDraw {
    pub run: u64,
    /// The run's `[run] seed`: its optical error and noise realization.
    pub run_seed: u64,
    /// Gyro bias in S (deg/h).
    pub gyro_bias_s_degph: [f64; 3],
    /// Accelerometer bias in S (µg).
    pub accel_bias_s_ug: [f64; 3],
    /// Roll, pitch, yaw error applied at the start of fine alignment (arcsec).
    pub initial_error_arcsec: [f64; 3],
    /// Direction of the sway displacement (deg from north: 0, 90, 180 or 270).
    pub sway_azimuth_deg: f64,
    /// Phase of the sway at power-on along that direction (deg).
    pub sway_phase_deg: f64,
}

/// Navigation − truth at the last flight sample (satellite separation for the Naro-1 case).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FlightResult {
    pub t_since_liftoff_s: f64,
    /// Position error N, E, D (m) and its norm.
    pub pos_ned_m: [f64; 3],
    pub pos_m: f64,
    /// Velocity error N, E, D (m/s) and its norm.
    pub vel_ned_mps: [f64; 3],
    pub vel_mps: f64,
    /// Norm of the attitude error vector (arcsec).
    pub att_total_arcsec: f64,
    /// Inclination of the osculating orbit, navigation − truth (deg).
    pub incl_err_deg: f64,
    /// The navigation's claimed 1σ at the same sample (nav/state): position N, E, D (m)
    /// and velocity (m/s).
    pub pos_sigma_ned_m: [f64; 3],
    pub vel_sigma_ned_mps: [f64; 3],
}

/// One run's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunResult {
    pub draw: RunDraw,
    /// The run's theodolite error, measured − true yaw (arcsec).
    pub optical_error_arcsec: f64,
    /// Alignment error of the handoff at liftoff, estimated − true roll, pitch, yaw (arcsec).
    pub liftoff_err_arcsec: [f64; 3],
    /// What theory predicts for it: the tilt of the specific force that the run's
    /// unobservable horizontal accel biases give (roll, pitch), and the optical error (yaw).
    pub theory_err_arcsec: [f64; 3],
    /// The handoff's attitude error vector, estimated − true, about N, E, D (arcsec):
    /// `Ĉ = (I + [ε×]) C`.
    pub handoff_att_err_arcsec: [f64; 3],
    /// The handoff's claimed 1σ about N, E, D (arcsec), from its covariance.
    pub handoff_sigma_arcsec: [f64; 3],
    /// Normalized estimation error squared of the handoff attitude, `εᵀ P_att⁻¹ ε` (3 dof);
    /// NaN when the handoff claims no (invertible) covariance.
    pub handoff_nees: f64,
    /// Seconds after fine start from which the attitude stays within 4″ of its final
    /// value (`None`: not settled by liftoff).
    pub attitude_settling_s: Option<f64>,
    /// `None` for a pad-only campaign.
    pub flight: Option<FlightResult>,
}

/// Mean, sample σ (N − 1), 3σ and the largest magnitude of a set of values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stat {
    pub n: usize,
    pub mean: f64,
    pub sigma: f64,
    pub three_sigma: f64,
    pub max_abs: f64,
}

impl Stat {
    /// Statistics of `xs`, summed in the order given (the two passes of [`summary::Acc`]).
    pub fn of(xs: impl Iterator<Item = f64> + Clone) -> Stat {
        let mut a = summary::Acc::default();
        xs.clone().for_each(|x| a.push1(x));
        a.end_pass1();
        xs.for_each(|x| a.push2(x));
        a.stat()
    }
}

/// One Euler axis of the alignment error at liftoff.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisStats {
    /// Measured error, estimated − true (arcsec).
    pub measured: Stat,
    /// The per-run theoretical offsets (arcsec).
    pub theory: Stat,
    /// Measured − theory (arcsec): what the loop leaves beyond the unobservable offsets.
    pub residual: Stat,
    /// Theoretical 1σ from the `[montecarlo]` σ's (arcsec), see [`theory_sigma_arcsec`].
    pub theory_sigma: f64,
    /// Theoretical mean: the offset of the scenario's own (nominal) biases (arcsec).
    pub theory_mean: f64,
    /// Measured 1σ / theoretical 1σ − 1 (NaN when the theory gives 0).
    pub sigma_rel_err: f64,
}

/// Navigation errors at separation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FlightStats {
    pub t_since_liftoff_s: f64,
    pub pos_n_m: Stat,
    pub pos_e_m: Stat,
    pub pos_d_m: Stat,
    pub pos_m: Stat,
    pub vel_n_mps: Stat,
    pub vel_e_mps: Stat,
    pub vel_d_mps: Stat,
    pub vel_mps: Stat,
    pub att_total_arcsec: Stat,
    pub incl_err_deg: Stat,
}

/// The σ's a campaign drew with, in edge units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DrawSigmas {
    pub gyro_bias_sigma_degph: [f64; 3],
    pub accel_bias_sigma_ug: [f64; 3],
    pub initial_error_sigma_arcsec: [f64; 3],
    pub optical_azimuth_sigma_arcsec: f64,
    pub sway_direction: Spread,
    pub sway_phase: Spread,
    /// The scenario's sway (`none`: direction and phase draws have no effect).
    pub sway_kind: SwayKind,
}

impl std::fmt::Display for DrawSigmas {
    /// The draws as the printed summary and the report page state them.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "gyro bias {:?} deg/h and accel bias {:?} µg per S axis about the scenario's values, initial attitude error at fine start {:?} arcsec, theodolite azimuth {} arcsec; sway ({:?}) direction {:?}, sway phase {:?}",
            self.gyro_bias_sigma_degph,
            self.accel_bias_sigma_ug,
            self.initial_error_sigma_arcsec,
            self.optical_azimuth_sigma_arcsec,
            self.sway_kind,
            self.sway_direction,
            self.sway_phase
        )
    }
}

/// Statistics of a campaign (the content of `stats.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CampaignStats {
    pub scenario: String,
    /// The fine-alignment filter (`pi`, `pi-scheduled`, `kf`).
    pub filter: String,
    pub seed: u64,
    pub runs: usize,
    pub pad_only: bool,
    pub sigmas: DrawSigmas,
    pub roll: AxisStats,
    pub pitch: AxisStats,
    pub yaw: AxisStats,
    pub flight: Option<FlightStats>,
    /// The alignment's and the navigation's claims against the campaign's errors.
    pub consistency: Consistency,
}

/// One axis of a claim against the campaign.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisConsistency {
    /// RMS of the claimed 1σ over the runs.
    pub claimed_sigma: f64,
    /// RMS of the errors about zero (what the claim, a zero-mean error, is about).
    pub measured_rms: f64,
    /// Sample σ of the errors (about their mean): the dispersion.
    pub measured_sigma: f64,
    /// `measured_rms / claimed_sigma` and `measured_sigma / claimed_sigma`.
    pub rms_ratio: f64,
    pub sigma_ratio: f64,
}

/// The consistency figures of a campaign.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Consistency {
    /// Mean NEES of the handoff attitude over the runs (3 dof), and the two-sided 95 %
    /// bound of that mean for this many runs (`χ²(3N)/N` at 2.5 % and 97.5 %).
    pub handoff_nees_mean: f64,
    pub handoff_nees_bound: [f64; 2],
    /// Runs whose handoff claimed no covariance (left out of the NEES).
    pub handoff_without_covariance: usize,
    /// Per N, E, D axis: the handoff's claimed 1σ against its errors (arcsec).
    pub handoff_axes: [AxisConsistency; 3],
    /// Attitude settling (4″ band) after fine start over the runs: median, 99th
    /// percentile, largest (s), and the runs not settled by liftoff.
    pub settling_p50_s: f64,
    pub settling_p99_s: f64,
    pub settling_max_s: f64,
    pub not_settled: usize,
    /// At separation: the navigation's claimed 1σ against its errors, position N, E, D (m)
    /// and velocity N, E, D (m/s); `None` for a pad-only campaign.
    pub nav_pos_axes: Option<[AxisConsistency; 3]>,
    pub nav_vel_axes: Option<[AxisConsistency; 3]>,
}

/// Quantile `p` of the chi-square distribution with `k` degrees of freedom, by the
/// Wilson–Hilferty cube-root normal approximation (relative error below 1e-4 for k ≥ 100:
/// Johnson, Kotz & Balakrishnan, *Continuous Univariate Distributions*, vol. 1, §18.5),
/// with `z` the standard normal quantile of `p`.
pub fn chi2_quantile(k: f64, z: f64) -> f64 {
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + z * a.sqrt()).powi(3)
}

/// The standard normal quantile of 0.975 (two-sided 95 %).
pub const Z_975: f64 = 1.959_963_984_540_054;

/// The two-sided 95 % bound of the mean NEES of `n` runs of `dof` degrees of freedom.
pub fn nees_bound(n: usize, dof: f64) -> [f64; 2] {
    let k = dof * n as f64;
    [
        chi2_quantile(k, -Z_975) / n as f64,
        chi2_quantile(k, Z_975) / n as f64,
    ]
}

/// A finished campaign: every run in index order and the statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct Campaign {
    pub runs: Vec<RunResult>,
    pub stats: CampaignStats,
    /// The report's histograms.
    pub histograms: Histograms,
}

/// How to run a campaign.
#[derive(Debug, Clone)]
pub struct CampaignOptions {
    pub runs: u64,
    /// Worker threads (≥ 1).
    pub threads: usize,
    /// Skip the flight even if the scenario has one.
    pub pad_only: bool,
    /// Campaign seed; `None`: `[montecarlo] seed`.
    pub seed: Option<u64>,
    /// Name of the scenario in the statistics.
    pub scenario_name: String,
}

/// The optical σ a campaign draws with (arcsec).
pub fn optical_sigma_arcsec(sc: &Scenario) -> f64 {
    sc.montecarlo
        .optical_azimuth_sigma_arcsec
        .unwrap_or(sc.optical.azimuth_sigma_arcsec)
}

/// The ChaCha20 stream of run `run` of a campaign seeded `campaign_seed`: what the run draws
/// depends on these two numbers only (not on the shards or the threads).
pub fn run_stream(campaign_seed: u64, run: u64) -> ChaCha20Rng {
    let mut rng = ChaCha20Rng::seed_from_u64(campaign_seed);
    rng.set_stream(run);
    rng
}

/// The `[run] seed` of run `run`: the first number of its stream.
pub fn run_seed(campaign_seed: u64, run: u64) -> u64 {
    run_stream(campaign_seed, run).next_u64()
}

/// The scenario of run `run` and what it drew. The draws come in a fixed order from the
/// ChaCha20 stream `run` of the key `campaign_seed`, every one of them drawn even when its σ
/// is 0 or its parameter fixed, so a draw never shifts another.
pub fn draw_run(
    base: &Scenario,
    campaign_seed: u64,
    run: u64,
    pad_only: bool,
) -> (Scenario, RunDraw) {
    let mc = &base.montecarlo;
    let mut rng = run_stream(campaign_seed, run);
    let run_seed = rng.next_u64();
    let mut gauss = |sigma: f64| -> f64 {
        let n: f64 = StandardNormal.sample(&mut rng);
        n * sigma
    };
    let mut sc = base.clone();
    // in this order: gyro x, y, z, accel x, y, z, initial roll, pitch, yaw
    let mut bg = base.imu.gyro_bias_degph;
    for (b, s) in bg.iter_mut().zip(mc.gyro_bias_sigma_degph) {
        *b += gauss(s);
    }
    let mut ba = base.imu.accel_bias_ug;
    for (b, s) in ba.iter_mut().zip(mc.accel_bias_sigma_ug) {
        *b += gauss(s);
    }
    let mut ie = base.alignment.initial_error_arcsec;
    for (e, s) in ie.iter_mut().zip(mc.initial_error_sigma_arcsec) {
        *e += gauss(s);
    }
    let quadrant: u32 = rng.random_range(0..4);
    let u_phase: f64 = rng.random();
    let (axis, reversed) = match mc.sway_direction {
        Spread::Fixed => (base.pad.sway.axis, false),
        Spread::Uniform => (
            if quadrant.is_multiple_of(2) {
                SwayAxis::North
            } else {
                SwayAxis::East
            },
            quadrant >= 2,
        ),
    };
    let phase_deg = match mc.sway_phase {
        Spread::Fixed => base.pad.sway.phase_deg,
        Spread::Uniform => 360.0 * u_phase,
    };
    // South and west are north and east half a period later: x(t) = A sin(ωt + φ + π) u = A sin(ωt + φ) (−u).
    let axis_azimuth_deg = match axis {
        SwayAxis::North => 0.0,
        SwayAxis::East => 90.0,
    };
    sc.imu.gyro_bias_degph = bg;
    sc.imu.accel_bias_ug = ba;
    sc.alignment.initial_error_arcsec = ie;
    sc.pad.sway.axis = axis;
    sc.pad.sway.phase_deg = if reversed {
        (phase_deg + 180.0).rem_euclid(360.0)
    } else {
        phase_deg
    };
    sc.optical.azimuth_sigma_arcsec = optical_sigma_arcsec(base);
    sc.run.seed = run_seed;
    if pad_only {
        sc.run.flight_duration_s = 0.0;
    }
    (
        sc,
        RunDraw {
            run,
            run_seed,
            gyro_bias_s_degph: bg,
            accel_bias_s_ug: ba,
            initial_error_arcsec: ie,
            sway_azimuth_deg: axis_azimuth_deg + if reversed { 180.0 } else { 0.0 },
            sway_phase_deg: phase_deg,
        },
    )
}

/// The theoretical alignment offsets (roll, pitch, yaw; arcsec) a scenario's biases and
/// optical error leave at liftoff.
pub fn theory_offsets_arcsec(
    sc: &Scenario,
    accel_bias_s_ug: &[f64; 3],
    optical_error_arcsec: f64,
) -> [f64; 3] {
    let p = AlignParams::from_flight(&sc.flight_software());
    let (r, pi) = padnav_align::coarse::expected_unobservable_offsets(
        &p.c_s_b,
        &(Vector3::from(*accel_bias_s_ug) * UG),
        p.g_mps2(),
    );
    [r / ARCSEC, pi / ARCSEC, optical_error_arcsec]
}

/// Theoretical 1σ of the liftoff alignment error (roll, pitch, yaw; arcsec) from the
/// `[montecarlo]` σ's, to first order: on the level pad the unobservable offsets are
/// roll ≈ −b_a,y^B/g and pitch ≈ b_a,x^B/g with b^B = C_S^B b^S (independent axes, so
/// σ²(b_a,i^B) = Σ_j C_ij² σ_j²), and the yaw follows the theodolite: σ_yaw = σ_optical.
pub fn theory_sigma_arcsec(sc: &Scenario) -> [f64; 3] {
    let p = AlignParams::from_flight(&sc.flight_software());
    let g = p.g_mps2();
    let s = &sc.montecarlo.accel_bias_sigma_ug;
    let sigma_b = |i: usize| -> f64 {
        (0..3)
            .map(|j| (p.c_s_b[(i, j)] * s[j] * UG).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    [
        sigma_b(1) / g / ARCSEC,
        sigma_b(0) / g / ARCSEC,
        optical_sigma_arcsec(sc),
    ]
}

/// Run `run` of a campaign: draw, then the plain-loop pipeline (pad, and the flight unless
/// `pad_only` or the scenario has none).
pub fn run_one(base: &Scenario, campaign_seed: u64, run: u64, pad_only: bool) -> Result<RunResult> {
    let (sc, draw) = draw_run(base, campaign_seed, run, pad_only);
    sc.validate(&format!("run {run} of the campaign (drawn scenario)"))?;
    // the pad rows for the settling time (4 MB for the 430 s pad, freed with the run)
    let out = run_mission(&sc, HandoffSource::Alignment, true)
        .with_context(|| format!("Monte Carlo run {run}"))?;
    let pad = out.pad.as_ref().context("no pad phase")?;
    let t = &pad.truth_at_liftoff;
    let g = ecef_to_geodetic(&t.r_e_m);
    let c_true = c_n_e(g.lat_rad, g.lon_rad).transpose() * t.c_b_e;
    let c_est = Matrix3::from_fn(|i, j| out.handoff.c_b_n[i][j]);
    let liftoff_err_arcsec = euler_error_arcsec(&c_est, &c_true);
    let eps = attitude_error_vector(&c_est, &c_true);
    let p_att = Matrix3::from_fn(|i, j| out.handoff.p_att_rad2[i][j]);
    let handoff_nees = match p_att.try_inverse() {
        Some(inv) if (0..3).all(|i| p_att[(i, i)] > 0.0) => (eps.transpose() * inv * eps)[(0, 0)],
        _ => f64::NAN,
    };
    let attitude_settling_s = crate::pad::attitude_settling_s(&pad.rows, sc.run.coarse_duration_s);
    let optical_error_arcsec = pad.facts.optical_error_arcsec;
    let theory_err_arcsec =
        theory_offsets_arcsec(&sc, &pad.facts.bias_accel_s_ug, optical_error_arcsec);
    let flight = match (out.nav.last(), out.truth.last()) {
        (Some(n), Some(tr)) => {
            let t_s = out.nav.len() as f64 * out.dt_s;
            let e = nav_error(n, tr, t_s);
            let (_, orbit) = flight_errors(&out);
            let (on, ot) = orbit.context("no orbit at the end of the flight")?;
            Some(FlightResult {
                t_since_liftoff_s: t_s,
                pos_ned_m: e.pos_ned_m,
                pos_m: e.pos_m,
                vel_ned_mps: e.vel_ned_mps,
                vel_mps: e.vel_mps,
                att_total_arcsec: e.att_total_arcsec,
                incl_err_deg: (on.incl_rad - ot.incl_rad).to_degrees(),
                pos_sigma_ned_m: e.pos_sigma_ned_m,
                vel_sigma_ned_mps: e.vel_sigma_ned_mps,
            })
        }
        _ => None,
    };
    Ok(RunResult {
        draw,
        optical_error_arcsec,
        liftoff_err_arcsec,
        theory_err_arcsec,
        handoff_att_err_arcsec: (eps / ARCSEC).into(),
        handoff_sigma_arcsec: [0, 1, 2].map(|i| p_att[(i, i)].max(0.0).sqrt() / ARCSEC),
        handoff_nees,
        attitude_settling_s,
        flight,
    })
}

/// Run a whole campaign on `opts.threads` threads; `on_run_done` is called once per
/// finished run, from any thread (a progress bar).
pub fn run_campaign(
    sc: &Scenario,
    opts: &CampaignOptions,
    on_run_done: &(dyn Fn() + Sync),
) -> Result<Campaign> {
    anyhow::ensure!(opts.runs >= 1, "--runs must be at least 1");
    anyhow::ensure!(opts.threads >= 1, "--threads must be at least 1");
    let seed = opts.seed.unwrap_or(sc.montecarlo.seed);
    let pad_only = opts.pad_only || sc.run.flight_duration_s <= 0.0;
    let runs = run_range(sc, seed, pad_only, opts.threads, 0..opts.runs, on_run_done)?;
    let (stats, histograms) = campaign_stats(sc, &opts.scenario_name, seed, pad_only, &runs);
    Ok(Campaign {
        runs,
        stats,
        histograms,
    })
}

/// Runs `range` of a campaign on `threads` threads, in index order (a shard runs its own
/// range; each run depends only on `seed` and its index).
pub fn run_range(
    sc: &Scenario,
    seed: u64,
    pad_only: bool,
    threads: usize,
    range: std::ops::Range<u64>,
    on_run_done: &(dyn Fn() + Sync),
) -> Result<Vec<RunResult>> {
    anyhow::ensure!(threads >= 1, "--threads must be at least 1");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("montecarlo-{i}"))
        .build()
        .context("starting the Monte Carlo worker threads")?;
    pool.install(|| {
        range
            .into_par_iter()
            .map(|i| {
                let r = run_one(sc, seed, i, pad_only);
                on_run_done();
                r
            })
            .collect::<Result<Vec<_>>>()
    })
}

/// Statistics and histograms of the runs, streamed in index order (twice) through a
/// [`Summary`], the same code a merge of shards runs.
pub fn campaign_stats(
    sc: &Scenario,
    scenario_name: &str,
    seed: u64,
    pad_only: bool,
    runs: &[RunResult],
) -> (CampaignStats, Histograms) {
    let mut s = Summary::new(sc);
    runs.iter().for_each(|r| s.push(r));
    s.second_pass();
    runs.iter().for_each(|r| s.push(r));
    s.finish(sc, scenario_name, seed, pad_only)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_depend_only_on_seed_and_index() {
        let sc = Scenario::default();
        let (_, a) = draw_run(&sc, 7, 3, true);
        let (_, b) = draw_run(&sc, 7, 3, true);
        let (_, c) = draw_run(&sc, 7, 4, true);
        let (_, d) = draw_run(&sc, 8, 3, true);
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        assert_ne!(a.accel_bias_s_ug, c.accel_bias_s_ug);
        assert_ne!(a.accel_bias_s_ug, d.accel_bias_s_ug);
    }

    #[test]
    fn fixed_sway_keeps_the_scenario_and_zero_sigma_keeps_the_values() {
        let mut sc = Scenario::default();
        sc.montecarlo.sway_direction = Spread::Fixed;
        sc.montecarlo.sway_phase = Spread::Fixed;
        sc.montecarlo.gyro_bias_sigma_degph = [0.0; 3];
        sc.pad.sway.axis = SwayAxis::East;
        sc.pad.sway.phase_deg = 30.0;
        let (s, d) = draw_run(&sc, 1, 0, true);
        assert_eq!(s.pad.sway.axis, SwayAxis::East);
        assert_eq!(s.pad.sway.phase_deg, 30.0);
        assert_eq!(d.sway_azimuth_deg, 90.0);
        assert_eq!(s.imu.gyro_bias_degph, sc.imu.gyro_bias_degph);
        assert_eq!(s.run.flight_duration_s, 0.0);
    }

    #[test]
    fn uniform_sway_direction_reaches_all_four_and_stays_in_range() {
        let sc = Scenario::default();
        let mut seen = [false; 4];
        for i in 0..64 {
            let (s, d) = draw_run(&sc, 1, i, false);
            seen[(d.sway_azimuth_deg / 90.0) as usize] = true;
            assert!((0.0..360.0).contains(&d.sway_phase_deg));
            assert!((0.0..360.0).contains(&s.pad.sway.phase_deg));
            assert_eq!(s.run.flight_duration_s, sc.run.flight_duration_s);
        }
        assert!(seen.iter().all(|s| *s), "{seen:?}");
    }

    #[test]
    fn theory_sigma_follows_the_mounting() {
        // default mounting: roll sees z_S (−y_B = z_S), pitch sees y_S (x_B = y_S);
        // 40 µg and 50 µg over local g: the paper's 8.26″ and 10.32″ (ALGORITHMS.md)
        let sc = Scenario::default();
        let s = theory_sigma_arcsec(&sc);
        assert!((s[0] - 8.26).abs() < 0.01, "{s:?}");
        assert!((s[1] - 10.32).abs() < 0.01, "{s:?}");
        assert_eq!(s[2], 2.0);
    }

    /// Tabulated χ² quantiles (Abramowitz & Stegun table 26.8, k = 100: 74.2219 and 129.561
    /// at 2.5 % and 97.5 %; the approximation is within 0.006 there); the mean NEES bound of
    /// 1000 runs of 3 dof is χ²(3000)/1000.
    #[test]
    fn chi_square_bounds_match_the_tables() {
        assert!((chi2_quantile(100.0, -Z_975) - 74.222).abs() < 0.01);
        assert!((chi2_quantile(100.0, Z_975) - 129.561).abs() < 0.01);
        let [lo, hi] = nees_bound(1000, 3.0);
        // ±1.96 √(2·3000)/1000 about 3 to first order, 2.848 … 3.152; the cube-root form
        // shifts both up by the distribution's skew, (2/3)(z² − 1)/1000 ≈ 0.002
        assert!(
            (lo - 2.850).abs() < 0.001 && (hi - 3.154).abs() < 0.001,
            "{lo} {hi}"
        );
    }

    #[test]
    fn stat_uses_the_sample_sigma() {
        let s = Stat::of([1.0, 2.0, 3.0, -4.0].into_iter());
        assert!((s.mean - 0.5).abs() < 1e-15);
        // Σ(x − 0.5)² = 0.25 + 2.25 + 6.25 + 20.25 = 29, /3
        assert!((s.sigma - (29.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(s.max_abs, 4.0);
        assert_eq!(s.three_sigma, 3.0 * s.sigma);
    }
}
