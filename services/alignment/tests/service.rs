//! The message-level service: sequence numbers, CRC, rejection of bad samples, gaps,
//! handoff and restart.

mod common;

use common::{paper, service};
use nalgebra::Matrix3;
use padnav_align::FilterKind;
use padnav_config::{SwayAxis, SwayKind};
use padnav_frames::earth::c_n_e;
use padnav_frames::rot::euler321_from_dcm;
use padnav_frames::units::{ARCSEC, DEG};
use padnav_messages::{status, ImuSample, Message};
use padnav_sensor::{SensorSim, SimOutput};

fn samples(sc: &padnav_config::Scenario) -> Vec<SimOutput> {
    let mut sim = SensorSim::new(sc).unwrap();
    let n = sc.pad_samples();
    let mut v = Vec::new();
    while let Some(o) = sim.next_sample() {
        if o.imu.header.seq > n {
            break;
        }
        v.push(o);
    }
    v
}

fn err_arcsec(st_c: &[[f64; 3]; 3], o: &SimOutput, sc: &padnav_config::Scenario) -> [f64; 3] {
    let c_est = Matrix3::from_fn(|i, j| st_c[i][j]);
    let c_true = c_n_e(sc.site.lat_deg * DEG, sc.site.lon_deg * DEG).transpose() * o.truth.c_b_e;
    let (r, p, y) = euler321_from_dcm(&c_est);
    let (rt, pt, yt) = euler321_from_dcm(&c_true);
    [(r - rt) / ARCSEC, (p - pt) / ARCSEC, (y - yt) / ARCSEC]
}

#[test]
fn states_carry_their_sample_and_own_sequence_and_are_sealed() {
    let sc = paper(SwayKind::Translation, SwayAxis::North, FilterKind::Pi);
    let data = samples(&sc);
    let mut svc = service(&sc);
    for (k, o) in data.iter().take(5000).enumerate() {
        if let Some(opt) = &o.optical {
            svc.on_optical(opt);
        }
        let st = svc
            .on_imu(&o.imu)
            .expect("every good sample yields a state");
        assert_eq!(st.header.seq, k as u64);
        assert_eq!(st.header.sample_seq, o.imu.header.seq);
        assert_eq!(st.header.t_sample_ns, o.imu.header.t_sample_ns);
        assert!(st.crc_ok());
        assert_ne!(st.header.status & status::VALID, 0);
        assert_eq!(
            st.phase,
            if k < 3000 { 0 } else { 1 },
            "coarse for samples 0..3000"
        );
    }
    let c = svc.counters();
    assert_eq!(
        (c.imu.accepted, c.states_published, c.optical_accepted),
        (5000, 5000, 50)
    );
}

#[test]
fn corrupt_duplicate_and_reordered_samples_are_rejected_and_counted() {
    let sc = paper(SwayKind::Translation, SwayAxis::North, FilterKind::Pi);
    let data = samples(&sc);
    let mut svc = service(&sc);
    for o in &data[..100] {
        svc.on_imu(&o.imu).unwrap();
    }
    assert!(svc.on_imu(&data[99].imu).is_none(), "duplicate");
    assert!(svc.on_imu(&data[50].imu).is_none(), "out of order");
    let mut bad: ImuSample = data[100].imu;
    bad.accel_counts[0] += 1000;
    assert!(svc.on_imu(&bad).is_none(), "corrupt");
    let mut bad_opt = data[100].optical.unwrap();
    bad_opt.yaw_rad += 1.0;
    svc.on_optical(&bad_opt);
    let st = svc.on_imu(&data[100].imu).unwrap();
    assert_eq!(st.samples_rejected, 3);
    let c = svc.counters();
    assert_eq!(
        (
            c.imu.duplicates,
            c.imu.out_of_order,
            c.imu.corrupt,
            c.optical_rejected
        ),
        (1, 1, 1, 1)
    );
    // a NaN quantum passes the CRC if sealed after the fault: the decoder's pulse-weight
    // check stops it
    let mut nan = data[101].imu;
    nan.gyro_quantum_rad = f64::NAN;
    nan.seal();
    assert!(svc.on_imu(&nan).is_none());
    assert_eq!(svc.counters().imu.nonfinite, 1);
}

/// Lost samples: the cumulative counts carry the whole increment across the gap, so the
/// steady result stays within the 0.3″ resolution of the lossless run.
#[test]
fn lost_samples_cost_only_time_resolution() {
    let sc = paper(SwayKind::Translation, SwayAxis::North, FilterKind::Pi);
    let data = samples(&sc);
    let run = |drop: &dyn Fn(u64) -> bool| {
        let mut svc = service(&sc);
        let mut sums = [0.0; 3];
        let mut n = 0.0;
        for o in &data {
            if let Some(opt) = &o.optical {
                svc.on_optical(opt);
            }
            let k = o.imu.header.seq;
            if k > 0 && drop(k) {
                continue;
            }
            if let Some(st) = svc.on_imu(&o.imu) {
                let t = k as f64 * 0.01 - 30.0;
                if (250.0..=400.0).contains(&t) {
                    let e = err_arcsec(&st.c_b_n, o, &sc);
                    for i in 0..3 {
                        sums[i] += e[i];
                    }
                    n += 1.0;
                }
            }
        }
        (sums.map(|s| s / n), svc.counters())
    };
    let (full, _) = run(&|_| false);
    // every 37th sample lost, plus a 50-sample burst at 200 s of fine alignment
    let (lossy, c) = run(&|k| k % 37 == 0 || (23_000..23_050).contains(&k));
    println!(
        "lossless {full:?}″, lossy {lossy:?}″, {} gaps, {} missing",
        c.imu.gaps, c.imu.missing
    );
    assert!(c.imu.missing > 1000);
    for i in 0..3 {
        assert!((full[i] - lossy[i]).abs() < 0.3, "axis {i}");
    }
}

#[test]
fn handoff_is_frozen_at_the_last_sample_with_the_survey_position() {
    let sc = paper(SwayKind::Translation, SwayAxis::North, FilterKind::Pi);
    let data = samples(&sc);
    let mut svc = service(&sc);
    let mut last = None;
    for o in &data {
        if let Some(opt) = &o.optical {
            svc.on_optical(opt);
        }
        last = svc.on_imu(&o.imu);
    }
    let st = last.unwrap();
    let h = svc.handoff(1);
    assert!(h.crc_ok());
    assert_eq!(h.header.sample_seq, 43_000);
    assert_eq!(
        h.header.t_sample_ns,
        data.last().unwrap().imu.header.t_sample_ns
    );
    assert_eq!(h.c_b_n, st.c_b_n);
    assert_eq!(h.bias_gyro_b_radps, st.bias_gyro_b_radps);
    assert_eq!((h.filter, h.liftoff_source), (0, 1));
    assert!((h.lat_rad - 34.43 * DEG).abs() < 1e-15 && (h.lon_rad - 127.53 * DEG).abs() < 1e-15);
    assert_ne!(h.header.status & status::VALID, 0);
    assert_ne!(h.header.status & status::IN_FLIGHT, 0);
    // a settled loop: the estimate sits on its reference to within the ripple
    println!(
        "handoff quality: tilt {:.3}″ yaw {:.3}″ residual {:.3}″ vz {:.2} mm/s",
        h.tilt_sigma_rad / ARCSEC,
        h.yaw_sigma_rad / ARCSEC,
        h.residual_rad / ARCSEC,
        h.vz_mps * 1e3
    );
    assert!(h.tilt_sigma_rad < 4.0 * ARCSEC);
    // liftoff during coarse alignment: not VALID, DEGRADED
    let mut early = service(&sc);
    for o in &data[..1000] {
        early.on_imu(&o.imu);
    }
    let h = early.handoff(2);
    assert_eq!(h.header.status & status::VALID, 0);
    assert_ne!(h.header.status & status::DEGRADED, 0);
}

/// A service restarted mid-fine-alignment from its last snapshot finishes within the
/// paper's bounds, and says it resumed.
#[test]
fn a_restarted_service_resumes_from_its_snapshot() {
    for filter in [FilterKind::Pi, FilterKind::PiScheduled, FilterKind::Kf] {
        let sc = paper(SwayKind::Translation, SwayAxis::North, filter);
        let data = samples(&sc);
        let mut svc = service(&sc);
        let cut = 23_000; // 200 s of fine alignment
        for o in &data[..cut] {
            if let Some(opt) = &o.optical {
                svc.on_optical(opt);
            }
            svc.on_imu(&o.imu);
        }
        let snap = svc.snapshot();
        let mut fresh = service(&sc);
        fresh.restore(&snap).unwrap();
        let mut sums = [0.0; 3];
        let mut n = 0.0;
        let mut resumed = false;
        for o in &data[cut..] {
            if let Some(opt) = &o.optical {
                fresh.on_optical(opt);
            }
            if let Some(st) = fresh.on_imu(&o.imu) {
                resumed = st.header.status & status::RESUMED != 0;
                let t = o.imu.header.seq as f64 * 0.01 - 30.0;
                if t >= 250.0 {
                    let e = err_arcsec(&st.c_b_n, o, &sc);
                    for i in 0..3 {
                        sums[i] += e[i];
                    }
                    n += 1.0;
                }
            }
        }
        let m = sums.map(|s| s / n);
        println!("{filter:?} restarted at 200 s: steady mean {m:?}″");
        assert!(resumed);
        assert!(
            (m[0] - 8.26).abs() < 0.3 && (m[1] - 10.32).abs() < 0.3,
            "{m:?}"
        );
    }
}
