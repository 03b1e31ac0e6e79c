//! The iceoryx2 transport between real processes: this test binary re-executes itself
//! (`current_exe()`), the env var `PADNAV_BUS_TEST_ROLE` selecting the child's role.

mod common;

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::time::Duration;

use common::*;
use padnav_bus::ipc::IpcBus;
use padnav_bus::{Bus, BusError, Delivery, PubConfig, Publish, Receive, RunId, SubConfig};
use padnav_messages::ImuSample;

/// Test name of the child dispatcher below.
const ENTRY: &str = "child_entry";

/// Not a test of its own: the body of every child process (no-op in a normal run).
#[test]
fn child_entry() {
    let Some((role, run, count)) = child_params() else {
        return;
    };
    let code = match child_main(&role, &run, count) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("child {role}: {e}");
            2
        }
    };
    std::process::exit(code);
}

fn child_main(role: &str, run: &str, count: u64) -> Result<(), String> {
    let run = RunId::new(run).map_err(|e| e.to_string())?;
    let bus = IpcBus::new(run, role).map_err(|e| e.to_string())?;
    match role {
        // subscribe (handshake), receive `count` samples in order, exit 0 if all are right
        "recv" => subscribe_and_receive_all(&bus, count),
        // subscribe with the smallest buffer, then never read (until SIGKILLed)
        "stall" => {
            let mut cfg = SubConfig::new(1);
            cfg.buffer_size = padnav_bus::limits::MAX_NOTIFY_EVERY;
            let _sub = bus
                .subscriber::<ImuSample>(&cfg)
                .map_err(|e| e.to_string())?;
            std::thread::sleep(Duration::from_secs(60));
            Err("stall child was not killed".into())
        }
        // a whole run in one process: publisher + subscriber, some traffic, then "READY" on
        // stdout and wait to be SIGKILLed
        "whole-run" => {
            let (mut p, mut sub) = publisher_and_subscriber(&bus)?;
            p.wait_for_subscribers(1, Duration::from_secs(5))
                .map_err(|e| e.to_string())?;
            for i in 0..count {
                p.publish(&mut imu_sample(i, 0))
                    .map_err(|e| e.to_string())?;
            }
            let _ = sub.receive();
            let mut out = std::io::stdout();
            writeln!(out, "\nPADNAV-READY").map_err(|e| e.to_string())?;
            out.flush().map_err(|e| e.to_string())?;
            std::thread::sleep(Duration::from_secs(60));
            Err("whole-run child was not killed".into())
        }
        other => Err(format!("unknown role {other}")),
    }
}

/// (a) Two processes, fast mode: the child subscribes and announces it; the parent waits
/// for it, publishes 20,000 samples with one wake-up per 100, every publish must reach the
/// child (else `Undelivered`); the child checks seq 0..N, CRC, payload and stamps of each
/// and exits 0 only if all are right.
#[test]
fn two_processes_fast_mode_lossless_in_order() {
    const N: u64 = 20_000;
    let run = RunId::unique("ipc-2proc");
    let bus = IpcBus::new(run.clone(), "parent").unwrap();
    let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    let mut child = spawn_child(ENTRY, "recv", run.as_str(), N);
    p.wait_for_subscribers(1, Duration::from_secs(20)).unwrap();
    for i in 0..N {
        let mut s = imu_sample(i, 0);
        assert_eq!(p.publish(&mut s).unwrap(), 1, "seq {i}");
        assert_eq!(s.header.seq, i, "the caller sees the stamped header");
    }
    p.flush().unwrap();
    let st = wait_child(&mut child, Duration::from_secs(60));
    assert!(st.success(), "child receiver failed: {st}");
    assert_eq!(p.next_seq(), N);
}

/// (c) A stuck, then SIGKILLed subscriber. While the child is alive but never reads, the
/// publisher blocks on its full buffer only until the back-pressure deadline and gets the
/// named `Backpressure` error. After SIGKILL a publish still fails by name, never hangs:
/// `Backpressure` while the dead node is not yet cleaned, `Undelivered` once any node
/// (another test's, in parallel) has cleaned it. A new node of the same run cleans the dead
/// node: the subscriber is gone and a publish is `Undelivered` (0 of 1) at once.
#[test]
fn sigkilled_subscriber_is_a_named_error_then_cleaned() {
    let run = RunId::unique("ipc-kill");
    let bus = IpcBus::new(run.clone(), "parent").unwrap();
    let deadline = Duration::from_millis(300);
    let cfg = PubConfig {
        delivery: Delivery::Lossless { deadline },
        ..PubConfig::fast(1)
    };
    let mut p = bus.publisher::<ImuSample>(&cfg).unwrap();
    let mut child = spawn_child(ENTRY, "stall", run.as_str(), 0);
    p.wait_for_subscribers(1, Duration::from_secs(20)).unwrap();

    // alive but stuck: nobody may clean it, so the deadline is what ends the wait
    let buffer = padnav_bus::limits::MAX_NOTIFY_EVERY as u64;
    let mut seq = 0;
    let e = loop {
        assert!(seq < 10 * buffer, "no back-pressure from a full buffer");
        match p.publish(&mut imu_sample(seq, 0)) {
            Ok(n) => assert_eq!(n, 1, "seq {seq}"),
            Err(e) => break e,
        }
        seq += 1;
    };
    assert!(
        seq >= buffer,
        "the buffer holds {buffer} samples, failed at {seq}"
    );
    assert_eq!(
        e,
        BusError::Backpressure {
            topic: padnav_messages::Topic::ImuSamples,
            seq,
            deadline
        }
    );

    child.kill().unwrap(); // SIGKILL
    let st = child.wait().unwrap();
    assert!(!st.success());
    seq += 1;
    let e = p.publish(&mut imu_sample(seq, 0)).unwrap_err();
    assert!(
        matches!(
            e,
            BusError::Backpressure { .. }
                | BusError::Undelivered {
                    reached: 0,
                    expected: 1,
                    ..
                }
        ),
        "{e}"
    );

    // a new node of the same run: node creation removes the dead node's resources
    let bus2 = IpcBus::new(run.clone(), "cleaner").unwrap();
    let _ = bus2.cleanup_dead_nodes();
    assert_eq!(
        p.subscriber_count(),
        0,
        "the dead subscriber is deregistered"
    );
    seq += 1;
    let e = p.publish(&mut imu_sample(seq, 0)).unwrap_err();
    assert_eq!(
        e,
        BusError::Undelivered {
            topic: padnav_messages::Topic::ImuSamples,
            seq,
            reached: 0,
            expected: 1
        }
    );
}

/// A whole run SIGKILLed: its services, segments and node files stay behind until a node
/// cleans dead nodes; after that nothing of the run is left, and `remove_run_resources`
/// finds nothing more to remove.
#[test]
fn killed_run_leaves_nothing_after_cleanup() {
    let run = RunId::unique("ipc-killrun");
    let exe = std::env::current_exe().unwrap();
    let mut child = Command::new(exe)
        .args([ENTRY, "--exact", "--nocapture", "--test-threads=1"])
        .env(ROLE_ENV, "whole-run")
        .env(RUN_ENV, run.as_str())
        .env(COUNT_ENV, "100")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut line = String::new();
    let stdout = child.stdout.take().unwrap();
    let mut reader = BufReader::new(stdout);
    // the harness prints its own text first ("test child_entry ... "); wait for our line
    loop {
        line.clear();
        let n = reader.read_line(&mut line).unwrap();
        assert!(n > 0, "child exited before PADNAV-READY");
        if line.trim() == "PADNAV-READY" {
            break;
        }
    }
    child.kill().unwrap();
    child.wait().unwrap();

    // node creation cleans dead nodes, but skips one another thread or process is cleaning
    // right now (parallel tests); cleanup_dead_nodes waits for that
    let bus = IpcBus::new(run.clone(), "after").unwrap();
    let _ = bus.cleanup_dead_nodes();
    // cleaning the dead node removed the services only it held
    assert_eq!(bus.run_services().unwrap(), Vec::<String>::new());
    let report = bus.remove_run_resources().unwrap();
    assert!(
        report.in_use.is_empty() && report.removed.is_empty(),
        "{report:?}"
    );
}
