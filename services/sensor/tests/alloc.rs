//! The sensor's 100 Hz step allocates nothing: a counting global allocator, per thread (the
//! test harness's main thread allocates when it parks waiting for a slow test — a loaded
//! machine made a process-wide counter see 4 of those in about one run in ten).

use padnav_config::Scenario;
use padnav_sensor::SensorSim;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static A: Counting = Counting;

fn allocs() -> u64 {
    ALLOCS.with(|c| c.get())
}

#[test]
fn sensor_steps_allocate_nothing_on_the_pad_or_in_flight() {
    let mut sc = Scenario::default();
    sc.run.pad_duration_s = 60.0;
    sc.run.flight_duration_s = 30.0;
    let mut sim = SensorSim::new(&sc).unwrap();
    // warm-up: the first flight sample creates the ascent generator (once per run)
    for _ in 0..=sc.pad_samples() + 1 {
        sim.next_sample();
    }
    let mut sim2 = SensorSim::new(&sc).unwrap();
    sim2.next_sample();
    let before = allocs();
    for _ in 0..sc.pad_samples() - 1 {
        std::hint::black_box(sim2.next_sample());
    }
    while let Some(s) = sim.next_sample() {
        std::hint::black_box(s);
    }
    let n = allocs() - before;
    assert_eq!(
        n,
        0,
        "{n} allocations in {} pad and {} flight steps",
        sc.pad_samples() - 1,
        sc.flight_samples() - 1
    );
}
