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

/// A recording of 100 s at 100 Hz (IMU increments, 1 Hz optical, a truth row per sample, at
/// the precision `padnav fly --imu-csv` writes) in a scratch folder.
fn recording(dir: &std::path::Path) -> Scenario {
    use std::fmt::Write;
    let mut imu = format!("{}\n", padnav_sensor::replay::IMU_HEADER);
    let mut opt = format!("{}\n", padnav_sensor::file::OPTICAL_HEADER);
    let mut truth = format!("{}\n", padnav_sensor::file::TRUTH_HEADER);
    for k in 1..=10_000u64 {
        let t = k as f64 * 0.01;
        writeln!(
            imu,
            "{t},7.292115e-7,1.5e-8,-2.25e-9,-0.0980665,1.2e-6,-3.4e-7"
        )
        .unwrap();
        if k % 100 == 0 {
            writeln!(opt, "{t},170.00055555555556,2").unwrap();
        }
        writeln!(truth, "{t},34.430000000000007,127.53000000000001,0.012345678901234,0.00012345678901234,-0.00023456789012345,0.000345678901234,0.0012345678901234,89.999876543210987,170.00012345678901").unwrap();
    }
    let mut sc = Scenario::default();
    sc.sensor.source = padnav_config::SourceKind::File;
    for (name, text, slot) in [
        ("imu.csv", imu, &mut sc.sensor.imu_csv),
        ("optical.csv", opt, &mut sc.sensor.optical_csv),
        ("truth.csv", truth, &mut sc.sensor.truth_csv),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        *slot = Some(p.display().to_string());
    }
    sc.sensor.liftoff_s = Some(50.0);
    sc
}

fn file_step(c: &mut Criterion) {
    use padnav_sensor::file::FileSource;
    let dir = std::env::temp_dir().join(format!("padnav-bench-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sc = recording(&dir);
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
