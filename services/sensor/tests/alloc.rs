//! The sensor's 100 Hz step allocates nothing: a counting global allocator, per thread (the
//! test harness's main thread allocates when it parks waiting for a slow test — a loaded
//! machine made a process-wide counter see 4 of those in about one run in ten).

use padnav_config::Scenario;
use padnav_sensor::SensorSim;
use padnav_testkit::allocs;

mod common;
use common::recording;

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

#[test]
fn the_file_source_streams_allocation_free_and_holds_no_rows() {
    use padnav_sensor::file::FileSource;
    let dir = std::env::temp_dir().join(format!("padnav-file-alloc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // opening (the check of every row) costs the same allocations for 10× the rows: its
    // memory does not grow with the recording (60 s and 600 s of samples)
    let mut opened = Vec::new();
    for n in [6_000u64, 60_000] {
        let sc = recording(&dir, n, 10.0);
        let before = allocs();
        let f = FileSource::open(&sc).unwrap();
        opened.push(allocs() - before);
        assert_eq!(f.summary().imu_rows, n);
        assert_eq!(f.summary().truth_rows, n);
        assert_eq!(f.summary().optical_rows, n / 100);
    }
    assert_eq!(
        opened[0], opened[1],
        "allocations opening 6,000 and 60,000 rows"
    );
    // the 100 Hz step: after the first samples (the line buffers' first growth), nothing
    let mut f = FileSource::open(&recording(&dir, 6_000, 10.0)).unwrap();
    for _ in 0..10 {
        f.next_sample().unwrap().unwrap();
    }
    let before = allocs();
    let mut steps = 0u64;
    let mut truths = 0u64;
    while let Some(o) = f.next_sample().unwrap() {
        truths += u64::from(o.truth.is_some());
        steps += 1;
        std::hint::black_box(o);
    }
    let n = allocs() - before;
    // samples 10..=6000 published, each with its truth row
    assert_eq!((steps, truths), (5_991, 5_991));
    assert_eq!(n, 0, "{n} allocations in {steps} file-source steps");
    let _ = std::fs::remove_dir_all(&dir);
}
