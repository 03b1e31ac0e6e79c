//! Telemetry cost per message: CCSDS space-packet encode (primary header, big-endian user
//! data in schema order, CRC-16) of the two 100 Hz payloads, and one recording write
//! (`Recorder::write`: length, topic, receive time, payload, CRC-32) into a `Vec`.

use criterion::{criterion_group, criterion_main, Criterion};
use padnav_messages::Message;
use padnav_telemetry::ccsds::{encode, MAX_PACKET_LEN};
use padnav_telemetry::record::Recorder;
use padnav_telemetry::timecode::MissionClock;
use std::hint::black_box;
use std::time::{Duration, Instant};

#[path = "../../../shared/messages/benches/common/payloads.rs"]
mod payloads;

/// The mission clock of a run starting 2026-12-19T00:00:00Z, 100 Hz.
static CLOCK: std::sync::LazyLock<MissionClock> =
    std::sync::LazyLock::new(|| MissionClock::new(1_797_638_400_000_000_000, 37, 10_000_000));

/// Records per timed batch: the buffer is allocated and touched before timing, so the
/// bench sees the write path, not page faults or `Vec` growth.
const BATCH: usize = 10_000;

fn bench_recorder<M: Message>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    m: M,
) {
    // record = length u32 + topic u16 + flags u16 + t_recv u64 + payload + CRC-32
    let rec_len = 4 + 2 + 2 + 8 + size_of::<M>() + 4;
    let mut spare: Option<Vec<u8>> = Some(vec![0u8; 4096 + BATCH * rec_len]);
    g.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let mut left = iters as usize;
            while left > 0 {
                let n = left.min(BATCH);
                let mut buf = spare.take().expect("buffer");
                buf.clear();
                let mut rec = Recorder::new(buf).expect("header into a Vec");
                let t0 = Instant::now();
                for t in 0..n as u64 {
                    rec.write(black_box(&m), t).expect("write into a Vec");
                }
                total += t0.elapsed();
                spare = Some(rec.into_inner());
                left -= n;
            }
            total
        })
    });
}

/// Bench encoding `m` into one space packet, its time code included, as `name`.
fn bench_encode<M: Message>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    m: &M,
) {
    let mut buf = [0u8; MAX_PACKET_LEN];
    g.bench_function(name, |b| {
        let mut seq = 0u16;
        b.iter(|| {
            seq = seq.wrapping_add(1);
            // the time code is part of every packet's cost
            let t = CLOCK.cuc_of(M::TOPIC, bytemuck::bytes_of(black_box(m)));
            black_box(encode(black_box(m), seq, t, &mut buf).expect("fits"))
        })
    });
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("telemetry");
    let mut s = payloads::imu(4_321);
    s.seal();
    let mut m = payloads::nav(4_321);
    m.seal();
    bench_encode(&mut g, "ccsds encode ImuSample", &s);
    bench_encode(&mut g, "ccsds encode NavState", &m);
    bench_recorder(&mut g, "recorder write ImuSample", s);
    bench_recorder(&mut g, "recorder write NavState", m);
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
