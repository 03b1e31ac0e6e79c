//! The crossbeam transport between threads: the same contract as iceoryx2 in one process.

mod common;

use std::thread;
use std::time::Duration;

use common::*;
use padnav_bus::local::LocalBus;
use padnav_bus::{Bus, BusError, PubConfig, Publish, Receive, RunId, SubConfig, Topic};
use padnav_messages::ImuSample;

/// (b) 20,000 samples, fast mode (batched wake-ups, lossless), publisher and subscriber in
/// two threads after the handshake: all received in order, CRC and payload intact.
#[test]
fn threads_fast_mode_lossless_in_order() {
    const N: u64 = 20_000;
    let bus = LocalBus::new(RunId::unique("local-fast"));
    let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    let sub_thread = {
        let bus = bus.clone();
        thread::spawn(move || subscribe_and_receive_all(&bus, N))
    };
    p.wait_for_subscribers(1, Duration::from_secs(10)).unwrap();
    publish_all(&mut p, N, 1);
    sub_thread.join().unwrap().unwrap();
}

/// Two consumers of one topic in two threads both get every sample.
#[test]
fn two_consumers_each_get_everything() {
    const N: u64 = 5_000;
    let bus = LocalBus::new(RunId::unique("local-fanout"));
    let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(2)).unwrap();
    let consumers: Vec<_> = (0..2)
        .map(|_| {
            let bus = bus.clone();
            thread::spawn(move || subscribe_and_receive_all(&bus, N))
        })
        .collect();
    p.wait_for_subscribers(2, Duration::from_secs(10)).unwrap();
    publish_all(&mut p, N, 2);
    for c in consumers {
        c.join().unwrap().unwrap();
    }
}

/// A consumer that goes away (thread ends, subscriber dropped) makes the next publish
/// `Undelivered` rather than blocking.
#[test]
fn dropped_subscriber_is_undelivered() {
    let bus = LocalBus::new(RunId::unique("local-drop"));
    let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    {
        let b = bus.clone();
        thread::spawn(move || {
            let _s = b.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
        })
        .join()
        .unwrap();
    }
    assert_eq!(p.subscriber_count(), 0);
    assert_eq!(
        p.publish(&mut imu_sample(0, 0)).unwrap_err(),
        BusError::Undelivered {
            topic: Topic::ImuSamples,
            seq: 0,
            reached: 0,
            expected: 1
        }
    );
}

/// (d) Isolation in-process: two buses, even with the same run id, share nothing.
#[test]
fn separate_buses_share_nothing() {
    let run = RunId::unique("local-iso");
    let a = LocalBus::new(run.clone());
    let b = LocalBus::new(run);
    let mut pa = a.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    let mut sa = a.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
    let mut sc = SubConfig::new(1);
    sc.attach_timeout = Duration::from_millis(30);
    assert!(matches!(
        b.subscriber::<ImuSample>(&sc).unwrap_err(),
        BusError::PublisherTimeout { found: 0, .. }
    ));
    let mut sb = b.subscriber::<ImuSample>(&SubConfig::new(0)).unwrap();
    assert_eq!(pa.publish(&mut imu_sample(0, 5)).unwrap(), 1);
    check_sample(&sa.receive().unwrap().unwrap(), 0, 5).unwrap();
    assert!(sb.receive().unwrap().is_none());
}
