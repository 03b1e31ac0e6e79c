//! Helpers shared by the bus tests: a deterministic IMU sample stream and child processes.
#![allow(dead_code)]

use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use padnav_bus::{Bus, BusError, Message, PubConfig, Publish, Receive, Received, SubConfig};
use padnav_messages::ImuSample;

/// Environment variable selecting a child role in a re-executed test binary.
pub const ROLE_ENV: &str = "PADNAV_BUS_TEST_ROLE";
pub const RUN_ENV: &str = "PADNAV_BUS_TEST_RUN";
pub const COUNT_ENV: &str = "PADNAV_BUS_TEST_COUNT";

/// Gyro pulse weight: 2 arcsec (Naro-1 IMU, ALGORITHMS.md).
const GYRO_QUANTUM_RAD: f64 = 2.0 / 3600.0 * core::f64::consts::PI / 180.0;
/// Accelerometer pulse weight: 1.7 mm/s (Naro-1 IMU, ALGORITHMS.md).
const ACCEL_QUANTUM_MPS: f64 = 0.0017;
/// 100 Hz sample period (ns).
const DT_NS: i64 = 10_000_000;

/// Sample number `i` of a synthetic stream; `marker` tells streams (runs) apart.
pub fn imu_sample(i: u64, marker: i64) -> ImuSample {
    let k = i as i64;
    let mut s = ImuSample {
        gyro_counts: [k, -2 * k, 3 * k + marker],
        accel_counts: [7 * k, k % 13, marker],
        gyro_quantum_rad: GYRO_QUANTUM_RAD,
        accel_quantum_mps: ACCEL_QUANTUM_MPS,
        ..Default::default()
    };
    s.header.sample_seq = i;
    s.header.t_sample_ns = k * DT_NS;
    s
}

/// Why a received sample is not sample `i` of stream `marker`, if it is not.
pub fn check_sample(r: &Received<ImuSample>, i: u64, marker: i64) -> Result<(), String> {
    let m = &r.msg;
    if m.header.seq != i {
        return Err(format!("seq {} where {i} was due", m.header.seq));
    }
    if !m.crc_ok() {
        return Err(format!("CRC mismatch at seq {i}"));
    }
    let want = imu_sample(i, marker);
    if m.gyro_counts != want.gyro_counts
        || m.accel_counts != want.accel_counts
        || m.header.sample_seq != i
        || m.header.t_sample_ns != want.header.t_sample_ns
    {
        return Err(format!("payload of seq {i} is not the one published"));
    }
    if m.header.t_pub_ns == 0 || r.t_recv_ns < m.header.t_pub_ns {
        return Err(format!(
            "stamps of seq {i}: pub {} recv {}",
            m.header.t_pub_ns, r.t_recv_ns
        ));
    }
    Ok(())
}

/// Receive `n` samples of stream `marker` in order (seq 0..n), sleeping between batches.
/// Gives up after `limit` without progress.
pub fn receive_all<S: Receive<ImuSample>>(
    sub: &mut S,
    n: u64,
    marker: i64,
    limit: Duration,
) -> Result<(), String> {
    let mut next = 0u64;
    let mut last_progress = Instant::now();
    while next < n {
        while let Some(r) = sub.receive().map_err(|e: BusError| e.to_string())? {
            check_sample(&r, next, marker)?;
            next += 1;
            last_progress = Instant::now();
        }
        if next >= n {
            break;
        }
        if last_progress.elapsed() > limit {
            return Err(format!("stalled after {next} of {n} samples"));
        }
        sub.wait(Duration::from_millis(200))
            .map_err(|e| e.to_string())?;
    }
    match sub.receive().map_err(|e| e.to_string())? {
        None => Ok(()),
        Some(r) => Err(format!("extra sample seq {}", r.msg.header.seq)),
    }
}

/// Subscribe to `bus` (one publisher expected) and receive its `n` samples of stream 0 in
/// order ([`receive_all`], 10 s without progress a failure).
pub fn subscribe_and_receive_all<B: Bus>(bus: &B, n: u64) -> Result<(), String> {
    let mut sub = bus
        .subscriber::<ImuSample>(&SubConfig::new(1))
        .map_err(|e| e.to_string())?;
    receive_all(&mut sub, n, 0, Duration::from_secs(10))
}

/// A fast-mode publisher of `imu/samples` on `bus` expecting one subscriber, and that
/// subscriber.
#[allow(clippy::type_complexity)]
pub fn publisher_and_subscriber<B: Bus>(
    bus: &B,
) -> Result<(B::Pub<ImuSample>, B::Sub<ImuSample>), String> {
    let p = bus
        .publisher::<ImuSample>(&PubConfig::fast(1))
        .map_err(|e| e.to_string())?;
    let sub = bus
        .subscriber::<ImuSample>(&SubConfig::new(1))
        .map_err(|e| e.to_string())?;
    Ok((p, sub))
}

/// Publish samples 0..`n` of stream 0, each reaching `reached` subscribers, then flush.
pub fn publish_all<P: Publish<ImuSample>>(p: &mut P, n: u64, reached: usize) {
    for i in 0..n {
        assert_eq!(
            p.publish(&mut imu_sample(i, 0)).unwrap(),
            reached,
            "seq {i}"
        );
    }
    p.flush().unwrap();
}

/// Re-execute this test binary running only the test `entry`, with `role`.
pub fn spawn_child(entry: &str, role: &str, run: &str, count: u64) -> Child {
    let exe = std::env::current_exe().expect("test binary path");
    Command::new(exe)
        .args([entry, "--exact", "--nocapture", "--test-threads=1"])
        .env(ROLE_ENV, role)
        .env(RUN_ENV, run)
        .env(COUNT_ENV, count.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("spawn child test process")
}

/// Wait for a child, killing it after `limit` (a hang is a failure, not a stuck test).
pub fn wait_child(child: &mut Child, limit: Duration) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(st) = child.try_wait().expect("wait on child") {
            return st;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let st = child.wait().expect("reap child");
            panic!("child did not finish within {limit:?} (killed: {st})");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The child's parameters, if this process is a child.
pub fn child_params() -> Option<(String, String, u64)> {
    let role = std::env::var(ROLE_ENV).ok()?;
    let run = std::env::var(RUN_ENV).ok()?;
    let count = std::env::var(COUNT_ENV).ok()?.parse().ok()?;
    Some((role, run, count))
}
