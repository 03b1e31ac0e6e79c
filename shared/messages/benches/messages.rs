//! Message integrity cost on the 100 Hz path: `seal` (CRC-32 of the payload with the CRC
//! field zeroed, then stored) and `crc_ok` (the receiver's check) for the two 100 Hz
//! payloads every sample crosses, `ImuSample` (sensor → alignment, navigation) and
//! `NavState` (navigation → telemetry).

use criterion::{criterion_group, criterion_main, Criterion};
use padnav_messages::{ImuSample, Message, NavState};
use std::hint::black_box;

/// A flight-like IMU sample (non-zero counts in every field the CRC covers).
fn imu(seq: u64) -> ImuSample {
    let k = seq as i64;
    let mut s = ImuSample {
        gyro_counts: [3 * k, -k, 17 * k],
        accel_counts: [-147 * k, 2 * k, -k],
        gyro_quantum_rad: 9.696e-6,
        accel_quantum_mps: 0.0017,
        ..Default::default()
    };
    s.header.seq = seq;
    s.header.sample_seq = seq;
    s.header.t_sample_ns = k * 10_000_000;
    s
}

/// A navigation state 100 s into the flight (values only need to be non-trivial bytes).
fn nav(seq: u64) -> NavState {
    let x = seq as f64;
    let mut m = NavState {
        r_e_m: [-3_200_123.4 + x, 4_170_456.7, 3_587_890.1 - x],
        v_e_mps: [120.5, -310.25, 880.0 + x * 1e-3],
        c_b_e: [[0.1, -0.2, 0.97], [0.3, 0.94, 0.1], [-0.95, 0.28, 0.12]],
        lat_rad: 0.59,
        lon_rad: 2.22,
        h_m: 85_000.0 + x,
        v_ned_mps: [-800.0, 140.0, -420.0],
        rpy_rad: [0.01, 0.6, 2.9],
        samples_integrated: seq,
        samples_missing: 0,
        ..Default::default()
    };
    m.header.seq = seq;
    m.header.sample_seq = seq + 43_000;
    m
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("messages");
    println!(
        "payload sizes: ImuSample {} B, NavState {} B",
        size_of::<ImuSample>(),
        size_of::<NavState>()
    );

    g.bench_function("seal ImuSample", |b| {
        let mut s = imu(12_345);
        b.iter(|| {
            s.header.seq += 1;
            black_box(&mut s).seal();
            black_box(s.header.crc)
        })
    });
    g.bench_function("crc_ok ImuSample", |b| {
        let mut s = imu(12_345);
        s.seal();
        b.iter(|| black_box(&s).crc_ok())
    });
    g.bench_function("seal NavState", |b| {
        let mut m = nav(12_345);
        b.iter(|| {
            m.header.seq += 1;
            black_box(&mut m).seal();
            black_box(m.header.crc)
        })
    });
    g.bench_function("crc_ok NavState", |b| {
        let mut m = nav(12_345);
        m.seal();
        b.iter(|| black_box(&m).crc_ok())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
