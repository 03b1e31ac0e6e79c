//! Message integrity cost on the 100 Hz path: `seal` (CRC-32 of the payload with the CRC
//! field zeroed, then stored) and `crc_ok` (the receiver's check) for the two 100 Hz
//! payloads every sample crosses, `ImuSample` (sensor → alignment, navigation) and
//! `NavState` (navigation → telemetry).

use criterion::{criterion_group, criterion_main, Criterion};
use padnav_messages::{ImuSample, Message, NavState};
use std::hint::black_box;

#[path = "common/payloads.rs"]
mod payloads;
use payloads::{imu, nav};

/// Bench sealing (the sender's CRC, after a header change) and checking (the receiver's)
/// the payload `m` as `name`.
fn bench_integrity<M: Message>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    mut m: M,
) {
    let mut sealed = m;
    sealed.seal();
    g.bench_function(format!("seal {name}"), |b| {
        b.iter(|| {
            m.header_mut().seq += 1;
            black_box(&mut m).seal();
            black_box(m.header().crc)
        })
    });
    g.bench_function(format!("crc_ok {name}"), |b| {
        b.iter(|| black_box(&sealed).crc_ok())
    });
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("messages");
    println!(
        "payload sizes: ImuSample {} B, NavState {} B",
        size_of::<ImuSample>(),
        size_of::<NavState>()
    );

    bench_integrity(&mut g, "ImuSample", imu(12_345));
    bench_integrity(&mut g, "NavState", nav(12_345));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
