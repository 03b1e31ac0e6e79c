//! criterion: whole missions in one process through the plain loop (the compute floor the
//! multi-process chain is compared with): the 430 s pad phase, and pad + 540 s flight.

use criterion::{criterion_group, criterion_main, Criterion};
use padnav::chain::plain::{run_mission, HandoffSource};
use padnav_config::Scenario;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("mission");
    g.sample_size(10);
    let mut pad = Scenario::default();
    pad.run.flight_duration_s = 0.0;
    g.bench_function(
        "pad phase 430 s, sim + PI alignment + navigation buffer",
        |b| {
            b.iter(|| {
                black_box(
                    run_mission(&pad, HandoffSource::Alignment, false)
                        .unwrap()
                        .handoff,
                )
            })
        },
    );
    let full = Scenario::default();
    g.bench_function(
        "full mission 430 s pad + 540 s flight (truth at 1 kHz)",
        |b| {
            b.iter(|| {
                black_box(
                    run_mission(&full, HandoffSource::Alignment, false)
                        .unwrap()
                        .nav
                        .len(),
                )
            })
        },
    );
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
