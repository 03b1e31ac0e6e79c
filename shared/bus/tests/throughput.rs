//! Throughput of one hop, printed, not asserted (timing belongs to measurements, not
//! tests). Run it optimized to read the numbers:
//!
//! `cargo test -p padnav-bus --release --test throughput -- --nocapture`
//!
//! iceoryx2: the parent publishes `ImuSample`s (104 B) to a child process that receives and
//! checks each (seq order, CRC); crossbeam: the same between two threads. The publisher is
//! back-pressured by the consumer, so its rate is the hop's rate (within one buffer, 512 of
//! N samples).

mod common;

use std::time::{Duration, Instant};

use common::*;
use padnav_bus::ipc::IpcBus;
use padnav_bus::local::LocalBus;
use padnav_bus::{Bus, Message, PubConfig, Publish, Receive, RunId, SubConfig};
use padnav_messages::ImuSample;

const ENTRY: &str = "child_entry";
/// IMU rate (ALGORITHMS.md): real-time ratio = samples/s / 100.
const RATE_HZ: f64 = 100.0;

#[test]
fn child_entry() {
    let Some((role, run, count)) = child_params() else {
        return;
    };
    let r = (|| -> Result<(), String> {
        if role != "sink" {
            return Err(format!("unknown role {role}"));
        }
        let bus = IpcBus::new(RunId::new(&run).map_err(|e| e.to_string())?, "sink")
            .map_err(|e| e.to_string())?;
        let mut s = bus
            .subscriber::<ImuSample>(&SubConfig::new(1))
            .map_err(|e| e.to_string())?;
        sink(&mut s, count)
    })();
    if let Err(e) = &r {
        eprintln!("sink: {e}");
    }
    std::process::exit(if r.is_ok() { 0 } else { 2 });
}

/// Receive `n` samples as a real consumer would: sleep between batches, check seq and CRC.
fn sink<S: Receive<ImuSample>>(s: &mut S, n: u64) -> Result<(), String> {
    let mut next = 0;
    while next < n {
        while let Some(r) = s.receive().map_err(|e| e.to_string())? {
            if r.msg.header.seq != next || !r.msg.crc_ok() {
                return Err(format!("bad sample at {next}"));
            }
            next += 1;
        }
        if next < n && !s.wait(Duration::from_secs(5)).map_err(|e| e.to_string())? {
            return Err(format!("stalled at {next}"));
        }
    }
    Ok(())
}

/// Publish samples 0..`n` of stream 0 and flush: how long it took.
fn timed_publish<P: Publish<ImuSample>>(p: &mut P, n: u64) -> Duration {
    let t0 = Instant::now();
    for i in 0..n {
        p.publish(&mut imu_sample(i, 0)).unwrap();
    }
    p.flush().unwrap();
    t0.elapsed()
}

fn report(what: &str, n: u64, dt: Duration) {
    let rate = n as f64 / dt.as_secs_f64();
    println!(
        "{what:<44} {n:>7} samples in {:>8.1} ms: {:>10.0} samples/s = {:>7.0}x real time (100 Hz)",
        dt.as_secs_f64() * 1e3,
        rate,
        rate / RATE_HZ
    );
}

#[test]
fn one_ipc_hop_samples_per_second() {
    const N: u64 = 100_000;
    for notify_every in [1usize, 100, 256] {
        let run = RunId::unique("tput");
        let bus = IpcBus::new(run.clone(), "src").unwrap();
        let cfg = PubConfig {
            notify_every,
            ..PubConfig::fast(1)
        };
        let mut p = bus.publisher::<ImuSample>(&cfg).unwrap();
        let mut child = spawn_child(ENTRY, "sink", run.as_str(), N);
        p.wait_for_subscribers(1, Duration::from_secs(20)).unwrap();
        let dt = timed_publish(&mut p, N);
        assert!(wait_child(&mut child, Duration::from_secs(60)).success());
        report(
            &format!("iceoryx2, 2 processes, notify every {notify_every}"),
            N,
            dt,
        );
    }
}

#[test]
fn one_local_hop_samples_per_second() {
    const N: u64 = 100_000;
    for notify_every in [1usize, 100] {
        let bus = LocalBus::new(RunId::unique("tput-local"));
        let cfg = PubConfig {
            notify_every,
            ..PubConfig::fast(1)
        };
        let mut p = bus.publisher::<ImuSample>(&cfg).unwrap();
        let b = bus.clone();
        let t = std::thread::spawn(move || {
            let mut s = b.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
            sink(&mut s, N)
        });
        p.wait_for_subscribers(1, Duration::from_secs(10)).unwrap();
        let dt = timed_publish(&mut p, N);
        t.join().unwrap().unwrap();
        report(
            &format!("crossbeam, 2 threads, notify every {notify_every}"),
            N,
            dt,
        );
    }
}
