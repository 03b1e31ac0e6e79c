//! The 100 Hz step functions allocate nothing: a counting global allocator (per thread, so
//! the test harness's own threads do not interfere) around `Aligner::step` (PI and KF) and
//! `AlignmentService::on_imu` after warm-up.

use nalgebra::Vector3;
use padnav_align::{AlignParams, Aligner, AlignmentService, FilterKind};
use padnav_config::{Scenario, SwayKind};
use padnav_messages::ImuSample;
use padnav_sensor::SensorSim;
use padnav_testkit::allocs;

#[global_allocator]
static GLOBAL: padnav_testkit::CountingAlloc = padnav_testkit::CountingAlloc;

fn scenario(filter: FilterKind) -> Scenario {
    let mut s = Scenario::default();
    s.run.flight_duration_s = 0.0;
    s.pad.sway.kind = SwayKind::Translation;
    s.alignment.filter = filter;
    s
}

/// A sample, its optical message, and its increments in B (Δθ, Δv).
type PadSample = (
    ImuSample,
    Option<padnav_messages::OpticalAzimuth>,
    Vector3<f64>,
    Vector3<f64>,
);

/// Pre-generated pad samples (the simulation is not under test here).
fn pad_samples(sc: &Scenario) -> Vec<PadSample> {
    let mut sim = SensorSim::new(sc).unwrap();
    let c_s_b = sim.c_s_b();
    let mut v = Vec::with_capacity(sc.pad_samples() as usize + 1);
    let mut prev: Option<ImuSample> = None;
    while let Some(o) = sim.next_sample() {
        if o.imu.header.seq > sc.pad_samples() {
            break;
        }
        let (dth, dv) = match prev {
            Some(p) => {
                let d = |a: [i64; 3], b: [i64; 3], q: f64| {
                    Vector3::new(
                        (a[0] - b[0]) as f64 * q,
                        (a[1] - b[1]) as f64 * q,
                        (a[2] - b[2]) as f64 * q,
                    )
                };
                (
                    c_s_b * d(o.imu.gyro_counts, p.gyro_counts, o.imu.gyro_quantum_rad),
                    c_s_b * d(o.imu.accel_counts, p.accel_counts, o.imu.accel_quantum_mps),
                )
            }
            None => (Vector3::zeros(), Vector3::zeros()),
        };
        prev = Some(o.imu);
        v.push((o.imu, o.optical, dth, dv));
    }
    v
}

#[test]
fn step_functions_allocate_nothing_after_warm_up() {
    for filter in [FilterKind::Pi, FilterKind::PiScheduled, FilterKind::Kf] {
        let sc = scenario(filter);
        let data = pad_samples(&sc);
        let warm = 3500; // past coarse alignment, into fine

        // Aligner::step
        let p = AlignParams::from_flight(&sc.flight_software());
        let mut a = Aligner::new(&p);
        a.set_coarse_perturbation_for_test(sc.coarse_perturbation_rad());
        a.set_optical_yaw(0.0);
        for (_, _, dth, dv) in &data[1..warm] {
            a.step(dth, dv, 1);
        }
        let before = allocs();
        for (_, opt, dth, dv) in &data[warm..] {
            if let Some(o) = opt {
                a.set_optical_yaw(o.yaw_rad);
            }
            a.step(dth, dv, 1);
            // a lost sample now and then takes the multi-interval path too
            a.step(&(dth * 2.0), &(dv * 2.0), 2);
        }
        let snap = a.snapshot();
        let n_aligner = allocs() - before;

        // AlignmentService::on_imu (and on_optical)
        let mut svc = AlignmentService::new(&sc.flight_software())
            .with_coarse_perturbation_for_test(sc.coarse_perturbation_rad());
        for (imu, opt, _, _) in &data[..warm] {
            if let Some(o) = opt {
                svc.on_optical(o);
            }
            svc.on_imu(imu);
        }
        let before = allocs();
        let mut published = 0u64;
        for (imu, opt, _, _) in &data[warm..] {
            if let Some(o) = opt {
                svc.on_optical(o);
            }
            if svc.on_imu(imu).is_some() {
                published += 1;
            }
        }
        let _ = svc.handoff(1);
        let n_service = allocs() - before;
        println!(
            "{filter:?}: {} Aligner::step calls → {n_aligner} allocations; {published} on_imu → {n_service} allocations",
            2 * (data.len() - warm)
        );
        assert_eq!(snap.phase, padnav_align::Phase::Fine);
        assert_eq!(n_aligner, 0, "{filter:?}: Aligner::step allocated");
        assert_eq!(n_service, 0, "{filter:?}: on_imu allocated");
        assert_eq!(published as usize, data.len() - warm);
    }
}
