//! The per-message paths allocate nothing after construction: a counting global allocator
//! (per thread, so the harness's own threads do not interfere) around `BusInjector::apply`
//! with every bus fault kind at once, `FaultyPublisher::publish` and `FaultyReceiver::receive`
//! over the in-process bus, and `ImuFaults::apply`.

use padnav_bus::local::LocalBus;
use padnav_bus::{Bus, PubConfig, Publish, Receive, RunId};
use padnav_faults::{mission_time_s, BusInjector, FaultyPublisher, ImuFaults};
use padnav_messages::{ImuSample, Message};
use padnav_testkit::allocs;

mod common;
use common::{faulty_subscriber, specs};

#[global_allocator]
static GLOBAL: padnav_testkit::CountingAlloc = padnav_testkit::CountingAlloc;

/// Every bus kind on one topic, each active often.
const ALL_BUS_KINDS: [&str; 9] = [
    "imu/samples:freeze:p=0.01,duration_s=0.05",
    "imu/samples:nan:p=0.01",
    "imu/samples:spike:p=0.01,sigma=50",
    "imu/samples:drop:p=0.01,burst=3",
    "imu/samples:duplicate:p=0.01",
    "imu/samples:reorder:p=0.01,depth=4",
    "imu/samples:delay:samples=7,start_s=10,end_s=20",
    "imu/samples:delay:ms=35,start_s=30,end_s=40",
    "imu/samples:corrupt:p=0.01,bits=5",
];

fn sample(k: u64) -> ImuSample {
    let mut s = ImuSample {
        gyro_counts: [k as i64; 3],
        accel_counts: [2 * k as i64; 3],
        gyro_quantum_rad: 9.696e-6,
        accel_quantum_mps: 0.0017,
        ..Default::default()
    };
    s.header.seq = k;
    s.header.t_sample_ns = k as i64 * 10_000_000;
    s.seal();
    s
}

#[test]
fn the_counter_sees_an_allocation() {
    let before = allocs();
    let v: Vec<u64> = Vec::with_capacity(16);
    assert!(allocs() > before && v.capacity() >= 16);
}

#[test]
fn bus_injector_apply_allocates_nothing() {
    let mut inj = BusInjector::<ImuSample>::for_publisher(&specs(&ALL_BUS_KINDS), 3).unwrap();
    let mut emitted = 0u64;
    let before = allocs();
    for k in 0..6000 {
        let s = sample(k);
        inj.apply(&s, mission_time_s(&s), &mut |_| emitted += 1);
    }
    inj.flush(&mut |_| emitted += 1);
    assert_eq!(allocs() - before, 0, "allocations in 6000 samples");
    // every kind fired
    for r in inj.report() {
        assert!(r.counters.injected > 0, "{} never fired", r.kind);
    }
    assert!(emitted > 5000);
}

#[test]
fn wrappers_over_the_local_bus_allocate_nothing_per_message() {
    let bus = LocalBus::new(RunId::unique("faults-alloc"));
    let faults = specs(&[
        "imu/samples:reorder:p=0.05,depth=3",
        "imu/samples:duplicate:p=0.05",
        "imu/samples>navigation:delay:samples=4",
        "imu/samples>navigation:corrupt:p=0.05",
    ]);
    let port = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    let mut r = faulty_subscriber(&bus, &faults, 5, "navigation");
    let mut p = FaultyPublisher::new(port, BusInjector::for_publisher(&faults, 5).unwrap());
    let mut got = 0u64;
    let mut bad = 0u64;
    let mut pump = |samples: std::ops::Range<u64>| {
        for k in samples {
            let mut s = sample(k);
            p.publish(&mut s).unwrap();
            while let Some(m) = r.receive().unwrap() {
                got += 1;
                bad += u64::from(!m.msg.crc_ok());
            }
        }
    };
    // warm-up: the transport's first sends (channel blocks) may allocate
    pump(0..200);
    let before = allocs();
    pump(200..5000);
    assert_eq!(allocs() - before, 0, "allocations in 4800 samples");
    assert!(got > 4000 && bad > 0);
}

#[test]
fn imu_faults_apply_allocates_nothing() {
    let mut f = ImuFaults::new(&specs(&[
        "imu:bias_step:axis=x,gyro_degph=10,start_s=1",
        "imu:stuck:axis=y,sensor=gyro,start_s=2,end_s=3",
        "imu:saturation:accel_mps2=5",
        "imu:scale_step:axis=z,accel_ppm=300",
    ]))
    .unwrap();
    let dt_s = 0.01;
    let mut saturated = 0;
    let before = allocs();
    for k in 1..1000 {
        let mut g = [1e-4; 3];
        let mut a = [0.098; 3];
        saturated += f.apply(k as f64 * dt_s, dt_s, &mut g, &mut a).count_ones();
    }
    assert_eq!(allocs() - before, 0);
    assert_eq!(saturated, 999, "9.8 m/s² clipped at 5 m/s² every sample");
}
