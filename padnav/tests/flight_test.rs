//! The flight-test view (issue 23): the GPS receiver's fixes against the navigation and the
//! truth on the default mission, bounded by the GPS error model of `[gps]`; the filtered
//! residuals at liftoff within the paper's 4″; a GPS outage and GPS faults counted, shown,
//! and leaving the navigation byte for byte as it was.

use padnav::chain::{decode, Outcome};
use padnav_config::Scenario;
use padnav_runtime::Mode;

mod common;
use common::{run_dir, run_fast, run_summary, unstamped, Scratch};

fn default_mission() -> Scenario {
    Scenario::from_toml(padnav::scenario::DEFAULT_MISSION, "default").expect("default mission")
}

/// On the default mission (GPS: 1 Hz, 0.1 s latency, white 10 m and 0.1 m/s per axis, a
/// Gauss-Markov bias of 20 m and 300 s), the INS − GPS differences and the INS − truth
/// errors at the same fixes differ by the GPS's own error, (INS − GPS) − (INS − truth) =
/// truth − GPS, which the error model bounds; the residuals' view at liftoff is within 4″.
#[test]
fn ins_minus_gps_agrees_with_ins_minus_truth_within_the_gps_accuracy() {
    let sc = default_mission();
    let rec = padnav::chain::threads::run_threads(&sc, Mode::Fast).expect("the chain runs");
    let o = Outcome::from_recording(&rec, &sc);
    let f = &o.flight_test;
    // fix epochs every 100 samples from power-on, each published 10 samples later; in
    // flight (samples 43001..=97000) the epochs 43100..=96900 are published: 539 fixes
    assert_eq!(f.tally.compared, 539, "{:?}", f.tally);
    assert_eq!(f.tally.unmatched, 0);
    assert_eq!(
        (f.tally.no_fix, f.tally.inconsistent, f.tally.stale),
        (0, 0, 0)
    );
    let names = ["altitude", "speed", "vertical angle", "horizontal angle"];
    for (i, q) in f.quantities.iter().enumerate() {
        let d = q.ins_minus_gps_stat().expect("INS − GPS");
        let e = q.gps_error_stat().expect("GPS − truth");
        let n = q.gps_error_normalized_stat().expect("normalized");
        eprintln!(
            "{}: INS − GPS RMS {:.4} max {:.4}; INS − truth RMS {:.4}; GPS − truth RMS {:.4} = {:.3}σ, max {:.2}σ over {} fixes",
            names[i],
            d.rms,
            d.max_abs,
            q.ins_minus_truth_stat().unwrap().rms,
            e.rms,
            n.rms,
            q.max_gps_error_sigmas,
            n.n
        );
        // every fix: |(INS − GPS) − (INS − truth)| = |GPS − truth| ≤ 5σ of the model
        // (P(|N(0,1)| > 5) = 5.7e-7 a fix, 1.3e-3 over the 4 × 539)
        assert!(
            q.max_gps_error_sigmas <= 5.0,
            "{}: {}σ",
            names[i],
            q.max_gps_error_sigmas
        );
        // the speed and the angles carry only the white velocity noise: the RMS of the
        // normalized error over N ≈ 500 fixes has sd √(1/(2N)) = 0.032; 5σ: 0.16
        if i > 0 {
            assert!((n.rms - 1.0).abs() < 0.16, "{}: {}σ RMS", names[i], n.rms);
        }
    }
    // the altitude error is the GPS's down error: bias b (σb = 20 m, φ = exp(−1 s/300 s))
    // plus white w (σw = 10 m). Over 540 s the bias has two independent values, so its RMS
    // is no test; its change between fixes is: var(Δe) = 2σw² + 2σb²(1 − φ) = 202.7 m²,
    // σ_Δ = 14.24 m; the lag-1 correlation of Δe is −σw²/var = −0.49, so the RMS of 538
    // steps has a relative sd √((1 + 2·0.49²)/(2·538)) = 3.7 %: 5σ = 19 %
    let step = f.quantities[0].gps_error_step_stat().expect("steps");
    let sigma_step = (2.0 * 100.0 + 2.0 * 400.0 * (1.0 - (-1.0f64 / 300.0).exp())).sqrt();
    assert!(
        (step.rms / sigma_step - 1.0).abs() < 0.19,
        "altitude error step RMS {} m, model {sigma_step} m",
        step.rms
    );
    // the paper's flight test: the filtered residuals within 4″ at liftoff. The reference's
    // quantization (one 1.7 mm/s pulse over the 1 s window is 1.7e-3/9.797 rad = 35.8″ of
    // tilt) reaches e_f through the LPF; the mission's 5 s LPF (τ-compensated gains, the
    // paper's ζ and ω_n) holds it inside the paper's band, and the integrator drives the
    // residual's mean to zero
    let m = f
        .residual_mean_before_liftoff_arcsec()
        .expect("residual mean");
    let at = f
        .residual_at_liftoff_arcsec(o.handoff.as_ref())
        .expect("residual at liftoff");
    eprintln!("e_f at liftoff {at:?}″, 10 s mean {m:?}″");
    for i in 0..3 {
        assert!(m[i].abs() < 4.0, "axis {i}: 10 s mean residual {}″", m[i]);
        assert!(
            at[i].abs() < 4.0,
            "axis {i}: residual at liftoff {}″",
            at[i]
        );
    }
}

fn run(scratch: &Scratch, name: &str, text: &str) -> (String, std::path::PathBuf) {
    let p = scratch.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    let out_dir = scratch.join(format!("runs-{name}"));
    let out = run_fast(&p, &out_dir);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    // faults detected make a DEGRADED run (exit 4); the products exist either way
    assert!(
        matches!(out.status.code(), Some(0) | Some(4)),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (stdout, run_dir(&out_dir))
}

/// A GPS outage and GPS faults — messages dropped, corrupted (CRC), and a position jump
/// (`spike` of 500 m on `h_m`, which leaves the geodetic and ECEF positions apart) — are
/// counted where they are seen (the accounting's gaps and CRC failures, the flight test's
/// no-fix and inconsistent fixes), shown in the outcome, summary.json and the report, and
/// leave every navigation state byte for byte as without them.
#[test]
fn gps_outage_and_faults_are_counted_shown_and_change_nothing_in_the_navigation() {
    let scratch = Scratch::new("flight-test");
    let base = padnav::scenario::DEFAULT_MISSION;
    let faulty = format!(
        "{base}\n[gps]\noutages = [[600.0, 620.0]]\n\n\
         [[faults]]\ntarget = \"gps/fix\"\nkind = \"drop\"\nparams = {{ p = 0.1 }}\nstart_s = 450.0\nend_s = 550.0\n\n\
         [[faults]]\ntarget = \"gps/fix\"\nkind = \"corrupt\"\nparams = {{ p = 0.1 }}\nstart_s = 650.0\nend_s = 750.0\n\n\
         [[faults]]\ntarget = \"gps/fix\"\nkind = \"spike\"\nparams = {{ field = \"h_m\", magnitude = 500.0 }}\nstart_s = 800.0\nend_s = 850.0\n"
    );
    let (_, clean_dir) = run(&scratch, "clean", base);
    let (stdout, dir) = run(&scratch, "faulty", &faulty);
    let summary = run_summary(&dir);
    let injected: Vec<u64> = summary["faults"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["injected"].as_u64().unwrap())
        .collect();
    eprintln!("injected {injected:?}");
    assert_eq!(injected.len(), 3);
    assert!(injected[0] > 0 && injected[1] > 0, "{injected:?}");
    // the spike's window [800, 850) s holds the fixes of epochs 800..=849 s
    assert_eq!(injected[2], 50);
    let ft = &summary["flight_test"];
    eprintln!("{}", serde_json::to_string(&ft["gps"]).unwrap());
    // the outage [600, 620) s: the epochs 600..=619 s publish no fix
    assert_eq!(ft["gps"]["no_fix"], 20);
    assert_eq!(ft["gps"]["inconsistent"].as_u64(), Some(injected[2]));
    // a message that fails its CRC is missing from the sequence too
    assert_eq!(ft["gps_gaps"].as_u64(), Some(injected[0] + injected[1]));
    assert_eq!(ft["gps_corrupt"].as_u64(), Some(injected[1]));
    // 970 epochs published (0..=969 s); what reached the ground intact is counted once
    let g = &ft["gps"];
    let n = |k: &str| g[k].as_u64().unwrap();
    assert_eq!(n("messages") + injected[0] + injected[1], 970);
    assert_eq!(
        n("fixes"),
        n("messages") - n("no_fix") - n("inconsistent") - n("stale") - n("non_finite")
    );
    // shown: the outcome's line, the report's table
    let line = stdout
        .lines()
        .find(|l| l.starts_with("gps: "))
        .unwrap_or_else(|| panic!("no gps line:\n{stdout}"));
    for want in [
        "20 no fix (outage)".to_string(),
        format!("{} inconsistent", injected[2]),
        format!(
            "missing {} ({} of them arrived corrupt)",
            injected[0] + injected[1],
            injected[1]
        ),
    ] {
        assert!(line.contains(&want), "`{want}` not in `{line}`");
    }
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(
        html.contains("20 without a fix")
            && html.contains(&format!("{} inconsistent", injected[2])),
        "the report's flight-test table names the refusals"
    );
    // the navigation does not use the GPS: every state as without the faults
    let a = decode(&padnav_telemetry::read_run_recording(&clean_dir).unwrap());
    let b = decode(&padnav_telemetry::read_run_recording(&dir).unwrap());
    assert_eq!(a.nav.len(), 54_000);
    assert_eq!(a.nav.len(), b.nav.len());
    for (i, (x, y)) in a.nav.iter().zip(&b.nav).enumerate() {
        assert_eq!(unstamped(x), unstamped(y), "nav state {i} differs");
    }
}
