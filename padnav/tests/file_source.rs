//! The sensor's file source (issue 15): the files `padnav fly --imu-csv` writes for the
//! default mission, replayed through the five processes, give the simulated chain's
//! navigation states byte for byte and its handoff; without the truth file the run still
//! produces every product and prints no error against truth.

use padnav::chain::decode;
use padnav::chain::processes::run_processes;
use padnav_config::{Scenario, SourceKind};
use padnav_runtime::Mode;

mod common;
use common::{assert_success, padnav, run_dir, run_fast, run_summary, unstamped, Scratch};

/// `padnav fly --imu-csv <dir>/imu.csv` on the built-in default mission; the replay
/// scenario it wrote beside it.
fn fly_files(scratch: &Scratch) -> std::path::PathBuf {
    let imu = scratch.join("imu.csv");
    let out = padnav()
        .args(["fly", "--imu-csv"])
        .arg(&imu)
        .output()
        .expect("padnav fly runs");
    assert_success(&out, "padnav fly");
    for f in [
        "imu.csv",
        "imu-optical.csv",
        "imu-truth.csv",
        "imu-gps.csv",
        "imu-scenario.toml",
    ] {
        assert!(scratch.join(f).is_file(), "{f} written");
    }
    scratch.join("imu-scenario.toml")
}

/// The simulated chain in fast mode against the file chain in `file_mode`: every
/// navigation state and the handoff byte for byte (transport stamps aside).
fn file_chain_reproduces_the_simulated_chain(file_mode: Mode) {
    let scratch = Scratch::new("file-source");
    let scen = fly_files(&scratch);
    let sim = Scenario::from_toml(padnav::scenario::DEFAULT_MISSION, "default").unwrap();
    let file = padnav::scenario::load(Some(&scen), "", "").expect("replay scenario");
    assert_eq!(file.sensor.source, SourceKind::File);
    // the timeline the file gives is the mission's: liftoff at 430 s, 540 s of flight
    assert_eq!(
        (file.pad_samples(), file.flight_samples()),
        (sim.pad_samples(), sim.flight_samples())
    );
    let runs = scratch.join("runs");
    let a = run_processes(&sim, Mode::Fast, &runs, false).expect("simulated chain");
    let b = run_processes(&file, file_mode, &runs, false).expect("file chain");
    let a = decode(&a.recording().expect("recording"));
    let b = decode(&b.recording().expect("recording"));
    let n = sim.flight_samples() as usize;
    assert_eq!(a.nav.len(), n, "simulated chain: every flight sample");
    assert_eq!(b.nav.len(), n, "file chain: every flight sample");
    for i in 0..n {
        assert_eq!(
            unstamped(&a.nav[i]),
            unstamped(&b.nav[i]),
            "nav state {i} differs"
        );
    }
    assert_eq!(
        unstamped(a.handoff.as_ref().expect("handoff (sim)")),
        unstamped(b.handoff.as_ref().expect("handoff (file)")),
        "the handoff differs"
    );
}

#[test]
fn the_file_chain_reproduces_the_simulated_chain_byte_for_byte() {
    file_chain_reproduces_the_simulated_chain(Mode::Fast);
}

/// The file chain paced in real time (the sensor publishes each row at its instant): the
/// same states and handoff as the simulated chain. It takes the mission's 970 s of wall
/// time, so it is run on demand:
/// `cargo test --release -p padnav --test file_source -- --ignored`.
#[test]
#[ignore = "real time: 970 s of wall time"]
fn in_real_time_the_file_chain_reproduces_the_simulated_chain_byte_for_byte() {
    file_chain_reproduces_the_simulated_chain(Mode::Realtime);
}

#[test]
fn without_truth_every_product_is_produced_and_no_truth_error_is_printed() {
    let scratch = Scratch::new("file-source");
    let scen = fly_files(&scratch);
    let text = std::fs::read_to_string(&scen).unwrap();
    let no_truth: String = text
        .lines()
        .filter(|l| !l.starts_with("truth_csv"))
        .map(|l| format!("{l}\n"))
        .collect();
    let scen = scratch.join("no-truth.toml");
    std::fs::write(&scen, no_truth).unwrap();
    let out = run_fast(&scen, &scratch.join("runs"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "padnav run: {stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("no truth (errors against truth unavailable)"),
        "{stdout}"
    );
    assert!(stdout.contains("verdict: NOMINAL"), "{stdout}");
    // every product: the alignment with its uncertainty, the trajectory, the orbit,
    // latency, accounting
    for want in [
        "alignment at liftoff (its own estimate): roll",
        "1σ tilt",
        "navigation integrated samples 43001..=97000 (54000 states)",
        "orbit (navigation; truth unavailable): perigee",
        "latency (µs)",
        "sequence accounting",
    ] {
        assert!(stdout.contains(want), "`{want}` missing:\n{stdout}");
    }
    // and no number against truth
    for line in stdout.lines() {
        let l = line.to_lowercase();
        if l.contains("truth") || l.contains("estimated − true") {
            assert!(
                l.contains("unavailable") || l.contains("unknown"),
                "a truth comparison printed: {line}"
            );
        }
    }
    assert!(!stdout.contains("estimated − true"), "{stdout}");
    assert!(!stdout.contains("orbit (nav / truth)"), "{stdout}");
    // issue 23: the flight-test view from the GPS file, without truth: the residuals at
    // liftoff and INS − GPS per quantity, printed, in summary.json and as Figs. 13–20
    for want in [
        "flight test: filtered residuals e_f at liftoff",
        "INS − GPS altitude: RMS",
        "INS − GPS speed: RMS",
        "INS − GPS vertical flight path angle: RMS",
        "INS − GPS horizontal flight path angle: RMS",
    ] {
        assert!(stdout.contains(want), "`{want}` missing:\n{stdout}");
    }
    assert!(!stdout.contains("INS − truth") && !stdout.contains("true alignment error"));
    let dir = run_dir(&scratch.join("runs"));
    let summary = run_summary(&dir);
    let ft = &summary["flight_test"];
    // the file's 970 fixes (0..=969 s), the 539 in flight compared
    assert_eq!(ft["gps"]["fixes"], 970, "{ft}");
    assert_eq!(ft["gps"]["compared"], 539, "{ft}");
    assert!(ft["residual_at_liftoff_arcsec"].is_array(), "{ft}");
    assert!(ft["true_alignment_error_arcsec"].is_null(), "{ft}");
    for (q, v) in ft["quantities"].as_object().unwrap() {
        let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
        assert!(
            keys.iter().any(|k| k.starts_with("ins_minus_gps_rms_")),
            "{q}: {keys:?}"
        );
        assert!(
            !keys
                .iter()
                .any(|k| k.contains("truth") || k.contains("gps_error")),
            "{q}: a truth-based number without truth: {keys:?}"
        );
    }
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    for id in padnav::report::FLIGHT_TEST_IDS {
        let at = html
            .find(&format!("id=\"{id}\""))
            .unwrap_or_else(|| panic!("{id} missing"));
        let tag = &html[at..at + html[at..].find('>').unwrap()];
        let n: usize = tag
            .split("data-points=\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or(0);
        assert!(n > 0, "{id} has no data: {tag}");
    }
    // without truth the figures draw no INS − truth line and the residual is not set
    // against a true error
    for id in padnav::report::FLIGHT_TEST_TRUTH_IDS {
        assert!(
            html.contains(&format!("<p id=\"{id}\" data-points=\"0\"")),
            "{id}"
        );
    }
    // Figs. 17–20 draw INS − GPS alone (one measured series: no INS − truth line), and the
    // metrics table has no INS − truth column
    for id in [
        "fig-ft-altitude",
        "fig-ft-speed",
        "fig-ft-vertical-angle",
        "fig-ft-horizontal-angle",
    ] {
        assert!(
            html.contains(&format!("id=\"{id}\" data-points=\"")),
            "{id}"
        );
        let at = html.find(&format!("id=\"{id}\"")).unwrap();
        let tag = &html[at..at + html[at..].find('>').unwrap()];
        assert!(tag.contains("data-series=\"1\""), "{id}: {tag}");
    }
    assert!(
        !html.contains("<th>INS − truth RMS<"),
        "an INS − truth column without truth"
    );
}

/// Bad input: a gap (4 rows removed from the flight) runs, DEGRADED (exit 4), naming the
/// gap and its line, every receiver counting the 4 samples; a malformed row is refused before
/// anything starts (exit 2) naming the file and line.
#[test]
fn a_gap_is_counted_and_degrades_the_verdict_and_a_bad_row_is_refused() {
    let scratch = Scratch::new("file-source");
    let scen = fly_files(&scratch);
    let text = std::fs::read_to_string(&scen).unwrap();
    let imu = std::fs::read_to_string(scratch.join("imu.csv")).unwrap();
    // lines 50002..=50005 are samples 50001..=50004 (line 1 is the header)
    let gap: String = imu
        .lines()
        .enumerate()
        .filter(|(i, _)| !(50_001..50_005).contains(i))
        .map(|(_, l)| format!("{l}\n"))
        .collect();
    std::fs::write(scratch.join("imu-gap.csv"), gap).unwrap();
    let bad: String = imu
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 59_999 {
                "599.99,abc,0,0,0,0,0\n".to_string()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    std::fs::write(scratch.join("imu-bad.csv"), bad).unwrap();
    let run = |imu_file: &str| {
        let s = scratch.join(format!("{imu_file}.toml"));
        std::fs::write(
            &s,
            text.replace(
                "imu_csv = \"imu.csv\"",
                &format!("imu_csv = \"{imu_file}\""),
            ),
        )
        .unwrap();
        let out = run_fast(&s, &scratch.join("runs"));
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (code, stdout, stderr) = run("imu-gap.csv");
    assert_eq!(code, Some(4), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("1 gaps, 4 samples missing (first before line 50002"),
        "{stdout}"
    );
    assert!(stdout.contains("verdict: DEGRADED"), "{stdout}");
    for who in ["alignment", "navigation"] {
        assert!(
            stdout
                .lines()
                .any(|l| l.contains(who) && l.contains("gap") && l.trim_end().ends_with(" 4")),
            "{who} counts the 4 samples:\n{stdout}"
        );
    }
    let (code, stdout, stderr) = run("imu-bad.csv");
    assert_eq!(code, Some(2), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("imu-bad.csv:60000:") && stderr.contains("not a number"),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
}
