//! The sensor's 100 Hz step allocates nothing: a counting global allocator, per thread (the
//! test harness's main thread allocates when it parks waiting for a slow test — a loaded
//! machine made a process-wide counter see 4 of those in about one run in ten).

use padnav_config::Scenario;
use padnav_sensor::SensorSim;
use padnav_testkit::allocs;

#[global_allocator]
static GLOBAL: padnav_testkit::CountingAlloc = padnav_testkit::CountingAlloc;

#[test]
fn sensor_steps_allocate_nothing_on_the_pad_or_in_flight() {
    let mut sc = Scenario::default();
    sc.run.pad_duration_s = 60.0;
    sc.run.flight_duration_s = 30.0;
    // the GPS at its highest rate, with an outage on the pad and one in flight
    sc.gps.rate_hz = 10.0;
    sc.gps.outages = vec![[20.0, 25.0], [70.0, 75.0]];
    let mut sim = SensorSim::new(&sc).unwrap();
    // warm-up: the first flight sample creates the ascent generator (once per run)
    for _ in 0..=sc.pad_samples() + 1 {
        sim.next_sample();
    }
    let mut sim2 = SensorSim::new(&sc).unwrap();
    sim2.next_sample();
    let mut fixes = 0u64;
    let before = allocs();
    for _ in 0..sc.pad_samples() - 1 {
        let s = std::hint::black_box(sim2.next_sample());
        fixes += s.is_some_and(|s| s.gps.is_some()) as u64;
    }
    while let Some(s) = sim.next_sample() {
        fixes += s.gps.is_some() as u64;
        std::hint::black_box(s);
    }
    let n = allocs() - before;
    // 10 Hz over the 59.99 s of the pad loop and the 29.99 s of flight: ~900 fixes
    assert!(fixes > 850, "{fixes} GPS fixes published");
    assert_eq!(
        n,
        0,
        "{n} allocations in {} pad and {} flight steps",
        sc.pad_samples() - 1,
        sc.flight_samples() - 1
    );
}
