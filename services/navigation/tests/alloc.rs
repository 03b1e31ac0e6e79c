//! (e) The 100 Hz paths allocate nothing after construction: `Navigator::step` (with the
//! geodetic solution), `NavigationService::on_imu` before and after the handoff, and the
//! handoff's catch-up. A counting global allocator, per thread (the test harness's other
//! threads do not count).

use nalgebra::Vector3;
use padnav_config::Scenario;
use padnav_frames::rot::dcm_from_euler321;
use padnav_messages::{AlignHandoff, ImuSample, Message, NavState};
use padnav_nav::params::rows_from_mat;
use padnav_nav::{NavInit, NavParams, NavigationService, Navigator};
use padnav_testkit::allocs;

#[global_allocator]
static GLOBAL: padnav_testkit::CountingAlloc = padnav_testkit::CountingAlloc;

fn sample(seq: u64) -> ImuSample {
    let k = seq as i64;
    let mut s = ImuSample {
        gyro_counts: [3 * k, -k, 7 * k],
        accel_counts: [-120 * k, 5 * k, 2 * k],
        gyro_quantum_rad: 9.696e-6,
        accel_quantum_mps: 0.0017,
        ..Default::default()
    };
    s.header.seq = seq;
    s.header.t_sample_ns = k * 10_000_000;
    s.seal();
    s
}

#[test]
fn hot_paths_do_not_allocate() {
    // Navigator
    let p = NavParams::from_flight(&Scenario::default().flight_software());
    let init = NavInit::from_geodetic(
        0.6,
        2.2,
        0.0,
        &Vector3::zeros(),
        &dcm_from_euler321(0.0, 0.0, 0.0),
        &Vector3::zeros(),
        &Vector3::zeros(),
    );
    let mut nav = Navigator::new(&init, &p);
    let (th, dv) = (
        Vector3::new(1e-4, -2e-4, 3e-4),
        Vector3::new(0.01, 0.0, -0.2),
    );
    nav.step(&th, &dv, 1);
    let before = allocs();
    let mut acc = 0.0;
    for k in 0..10_000u64 {
        nav.step(&th, &dv, 1 + k % 3);
        acc += nav.solution().geodetic.h_m;
    }
    let nav_allocs = allocs() - before;
    assert!(acc.is_finite());

    // Service: construction allocates the ring; after it, nothing does
    let mut svc = NavigationService::new(&Scenario::default().flight_software());
    let mut h = AlignHandoff {
        c_b_n: rows_from_mat(&dcm_from_euler321(0.0, 0.0, 0.0)),
        lat_rad: 0.6,
        lon_rad: 2.2,
        // a covariance, so that its propagation runs in the measured steps too
        p_att_rad2: [[1e-9, 0.0, 0.0], [0.0, 1e-9, 0.0], [0.0, 0.0, 1e-10]],
        p_ba_m2ps4: [[1e-7, 0.0, 0.0], [0.0, 1e-7, 0.0], [0.0, 0.0, 1e-9]],
        ..Default::default()
    };
    h.header.sample_seq = 1500;
    h.seal();
    let mut published = 0u64;
    let mut last_seq = 0u64;
    let before = allocs();
    {
        let mut out = |m: &NavState| {
            published += 1;
            last_seq = m.header.sample_seq;
        };
        for k in 0..=2000 {
            svc.on_imu(&sample(k), &mut out); // pad: into the ring (overwriting after 1000)
        }
        svc.on_handoff(&h, &mut out).expect("accepted"); // catch-up of 500 samples
        assert!(
            svc.covariance().is_some(),
            "the covariance path is measured"
        );
        for k in 2001..=4000 {
            if k % 97 != 0 {
                svc.on_imu(&sample(k), &mut out);
            }
            if k % 89 == 0 {
                svc.on_imu(&sample(k - 5), &mut out); // out of order
            }
        }
    }
    let svc_allocs = allocs() - before;
    println!("allocations: Navigator::step+solution ×10000: {nav_allocs}; NavigationService on_imu ×4000 + on_handoff: {svc_allocs}");
    assert_eq!(nav_allocs, 0);
    assert_eq!(svc_allocs, 0);
    assert_eq!(last_seq, 4000);
    assert_eq!(published, svc.counters().integrated);
}
