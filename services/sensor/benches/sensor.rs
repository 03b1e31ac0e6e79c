//! criterion: one sensor-sim step on the pad (truth with sway, error model, quantization,
//! optical) and in flight (1 kHz ascent truth, increments, error model, quantization), the
//! truth in its default EGM2008 zonal field and in the navigation's J2 field; one GPS fix
//! (its epoch's draws, the error in NED, the geodetic conversion, the publication); one step
//! of the file source replaying a recording (the next IMU, optical and truth rows read and
//! parsed, the sample built and sealed).

use criterion::{criterion_group, criterion_main, Criterion};
use padnav_config::Scenario;
use padnav_sensor::SensorSim;
use std::hint::black_box;

#[path = "../tests/common/mod.rs"]
mod common;

fn bench(c: &mut Criterion) {
    let sc = Scenario::default();
    c.bench_function("sensor sim step (pad, sway north)", |b| {
        let mut sim = SensorSim::new(&sc).unwrap();
        let mut k = 0u64;
        b.iter(|| {
            k += 1;
            if k >= sc.pad_samples() {
                sim = SensorSim::new(&sc).unwrap();
                k = 1;
            }
            black_box(sim.next_sample())
        })
    });
    flight(c, "sensor sim step (flight, 1 kHz truth)", &sc);
    // the truth in the navigation's own J2 field (before issue 20: the cost of the richer field)
    let mut j2 = sc.clone();
    j2.truth.gravity = padnav_config::TruthGravity::Wgs84J2;
    flight(c, "sensor sim step (flight, 1 kHz truth, J2 field)", &j2);
    c.bench_function("gps fix (one epoch, made and published)", |b| {
        let cfg = padnav_config::Gps {
            rate_hz: 10.0,
            latency_s: 0.0,
            ..Default::default()
        };
        let mut sim = SensorSim::new(&sc).unwrap();
        let truth = sim.next_sample().unwrap().truth;
        let mut g = padnav_sensor::gps::GpsSim::new(&cfg, sc.imu.rate_hz, 1);
        let mut k = 0u64;
        b.iter(|| {
            k += 10;
            black_box(g.step(k, &truth))
        })
    });
    file_step(c);
}

fn file_step(c: &mut Criterion) {
    use padnav_sensor::file::FileSource;
    let dir = std::env::temp_dir().join(format!("padnav-bench-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // 100 s at 100 Hz, lift-off at 50 s
    let sc = common::recording(&dir, 10_000, 50.0);
    c.bench_function("sensor file step (IMU + optical + truth rows)", |b| {
        // only the steps are timed: the check pass of a re-opened recording is not a step
        b.iter_custom(|iters| {
            let mut total = std::time::Duration::ZERO;
            let mut f = FileSource::open(&sc).unwrap();
            let mut done = 0;
            while done < iters {
                let t0 = std::time::Instant::now();
                let mut n = 0;
                while done + n < iters {
                    match f.next_sample().unwrap() {
                        Some(o) => {
                            black_box(o);
                            n += 1;
                        }
                        None => break,
                    }
                }
                total += t0.elapsed();
                done += n;
                if done < iters {
                    f = FileSource::open(&sc).unwrap();
                }
            }
            total
        })
    });
    let _ = std::fs::remove_dir_all(&dir);
}

fn flight(c: &mut Criterion, name: &str, sc: &Scenario) {
    c.bench_function(name, |b| {
        let mut sim = SensorSim::new(sc).unwrap();
        for _ in 0..=sc.pad_samples() {
            sim.next_sample();
        }
        let mut left = sc.flight_samples();
        b.iter(|| {
            if left == 0 {
                sim = SensorSim::new(sc).unwrap();
                for _ in 0..=sc.pad_samples() {
                    sim.next_sample();
                }
                left = sc.flight_samples();
            }
            left -= 1;
            black_box(sim.next_sample())
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
