//! The wrappers over the in-process transport: what a subscriber receives is exactly what the
//! injector emitted (byte for byte), and the shared IMU decoder detects every injected fault.

use padnav_bus::local::LocalBus;
use padnav_bus::{Bus, PubConfig, Publish, Receive, RunId, SubConfig};
use padnav_faults::{mission_time_s, BusInjector, FaultyPublisher};
use padnav_messages::imu::{ImuCounters, ImuDecoder};
use padnav_messages::{ImuSample, Message};

mod common;
use common::{faulty_subscriber, specs};

const SEED: u64 = 11;
/// Sample interval of the stream (ns): 100 Hz.
const DT_NS: i64 = 10_000_000;

/// Sample `k` as the sensor makes it (the bus stamps seq, t_pub_ns and the CRC).
fn sample(k: u64) -> ImuSample {
    let mut s = ImuSample {
        gyro_counts: [k as i64, -(k as i64), 3 * k as i64],
        accel_counts: [2 * k as i64, 7, -(k as i64)],
        gyro_quantum_rad: 9.696e-6,
        accel_quantum_mps: 0.0017,
        ..Default::default()
    };
    s.header.sample_seq = k;
    s.header.t_sample_ns = k as i64 * DT_NS;
    s
}

/// What one run over the bus gave.
struct Run {
    /// The caller's copies after publish: stamped and sealed, before any fault.
    clean: Vec<ImuSample>,
    /// What the subscriber received, in order.
    received: Vec<ImuSample>,
    injected: u64,
    events: u64,
}

/// Publish `n` samples through a FaultyPublisher on a LocalBus and receive them on one
/// plain subscriber, interleaved (one thread; the subscriber buffer never fills).
fn run(texts: &[&str], n: u64) -> Run {
    let bus = LocalBus::new(RunId::unique("faults"));
    let faults = specs(texts);
    let port = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    let mut sub = bus.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
    let mut p = FaultyPublisher::new(port, BusInjector::for_publisher(&faults, SEED).unwrap());
    let mut clean = Vec::new();
    let mut received = Vec::new();
    for k in 0..n {
        let mut s = sample(k);
        p.publish(&mut s).unwrap();
        clean.push(s);
        while let Some(r) = sub.receive().unwrap() {
            received.push(r.msg);
        }
    }
    p.release_held().unwrap();
    p.flush().unwrap();
    while let Some(r) = sub.receive().unwrap() {
        received.push(r.msg);
    }
    let report = p.injector().report();
    Run {
        clean,
        received,
        injected: report.iter().map(|r| r.counters.injected).sum(),
        events: report.iter().map(|r| r.counters.events).sum(),
    }
}

fn decode(msgs: &[ImuSample]) -> ImuCounters {
    let mut d = ImuDecoder::new();
    for m in msgs {
        d.push(m);
    }
    d.counters()
}

#[test]
fn the_subscriber_receives_exactly_what_the_injector_emitted() {
    let texts = [
        "imu/samples:drop:p=0.02,burst=4",
        "imu/samples:duplicate:p=0.02",
        "imu/samples:reorder:p=0.02,depth=2",
        "imu/samples:corrupt:p=0.02,bits=2",
        "imu/samples:spike:p=0.02,field=accel_counts,magnitude=1000",
    ];
    let r = run(&texts, 20_000);
    // the caller's copies are stamped as the bus stamps: consecutive seqs, a publish time,
    // a good CRC
    for (k, m) in r.clean.iter().enumerate() {
        assert_eq!(m.header.seq, k as u64);
        assert!(m.header.t_pub_ns > 0 && m.crc_ok());
    }
    // a fresh injector with the same faults and seed, fed the same sealed messages, emits
    // what went over the bus, byte for byte
    let mut reference = BusInjector::<ImuSample>::for_publisher(&specs(&texts), SEED).unwrap();
    let mut want = Vec::new();
    for m in &r.clean {
        reference.apply(m, mission_time_s(m), &mut |x| want.push(*x));
    }
    reference.flush(&mut |x| want.push(*x));
    assert_eq!(r.received.len(), want.len());
    for (i, (a, b)) in r.received.iter().zip(&want).enumerate() {
        assert_eq!(bytemuck::bytes_of(a), bytemuck::bytes_of(b), "message {i}");
    }
    assert!(r.injected > 0);
}

#[test]
fn no_fault_is_the_plain_bus() {
    let r = run(&[], 1000);
    assert_eq!(r.received, r.clean);
    assert_eq!(r.injected, 0);
}

#[test]
fn the_decoder_detects_every_injected_fault() {
    // one kind per run, the first and last samples clean so every loss is a gap
    let n = 30_000;
    let end = "start_s=1,end_s=290";

    let r = run(&[&format!("imu/samples:drop:p=0.01,burst=10,{end}")], n);
    let c = decode(&r.received);
    assert_eq!(c.missing, r.injected, "every drop counted");
    assert_eq!(r.injected, 10 * r.events, "10-sample bursts");
    // back-to-back bursts make one longer gap
    assert!(c.gaps <= r.events && c.gaps > 0);
    assert_eq!((c.corrupt, c.duplicates, c.out_of_order), (0, 0, 0));

    let r = run(&[&format!("imu/samples:corrupt:p=0.01,{end}")], n);
    let c = decode(&r.received);
    assert_eq!(c.corrupt, r.injected, "CRC detected == injected");
    assert!(r.injected > 200);

    let r = run(&[&format!("imu/samples:duplicate:p=0.01,{end}")], n);
    let c = decode(&r.received);
    assert_eq!(c.duplicates, r.injected);
    assert_eq!(c.accepted, n);

    let r = run(&[&format!("imu/samples:reorder:p=0.01,depth=3,{end}")], n);
    let c = decode(&r.received);
    assert_eq!(c.out_of_order, r.injected);
    // a late sample was bridged as a gap by the cumulative counts when it was overtaken
    assert_eq!(c.missing, r.injected);
    assert_eq!(c.accepted + c.out_of_order, n);
}

#[test]
fn a_directed_fault_reaches_only_its_subscriber() {
    let bus = LocalBus::new(RunId::unique("faults-directed"));
    let faults = specs(&["imu/samples>navigation:drop:p=0.05"]);
    let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(2)).unwrap();
    let mut nav = faulty_subscriber(&bus, &faults, SEED, "navigation");
    // alignment's side has no fault: its wrapper passes everything
    let mut align = faulty_subscriber(&bus, &faults, SEED, "alignment");
    assert!(align.injector().is_empty());
    let n = 10_000u64;
    let (mut got_nav, mut got_align) = (Vec::new(), Vec::new());
    for k in 0..n {
        p.publish(&mut sample(k)).unwrap();
        while let Some(r) = nav.receive().unwrap() {
            got_nav.push(r.msg.header.seq);
        }
        while let Some(r) = align.receive().unwrap() {
            got_align.push(r.msg.header.seq);
        }
    }
    assert_eq!(got_align, (0..n).collect::<Vec<_>>());
    let dropped = nav.injector().counters(0).unwrap().injected;
    assert_eq!(got_nav.len() as u64, n - dropped);
    assert!(got_nav.windows(2).all(|w| w[0] < w[1]));
    assert!(dropped > 0);
}

#[test]
fn a_receiver_delay_holds_then_releases_in_order() {
    let bus = LocalBus::new(RunId::unique("faults-delay"));
    let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    let delay = specs(&["imu/samples>navigation:delay:samples=5"]);
    let mut nav = faulty_subscriber(&bus, &delay, SEED, "navigation");
    let mut got = Vec::new();
    for k in 0..20u64 {
        p.publish(&mut sample(k)).unwrap();
        while let Some(r) = nav.receive().unwrap() {
            // sample k - 5 arrives with sample k
            assert_eq!(r.msg.header.seq + 5, k);
            got.push(r.msg.header.seq);
        }
    }
    nav.release_held();
    while let Some(r) = nav.receive().unwrap() {
        got.push(r.msg.header.seq);
    }
    assert_eq!(got, (0..20).collect::<Vec<_>>());
}

/// `publish_clean` sends past every fault with the seq stream continuous: with a corrupt
/// fault on every message, the clean ones arrive intact and in sequence between the others.
#[test]
fn a_clean_publish_bypasses_the_faults_and_keeps_the_sequence() {
    let bus = LocalBus::new(RunId::unique("faults-clean"));
    let port = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    let mut sub = bus.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
    let faults = specs(&["imu/samples:corrupt:p=1"]);
    let mut p = FaultyPublisher::new(port, BusInjector::for_publisher(&faults, SEED).unwrap());
    for k in 0..10u64 {
        let mut s = sample(k);
        if k % 2 == 0 {
            p.publish(&mut s).unwrap();
        } else {
            p.publish_clean(&mut s).unwrap();
        }
        let r = sub.receive().unwrap().expect("one message per publish");
        assert_eq!(r.msg.header.seq, k, "seq continuous");
        assert_eq!(r.msg.crc_ok(), k % 2 == 1, "sample {k}");
    }
    assert_eq!(p.next_seq(), 10);
    assert_eq!(p.injector().report()[0].counters.injected, 5);
}
