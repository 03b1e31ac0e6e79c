//! Fault injection through the real processes (iceoryx2, fast mode, fixed seeds): every
//! injected fault is detected by the receivers that see it, and the flight software keeps
//! its results within the bounds.
//!
//! Why the navigation bounds are taken against a run whose *alignment* saw the same faults:
//! a fault on `imu/samples` before liftoff changes the handoff by ~0.1″ (the PI loop's
//! quantization ripple at the liftoff instant, well inside the 0.5″ alignment bound), and a
//! 0.1″ tilt alone moves the vehicle ~5 m by separation (issue 3's error budget). So the
//! navigation's own response to a fault is the difference between a run with the fault on
//! both consumers and a run with it on the alignment only — the same handoff, bit for bit.

mod common;
use common::{short_mission, unstamped, Scratch};
use nalgebra::{Matrix3, Vector3};
use padnav::chain::processes::run_processes;
use padnav::chain::{decode, ChainRun, Decoded};
use padnav::faults::{gather, prepare, recording_detections, RunDetections};
use padnav_config::Scenario;
use padnav_messages::status::{self, EventKind};
use padnav_messages::{
    AlignHandoff, AlignState, ImuSample, Message, NavState, SequenceEvent, Topic,
};
use padnav_runtime::Mode;

struct Run {
    run: ChainRun,
    out: Decoded,
    det: RunDetections,
    _scratch: Scratch,
}

fn run_with(faults: &[&str]) -> Run {
    run_on(short_mission(11), faults)
}

/// The restart cases of the issue name T−100 s and T+100 s: a pad and a flight of 150 s
/// each (fine alignment from 20 s), so both fall inside them.
fn restart_mission() -> Scenario {
    let mut sc = short_mission(11);
    sc.run.pad_duration_s = 150.0;
    sc.run.flight_duration_s = 150.0;
    sc
}

fn run_on(mut sc: Scenario, faults: &[&str]) -> Run {
    let specs: Vec<String> = faults.iter().map(|s| s.to_string()).collect();
    prepare(&mut sc, "test", &specs).expect("faults check");
    let scratch = Scratch::new("faults");
    let run = run_processes(&sc, Mode::Fast, scratch.path(), false).expect("chain run");
    let out = decode(&run.recording().expect("the run's recording"));
    let det = gather(
        &run.dir,
        Some(&run.report.detections),
        &recording_detections(&run.recording().expect("the run's recording")),
    );
    Run {
        run,
        out,
        det,
        _scratch: scratch,
    }
}

fn handoff(r: &Run) -> AlignHandoff {
    r.out.handoff.expect("a handoff was recorded")
}

/// Largest 3-2-1 angle difference between two handoff attitudes (arcsec).
fn handoff_diff_arcsec(a: &AlignHandoff, b: &AlignHandoff) -> f64 {
    let m = |h: &AlignHandoff| Matrix3::from_fn(|i, j| h.c_b_n[i][j]);
    padnav::compare::euler_error_arcsec(&m(a), &m(b))
        .iter()
        .fold(0.0f64, |x, y| x.max(y.abs()))
}

/// Position (m) and velocity (m/s) differences of the last navigation states.
fn nav_diff(a: &Run, b: &Run) -> (f64, f64) {
    let (x, y) = (a.out.nav.last().unwrap(), b.out.nav.last().unwrap());
    assert_eq!(x.header.sample_seq, y.header.sample_seq, "same last sample");
    (
        (Vector3::from(x.r_e_m) - Vector3::from(y.r_e_m)).norm(),
        (Vector3::from(x.v_e_mps) - Vector3::from(y.v_e_mps)).norm(),
    )
}

/// The alignment's states in the run's recording, in order.
fn align_states(r: &Run) -> Vec<AlignState> {
    r.run
        .recording()
        .expect("the run's recording")
        .records
        .iter()
        .filter_map(|x| x.decode::<AlignState>())
        .collect()
}

/// The first sequence event of `kind` the run recorded.
fn first_event(r: &Run, kind: EventKind) -> Option<&SequenceEvent> {
    r.out.events.iter().find(|e| e.kind == kind as u32)
}

/// The run's first fault was injected more than 100 times, and each consumer of the IMU
/// samples counted every injection as an event of `kind`; `what` says what was counted.
fn assert_every_injection_counted(r: &Run, kind: EventKind, what: &str) {
    let n = injected(r, 0);
    assert!(n > 100);
    for who in ["alignment", "navigation", "telemetry"] {
        assert_eq!(r.det.get(who, kind, Topic::ImuSamples), n, "{who}: {what}");
    }
}

fn injected(r: &Run, index: usize) -> u64 {
    r.det.injected.get(&index).map_or(0, |x| x.3)
}

/// Issue 6's bounds on the results with a fault.
const ALIGN_BOUND_ARCSEC: f64 = 0.5;
const NAV_POS_BOUND_M: f64 = 1.0;
const NAV_VEL_BOUND_MPS: f64 = 0.01;

#[test]
fn a_fault_free_run_counts_no_detection_of_any_kind() {
    let r = run_with(&[]);
    assert_eq!(
        r.det.total(),
        0,
        "false alarms in a fault-free run: {:?}",
        r.det.counts
    );
    assert!(r.det.injected.is_empty());
    // the status of every state is clean
    for n in &r.out.nav {
        assert_eq!(
            n.header.status & (status::DEGRADED | status::IMU_FAULT),
            0,
            "nav state {} flagged",
            n.header.sample_seq
        );
    }
}

#[test]
fn drops_and_bursts_are_counted_and_lose_no_integrated_motion() {
    let free = run_with(&[]);
    let drop = "imu/samples:drop:p=0.01,burst=10";
    let both = run_with(&[drop]);
    let align_only = run_with(&["imu/samples>alignment:drop:p=0.01,burst=10"]);
    let n = injected(&both, 0);
    assert!(
        n > 1000,
        "1 % bursts of 10 over 20,001 samples drop ~2,000; got {n}"
    );
    // every drop counted, by every receiver
    for who in ["alignment", "navigation", "telemetry"] {
        assert_eq!(
            both.det.samples(who, EventKind::Gap, Topic::ImuSamples),
            n,
            "{who}: samples counted missing vs dropped"
        );
    }
    assert_eq!(
        align_only
            .det
            .samples("alignment", EventKind::Gap, Topic::ImuSamples),
        injected(&align_only, 0)
    );
    // the alignment's handoff
    let d = handoff_diff_arcsec(&handoff(&both), &handoff(&free));
    assert!(
        d < ALIGN_BOUND_ARCSEC,
        "handoff moved {d:.3}″ with the drops"
    );
    // the same drops reach the alignment in both runs: the same handoff
    assert_eq!(handoff(&both).c_b_n, handoff(&align_only).c_b_n);
    // navigation's own response to the drops
    let (dp, dv) = nav_diff(&both, &align_only);
    assert!(
        dp < NAV_POS_BOUND_M && dv < NAV_VEL_BOUND_MPS,
        "navigation moved {dp:.3} m, {dv:.5} m/s with the drops"
    );
    // the states say how many samples were bridged
    let last = both.out.nav.last().unwrap();
    assert!(last.samples_missing > 0);
}

#[test]
fn corrupted_messages_on_every_topic_are_all_caught_by_their_crc_and_none_is_used() {
    // every topic a fault may target (flightctl's own are refused: see faults::prepare)
    let topics: Vec<Topic> = Topic::ALL
        .into_iter()
        .filter(|t| padnav::faults::refused_topic(*t).is_none())
        .collect();
    // 1 % on each; a fast run beats only a few times (ready, running, then 10 Hz while it
    // lasts; its closing beats go out clean), so 75 % there: a corrupted ready beat delays
    // the start by a beat period, and the run beats on
    let specs: Vec<String> = topics
        .iter()
        .map(|t| match t {
            Topic::HealthHeartbeat => format!("{}:corrupt:p=0.75", t.name()),
            _ => format!("{}:corrupt:p=0.01", t.name()),
        })
        .collect();
    let refs: Vec<&str> = specs.iter().map(String::as_str).collect();
    let r = run_with(&refs);
    for (i, t) in topics.iter().enumerate() {
        let n = injected(&r, i);
        // 1 % of 20,001 (imu, truth) or 10,001 (align/state) messages: 200 ± 14, 100 ± 10
        if matches!(t, Topic::ImuSamples | Topic::SimTruth) {
            assert!(n > 140, "{}: got {n}", t.name());
        }
        if *t == Topic::AlignState {
            assert!(n > 60, "{}: got {n}", t.name());
        }
        if *t == Topic::HealthHeartbeat {
            assert!(n > 0, "no heartbeat corrupted");
        }
        for s in (*t).subscribers() {
            let who = (*s).name();
            if matches!(t, Topic::HealthHeartbeat | Topic::SequenceEvents) && who == "flightctl" {
                // flightctl counts what it checks: heartbeats; events only feed its tallies
                if *t == Topic::SequenceEvents {
                    continue;
                }
            }
            assert_eq!(
                r.det.get(who, EventKind::Crc, *t),
                n,
                "{who} on {}: CRC failures vs corrupted",
                t.name()
            );
            // a corrupt message's hole is not counted as a loss
            assert_eq!(
                r.det.samples(who, EventKind::Gap, *t),
                0,
                "{who} on {}: a corrupted message counted as lost",
                t.name()
            );
        }
    }
    // none used: the IMU samples that failed their CRC in the recording (the same corrupted
    // copy reached every subscriber) are exactly those no state was computed from
    let mut good = std::collections::BTreeSet::new();
    let mut last = 0;
    for rec in &r.run.recording().expect("the run's recording").records {
        if let Some(s) = rec.decode::<ImuSample>() {
            if s.crc_ok() {
                good.insert(s.header.seq);
                last = last.max(s.header.seq);
            }
        }
    }
    let corrupted: Vec<u64> = (0..=last).filter(|k| !good.contains(k)).collect();
    assert_eq!(corrupted.len() as u64, injected(&r, 0));
    let nav_good = r.out.nav.iter().filter(|n| n.crc_ok());
    for n in nav_good {
        assert!(
            good.contains(&n.header.sample_seq),
            "a nav state from corrupted sample {}",
            n.header.sample_seq
        );
    }
    for rec in &r.run.recording().expect("the run's recording").records {
        if let Some(a) = rec.decode::<AlignState>() {
            if a.crc_ok() && a.header.sample_seq > 0 {
                assert!(
                    good.contains(&a.header.sample_seq),
                    "an alignment state from corrupted sample {}",
                    a.header.sample_seq
                );
            }
        }
    }
    let h = handoff(&r);
    assert!(good.contains(&h.header.sample_seq));
}

#[test]
fn nan_inf_and_spikes_are_rejected_counted_and_bridged() {
    let free = run_with(&[]);
    let pad_end = short_mission(11).run.pad_duration_s;
    // disjoint windows, so no sample takes two faults: NaN/Inf in the first half of the pad,
    // the alignment's spikes in the second, the navigation's in flight
    let half = 0.5 * pad_end;
    let nan = format!("imu/samples:nan:p=0.01,field=gyro_quantum_rad,end_s={half}");
    let inf = format!("imu/samples:nan:p=0.005,field=accel_quantum_mps,inf=true,end_s={half}");
    // a spike far beyond every plausibility limit (pad 1 rad/s, 5 g; flight 400°/s, 50 g)
    let spike_pad = format!(
        "imu/samples>alignment:spike:p=0.01,field=accel_counts,magnitude=1000000,start_s={half},end_s={pad_end}"
    );
    let spike_flight = format!(
        "imu/samples>navigation:spike:p=0.01,field=gyro_counts,magnitude=1000000,start_s={}",
        pad_end + 0.005
    );
    let all = run_with(&[&nan, &inf, &spike_pad, &spike_flight]);
    let align_only = run_with(&[
        &nan.replace("imu/samples:", "imu/samples>alignment:"),
        &inf.replace("imu/samples:", "imu/samples>alignment:"),
        &spike_pad,
    ]);
    // the distinct samples changed (a NaN and an Inf may hit the same one), as recorded
    let nonfinite = all
        .run
        .recording()
        .expect("the run's recording")
        .records
        .iter()
        .filter_map(|r| r.decode::<ImuSample>())
        .filter(|s| !(s.gyro_quantum_rad.is_finite() && s.accel_quantum_mps.is_finite()))
        .count() as u64;
    assert_eq!(nonfinite, injected(&all, 0) + injected(&all, 1));
    assert!(nonfinite > 40, "1.5 % of 5,000 samples; got {nonfinite}");
    for who in ["alignment", "navigation"] {
        assert_eq!(
            all.det.get(who, EventKind::NonFinite, Topic::ImuSamples),
            nonfinite,
            "{who}: non-finite samples counted vs injected"
        );
    }
    assert_eq!(
        all.det
            .get("alignment", EventKind::Implausible, Topic::ImuSamples),
        injected(&all, 2),
        "alignment: spikes rejected vs injected"
    );
    assert_eq!(
        all.det
            .get("navigation", EventKind::Implausible, Topic::ImuSamples),
        injected(&all, 3),
        "navigation: spikes rejected vs injected"
    );
    let d = handoff_diff_arcsec(&handoff(&all), &handoff(&free));
    assert!(d < ALIGN_BOUND_ARCSEC, "handoff moved {d:.3}″");
    assert_eq!(handoff(&all).c_b_n, handoff(&align_only).c_b_n);
    let (dp, dv) = nav_diff(&all, &align_only);
    assert!(
        dp < NAV_POS_BOUND_M && dv < NAV_VEL_BOUND_MPS,
        "navigation moved {dp:.3} m, {dv:.5} m/s"
    );
    // no state is non-finite, and a spike never re-referenced the navigation
    for n in &all.out.nav {
        assert!(n.r_e_m.iter().chain(&n.v_e_mps).all(|x| x.is_finite()));
        assert_eq!(n.header.status & status::DEGRADED, 0);
    }
}

#[test]
fn duplicates_are_ignored_byte_for_byte_and_reordering_is_counted() {
    let free = run_with(&[]);
    let dup = run_with(&["imu/samples:duplicate:p=0.01"]);
    assert_every_injection_counted(&dup, EventKind::Duplicate, "duplicates counted vs injected");
    // byte-identical results (without the transport's stamps)
    assert_eq!(free.out.nav.len(), dup.out.nav.len());
    for (a, b) in free.out.nav.iter().zip(&dup.out.nav) {
        assert_eq!(
            unstamped(a),
            unstamped(b),
            "nav state {}",
            a.header.sample_seq
        );
    }
    assert_eq!(unstamped(&handoff(&free)), unstamped(&handoff(&dup)));

    let both = run_with(&["imu/samples:reorder:p=0.01,depth=1"]);
    let align_only = run_with(&["imu/samples>alignment:reorder:p=0.01,depth=1"]);
    let what = "late samples counted vs reordered";
    assert_every_injection_counted(&both, EventKind::OutOfOrder, what);
    for who in ["alignment", "navigation", "telemetry"] {
        // a late sample fills the gap it left: nothing is lost
        assert_eq!(
            both.det.samples(who, EventKind::Gap, Topic::ImuSamples),
            0,
            "{who}"
        );
    }
    let d = handoff_diff_arcsec(&handoff(&both), &handoff(&free));
    assert!(d < ALIGN_BOUND_ARCSEC, "handoff moved {d:.3}″");
    let (dp, dv) = nav_diff(&both, &align_only);
    assert!(
        dp < NAV_POS_BOUND_M && dv < NAV_VEL_BOUND_MPS,
        "navigation moved {dp:.3} m, {dv:.5} m/s"
    );
}

#[test]
fn a_frozen_imu_stream_is_detected_within_a_second_and_flagged() {
    // the stream freezes for 3 s at T−40 s (mission time 60 s)
    let r = run_with(&["imu/samples:freeze:p=1,duration_s=3,count=1,start_s=60"]);
    let start = 6000u64; // sample at 60 s, 100 Hz
    let mut first = None;
    let mut flagged = 0;
    let mut before: Option<AlignState> = None;
    for rec in &r.run.recording().expect("the run's recording").records {
        if let Some(e) = rec.decode::<padnav_messages::SequenceEvent>() {
            if e.kind == EventKind::Frozen as u32 && first.is_none() {
                first = Some(e.header.sample_seq);
            }
        }
        if let Some(a) = rec.decode::<AlignState>() {
            if a.header.status & status::IMU_FAULT == 0 && flagged == 0 {
                before = Some(a);
            }
            if a.header.status & status::IMU_FAULT != 0 {
                flagged += 1;
                // held, not integrated: the estimate of the last good sample
                let b = before.expect("a state before the freeze");
                assert_eq!(a.c_b_n, b.c_b_n, "the estimate moved on frozen samples");
                assert_eq!(a.vz_mps, b.vz_mps);
                // the held state is that of the last good sample, just before the freeze
                assert!(
                    (start - 1..start + 400).contains(&a.header.sample_seq),
                    "flag outside the freeze: {}",
                    a.header.sample_seq
                );
            }
        }
    }
    let at = first.expect("a frozen-stream detection event");
    assert!(
        at >= start && at - start <= 100,
        "detected at sample {at}, {} samples after the freeze began",
        at - start
    );
    assert!(flagged > 0, "no alignment state carried IMU_FAULT");
    for who in ["alignment", "navigation"] {
        assert_eq!(
            r.det.get(who, EventKind::Frozen, Topic::ImuSamples),
            1,
            "{who}"
        );
    }
}

#[test]
fn a_bad_fault_entry_is_named_before_anything_starts() {
    let exe = env!("CARGO_BIN_EXE_padnav");
    let scratch = Scratch::new("bad-fault");
    let out = scratch.join("out");
    for (spec, expect) in [
        ("imu/samplez:drop:p=0.1", "imu/samplez"),
        ("imu/samples:explode:p=0.1", "explode"),
        ("imu/samples:drop:p=1.5", "p"),
        ("control/command:drop:p=0.1", "control/command"),
        ("sim/truth>navigation:drop:p=0.1", "does not subscribe"),
        ("nav/state>telemetry:drop:p=0.1", "telemetry"),
    ] {
        let o = std::process::Command::new(exe)
            .args(["run", "--fault", spec, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{spec} was accepted");
        assert!(
            err.contains(expect),
            "{spec}: error does not name `{expect}`: {err}"
        );
        assert!(!out.exists(), "{spec}: a run folder was created");
    }
    // a scheduled kill needs the held clock of fast mode: refused in real time, by reason
    let o = std::process::Command::new(exe)
        .args([
            "run",
            "--realtime",
            "--fault",
            "navigation:kill:at_s=5,restart=true",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("fast mode"), "{err}");
    assert!(!out.exists(), "a run folder was created");
}

#[test]
fn the_fault_matrix_detects_every_standard_fault_without_false_alarms() {
    let scratch = Scratch::new("matrix");
    let dir = scratch.path();
    let scen = dir.join("short.toml");
    std::fs::write(&scen, toml::to_string(&short_mission(11)).unwrap()).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_padnav"))
        .args(["faults", "matrix", "--scenario"])
        .arg(&scen)
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("matrix: PASSED"),
        "the matrix's own check is not printed"
    );
    let text = std::fs::read_to_string(dir.join("faults-matrix/faults-matrix.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["fault_free_detections"], 0);
    let cases = v["cases"].as_array().unwrap();
    assert!(cases.len() >= 10);
    for c in cases {
        let f = c["fault"].as_str().unwrap();
        assert_eq!(c["missed"], 0, "{f}: missed detections");
        assert_eq!(c["false_alarms"], 0, "{f}: false alarms");
        assert_eq!(c["increments_lost"], 0, "{f}: increments lost");
        // every case, the heartbeat's in fast mode too: a case that injects nothing tests
        // nothing (and fails the matrix's own check)
        assert!(c["injected"].as_u64().unwrap() > 0, "{f}: nothing injected");
        if f.starts_with("imu/samples") {
            // the 0.5″ bound is the for lost and rejected samples; a 3 s frozen
            // stream is 3 s without a reference for a loop 80 s into its 200 s period
            if f.contains(":freeze:") {
                continue;
            }
            assert!(
                c["alignment_effect_arcsec"].as_f64().unwrap() < ALIGN_BOUND_ARCSEC,
                "{f}: alignment"
            );
            assert!(
                c["navigation_own_position_effect_m"].as_f64().unwrap() < NAV_POS_BOUND_M,
                "{f}: navigation"
            );
        }
    }
    // the page: one row per case, Δ's to their unit's precision (″ 2, m 2, m/s 4 decimals)
    let html = std::fs::read_to_string(dir.join("faults-matrix/faults-matrix.html")).unwrap();
    assert!(html.contains(&format!("data-points=\"{}\"", cases.len())));
    common::pages::assert_table_numbers(&html, "faults-matrix.html");
}

/// Detections with no topic (dead node, restart, degraded) by `service`.
fn untopical(r: &Run, service: &str, kind: EventKind) -> (u64, u64) {
    let k = (service.to_string(), kind.name().to_string(), String::new());
    (
        r.det.counts.get(&k).copied().unwrap_or(0),
        r.det.samples.get(&k).copied().unwrap_or(0),
    )
}

/// The sample of a mission time in the short mission (100 Hz).
fn sample_at(t_s: f64) -> u64 {
    (t_s * 100.0).round() as u64
}

#[test]
fn a_killed_alignment_resumes_from_its_last_state() {
    let free = run_on(restart_mission(), &[]);
    // killed at T−100 s (fine alignment since 20 s) and started again at once
    let r = run_on(restart_mission(), &["alignment:kill:at_s=50,restart=true"]);
    assert_eq!(untopical(&r, "flightctl", EventKind::DeadNode).0, 1);
    assert_eq!(untopical(&r, "flightctl", EventKind::Restarted).0, 1);
    let d = handoff_diff_arcsec(&handoff(&r), &handoff(&free));
    assert!(d < 1.0, "handoff differs from the fault-free one by {d}″");
    // resumed, not restarted from coarse alignment: the first state of the replacement
    // (re-computed from its checkpoint, before the kill) is in the fine phase, flagged
    // RESUMED, and agrees with the one the killed process had published for that sample
    let kill = sample_at(50.0);
    let states = align_states(&r);
    let first_after = states
        .iter()
        .find(|a| a.header.status & status::RESUMED != 0)
        .expect("the replacement publishes RESUMED states");
    assert!(first_after.header.sample_seq < kill);
    let last_before = states
        .iter()
        .find(|a| {
            a.header.status & status::RESUMED == 0
                && a.header.sample_seq == first_after.header.sample_seq
        })
        .expect("the killed process's state of the same sample");
    assert_eq!(
        first_after.phase,
        status::AlignPhase::Fine as u32,
        "the replacement started over"
    );
    let m = |a: &AlignState| Matrix3::from_fn(|i, j| a.c_b_n[i][j]);
    let step = padnav::compare::euler_error_arcsec(&m(first_after), &m(last_before))
        .iter()
        .fold(0.0f64, |x, y| x.max(y.abs()));
    // the same sample from the same state: within the handoff bound; a coarse restart would
    // be off by the coarse errors (tens of arcsec)
    assert!(step < 1.0, "estimate jumped by {step}″ across the restart");
}

#[test]
fn a_killed_navigation_catches_up_from_the_sensor_history() {
    let free = run_on(restart_mission(), &[]);
    // T+100 s, down for 1 s: inside the sensor's 5.12 s history
    let r = run_on(
        restart_mission(),
        &["navigation:kill:at_s=250,restart=true,restart_after_s=1"],
    );
    assert_eq!(untopical(&r, "flightctl", EventKind::Restarted).0, 1);
    assert_eq!(untopical(&r, "navigation", EventKind::Degraded).0, 0);
    let (dp, dv) = nav_diff(&r, &free);
    assert!(dp < NAV_POS_BOUND_M, "position differs by {dp} m");
    assert!(dv < NAV_VEL_BOUND_MPS, "velocity differs by {dv} m/s");
    let last = r.out.nav.last().unwrap();
    assert_ne!(last.header.status & status::RESUMED, 0);
    assert_eq!(last.header.status & status::DEGRADED, 0);
}

#[test]
fn a_navigation_down_longer_than_the_history_flags_itself_degraded_with_the_gap() {
    // T+100 s, down for 10 s: longer than the history
    let r = run_on(
        restart_mission(),
        &["navigation:kill:at_s=250,restart=true,restart_after_s=10"],
    );
    let (kill, restart) = (sample_at(250.0), sample_at(260.0));
    // it had integrated up to kill − 1; its last checkpoint is the last multiple of the
    // period before; the sensor's history reaches back IMU_CATCHUP_HISTORY samples from the
    // restart: everything in between went in as one step
    let period = padnav_runtime::restart::CHECKPOINT_PERIOD_SAMPLES;
    let checkpoint = (kill - 1) / period * period;
    let first_seen = restart - padnav_bus::limits::IMU_CATCHUP_HISTORY as u64;
    let gap = first_seen - checkpoint - 1;
    assert_eq!(untopical(&r, "navigation", EventKind::Degraded).0, 1);
    let ev = first_event(&r, EventKind::Degraded).expect("a degraded event");
    assert_eq!(ev.value, gap as f64, "the degraded event's gap length");
    assert_eq!(ev.header.sample_seq, first_seen);
    // and the gap itself, counted on the IMU stream
    assert_eq!(
        r.det
            .samples("navigation", EventKind::Gap, Topic::ImuSamples),
        gap
    );
    let last = r.out.nav.last().unwrap();
    assert_ne!(last.header.status & status::DEGRADED, 0);
}

#[test]
fn a_killed_telemetry_is_restarted_and_the_recording_accounts_for_the_gap() {
    let free = run_with(&[]);
    // down for 2 s at T+50 s
    let r = run_with(&["telemetry:kill:at_s=150,restart=true,restart_after_s=2"]);
    let (kill, restart) = (sample_at(150.0), sample_at(152.0));
    assert!(r.run.dir.join(padnav_telemetry::segment_file(1)).exists());
    // the flight software never noticed: the states recorded are the fault-free ones
    let by_sample: std::collections::HashMap<u64, &NavState> = free
        .out
        .nav
        .iter()
        .map(|n| (n.header.sample_seq, n))
        .collect();
    for n in &r.out.nav {
        let f = by_sample[&n.header.sample_seq];
        assert_eq!(n.r_e_m, f.r_e_m, "nav state {}", n.header.sample_seq);
        assert_eq!(n.v_e_mps, f.v_e_mps);
    }
    assert_eq!(
        r.out.nav.last().unwrap().header.sample_seq,
        free.out.nav.last().unwrap().header.sample_seq
    );
    let acc = &r.out.accounting;
    // the IMU gap is refilled from the sensor's history (2 s < 5.12 s)
    assert!(acc.get(Topic::ImuSamples).unwrap().gaps.is_empty());
    // the other topics: every sample published while the recorder was down is missing,
    // and so are those it had not yet drained when it was killed (at most its last pass,
    // one fast-mode batch); the accounting names each of them
    let batch = padnav_bus::limits::FAST_NOTIFY_EVERY as u64;
    let truth = acc.get(Topic::SimTruth).unwrap();
    let truth_missing: Vec<u64> = truth.gaps.iter().flat_map(|&(a, b)| a..=b).collect();
    assert_eq!(truth_missing.len() as u64, truth.missing);
    for k in kill..restart {
        assert!(
            truth_missing.contains(&k),
            "sim/truth {k} recorded while down"
        );
    }
    assert!(
        truth_missing
            .iter()
            .all(|k| (kill - batch..restart).contains(k)),
        "sim/truth gaps {:?}",
        truth.gaps
    );
    assert_eq!(
        truth.received - truth.duplicates + truth.missing,
        free.out.truth.len() as u64,
        "sim/truth: recorded + missing = published"
    );
    // nav/state: its own sequence numbers; the states missing are those of the same samples
    let nav = acc.get(Topic::NavState).unwrap();
    let recorded: std::collections::HashSet<u64> =
        r.out.nav.iter().map(|n| n.header.sample_seq).collect();
    for k in kill..restart {
        assert!(
            !recorded.contains(&k),
            "state of sample {k} recorded while down"
        );
    }
    for n in &free.out.nav {
        let k = n.header.sample_seq;
        assert!(
            recorded.contains(&k) || (kill - batch..restart).contains(&k),
            "the state of sample {k} is missing outside the recorder's down time"
        );
    }
    assert_eq!(
        recorded.len() as u64 + nav.missing,
        free.out.nav.len() as u64,
        "recorded + missing = published"
    );
}

#[test]
fn a_stuck_gyro_axis_is_detected_within_a_second_and_flagged() {
    // the north gyro (y_S: the largest Earth-rate component) stuck at 0 at T−40 s
    let r = run_with(&["imu:stuck:axis=y,sensor=gyro,gyro_degps=0,start_s=60,end_s=63"]);
    let start = sample_at(60.0);
    let ev = first_event(&r, EventKind::StuckAxis).expect("a stuck-axis detection event");
    assert!(
        ev.header.sample_seq >= start && ev.header.sample_seq - start <= 100,
        "detected at sample {}",
        ev.header.sample_seq
    );
    assert_eq!(ev.value, 1.0, "the event names the y axis of S");
    let flagged = align_states(&r)
        .iter()
        .filter(|a| a.header.status & status::IMU_FAULT != 0)
        .count();
    assert!(flagged > 0, "no alignment state carried IMU_FAULT");
    assert_eq!(
        r.det
            .get("alignment", EventKind::StuckAxis, Topic::ImuSamples),
        1
    );
    // a frozen stream is a different detection: none here
    assert_eq!(
        r.det.get("alignment", EventKind::Frozen, Topic::ImuSamples),
        0
    );
}

/// Issue 13: two faults at once on one topic — drops on the way to the navigation alone
/// (`imu/samples>navigation:drop`) and a corruption every receiver sees
/// (`imu/samples:corrupt`) — are tallied per receiver against what that receiver was sent.
/// The corrupted samples the navigation's drop took away never reached it; the drop stage
/// counts them (a failing CRC, `withheld`), so the navigation's CRC detections, the
/// sensor's corruption count and the drop's withheld count balance exactly, and the
/// corruption's row gives detected == injected, as does the drop's.
#[test]
fn combined_faults_tally_each_receiver_against_what_it_was_sent() {
    let drop = "imu/samples>navigation:drop:p=0.05";
    let corrupt = "imu/samples:corrupt:p=0.05";
    let r = run_with(&[drop, corrupt]);
    let mut sc = short_mission(11);
    prepare(&mut sc, "test", &[drop.to_string(), corrupt.to_string()]).expect("faults");
    let rows = padnav::faults::rows(&sc, &r.det);
    let n = |v: &serde_json::Value| v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"));
    let c = &rows[1];
    let injected = n(&c["injected"]);
    let withheld = r
        .det
        .withheld
        .get(&("imu/samples>navigation".to_string(), "corrupt".to_string()))
        .copied()
        .unwrap_or(0);
    println!(
        "corrupt: injected {injected}, withheld on the navigation's way {withheld}; sent {}; detected by {}",
        c["sent_to"], c["detected_by"]
    );
    // 5 % of 20,001 samples ≈ 1000 corrupted; 5 % of those ≈ 50 dropped on the navigation's way
    assert!(
        injected > 800 && withheld > 20,
        "injected {injected}, withheld {withheld}"
    );
    assert_eq!(n(&c["sent_to"]["navigation"]), injected - withheld, "{c}");
    for who in ["alignment", "telemetry"] {
        assert_eq!(n(&c["sent_to"][who]), injected, "{who}: {c}");
    }
    for who in ["alignment", "navigation", "telemetry"] {
        assert_eq!(
            n(&c["detected_by"][who]),
            n(&c["sent_to"][who]),
            "{who} detected every corrupted sample it was sent: {c}"
        );
    }
    assert_eq!(n(&c["detected"]), injected, "{c}");
    let d = &rows[0];
    assert!(n(&d["injected"]) > 800, "{d}");
    assert_eq!(n(&d["detected"]), n(&d["injected"]), "{d}");
}
