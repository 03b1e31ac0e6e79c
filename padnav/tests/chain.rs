//! The multi-process chain: determinism contract, handoff integrity, completeness in real
//! time, and recovery from a SIGKILLed tree. Each test uses its own run id, so they may run
//! in parallel.

use padnav::chain::decode;
use padnav::chain::plain::{run_mission, HandoffSource};
use padnav::chain::processes::run_processes;
use padnav::chain::threads::run_threads;
use padnav_config::Scenario;
use padnav_messages::{NavState, Topic};
use padnav_runtime::Mode;

mod common;
use common::{
    all_output, assert_success, mission, padnav, run_dir, run_summary, scenario_file,
    short_mission, spawn_realtime, ten_second_mission, unstamped, Scratch,
};

#[test]
fn processes_threads_and_plain_loop_are_byte_identical() {
    let scratch = Scratch::new("chain");
    let sc = short_mission(7);
    let plain = run_mission(&sc, HandoffSource::Alignment, false).expect("plain loop");
    let threads = decode(&run_threads(&sc, Mode::Fast).expect("in-process crossbeam run"));
    let procs = run_processes(&sc, Mode::Fast, scratch.path(), false).expect("multi-process run");
    assert!(
        procs
            .recording()
            .expect("the run's recording")
            .truncation
            .is_none(),
        "{:?}",
        procs.recording().expect("the run's recording").truncation
    );
    let procs = decode(&procs.recording().expect("the run's recording"));
    let n = sc.flight_samples() as usize;
    assert_eq!(plain.nav.len(), n);
    assert_eq!(
        threads.nav.len(),
        n,
        "in-process run lost navigation states"
    );
    assert_eq!(
        procs.nav.len(),
        n,
        "multi-process run lost navigation states"
    );
    for i in 0..n {
        let p = unstamped(&plain.nav[i]);
        assert_eq!(
            p,
            unstamped(&threads.nav[i]),
            "crossbeam run differs at nav state {i}"
        );
        assert_eq!(
            p,
            unstamped(&procs.nav[i]),
            "iceoryx2 run differs at nav state {i}"
        );
    }
    let strip = |h: &padnav_messages::AlignHandoff| {
        let mut h = *h;
        h.header.t_pub_ns = 0;
        h.header.t_in_ns = 0;
        h.header.crc = 0;
        bytemuck::bytes_of(&h).to_vec()
    };
    let hp = strip(&plain.handoff);
    assert_eq!(
        hp,
        strip(threads.handoff.as_ref().expect("handoff recorded")),
        "handoff differs (threads)"
    );
    assert_eq!(
        hp,
        strip(procs.handoff.as_ref().expect("handoff recorded")),
        "handoff differs (processes)"
    );
}

#[test]
fn handoff_integrity_and_no_sample_skipped() {
    let scratch = Scratch::new("chain");
    let sc = short_mission(7);
    let run = run_processes(&sc, Mode::Fast, scratch.path(), false).expect("multi-process run");
    let o = decode(&run.recording().expect("the run's recording"));
    let h = o.handoff.expect("a handoff was recorded");
    assert!(
        padnav_messages::Message::crc_ok(&h),
        "the recorded handoff fails its checksum"
    );
    assert_eq!(
        h.header.sample_seq,
        sc.pad_samples(),
        "handoff valid at the liftoff sample"
    );
    // navigation's first integrated sample is the handoff's sample + 1, then every one
    assert_eq!(o.nav[0].header.sample_seq, h.header.sample_seq + 1);
    for (i, n) in o.nav.iter().enumerate() {
        assert_eq!(
            n.header.sample_seq,
            h.header.sample_seq + 1 + i as u64,
            "nav state {i} skips a sample"
        );
        assert_eq!(n.samples_missing, 0);
    }
    // the recording accounts for every IMU sample and every nav state: zero gaps in fast mode
    let imu = o.accounting.get(Topic::ImuSamples).expect("imu recorded");
    assert_eq!(
        (imu.received, imu.missing, imu.duplicates, imu.out_of_order),
        (sc.pad_samples() + sc.flight_samples() + 1, 0, 0, 0)
    );
    let nav = o.accounting.get(Topic::NavState).expect("nav recorded");
    assert_eq!((nav.received, nav.missing), (sc.flight_samples(), 0));
    // initial attitude = handoff bit for bit: one step of the same navigation from that
    // attitude reproduces the recorded first state exactly (the plain loop did just that)
    let plain = run_mission(&sc, HandoffSource::Alignment, false).expect("plain loop");
    assert_eq!(unstamped(&plain.nav[0]), unstamped(&o.nav[0]));
}

#[test]
fn realtime_run_completes_in_order() {
    let scratch = Scratch::new("chain");
    let sc = mission(5.0, 10.0, 10.0);
    let run = run_processes(&sc, Mode::Realtime, scratch.path(), false).expect("real-time run");
    let o = decode(&run.recording().expect("the run's recording"));
    let imu = o.accounting.get(Topic::ImuSamples).expect("imu recorded");
    assert_eq!(
        (imu.received, imu.missing, imu.out_of_order),
        (sc.pad_samples() + sc.flight_samples() + 1, 0, 0)
    );
    assert_eq!(o.nav.len() as u64, sc.flight_samples());
    assert!(o
        .nav
        .windows(2)
        .all(|w| w[1].header.sample_seq == w[0].header.sample_seq + 1));
    // the live status the heartbeats carry is the service's output at the sample the beat
    // names: the alignment's |e_f| (horizontal) and V̂z on the pad, the navigation's height
    // and speed in flight
    use padnav_messages::status::ServiceId;
    use padnav_messages::{AlignState, Heartbeat};
    let align: std::collections::HashMap<u64, AlignState> = run
        .recording()
        .expect("the run's recording")
        .records
        .iter()
        .filter_map(|r| r.decode::<AlignState>())
        .map(|a| (a.header.sample_seq, a))
        .collect();
    let nav: std::collections::HashMap<u64, &NavState> =
        o.nav.iter().map(|n| (n.header.sample_seq, n)).collect();
    let (mut align_beats, mut nav_beats) = (0, 0);
    for h in run
        .recording()
        .expect("the run's recording")
        .records
        .iter()
        .filter_map(|r| r.decode::<Heartbeat>())
    {
        let k = h.last_sample_seq;
        if h.service == ServiceId::Alignment as u32 && k > 0 && k < sc.pad_samples() {
            let a = align
                .get(&k)
                .expect("an alignment state for every pad sample");
            let e = a.err_filtered_rad;
            assert_eq!(
                [h.align_ef_horizontal_rad, h.align_vz_mps],
                [e[0].hypot(e[1]), a.vz_mps],
                "alignment beat at {k}"
            );
            assert_eq!([h.nav_h_m, h.nav_speed_mps], [0.0; 2]);
            align_beats += 1;
        }
        if h.service == ServiceId::Navigation as u32 && k > sc.pad_samples() {
            let n = nav
                .get(&k)
                .expect("a navigation state for every flight sample");
            let v = n.v_ned_mps;
            let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            assert_eq!(
                [h.nav_h_m, h.nav_speed_mps],
                [n.h_m, speed],
                "navigation beat at {k}"
            );
            assert_eq!([h.align_ef_horizontal_rad, h.align_vz_mps], [0.0; 2]);
            nav_beats += 1;
        }
    }
    // 10 Hz beats over ~10 s of each phase
    assert!(
        align_beats >= 50 && nav_beats >= 50,
        "{align_beats} / {nav_beats} beats"
    );
}

#[test]
fn a_sigkilled_tree_leaves_nothing_that_blocks_the_next_run() {
    let scratch = Scratch::new("chain");
    let dir = scratch.join("killed");
    // real time: still going when it is killed (fast mode would have finished)
    let mut child = padnav()
        .args(["run", "--realtime", "--out"])
        .arg(&dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start padnav run");
    // let the services start and the run get going, then kill flightctl hard
    std::thread::sleep(std::time::Duration::from_millis(1500));
    unsafe { libc::kill(child.id() as i32, libc::SIGKILL) };
    let _ = child.wait();
    // the services die with it (PR_SET_PDEATHSIG); give the kernel a moment
    std::thread::sleep(std::time::Duration::from_millis(300));
    let mut sc = short_mission(7);
    sc.run.flight_duration_s = 20.0;
    let run = run_processes(&sc, Mode::Fast, scratch.path(), false)
        .expect("a new run after the SIGKILLed one");
    let o = decode(&run.recording().expect("the run's recording"));
    assert_eq!(o.nav.len() as u64, sc.flight_samples());
}

/// Children of `parent` that run the service `role` (`padnav service <role> …`).
fn children_named(parent: u32, role: &str) -> Vec<u32> {
    let mut v = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        // ppid is the 4th field after the parenthesised command
        let ppid = stat
            .rsplit(')')
            .next()
            .and_then(|r| r.split_whitespace().nth(1))
            .and_then(|p| p.parse::<u32>().ok());
        let cmd = std::fs::read_to_string(format!("/proc/{pid}/cmdline")).unwrap_or_default();
        let args: Vec<&str> = cmd.split('\0').collect();
        if ppid == Some(parent) && args.get(1) == Some(&"service") && args.get(2) == Some(&role) {
            v.push(pid);
        }
    }
    v
}

/// `padnav run` of the default mission in real time: certainly still going when a test acts
/// on it (fast mode finishes the whole mission in well under a second).
fn spawn_run(dir: &std::path::Path) -> std::process::Child {
    padnav()
        .args(["run", "--realtime", "--out"])
        .arg(dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start padnav run")
}

fn wait_for_child(parent: u32, role: &str) -> u32 {
    let t = std::time::Instant::now();
    loop {
        if let Some(&p) = children_named(parent, role).first() {
            return p;
        }
        assert!(t.elapsed().as_secs() < 30, "{role} never started");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// SIGKILL the service `role` of the run `run` once it has run for `after`; the run's
/// output at its end.
fn kill_service_after(
    run: std::process::Child,
    role: &str,
    after: std::time::Duration,
) -> std::process::Output {
    let pid = wait_for_child(run.id(), role);
    std::thread::sleep(after);
    unsafe { libc::kill(pid as i32, libc::SIGKILL) };
    run.wait_with_output().unwrap()
}

/// A real-time run in `dir` whose navigation is SIGKILLed `after` it started: the run
/// fails, and its stderr names the dead service and its signal.
fn assert_killed_navigation_is_named(dir: &std::path::Path, after: std::time::Duration) {
    let out = kill_service_after(spawn_run(dir), "navigation", after);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the run must fail");
    assert!(
        err.contains("navigation") && err.contains("signal 9"),
        "stderr does not name the dead service and its signal: {err}"
    );
}

#[test]
fn a_dead_service_is_reported_by_name_and_fails_the_run() {
    let scratch = Scratch::new("chain");
    // let it attach, then kill it hard
    let attached = std::time::Duration::from_millis(300);
    assert_killed_navigation_is_named(&scratch.join("dead-child"), attached);
}

/// Killed at once, before it could attach: the handshake times out, and the error still
/// names the service and its signal.
#[test]
fn a_service_dead_before_it_attached_is_named() {
    let scratch = Scratch::new("chain");
    let at_once = std::time::Duration::ZERO;
    assert_killed_navigation_is_named(&scratch.join("dead-before-attach"), at_once);
}

#[test]
fn sigterm_stops_every_child() {
    let scratch = Scratch::new("chain");
    let run = spawn_run(&scratch.join("sigterm"));
    let pid = run.id();
    let kids: Vec<u32> = ["sensor", "alignment", "navigation", "telemetry"]
        .iter()
        .map(|b| wait_for_child(pid, b))
        .collect();
    std::thread::sleep(std::time::Duration::from_millis(300));
    unsafe { libc::kill(pid as i32, libc::SIGTERM) };
    let out = run.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("stopped by signal"), "{err}");
    for k in kids {
        assert!(
            !std::path::Path::new(&format!("/proc/{k}")).exists()
                || std::fs::read_to_string(format!("/proc/{k}/stat"))
                    .map(|s| s.contains(") Z "))
                    .unwrap_or(true),
            "child {k} still runs"
        );
    }
}

#[test]
fn udp_downlink_matches_the_recording_with_continuous_counts() {
    let scratch = Scratch::new("chain");
    use padnav_telemetry::ccsds;
    // a real socket on loopback, the ground station's side
    let sock = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(std::time::Duration::from_millis(200)))
        .unwrap();
    let port = sock.local_addr().unwrap().port();
    let mut sc = Scenario::default();
    sc.run.coarse_duration_s = 2.0;
    sc.run.pad_duration_s = 4.0;
    sc.run.flight_duration_s = 4.0;
    sc.telemetry.downlink_port = port;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let s2 = stop.clone();
    let ground = std::thread::spawn(move || {
        let mut got: Vec<Vec<u8>> = Vec::new();
        let mut buf = [0u8; 2048];
        while !s2.load(std::sync::atomic::Ordering::Relaxed) {
            if let Ok(n) = sock.recv(&mut buf) {
                got.push(buf[..n].to_vec());
            }
        }
        got
    });
    // real time: 100 Hz, the downlink's intended rate
    let run = run_processes(&sc, Mode::Realtime, scratch.path(), false).expect("real-time run");
    std::thread::sleep(std::time::Duration::from_millis(300));
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let datagrams = ground.join().unwrap();
    let o = decode(&run.recording().expect("the run's recording"));
    let recorded_imu: std::collections::HashMap<u64, padnav_messages::ImuSample> = run
        .recording()
        .expect("the run's recording")
        .records
        .iter()
        .filter_map(|r| r.decode::<padnav_messages::ImuSample>())
        .map(|s| (s.header.seq, s))
        .collect();
    let mut last_count: std::collections::HashMap<u16, u16> = std::collections::HashMap::new();
    let (mut imu_n, mut nav_n) = (0, 0);
    for d in &datagrams {
        let p = ccsds::decode(d).expect("every datagram is a valid space packet");
        if let Some(prev) = last_count.insert(p.apid, p.seq_count) {
            assert_eq!(
                p.seq_count,
                (prev + 1) % ccsds::SEQ_COUNT_MODULUS,
                "APID {:#x}: sequence count jumps",
                p.apid
            );
        } else {
            assert_eq!(p.seq_count, 0, "APID {:#x} starts at 0", p.apid);
        }
        if p.topic == Topic::ImuSamples {
            let m: padnav_messages::ImuSample = p.message().unwrap();
            assert_eq!(
                Some(&m),
                recorded_imu.get(&m.header.seq),
                "downlinked imu sample {} differs from the recording",
                m.header.seq
            );
            imu_n += 1;
        }
        if p.topic == Topic::NavState {
            let m: padnav_messages::NavState = p.message().unwrap();
            assert_eq!(
                Some(&m),
                o.nav.iter().find(|n| n.header.seq == m.header.seq),
                "downlinked nav state differs"
            );
            nav_n += 1;
        }
    }
    assert_eq!(
        imu_n,
        recorded_imu.len(),
        "every recorded imu sample was downlinked (decimation 1)"
    );
    assert_eq!(nav_n, o.nav.len());
    // the XTCE definition of this build sits beside the recording
    let xtce = std::fs::read_to_string(run.dir.join(padnav_telemetry::XTCE_FILE)).unwrap();
    assert!(xtce.contains("SpaceSystem") && xtce.contains("imu_samples_gyro_counts_0"));
}

/// The navigation's own account of its last state (`navigation.json` in run folder `d`)
/// equals the plain loop's last state bit for bit.
fn assert_final_state_is_the_plain_loops(d: &std::path::Path, sc: &Scenario) {
    let nav: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("navigation.json")).unwrap()).unwrap();
    let plain = run_mission(sc, HandoffSource::Alignment, false).expect("plain loop");
    let last = plain.nav.last().unwrap();
    let st = &nav["last_state"];
    assert_eq!(st["sample_seq"].as_u64(), Some(last.header.sample_seq));
    for i in 0..3 {
        assert_eq!(st["r_e_m"][i].as_f64(), Some(last.r_e_m[i]), "r_e_m[{i}]");
        assert_eq!(
            st["v_e_mps"][i].as_f64(),
            Some(last.v_e_mps[i]),
            "v_e_mps[{i}]"
        );
    }
}

/// Telemetry SIGKILLed mid-run (real time): the flight software goes on to the end with
/// exactly the fault-free result (the navigation's own final state equals the plain loop's
/// bit for bit), flightctl reports the loss, and the recording reads up to its last
/// complete record — an unbroken prefix of every topic — and reports the truncation.
#[test]
fn killing_telemetry_mid_run_leaves_the_chain_unaffected() {
    let scratch = Scratch::new("chain");
    let sc = ten_second_mission();
    let (run, dir) = spawn_realtime(&scratch, &sc, "kill-telemetry", &[]);
    // services start within ~1 s; the 10 s mission then runs; kill 4 s in
    let out = kill_service_after(run, "telemetry", std::time::Duration::from_millis(4000));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // the flight goes on without its recorder: DEGRADED (exit 4), not FAILED
    assert_eq!(
        out.status.code(),
        Some(4),
        "the run must go on: {stdout}\n{stderr}"
    );
    assert!(
        stdout.contains("telemetry was killed by signal 9"),
        "the loss is reported: {stdout}"
    );
    let d = run_dir(&dir);
    // the flight software's own account, independent of the recorder
    assert_final_state_is_the_plain_loops(&d, &sc);
    // the recording: a prefix, every record sound, the truncation reported
    let f = std::fs::File::open(d.join(padnav_telemetry::RECORDING_FILE)).unwrap();
    let rec = padnav_telemetry::reader::read_recording(std::io::BufReader::new(f)).unwrap();
    let why = rec
        .truncation
        .as_deref()
        .expect("the truncation is reported");
    assert!(
        why.contains("no end record") || why.contains("incomplete record"),
        "{why}"
    );
    let o = decode(&rec);
    let imu = o
        .accounting
        .get(Topic::ImuSamples)
        .expect("imu recorded before the kill");
    assert!(
        imu.received > 100,
        "4 s of a 10 s run recorded: {}",
        imu.received
    );
    assert!(
        imu.received < sc.pad_samples() + sc.flight_samples() + 1,
        "killed before the end"
    );
    assert_eq!((imu.first, imu.missing, imu.out_of_order), (Some(0), 0, 0));
    for r in &rec.records {
        if let Some(s) = r.decode::<padnav_messages::ImuSample>() {
            assert!(padnav_messages::Message::crc_ok(&s));
        }
    }
}

/// `padnav run` writes `summary.json` and `report.html`; the report holds every figure of
/// the issue with data, and its summary table shows exactly the JSON's numbers.
#[test]
fn padnav_run_writes_a_report_that_matches_its_summary() {
    let scratch = Scratch::new("chain");
    // real time, so the latency and jitter figures hold measurements, not queueing
    let sc = ten_second_mission();
    let dir = scratch.join(format!("report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = padnav()
        .args(["run", "--realtime", "--scenario"])
        .arg(scenario_file(&scratch, &sc, "report"))
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("padnav run");
    assert_success(&out, "padnav run");
    let d = run_dir(&dir);
    let summary = run_summary(&d);
    let html = std::fs::read_to_string(d.join("report.html")).unwrap();
    for id in padnav::report::FIGURE_IDS {
        let at = html
            .find(&format!("id=\"{id}\""))
            .unwrap_or_else(|| panic!("figure {id} missing"));
        let tag_end = at + html[at..].find('>').unwrap();
        let tag = &html[at..tag_end];
        let n: usize = tag
            .split("data-points=\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{id} has no data-points: {tag}"));
        // faults: none injected in this run, so the table is empty by design; 5 s after
        // liftoff the state is sub-orbital, so there are no orbit elements, only the statement
        if *id != "tbl-faults" && *id != "tbl-orbit" {
            assert!(n > 0, "{id} has no data");
        }
    }
    assert!(
        html.contains("<p id=\"tbl-orbit\" data-points=\"0\"") && html.contains("sub-orbital"),
        "a 5 s flight ends sub-orbital and the page says so"
    );
    let leaves = padnav::report::summary_leaves(&summary);
    assert!(leaves.len() > 30, "summary has {} numbers", leaves.len());
    for (path, v) in leaves {
        // numbers (strings are HTML-escaped in the page; the numbers are what must agree)
        if !v.is_number() {
            continue;
        }
        let Some(text) = padnav::report::scalar_text(v) else {
            continue;
        };
        // the cell keeps the exact value in `data-value` and shows it in its unit's precision
        let id = padnav::report::summary_id(&path);
        let needle = format!("id=\"{id}\" data-value=\"");
        let at = html
            .find(&needle)
            .unwrap_or_else(|| panic!("summary value {path} missing"));
        let cell = &html[at + needle.len()..];
        let exact = &cell[..cell.find('"').unwrap()];
        assert_eq!(exact, text, "{path}");
        assert_eq!(v.as_f64(), exact.parse::<f64>().ok(), "{path} reads back");
        let shown = &cell[cell.find('>').unwrap() + 1..];
        let shown = &shown[..shown.find('<').unwrap()];
        match (v.is_f64(), padnav::report::fmt::unit_of_key(&path)) {
            (true, Some(u)) => assert_eq!(
                shown,
                padnav::report::fmt::unit(v.as_f64().unwrap(), u),
                "{path} in {u}"
            ),
            (false, _) => assert_eq!(shown, text, "{path}: an integer as it is"),
            (true, None) => {}
        }
    }
    assert!(
        summary["latency"]["navigation compute"]["count"].as_u64() == Some(sc.flight_samples())
    );
}

/// Navigation SIGKILLed in flight with `[run] restart_crashed` (real time): flightctl
/// restarts it, it resumes from its checkpoint and re-integrates the samples it missed from
/// the sensor's history, so its final state is the plain loop's bit for bit.
#[test]
fn a_crashed_navigation_is_restarted_and_catches_up_exactly() {
    let scratch = Scratch::new("chain");
    let mut sc = ten_second_mission();
    sc.run.restart_crashed = true;
    let (run, dir) = spawn_realtime(&scratch, &sc, "crash-navigation", &[]);
    // services start within ~1 s, liftoff 5 s later: kill 7.5 s in, in flight
    let out = kill_service_after(run, "navigation", std::time::Duration::from_millis(7500));
    let stderr = String::from_utf8_lossy(&out.stderr);
    // a crash the plan did not ask for, recovered: the run goes on, DEGRADED (exit 4)
    assert_eq!(out.status.code(), Some(4), "the run goes on: {stderr}");
    assert!(
        stderr.contains("restarting it"),
        "the restart is reported: {stderr}"
    );
    let d = run_dir(&dir);
    assert_final_state_is_the_plain_loops(&d, &sc);
    // the summary counts the restart
    let summary = run_summary(&d);
    let restarted = summary["detections"]
        .as_array()
        .unwrap()
        .iter()
        .any(|r| r["kind"] == "restarted" && r["service"] == "flightctl");
    assert!(restarted, "{}", summary["detections"]);
}

/// A fault switched off by an operator while the run goes on (`padnav faults switch`): the
/// command reaches every service over `control/command`, the recording keeps it, and no
/// sample is dropped after it.
#[test]
fn an_operator_switches_a_fault_off_while_the_run_goes_on() {
    let scratch = Scratch::new("chain");
    let sc = ten_second_mission();
    let (run, dir) = spawn_realtime(
        &scratch,
        &sc,
        "switch",
        &["--fault", "imu/samples:drop:p=0.2"],
    );
    wait_for_child(run.id(), "sensor");
    std::thread::sleep(std::time::Duration::from_millis(3000));
    let d = run_dir(&dir);
    let sw = padnav()
        .args(["faults", "switch", "--fault", "0", "--off", "--run"])
        .arg(&d)
        .output()
        .unwrap();
    assert_success(&sw, "padnav faults switch");
    let out = run.wait_with_output().unwrap();
    // the drops before the switch make the run DEGRADED (exit 4), not FAILED
    assert_eq!(
        out.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rec = padnav_telemetry::read_run_recording(&d).unwrap();
    // the IMU samples recorded before the operator's command
    let mut newest_before = None;
    let mut switched = false;
    for r in &rec.records {
        if let Some(c) = r.decode::<padnav_messages::ControlCommand>() {
            if c.kind == padnav_messages::status::CommandKind::FaultOff as u32 {
                assert_eq!(
                    c.source,
                    padnav_messages::status::ServiceId::Operator as u32
                );
                switched = true;
            }
        }
        if let Some(s) = r.decode::<padnav_messages::ImuSample>() {
            if !switched {
                newest_before = Some(s.header.seq);
            }
        }
    }
    assert!(switched, "the recording keeps the operator's command");
    let at = newest_before.expect("samples before the switch");
    let o = decode(&rec);
    let imu = o.accounting.get(Topic::ImuSamples).unwrap();
    assert!(
        imu.missing > 0,
        "the fault dropped samples before the switch"
    );
    // the sensor applies the switch at its next sample: a few samples of slack for the
    // command's way through the recorder
    for (a, b) in &imu.gaps {
        assert!(
            *b <= at + 5,
            "samples {a}..={b} dropped after the switch at sample {at}"
        );
    }
    // every control/command stream (flightctl's and the operator's) counts without a gap
    for (t, src, acc) in &o.accounting.topics {
        if *t == Topic::ControlCommand {
            assert_eq!((acc.missing, acc.duplicates), (0, 0), "source {src}");
        }
    }
}

/// A child of another build — the example `foreign_build`, the same services reporting
/// another build identity, as a stale or separately installed executable would — is
/// refused by name, and the run fails (FAILED, exit 5) without a navigation result.
#[test]
fn a_child_of_another_build_is_refused_by_name() {
    let padnav = std::path::Path::new(env!("CARGO_BIN_EXE_padnav"));
    let foreign = padnav.parent().unwrap().join("examples/foreign_build");
    assert!(
        foreign.is_file(),
        "{} is missing: `cargo test --workspace` builds the padnav examples (or: cargo build -p padnav --example foreign_build)",
        foreign.display()
    );
    let scratch = Scratch::new("chain");
    let sc = scenario_file(&scratch, &ten_second_mission(), "foreign");
    let out = std::process::Command::new(padnav)
        .args(["run", "--scenario"])
        .arg(&sc)
        .arg("--service-exe")
        .arg(format!("navigation={}", foreign.display()))
        .arg("--out")
        .arg(scratch.join("foreign"))
        .output()
        .expect("start padnav run");
    let all = all_output(&out);
    assert_eq!(
        out.status.code(),
        Some(5),
        "a foreign child must fail the run: {all}"
    );
    assert!(
        all.contains("navigation (pid") && all.contains("is another build: 0.0.1"),
        "the refusal does not name the child and its build: {all}"
    );
    // the other services are this build: none of them is named
    for s in ["sensor (pid", "alignment (pid", "telemetry (pid"] {
        assert!(!all.contains(s), "{s} is this build, yet named: {all}");
    }
}

/// Issue 14: a fast run's products read the recording while it is written
/// (`Outcome::follow`); what they read is what a reading after the run gives, from the same
/// bytes (the whole `Outcome`, every float to its last bit through `{:?}`).
#[test]
fn the_recording_read_while_written_equals_the_recording_read_after() {
    let scratch = Scratch::new("chain");
    let sc = short_mission(7);
    let mut run = run_processes(&sc, Mode::Fast, &scratch.join("follow"), false).unwrap();
    let followed = run
        .followed
        .take()
        .expect("a fast run reads its recording while it is written")
        .unwrap()
        .expect("a recording");
    let after = padnav::chain::Outcome::read(&run.dir, &sc)
        .unwrap()
        .expect("a recording");
    assert!(followed.segments >= 1);
    assert_eq!(format!("{followed:?}"), format!("{after:?}"));
}
