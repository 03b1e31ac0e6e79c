//! Navigation cost: one step with the geodetic solution (issue 3 target ≤ 400 ns, issue 7
//! ≤ 300 ns), 54,000 steps = the 540 s flight (≤ 30 ms), the geodetic conversions alone (the
//! exact closed form and the one-pass Bowring the solution uses), and the service's
//! per-sample path (decode, S→B, step, solution, seal).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix3, Vector3};
use padnav_config::Scenario;
use padnav_frames::earth::{ecef_to_geodetic, ecef_to_geodetic_bowring_trig};
use padnav_frames::rot::dcm_from_euler321;
use padnav_frames::units::DEG;
use padnav_messages::{AlignHandoff, ImuSample, Message, NavState};
use padnav_nav::params::rows_from_mat;
use padnav_nav::{NavInit, NavParams, NavigationService, Navigator};
use std::hint::black_box;
use std::time::{Duration, Instant};

#[path = "../../../shared/messages/benches/common/payloads.rs"]
mod payloads;

fn navigator() -> Navigator {
    let p = NavParams::from_flight(&Scenario::default().flight_software());
    let init = NavInit::from_geodetic(
        34.43 * DEG,
        127.53 * DEG,
        0.0,
        &Vector3::zeros(),
        &dcm_from_euler321(0.0, -30.0 * DEG, 170.0 * DEG),
        &Vector3::new(1e-6, -2e-6, 2.4e-6),
        &Vector3::new(0.0, 0.0, 4e-4),
    );
    Navigator::new(&init, &p)
}

/// Flight-like increments: ~2.5 g thrust along the nose, a slow pitch rate, a small
/// vibration (so the coning/sculling terms are non-trivial).
fn increments(k: u64) -> (Vector3<f64>, Vector3<f64>) {
    let x = k as f64 * 0.01;
    (
        Vector3::new(1e-5 * (31.4 * x).sin(), 1.7e-4, 2e-6 * (31.4 * x).cos()),
        Vector3::new(0.002 * (31.4 * x).sin(), 0.0, -0.25),
    )
}

/// Bench `name`: one navigator stepping through `inc` (from its start again at its end),
/// `after` each step.
fn bench_steps<R>(
    c: &mut Criterion,
    name: &str,
    inc: &[(Vector3<f64>, Vector3<f64>)],
    mut after: impl FnMut(&Navigator) -> R,
) {
    c.bench_function(name, |b| {
        let mut nav = navigator();
        let mut k = 0usize;
        b.iter(|| {
            let (th, dv) = &inc[k % inc.len()];
            k += 1;
            nav.step(black_box(th), black_box(dv), 1);
            after(&nav)
        })
    });
}

fn bench(c: &mut Criterion) {
    let inc: Vec<_> = (0..54_000u64).map(increments).collect();

    bench_steps(c, "nav step + geodetic solution", &inc, |nav| {
        // sink the 272-byte solution by reference: `black_box(value)` would add a memcpy
        // of it (~50 instructions) to every iteration
        let sol = nav.solution();
        black_box(&sol);
    });
    bench_steps(c, "nav step only", &inc, |nav| black_box(nav.r_e_m()));

    c.bench_function("ecef_to_geodetic", |b| {
        let r = Vector3::new(-3_200_123.4, 4_170_456.7, 3_587_890.1);
        b.iter(|| black_box(ecef_to_geodetic(black_box(&r))))
    });

    c.bench_function("ecef_to_geodetic_bowring_trig", |b| {
        let r = Vector3::new(-3_200_123.4, 4_170_456.7, 3_587_890.1);
        b.iter(|| black_box(ecef_to_geodetic_bowring_trig(black_box(&r))))
    });

    let mut g = c.benchmark_group("flight");
    g.sample_size(20);
    g.bench_function("54000 nav steps + solutions (540 s)", |b| {
        b.iter(|| {
            let mut nav = navigator();
            let mut h = 0.0;
            for (th, dv) in &inc {
                nav.step(th, dv, 1);
                h += nav.solution().geodetic.h_m;
            }
            black_box(h)
        })
    });
    g.finish();

    // the service's step, without and with the error covariance (a handoff that carries
    // none publishes infinite 1σ and propagates nothing)
    for (name, with_cov) in [
        ("service on_imu (decode, step, solution, seal)", false),
        (
            "service on_imu with covariance (decode, step, covariance, solution, seal)",
            true,
        ),
    ] {
        c.bench_function(name, |b| {
            let sample = |seq: u64| {
                let mut s = payloads::imu(seq);
                s.seal();
                s
            };
            let mut h = AlignHandoff {
                c_b_n: rows_from_mat(&Matrix3::identity()),
                lat_rad: 34.43 * DEG,
                lon_rad: 127.53 * DEG,
                ..Default::default()
            };
            if with_cov {
                // the paper case's magnitudes: 8″/10″/2″ attitude, 0.02 deg/h, 50 µg
                let d = |v: f64| [[v, 0.0, 0.0], [0.0, v, 0.0], [0.0, 0.0, v]];
                h.p_att_rad2 = d(4e-5f64.powi(2));
                h.p_bg_rad2ps2 = d(1e-7f64.powi(2));
                h.p_ba_m2ps4 = d(5e-4f64.powi(2));
            }
            h.header.sample_seq = 0;
            h.seal();
            let samples: Vec<ImuSample> = (1..=54_000).map(sample).collect();
            let mut sink = |m: &NavState| {
                black_box(m.header.crc);
            };
            // a fresh service per 54,000 samples, timed only while it integrates
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                let mut remaining = iters as usize;
                while remaining > 0 {
                    let n = remaining.min(samples.len());
                    let mut svc = NavigationService::new(&Scenario::default().flight_software());
                    svc.on_imu(&sample(0), &mut sink);
                    svc.on_handoff(&h, &mut sink).expect("handoff");
                    assert_eq!(svc.covariance().is_some(), with_cov);
                    let t0 = Instant::now();
                    for s in &samples[..n] {
                        svc.on_imu(black_box(s), &mut sink);
                    }
                    total += t0.elapsed();
                    remaining -= n;
                }
                total
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
