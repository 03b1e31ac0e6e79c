//! criterion: one sensor-sim step on the pad (truth with sway, error model, quantization,
//! optical) and in flight (1 kHz ascent truth, increments, error model, quantization), the
//! truth in its default EGM2008 zonal field and in the navigation's J2 field; one GPS fix
//! (its epoch's draws, the error in NED, the geodetic conversion, the publication).

use criterion::{criterion_group, criterion_main, Criterion};
use padnav_config::Scenario;
use padnav_sensor::SensorSim;
use std::hint::black_box;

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
