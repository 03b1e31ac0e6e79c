//! Monte Carlo: thread-count independence (bitwise), the liftoff alignment statistics
//! against theory, the command's files, and clear errors for a bad `[montecarlo]` section.

mod common;
use common::Scratch;
use padnav::campaign::output::RUNS_HEADER;
use padnav::campaign::{nees_bound, run_campaign, theory_sigma_arcsec, Campaign, CampaignOptions};
use padnav::cli::MonteCarloArgs;
use padnav::command::montecarlo::run as run_command;
use padnav::scenario::DEFAULT_PAD;
use padnav_align::AlignParams;
use padnav_config::{FilterKind, Scenario, SwayKind};
use padnav_frames::units::{ARCSEC, UG};

fn campaign(sc: &Scenario, runs: u64, threads: usize, seed: u64) -> Campaign {
    let opts = CampaignOptions {
        runs,
        threads,
        pad_only: false,
        seed: Some(seed),
        scenario_name: "test".into(),
    };
    run_campaign(sc, &opts, &|| {}).expect("campaign runs")
}

/// A short mission that exercises every draw: sway on, sensor noise on (its realization
/// comes from each run's seed), a short flight after a short pad.
fn short_mission() -> Scenario {
    let mut sc = Scenario::default();
    sc.run.pad_duration_s = 60.0;
    sc.run.flight_duration_s = 20.0;
    sc.pad.sway.kind = SwayKind::Translation;
    sc.imu.gyro_arw_deg_per_rthr = 0.005;
    sc.imu.accel_vrw_mps_per_rthr = 0.01;
    // the flight software's datasheet says so too (the validation keeps the unit within it)
    sc.datasheet.gyro_arw_deg_per_rthr = 0.005;
    sc.datasheet.accel_vrw_mps_per_rthr = 0.01;
    sc
}

#[test]
fn one_and_two_threads_give_identical_campaigns() {
    let sc = short_mission();
    let a = campaign(&sc, 12, 1, 42);
    let b = campaign(&sc, 12, 2, 42);
    assert_eq!(a.runs.len(), 12);
    assert!(a.runs.iter().all(|r| r.flight.is_some()));
    // Debug prints every f64 in its shortest round-trip form (−0.0 and NaN included), so
    // equal strings are equal bits.
    assert_eq!(format!("{:?}", a.runs), format!("{:?}", b.runs));
    assert_eq!(format!("{:?}", a.stats), format!("{:?}", b.stats));
    // a run depends on (seed, index) only, not on the campaign's size…
    let c = campaign(&sc, 5, 2, 42);
    assert_eq!(format!("{:?}", c.runs), format!("{:?}", &a.runs[..5]));
    // …and the seed matters
    let d = campaign(&sc, 2, 2, 43);
    assert_ne!(d.runs[0].liftoff_err_arcsec, a.runs[0].liftoff_err_arcsec);
    assert_ne!(d.runs[0].draw.run_seed, a.runs[0].draw.run_seed);
}

/// The sample σ of N Gaussian draws has relative spread 1/√(2(N−1)) (chi-square with N−1
/// degrees of freedom, large-N form); 3 of those is the band a seeded campaign must hit.
fn chi_band(n: usize) -> f64 {
    3.0 / (2.0 * (n as f64 - 1.0)).sqrt()
}

#[test]
fn liftoff_alignment_statistics_agree_with_theory() {
    const N: u64 = 300;
    let sc = Scenario::from_toml(DEFAULT_PAD, "paper-sway-north").expect("built-in pad case");
    let c = campaign(&sc, N, 2, 2024);
    let s = &c.stats;
    let n = c.runs.len();
    assert_eq!(n as u64, N);
    assert!(s.pad_only && s.flight.is_none());

    // Theory, derived here from the σ's and the mounting (default C_S^B: x_B = y_S,
    // y_B = −z_S): roll ≈ −b_a,y^B/g = b_a,zS/g, pitch ≈ b_a,x^B/g = b_a,yS/g;
    // yaw = the theodolite error.
    let p = AlignParams::from_flight(&sc.flight_software());
    let g = p.g_mps2();
    let sig_roll = sc.montecarlo.accel_bias_sigma_ug[2] * UG / g / ARCSEC;
    let sig_pitch = sc.montecarlo.accel_bias_sigma_ug[1] * UG / g / ARCSEC;
    let sig_yaw = sc.optical.azimuth_sigma_arcsec;
    let th = theory_sigma_arcsec(&sc);
    assert!((th[0] - sig_roll).abs() < 1e-9 && (th[1] - sig_pitch).abs() < 1e-9);
    assert_eq!(th[2], sig_yaw);
    // ALGORITHMS.md: 40 µg and 50 µg over local g are 8.26″ and 10.32″
    assert!((sig_roll - 8.26).abs() < 0.01 && (sig_pitch - 10.32).abs() < 0.01);

    // Other contribution: the 2″ gyro pulse. The propagated attitude lags the true angle by
    // the converter's residual, uniform over one pulse, so each axis carries an error of
    // σ = q_g/√12 (0.58″) independent of the drawn biases and optical error; it adds in
    // quadrature. (The initial error at fine start has decayed by exp(−ζω_n·400 s) ≈ 2e−4;
    // the constant gyro bias leaves no steady error in the type-2 loop.)
    let q_g = sc.imu.gyro_quantum_arcsec;
    let sig_q = q_g / 12f64.sqrt();
    let k = chi_band(n);
    for (name, a, sig) in [
        ("roll", &s.roll, sig_roll),
        ("pitch", &s.pitch, sig_pitch),
        ("yaw", &s.yaw, sig_yaw),
    ] {
        // the drawn offsets themselves follow the input σ
        assert!(
            (a.theory.sigma / sig - 1.0).abs() < k,
            "{name}: σ of the drawn offsets {:.3}″ vs {sig:.3}″ (band ±{:.0} %)",
            a.theory.sigma,
            100.0 * k
        );
        // the measured errors: σ² = σ_theory² + q²/12
        let expect = (sig * sig + sig_q * sig_q).sqrt();
        println!(
            "{name}: measured σ {:.3}″, theory {sig:.3}″ (with the gyro pulse {expect:.3}″), band ±{:.0} %; 3σ {:.2}″ vs {:.2}″; mean {:.3}″ vs {:.3}″",
            a.measured.sigma,
            100.0 * k,
            a.measured.three_sigma,
            3.0 * expect,
            a.measured.mean,
            a.theory_mean
        );
        assert!(
            (a.measured.sigma / expect - 1.0).abs() < k,
            "{name}: measured σ {:.3}″ vs theory {expect:.3}″ (band ±{:.0} %)",
            a.measured.sigma,
            100.0 * k
        );
        // the mean: the nominal offset, within 3 standard errors
        assert!(
            (a.measured.mean - a.theory_mean).abs() < 3.0 * expect / (n as f64).sqrt(),
            "{name}: mean {:.3}″ vs {:.3}″",
            a.measured.mean,
            a.theory_mean
        );
        // ALGORITHMS.md: after settling the attitude is within 4″ beyond the offsets, every run
        assert!(
            a.residual.max_abs < 4.0,
            "{name}: a run ends {:.2}″ beyond its theoretical offset",
            a.residual.max_abs
        );
    }
    // the nominal offsets are the paper's (positive with this mounting, ALGORITHMS.md)
    assert!((s.roll.theory_mean - 8.26).abs() < 0.01 && (s.pitch.theory_mean - 10.32).abs() < 0.01);
}

#[test]
fn the_command_writes_runs_stats_and_report() {
    let scratch = Scratch::new("mc-cmd");
    let dir = scratch.path();
    let scen = dir.join("short.toml");
    std::fs::write(
        &scen,
        "[run]\npad_duration_s = 45.0\nflight_duration_s = 0.0\n[montecarlo]\nseed = 5\n",
    )
    .expect("write scenario");
    let out = dir.join("out");
    let args = MonteCarloArgs {
        scenario: Some(scen),
        runs: 6,
        threads: Some(2),
        out: Some(out.clone()),
        seed: None,
        pad_only: false,
        filter: None,
        shard: None,
    };
    run_command(&args).expect("montecarlo command");
    let csv = std::fs::read_to_string(out.join("runs.csv")).expect("runs.csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], RUNS_HEADER);
    assert_eq!(lines.len(), 7);
    let cols = RUNS_HEADER.split(',').count();
    for (i, l) in lines[1..].iter().enumerate() {
        assert_eq!(l.split(',').count(), cols, "row {i}");
        assert!(l.starts_with(&format!("{i},")), "row {i} is run {i}");
    }
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("stats.json")).expect("stats"))
            .expect("stats.json is JSON");
    assert_eq!(stats["runs"], 6);
    assert_eq!(stats["seed"], 5);
    assert!(stats["roll"]["measured"]["sigma"].as_f64().is_some());
    assert!(stats["flight"].is_null());
    let html = std::fs::read_to_string(out.join("montecarlo.html")).expect("report");
    // three error histograms and three residual histograms, each counting every run
    assert_eq!(html.matches("<svg").count(), 6);
    assert_eq!(html.matches("<figure data-points=\"6\">").count(), 6);
    // numbers to their unit's precision (arcsec 2 decimals), ticks without spurious decimals
    common::pages::assert_table_numbers(&html, "montecarlo.html");
    for f in common::pages::blocks(&html, "<figure", "</figure>") {
        common::pages::assert_tick_labels(f, "montecarlo histogram");
    }
}

fn padnav(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_padnav"))
        .args(args)
        .output()
        .expect("run padnav")
}

#[test]
fn bad_montecarlo_sections_are_errors_naming_the_key() {
    let scratch = Scratch::new("mc-bad");
    let dir = scratch.path();
    for (text, key) in [
        (
            "[montecarlo]\ngyro_sigma_degph = [1, 1, 1]\n",
            "gyro_sigma_degph",
        ),
        (
            "[montecarlo]\ngyro_bias_sigma_degph = [0.2, 0.4, -0.5]\n",
            "montecarlo.gyro_bias_sigma_degph[2]",
        ),
        (
            "[montecarlo]\noptical_azimuth_sigma_arcsec = -1.0\n",
            "montecarlo.optical_azimuth_sigma_arcsec",
        ),
    ] {
        let p = dir.join("bad.toml");
        std::fs::write(&p, text).expect("write scenario");
        let o = padnav(&[
            "montecarlo",
            "--runs",
            "2",
            "--scenario",
            p.to_str().expect("utf-8 path"),
            "--out",
            dir.join("out").to_str().expect("utf-8 path"),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{text}: accepted");
        assert!(err.contains(key), "{text}: `{err}` does not name {key}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let o = padnav(&["montecarlo", "--runs", "0", "--out", "/nonexistent/x"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--runs"));
}

/// The consistency scenarios shipped in config/scenarios (the datasheet's zero-mean
/// population).
fn consistency_scenario(file: &str) -> Scenario {
    let path = format!("{}/../config/scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("shipped scenario");
    Scenario::from_toml(&text, &path).expect("valid scenario")
}

/// Issue 18, consistency of the handoff covariance, for every filter, on the datasheet's
/// population (config/scenarios/consistency-pad.toml), 150 runs each (the 1000-run
/// figures are the campaign's, README): the mean NEES of the attitude lies inside the
/// two-sided 95 % χ² bound of its run count (χ²(3N)/N: 2.62 … 3.40 for N = 150; a claim
/// off by a factor s in σ moves the mean NEES to 3/s², out of the bound for s outside
/// 0.94 … 1.07), and per axis the RMS error over the claimed 1σ is within 0.8 … 1.25 (the
/// sample RMS of 150 draws has relative spread 1/√(2·150) = 5.8 %: a right claim lands in
/// 0.83 … 1.17 at 3σ). The scheduled PI loop's 99th-percentile attitude settling (4″ band)
/// is ≤ 60 s and the same campaign's liftoff dispersion is the paper loop's within 10 %
/// (same draws, same steady state).
#[test]
fn every_filters_handoff_covariance_is_consistent_with_its_errors() {
    const N: u64 = 150;
    let base = consistency_scenario("consistency-pad.toml");
    let mut sigma_pi = [0.0; 3];
    for filter in [FilterKind::Pi, FilterKind::PiScheduled, FilterKind::Kf] {
        let mut sc = base.clone();
        sc.alignment.filter = filter;
        let c = campaign(&sc, N, 2, 18);
        let k = &c.stats.consistency;
        let [lo, hi] = nees_bound(N as usize, 3.0);
        println!(
            "{filter:?}: mean NEES {:.3} (bound {lo:.3} … {hi:.3}); RMS/claimed N {:.3} E {:.3} D {:.3}; settling p50 {:.1} s p99 {:.1} s max {:.1} s",
            k.handoff_nees_mean,
            k.handoff_axes[0].rms_ratio,
            k.handoff_axes[1].rms_ratio,
            k.handoff_axes[2].rms_ratio,
            k.settling_p50_s,
            k.settling_p99_s,
            k.settling_max_s
        );
        assert_eq!(k.handoff_without_covariance, 0, "{filter:?}");
        assert!(
            (lo..=hi).contains(&k.handoff_nees_mean),
            "{filter:?}: mean NEES {} outside {lo} … {hi}",
            k.handoff_nees_mean
        );
        for (axis, a) in k.handoff_axes.iter().enumerate() {
            assert!(
                (0.8..=1.25).contains(&a.rms_ratio),
                "{filter:?} axis {axis}: RMS {}″ against claimed {}″",
                a.measured_rms,
                a.claimed_sigma
            );
        }
        assert_eq!(k.not_settled, 0, "{filter:?}");
        let s = &c.stats;
        let sig = [
            s.roll.measured.sigma,
            s.pitch.measured.sigma,
            s.yaw.measured.sigma,
        ];
        match filter {
            FilterKind::Pi => sigma_pi = sig,
            FilterKind::PiScheduled => {
                assert!(
                    k.settling_p99_s <= 60.0,
                    "p99 settling {} s",
                    k.settling_p99_s
                );
                for i in 0..3 {
                    assert!(
                        (sig[i] / sigma_pi[i] - 1.0).abs() < 0.1,
                        "axis {i}: σ {} vs the paper loop's {}",
                        sig[i],
                        sigma_pi[i]
                    );
                }
            }
            FilterKind::Kf => {}
        }
    }
}

/// Issue 18, the navigation's covariance: on the datasheet's population with the Naro-1-like
/// flight (config/scenarios/consistency-naro1.toml, 200 runs), the claimed 1σ of position and
/// velocity at separation matches the campaign's dispersion (sample σ) within 20 % per axis.
/// The sample σ of 200 runs has relative spread 1/√(2·199) = 5 %; the claim comes from the
/// handoff's covariance (its tilt/accel-bias correlation included) through the INS error
/// model, with no knowledge of the draws.
#[test]
fn the_navigations_claimed_sigma_at_separation_matches_the_flight_dispersion() {
    const N: u64 = 200;
    let sc = consistency_scenario("consistency-naro1.toml");
    let c = campaign(&sc, N, 2, 18);
    let k = &c.stats.consistency;
    let (p, v) = (
        k.nav_pos_axes.expect("a flight campaign"),
        k.nav_vel_axes.expect("a flight campaign"),
    );
    for (what, axes) in [("position", p), ("velocity", v)] {
        for (i, a) in axes.iter().enumerate() {
            println!(
                "{what} {}: claimed 1σ {:.4}, dispersion σ {:.4} (RMS {:.4}): σ/claimed {:.3}",
                ["N", "E", "D"][i],
                a.claimed_sigma,
                a.measured_sigma,
                a.measured_rms,
                a.sigma_ratio
            );
            assert!(
                (0.8..=1.2).contains(&a.sigma_ratio),
                "{what} axis {i}: dispersion {} against claimed {}",
                a.measured_sigma,
                a.claimed_sigma
            );
        }
    }
}
