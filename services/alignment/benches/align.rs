//! Cost per step of the alignment (issue 2 targets: PI step ≤ 250 ns, KF step ≤ 3 µs, the
//! whole 430 s pad phase with the simulation ≤ 50 ms; issue 18: the scheduled PI step
//! ≤ 200 ns, in its schedule and after it).
//!
//! The step benches cycle through real pad increments from the simulation (sway north,
//! quantized), with the filter in its steady state (warmed up past coarse alignment).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use padnav_align::{AlignParams, Aligner, AlignmentService, FilterKind};
use padnav_config::Scenario;
use padnav_messages::{ImuSample, Message};
use padnav_sensor::SensorSim;
use std::hint::black_box;
use std::time::{Duration, Instant};

fn scenario(filter: FilterKind) -> Scenario {
    let mut s = Scenario::default();
    s.run.flight_duration_s = 0.0;
    s.alignment.filter = filter;
    s
}

/// The filter's name in the bench names.
fn filter_name(filter: FilterKind) -> &'static str {
    match filter {
        FilterKind::Pi => "pi",
        FilterKind::PiScheduled => "pi_scheduled",
        FilterKind::Kf => "kf",
    }
}

/// The aligner of `filter` as the service starts it (the scenario's test perturbation of
/// the coarse result), its optical azimuth 0.
fn aligner(filter: FilterKind) -> (AlignParams, Aligner) {
    let sc = scenario(filter);
    let p = AlignParams::from_flight(&sc.flight_software());
    let mut a = Aligner::new(&p);
    a.set_coarse_perturbation_for_test(sc.coarse_perturbation_rad());
    a.set_optical_yaw(0.0);
    (p, a)
}

/// The alignment service of `sc` as the simulated chain starts it.
fn service(sc: &Scenario) -> AlignmentService {
    AlignmentService::new(&sc.flight_software())
        .with_coarse_perturbation_for_test(sc.coarse_perturbation_rad())
}

/// One increment in B: (Δθ rad, Δv m/s).
type Increment = (Vector3<f64>, Vector3<f64>);

/// Increments in B of the whole pad phase, and the raw samples.
fn pad_data(sc: &Scenario) -> (Vec<Increment>, Vec<ImuSample>) {
    let mut sim = SensorSim::new(sc).expect("scenario");
    let c_s_b = sim.c_s_b();
    let mut inc = Vec::new();
    let mut raw = Vec::new();
    let mut prev: Option<ImuSample> = None;
    while let Some(o) = sim.next_sample() {
        if o.imu.header.seq > sc.pad_samples() {
            break;
        }
        if let Some(p) = prev {
            let g = |i: usize| {
                (o.imu.gyro_counts[i] - p.gyro_counts[i]) as f64 * o.imu.gyro_quantum_rad
            };
            let a = |i: usize| {
                (o.imu.accel_counts[i] - p.accel_counts[i]) as f64 * o.imu.accel_quantum_mps
            };
            inc.push((
                c_s_b * Vector3::new(g(0), g(1), g(2)),
                c_s_b * Vector3::new(a(0), a(1), a(2)),
            ));
        }
        prev = Some(o.imu);
        raw.push(o.imu);
    }
    (inc, raw)
}

fn bench_steps(c: &mut Criterion) {
    let sc = scenario(FilterKind::Pi);
    let (inc, raw) = pad_data(&sc);
    let warm = 20_000; // 170 s into fine alignment: steady state
    let mut group = c.benchmark_group("align");
    for filter in [FilterKind::Pi, FilterKind::PiScheduled, FilterKind::Kf] {
        let (_, mut a) = aligner(filter);
        for (dth, dv) in &inc[..warm] {
            a.step(dth, dv, 1);
        }
        let steady = &inc[warm..];
        let mut i = 0usize;
        group.bench_function(format!("{}_step", filter_name(filter)), |b| {
            b.iter(|| {
                let (dth, dv) = &steady[i];
                i += 1;
                if i == steady.len() {
                    i = 0;
                }
                black_box(a.step(black_box(dth), black_box(dv), 1))
            })
        });
    }
    // the scheduled PI inside its schedule: from fine start through the scheduled gains,
    // a fresh copy of the aligner at fine start for every pass (the copy is not timed)
    {
        let (p, mut a) = aligner(FilterKind::PiScheduled);
        let coarse = p.coarse_samples as usize;
        for (dth, dv) in &inc[..coarse] {
            a.step(dth, dv, 1);
        }
        let span = &inc[coarse..coarse + 7_000]; // the first 70 s of the 135 s schedule
        group.bench_function("pi_scheduled_step_in_schedule", |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                let mut left = iters as usize;
                while left > 0 {
                    let n = left.min(span.len());
                    let mut x = a.clone();
                    let t0 = Instant::now();
                    for (dth, dv) in &span[..n] {
                        black_box(x.step(black_box(dth), black_box(dv), 1));
                    }
                    total += t0.elapsed();
                    left -= n;
                }
                total
            })
        });
    }
    // the service path: decode + S→B + PI step + state message (euler, CRC seal)
    {
        let mut svc = service(&sc);
        for s in &raw[..warm] {
            svc.on_imu(s);
        }
        // re-number the steady samples as an endless stream so none is a duplicate
        let steady: Vec<ImuSample> = raw[warm..].to_vec();
        let span = steady.len() as u64;
        let first = steady[0];
        let mut lap = 0u64;
        let mut i = 0usize;
        let end = *raw.last().expect("samples");
        group.bench_function("service_on_imu_pi", |b| {
            b.iter(|| {
                let mut s = steady[i];
                // shift seq and counts by whole laps so the stream stays continuous
                s.header.seq += lap * span;
                for k in 0..3 {
                    s.gyro_counts[k] += lap as i64 * (end.gyro_counts[k] - first.gyro_counts[k]);
                    s.accel_counts[k] += lap as i64 * (end.accel_counts[k] - first.accel_counts[k]);
                }
                s.seal();
                i += 1;
                if i == steady.len() {
                    i = 0;
                    lap += 1;
                }
                black_box(svc.on_imu(black_box(&s)))
            })
        });
    }
    group.finish();
}

fn bench_pad_phase(c: &mut Criterion) {
    let mut group = c.benchmark_group("align");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    for filter in [FilterKind::Pi, FilterKind::PiScheduled, FilterKind::Kf] {
        let sc = scenario(filter);
        let name = format!("pad_phase_430s_with_sim_{}", filter_name(filter));
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut sim = SensorSim::new(&sc).expect("scenario");
                let mut svc = service(&sc);
                let n = sc.pad_samples();
                while let Some(o) = sim.next_sample() {
                    if o.imu.header.seq > n {
                        break;
                    }
                    if let Some(opt) = &o.optical {
                        svc.on_optical(opt);
                    }
                    black_box(svc.on_imu(&o.imu));
                }
                black_box(svc.handoff(1))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_steps, bench_pad_phase);
criterion_main!(benches);
