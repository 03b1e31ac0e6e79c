//! Honest outcomes at the edges (issue 13), through the real processes as a user runs them:
//! `padnav run …`, its exit status, and its `summary.json` (`verdict`, `reasons`). Each test
//! asserts the verdict, the exit code and the named reason of one class of edge.

use serde_json::Value;
use std::path::{Path, PathBuf};

mod common;
use common::{all_output, padnav, quiet_mission, run_summary, scenario_file, Scratch};

/// Exit statuses of `padnav run` (README "Verdicts and exit codes").
const EXIT_NOMINAL: i32 = 0;

/// One `padnav run` of the default mission (fast mode) with the given faults.
struct Outcome {
    code: Option<i32>,
    text: String,
    stderr: String,
    summary: Value,
}

impl Outcome {
    /// The run ended with `verdict`, exit status `code`.
    fn assert_verdict(&self, verdict: &str, code: i32) {
        assert_eq!(self.code, Some(code), "{}", self.text);
        assert_eq!(self.summary["verdict"], verdict, "{}", self.text);
    }
}

/// The reason of `summary.json` for the check `check`.
fn reason<'a>(summary: &'a Value, check: &str) -> Option<&'a Value> {
    summary["reasons"]
        .as_array()
        .expect("reasons")
        .iter()
        .find(|r| r["check"] == check)
}

fn padnav_run(scratch: &Scratch, tag: &str, args: &[&str]) -> Outcome {
    let out_dir = scratch.join(tag);
    let out = padnav()
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .expect("start padnav run");
    let text = all_output(&out);
    let summary = run_folder(&out_dir)
        .map(|d| d.join("summary.json"))
        .and_then(|p| std::fs::read_to_string(p).ok())
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(Value::Null);
    Outcome {
        code: out.status.code(),
        text,
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        summary,
    }
}

/// [`padnav_run`] of the 10 s mission (3 s coarse, 2 s fine, 5 s of flight) with `args`.
fn ten_second_run(scratch: &Scratch, tag: &str, args: &[&str]) -> Outcome {
    let scen = ten_second_mission(scratch);
    let scen = scen.to_str().expect("utf-8 path");
    padnav_run(scratch, tag, &[&["--scenario", scen], args].concat())
}

fn run_folder(out: &Path) -> Option<PathBuf> {
    std::fs::read_dir(out)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.is_dir())
}

fn num(v: &Value, path: &[&str]) -> f64 {
    path.iter()
        .fold(v, |v, k| &v[*k])
        .as_f64()
        .unwrap_or_else(|| panic!("summary.json has no number at {path:?}: {v}"))
}

/// The handoff's attitude errors (roll, pitch, yaw; arcsec) and the position error at
/// separation (N, E, D; m).
fn results(o: &Outcome) -> ([f64; 3], [f64; 3]) {
    let s = &o.summary;
    (
        [
            "roll_error_arcsec",
            "pitch_error_arcsec",
            "yaw_error_arcsec",
        ]
        .map(|k| num(s, &["alignment", k])),
        [
            "position_error_n_m",
            "position_error_e_m",
            "position_error_d_m",
        ]
        .map(|k| num(s, &["navigation", k])),
    )
}

/// Issue 13: a service killed before its first checkpoint restarts cold — the navigation on
/// the pad (it had not started integrating) waits for the handoff again, the alignment
/// starts over from coarse alignment on the sensor's history — and the run ends NOMINAL
/// within 1″ of the fault-free handoff and 1 m of its separation (the bounds).
#[test]
fn a_service_killed_before_its_first_checkpoint_restarts_cold_and_the_run_is_nominal() {
    let scratch = Scratch::new("honest");
    let free = padnav_run(&scratch, "free", &[]);
    assert_eq!(free.code, Some(EXIT_NOMINAL), "{}", free.text);
    let (h0, p0) = results(&free);
    for (tag, fault) in [
        ("nav200", "navigation:kill:at_s=200,restart=true"),
        ("align0", "alignment:kill:at_s=0,restart=true"),
    ] {
        let o = padnav_run(&scratch, tag, &["--fault", fault]);
        assert_eq!(o.code, Some(EXIT_NOMINAL), "{fault}: {}", o.text);
        assert_eq!(o.summary["verdict"], "NOMINAL", "{fault}: {}", o.text);
        let restarted = o.summary["reasons"]
            .as_array()
            .expect("reasons")
            .iter()
            .any(|r| {
                r["check"] == "services"
                    && r["detail"]
                        .as_str()
                        .is_some_and(|d| d.contains("restarted 1×"))
            });
        assert!(
            restarted,
            "{fault}: the restart is not among the reasons: {}",
            o.summary["reasons"]
        );
        let (h, p) = results(&o);
        for i in 0..3 {
            assert!(
                (h[i] - h0[i]).abs() < 1.0,
                "{fault}: handoff axis {i}: {} against {}″",
                h[i],
                h0[i]
            );
            assert!(
                (p[i] - p0[i]).abs() < 1.0,
                "{fault}: separation axis {i}: {} against {} m",
                p[i],
                p0[i]
            );
        }
    }
}

/// Issue 13: losing the optical azimuth entirely (2.2° of yaw error, 89 km at separation in
/// the run) is no longer silent: the alignment flags its gyrocompass fallback in its
/// states and handoff (AZIMUTH_GYROCOMPASS), and the run is DEGRADED (exit 4) naming it.
#[test]
fn a_lost_theodolite_degrades_the_run_and_the_alignment_flags_its_gyrocompass_azimuth() {
    let scratch = Scratch::new("honest");
    let o = padnav_run(
        &scratch,
        "optical",
        &["--fault", "optical/azimuth:drop:p=1"],
    );
    o.assert_verdict("DEGRADED", 4);
    let optical = reason(&o.summary, "optical").expect("an optical check");
    assert_eq!(optical["ok"], false);
    let d = optical["detail"].as_str().unwrap_or("");
    assert!(
        d.contains("gyrocompass") && d.contains("the alignment flagged it"),
        "the optical reason does not say the alignment flagged its fallback: {d}"
    );
}

/// The navigation's last state of the run under `dir` (its `navigation.json`).
fn last_nav_state(dir: &std::path::Path) -> Value {
    let d = run_folder(dir).expect("run folder");
    let v: Value = serde_json::from_str(
        &std::fs::read_to_string(d.join("navigation.json")).expect("navigation.json"),
    )
    .expect("navigation.json");
    v["last_state"].clone()
}

/// The two runs' navigations end on the same sample with the same position and velocity,
/// bit for bit.
fn assert_same_separation(a: &std::path::Path, b: &std::path::Path) {
    let (a, b) = (last_nav_state(a), last_nav_state(b));
    assert_eq!(a["sample_seq"], b["sample_seq"]);
    assert_eq!(
        a["r_e_m"], b["r_e_m"],
        "position at separation, bit for bit"
    );
    assert_eq!(
        a["v_e_mps"], b["v_e_mps"],
        "velocity at separation, bit for bit"
    );
}

/// A 10 s mission (3 s coarse, 2 s fine, 5 s of flight) written where the processes read
/// it.
fn ten_second_mission(scratch: &Scratch) -> PathBuf {
    scenario_file(scratch, &common::ten_second_mission(), "ten-seconds")
}

/// Issue 13, noise: a failing run — a navigation executable that exits at once
/// (`--service-exe navigation=/bin/false`: FAILED, exit 5) — says each thing once on stderr:
/// the run's reason on the one `padnav: run FAILED` line, each service's own error on its
/// one `padnav-<service>:` line, no tracing ERROR line repeating either; and, stderr being a
/// pipe, no ANSI colour codes.
#[test]
fn a_failure_is_said_once_without_colour_codes_when_stderr_is_a_pipe() {
    let scratch = Scratch::new("honest-once");
    let o = ten_second_run(
        &scratch,
        "false",
        &["--service-exe", "navigation=/bin/false"],
    );
    o.assert_verdict("FAILED", 5);
    let reason = reason(&o.summary, "sequence")
        .and_then(|r| r["detail"].as_str())
        .expect("the sequence check names the failure")
        .to_string();
    assert!(reason.contains("navigation exited"), "{reason}");
    // stderr alone: stdout prints the verdict with its reasons, first and last
    let err = o.stderr.as_str();
    assert_eq!(
        err.matches(reason.as_str()).count(),
        1,
        "the reason `{reason}` is not on stderr exactly once:\n{err}"
    );
    for line in err.lines() {
        if let Some((who, what)) = line.split_once(": ") {
            if who.starts_with("padnav-") {
                // each service's line once; its text nowhere else (two services stopped by
                // flightctl may say the same thing, each on its own line)
                assert_eq!(
                    err.lines().filter(|l| *l == line).count(),
                    1,
                    "said twice: `{line}`:\n{err}"
                );
                let own = err
                    .lines()
                    .filter(|l| {
                        l.starts_with("padnav-") && l.split_once(": ").map(|x| x.1) == Some(what)
                    })
                    .count();
                assert_eq!(
                    err.matches(what).count(),
                    own,
                    "said twice: `{what}`:\n{err}"
                );
            }
        }
    }
    assert!(!err.contains(" ERROR "), "{err}");
    assert!(!o.text.contains("\x1b["), "ANSI codes: {}", o.text);
}

/// Issue 13: `padnav run | head` — stdout closed before the run prints (EPIPE on every
/// write; `head` closes it after its lines, here it is closed before the first, so the
/// test does not depend on who is faster) — neither panics (exit 101 before) nor cuts the
/// run short: the run goes on, its products are written, its exit status is its verdict's
/// (NOMINAL, 0), and nothing is said about the closed pipe.
#[test]
fn a_reader_that_stops_early_does_not_break_the_run() {
    let scratch = Scratch::new("honest-head");
    let scen = ten_second_mission(&scratch);
    let out_dir = scratch.join("head");
    let mut child = padnav()
        .arg("run")
        .arg("--scenario")
        .arg(&scen)
        .arg("--out")
        .arg(&out_dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start padnav run");
    // the reader goes away at once: the read end closes
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("wait for padnav run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(EXIT_NOMINAL), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!stderr.to_lowercase().contains("broken pipe"), "{stderr}");
    let s = run_summary(&run_folder(&out_dir).expect("a run folder"));
    assert_eq!(s["verdict"], "NOMINAL");
}

/// Issue 13: the handoff carries the IMU counts of its own sample, so when that sample is
/// lost on its way to the navigation (`imu/samples>navigation:drop:p=1` in a window that
/// holds only sample h, at t = h·T) the navigation still references its counts there: it
/// starts at h + 1, loses no increment, and its last state is the fault-free one bit for
/// bit (the same reference counts give the same increments, and the drop changes nothing
/// else the navigation computes).
#[test]
fn a_lost_handoff_sample_costs_the_navigation_no_increment() {
    let scratch = Scratch::new("honest-handoff-sample");
    let free = ten_second_run(&scratch, "free", &[]);
    assert_eq!(free.code, Some(EXIT_NOMINAL), "{}", free.text);
    let h = num(&free.summary, &["alignment", "handoff_sample"]) as u64;
    // T = 10 ms (100 Hz); the window [h − ½, h + ½)·T holds sample h alone
    let fault = format!(
        "imu/samples>navigation:drop:p=1,start_s={},end_s={}",
        (h as f64 - 0.5) * 0.01,
        (h as f64 + 0.5) * 0.01
    );
    let o = ten_second_run(&scratch, "lost", &["--fault", &fault]);
    assert_eq!(o.code, Some(EXIT_NOMINAL), "{fault}: {}", o.text);
    assert_eq!(o.summary["faults"][0]["injected"], 1, "{fault}: {}", o.text);
    assert_eq!(o.summary["faults"][0]["detected"], 1, "{fault}: {}", o.text);
    assert_eq!(
        num(&o.summary, &["navigation", "first_sample"]) as u64,
        h + 1,
        "{}",
        o.text
    );
    let nav = &o.summary["service_counts"]["navigation"];
    assert_eq!(nav["lost_at_handoff"], 0, "{nav}");
    assert_eq!(nav["missing_in_flight"], 0, "{nav}");
    assert_eq!(
        nav["integrated"], free.summary["service_counts"]["navigation"]["integrated"],
        "{nav}"
    );
    assert_same_separation(&scratch.join("free"), &scratch.join("lost"));
}

/// Issue 13, a race seen under load: in fast mode an alignment that runs behind may publish
/// the handoff after the navigation has received every IMU sample; the navigation then ended
/// without it ("no navigation state was recorded", FAILED) although nothing was lost. Made
/// certain here with a delay that holds the handoff until the end of the stream
/// (`delay:samples=1` on a topic with one message: released when the stream ends): the
/// navigation waits for it — flightctl announces its end of stream only once the alignment has
/// ended — and integrates the flight from its history ring (`navigation.history_depth` 1000 ≥
/// the 500 flight samples of this mission), so its states equal the fault-free run's bit for
/// bit and the run is NOMINAL (the fault injected once, with no effect to detect).
#[test]
fn a_handoff_that_comes_after_the_last_sample_is_flown_from_the_history() {
    let scratch = Scratch::new("honest-late-handoff");
    let free = ten_second_run(&scratch, "free", &[]);
    assert_eq!(free.code, Some(EXIT_NOMINAL), "{}", free.text);
    let fault = "align/handoff>navigation:delay:samples=1";
    let o = ten_second_run(&scratch, "late", &["--fault", fault]);
    assert_eq!(o.code, Some(EXIT_NOMINAL), "{fault}: {}", o.text);
    assert_eq!(o.summary["faults"][0]["injected"], 1, "{fault}: {}", o.text);
    let h = num(&free.summary, &["alignment", "handoff_sample"]) as u64;
    assert_eq!(
        num(&o.summary, &["navigation", "first_sample"]) as u64,
        h + 1,
        "{}",
        o.text
    );
    // 5 s of flight at 100 Hz
    assert_eq!(
        o.summary["service_counts"]["navigation"]["integrated"], 500,
        "{}",
        o.text
    );
    assert_same_separation(&scratch.join("free"), &scratch.join("late"));
}

/// Issue 13: a slow disk degrades the recording, never the flight software. The recorder
/// writes through a bounded queue to a writer thread; with the test hook
/// `PADNAV_TEST_RECORDER_DELAY_MS=2000` (each block of at most 64 KiB takes 2 s more: a
/// disk stalled beyond the 1 s a fast-mode record may wait for a free block, against the
/// ≈ 4 MB a fast run of 6,001 samples produces in a few seconds) the chain still completes, the navigation integrated every sample (its own account),
/// the recorder counted the records it dropped, and the verdict says the recording is
/// incomplete: DEGRADED, exit 4.
#[test]
fn a_slow_disk_degrades_the_recording_not_the_flight_software() {
    let scratch = Scratch::new("honest-slow-disk");
    let scen = scenario_file(&scratch, &quiet_mission(20.0, 40.0, 20.0), "sixty-seconds");
    let out_dir = scratch.join("slow");
    let out = padnav()
        .arg("run")
        .arg("--scenario")
        .arg(&scen)
        .arg("--out")
        .arg(&out_dir)
        .env("PADNAV_TEST_RECORDER_DELAY_MS", "2000")
        .output()
        .expect("start padnav run");
    let text = all_output(&out);
    let s = run_summary(&run_folder(&out_dir).expect("run folder"));
    assert_eq!(out.status.code(), Some(4), "{text}");
    assert_eq!(s["verdict"], "DEGRADED", "{text}");
    let dropped = s["telemetry"]["records_dropped"]
        .as_u64()
        .expect("records_dropped");
    assert!(dropped > 0, "{text}");
    let check =
        |check: &str| reason(&s, check).unwrap_or_else(|| panic!("no {check} check: {text}"));
    let rec = check("recording");
    assert_eq!(rec["ok"], false, "{rec}");
    assert!(
        rec["detail"]
            .as_str()
            .is_some_and(|t| t.contains(&format!("{dropped} records dropped"))),
        "{rec}"
    );
    // the flight software was not held up: the chain ended as planned, the navigation
    // integrated every sample from the handoff to separation
    for name in ["sequence", "services", "alignment", "navigation"] {
        let r = check(name);
        assert_eq!(r["ok"], true, "{name}: {r}\n{text}");
    }
    let nav = &s["service_counts"]["navigation"];
    assert_eq!(nav["missing_in_flight"], 0, "{nav}");
    // every sample from the handoff's + 1 to the last, 6000 (40 s of pad, 20 s of flight)
    let h = num(&s, &["alignment", "handoff_sample"]) as u64;
    assert_eq!(nav["integrated"].as_u64(), Some(6000 - h), "{nav}");
}

/// The non-regression of the honest verdicts: the default mission and every scenario shipped
/// in `config/scenarios`, fault-free through the five processes, end NOMINAL (exit 0) with
/// zero detections — no check of the verdict raises a false alarm on a valid configuration.
#[test]
fn the_default_mission_and_every_shipped_scenario_are_nominal_with_zero_detections() {
    let scratch = Scratch::new("honest");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/scenarios");
    let mut cases: Vec<(String, Vec<String>)> = vec![("default".into(), Vec::new())];
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("config/scenarios")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 8,
        "{} scenarios in {}",
        files.len(),
        dir.display()
    );
    for f in files {
        let tag = f.file_stem().unwrap().to_string_lossy().into_owned();
        cases.push((tag, vec!["--scenario".into(), f.display().to_string()]));
    }
    // two at a time: the machine has two cores and each run is five processes
    let outcomes: Vec<(String, Outcome)> = cases
        .chunks(2)
        .flat_map(|pair| {
            std::thread::scope(|s| {
                let hs: Vec<_> = pair
                    .iter()
                    .map(|(tag, args)| {
                        let scratch = &scratch;
                        s.spawn(move || {
                            let a: Vec<&str> = args.iter().map(String::as_str).collect();
                            (tag.clone(), padnav_run(scratch, tag, &a))
                        })
                    })
                    .collect();
                hs.into_iter()
                    .map(|h| h.join().expect("run thread"))
                    .collect::<Vec<_>>()
            })
        })
        .collect();
    // the pre-start disk check's estimate is the recording's size (events, heartbeats and
    // optical azimuths are the rest: well under 3 %)
    let sc = padnav::scenario::load(None, padnav::scenario::DEFAULT_MISSION, "built-in")
        .expect("the default mission");
    let est = padnav::chain::space::recording_bytes(&sc) as f64;
    let rec = run_folder(&scratch.join("default"))
        .expect("the default run's folder")
        .join("recording.pnr");
    let size = std::fs::metadata(&rec).expect("recording.pnr").len() as f64;
    assert!(
        (size / est - 1.0).abs() < 0.03,
        "recording {size} bytes against the estimate {est}"
    );
    for (tag, o) in &outcomes {
        assert_eq!(
            o.summary["verdict"], "NOMINAL",
            "{tag}: {}\n{}",
            o.summary["reasons"], o.text
        );
        assert_eq!(o.code, Some(EXIT_NOMINAL), "{tag}: {}", o.text);
        assert_eq!(
            o.summary["detections_total"].as_u64(),
            Some(0),
            "{tag}: {}",
            o.summary["detections"]
        );
    }
}

/// The named reasons of `summary.json` whose check failed, as `check: detail` lines.
fn failed_reasons(summary: &Value) -> String {
    summary["reasons"]
        .as_array()
        .map(|rs| {
            rs.iter()
                .filter(|r| r["ok"] == false)
                .map(|r| format!("{}: {}", r["check"].as_str().unwrap_or("?"), r["detail"]))
                .collect::<Vec<_>>()
                .join("\n")
        })
        .unwrap_or_default()
}

/// Issue 13, exit 0 with missing results: a handoff that never reaches the navigation
/// (`align/handoff:drop:p=1`) is a FAILED run (exit 5) whose reason says there is no
/// navigation, and no separation error is given — not "detections: none" and an exit 0.
#[test]
fn a_handoff_that_never_arrives_fails_the_run_naming_the_navigation() {
    let scratch = Scratch::new("honest");
    let o = ten_second_run(
        &scratch,
        "handoff-lost",
        &["--fault", "align/handoff:drop:p=1"],
    );
    o.assert_verdict("FAILED", 5);
    let why = failed_reasons(&o.summary);
    // said as "the navigation never started: no handoff" or "no navigation state was
    // recorded" (whichever evidence the recording holds), never as numbers
    assert!(
        why.lines().any(|l| l.starts_with("navigation:")
            && (l.contains("never started") || l.contains("no navigation state"))),
        "{why}"
    );
    assert!(
        o.summary["navigation"]["position_error_m"].is_null(),
        "{}",
        o.summary["navigation"]
    );
}

/// Issue 13, hangs and late failures: a sensor killed for good ends the run at once as
/// FAILED naming the clock master (it hung before); one killed with a restart the design
/// cannot carry out is refused before anything starts (exit 2), naming why.
#[test]
fn a_killed_sensor_ends_the_run_at_once_and_its_restart_is_refused_before_the_start() {
    let scratch = Scratch::new("honest");
    let t0 = std::time::Instant::now();
    let o = ten_second_run(
        &scratch,
        "sensor-killed",
        &["--fault", "sensor:kill:at_s=4"],
    );
    let took_s = t0.elapsed().as_secs_f64();
    o.assert_verdict("FAILED", 5);
    let why = failed_reasons(&o.summary);
    assert!(why.contains("clock master"), "{why}");
    // the sequencer's deadlines are 30 s; a run that waited for one of them would show it
    assert!(took_s < 25.0, "the run took {took_s:.1} s to end");
    let o = ten_second_run(
        &scratch,
        "sensor-restart",
        &["--fault", "sensor:kill:at_s=4,restart=true"],
    );
    assert_eq!(o.code, Some(2), "{}", o.text);
    assert!(
        o.stderr.contains("the sensor cannot be restarted"),
        "{}",
        o.stderr
    );
    assert!(o.summary.is_null(), "a refused run leaves no summary");
}
