//! Flight: ideal-sensor mechanization accuracy, the error budget's linearity and its
//! physics (cross-range velocity and inclination from the azimuth error), and the replay
//! path reproducing `fly`.

mod common;
use common::Scratch;
use nalgebra::{Matrix3, Vector3};
use padnav::command::fly::{budget, separation_error, synthetic_handoff};
use padnav::command::replay::replay_rows;
use padnav::pipeline::{nav_error, nav_row_msg, run_mission, HandoffSource};
use padnav_config::{Scenario, SwayKind, TruthGravity};
use padnav_frames::earth::{c_n_e, ecef_to_geodetic};
use padnav_frames::rot::dcm_from_euler321;
use padnav_frames::units::ARCSEC;

fn ideal(mut sc: Scenario) -> Scenario {
    sc.imu.gyro_bias_degph = [0.0; 3];
    sc.imu.accel_bias_ug = [0.0; 3];
    sc.imu.gyro_quantum_arcsec = 0.0;
    sc.imu.accel_quantum_mps = 0.0;
    sc.pad.sway.kind = SwayKind::None;
    sc
}

fn mission() -> Scenario {
    let mut sc = Scenario::default();
    sc.pad.sway.kind = SwayKind::None;
    sc
}

/// The perfect handoff: truth at liftoff (B = N on a still pad), no bias estimates.
fn perfect_handoff(sc: &Scenario) -> padnav_messages::AlignHandoff {
    let probe = run_mission(
        &{
            let mut s = sc.clone();
            s.run.flight_duration_s = 0.0;
            s
        },
        HandoffSource::Alignment,
        false,
    )
    .unwrap();
    let z = Vector3::zeros();
    synthetic_handoff(&probe.handoff, &Matrix3::identity(), &z, &z)
}

#[test]
fn ideal_sensors_and_perfect_handoff_follow_the_truth() {
    // the mechanization's own error: the truth in the navigation's own J2 field (the
    // default truth's richer field is the budget's "gravity model" row)
    let mut sc = ideal(mission());
    sc.truth.gravity = TruthGravity::Wgs84J2;
    let h = perfect_handoff(&sc);
    let out = run_mission(&sc, HandoffSource::Given(Box::new(h)), false).unwrap();
    assert_eq!(out.nav.len() as u64, sc.flight_samples());
    let n = out.nav.last().unwrap();
    let t = out.truth.last().unwrap();
    let e = nav_error(n, t, sc.run.flight_duration_s);
    println!(
        "ideal: |dpos| {:.4} m, |dvel| {:.6} m/s, |datt| {:.4}\" at separation",
        e.pos_m, e.vel_mps, e.att_total_arcsec
    );
    // issue 3: the mechanization's own error over 540 s
    assert!(e.pos_m < 1.0, "position error {} m", e.pos_m);
    assert!(e.vel_mps < 0.01, "velocity error {} m/s", e.vel_mps);
    assert!(
        e.att_total_arcsec < 1.0,
        "attitude error {}\"",
        e.att_total_arcsec
    );
}

#[test]
fn error_budget_adds_up_and_the_azimuth_error_acts_as_theory_says() {
    let sc = mission();
    let full = run_mission(&sc, HandoffSource::Alignment, false).unwrap();
    let rows = budget(&sc, &full).unwrap();
    let (tp, tv, ti) = separation_error(&full).unwrap();
    let mut sp = Vector3::zeros();
    let mut sv = Vector3::zeros();
    let mut si = 0.0;
    for r in &rows {
        println!(
            "{:<48} pos {:?} vel {:?} incl {:.6}",
            r.source, r.pos_ned_m, r.vel_ned_mps, r.incl_deg
        );
        sp += Vector3::from(r.pos_ned_m);
        sv += Vector3::from(r.vel_ned_mps);
        si += r.incl_deg;
    }
    println!("total pos {tp:?} vel {tv:?} incl {ti:.6}");
    // linear at these magnitudes: the sources add up to the total within 10 %
    assert!(
        (sp - tp).norm() <= 0.1 * tp.norm(),
        "position: sum {sp:?} vs total {tp:?}"
    );
    assert!(
        (sv - tv).norm() <= 0.1 * tv.norm(),
        "velocity: sum {sv:?} vs total {tv:?}"
    );
    assert!(
        (si - ti).abs() <= 0.1 * ti.abs(),
        "inclination: sum {si} vs total {ti} deg"
    );
}

#[test]
fn yaw_error_gives_cross_range_velocity_and_inclination_error() {
    // A deliberate 60″ azimuth error, alone, with ideal sensors: the error-growth model says
    // cross-range velocity ≈ ψ·v and Δi ≈ cos L cos Az / sin i · ψ ≈ 0.82 ψ (ALGORITHMS.md).
    let sc = ideal(mission());
    let psi = 60.0 * ARCSEC;
    let h0 = perfect_handoff(&sc);
    let z = Vector3::zeros();
    let base = run_mission(&sc, HandoffSource::Given(Box::new(h0)), false).unwrap();
    let yawed = run_mission(
        &sc,
        HandoffSource::Given(Box::new(synthetic_handoff(
            &h0,
            &dcm_from_euler321(0.0, 0.0, psi),
            &z,
            &z,
        ))),
        false,
    )
    .unwrap();
    let (bp, bv, bi) = separation_error(&base).unwrap();
    let (_, yv, yi) = separation_error(&yawed).unwrap();
    let dv = yv - bv;
    let t = base.truth.last().unwrap();
    let g = ecef_to_geodetic(&t.r_e_m);
    let v_ned = c_n_e(g.lat_rad, g.lon_rad).transpose() * t.v_e_mps;
    let v_h = Vector3::new(v_ned.x, v_ned.y, 0.0);
    let cross_dir = Vector3::new(-v_h.y, v_h.x, 0.0).normalize();
    let cross = dv.dot(&cross_dir);
    let predicted = psi * v_h.norm();
    println!("cross-range dv {cross:.4} m/s vs psi*v {predicted:.4} m/s; dincl {:.6} deg vs 0.82 psi {:.6} deg (base {bp:?})", yi - bi, 0.82 * psi.to_degrees());
    assert!(
        (cross.abs() - predicted).abs() <= 0.2 * predicted,
        "cross-range {cross} vs ψ·v {predicted}"
    );
    let lat = sc.site.lat_deg.to_radians();
    let az = sc.flight.launch_azimuth_deg.to_radians();
    let incl = (lat.cos() * az.sin()).acos();
    let k = lat.cos() * az.cos().abs() / incl.sin();
    assert!((k - 0.82).abs() < 0.01, "coefficient {k}");
    let di = (yi - bi).to_radians();
    assert!(
        (di.abs() - k * psi).abs() <= 0.2 * k * psi,
        "Δi {di} rad vs {} rad",
        k * psi
    );
}

#[test]
fn replay_of_the_simulated_imu_reproduces_fly() {
    let sc = mission();
    let out = run_mission(&sc, HandoffSource::Alignment, false).unwrap();
    let scratch = Scratch::new("replay");
    let dir = scratch.path();
    let imu = dir.join("imu.csv");
    let t0 = out.liftoff_sample as f64 * out.dt_s;
    let mut text = String::from(padnav_sensor::replay::IMU_HEADER);
    text.push('\n');
    for (i, (a, b)) in out.imu_increments_s.iter().enumerate() {
        text += &format!(
            "{},{},{},{},{},{},{}\n",
            t0 + (i + 1) as f64 * out.dt_s,
            a[0],
            a[1],
            a[2],
            b[0],
            b[1],
            b[2]
        );
    }
    std::fs::write(&imu, text).unwrap();
    let init = padnav::command::fly::initial_state(&out.handoff, &sc, t0);
    let log = padnav_sensor::replay::parse_imu(
        std::io::BufReader::new(std::fs::File::open(&imu).unwrap()),
        "imu.csv",
    )
    .unwrap();
    let rows = replay_rows(&init, &log).unwrap();
    assert_eq!(rows.len(), out.nav.len());
    // Position and velocity to 1e-9 relative; attitude compared as rotations: near the
    // 3-2-1 singularity (x_B vertical during the kick burn) roll and yaw are ill-conditioned
    // and amplify 1e-16 rad of rounding, so the angle between the two attitudes is what must
    // stay at the 1e-9 level (rad).
    let mut worst: f64 = 0.0;
    let mut worst_att: f64 = 0.0;
    for (i, (r, n)) in rows.iter().zip(&out.nav).enumerate() {
        let f = nav_row_msg(r.t_s, n);
        let pos = |x: &padnav::output::NavRow| {
            padnav_frames::earth::geodetic_to_ecef(&padnav_frames::earth::Geodetic {
                lat_rad: x.lat_deg.to_radians(),
                lon_rad: x.lon_deg.to_radians(),
                h_m: x.h_m,
            })
        };
        let (pa, pb) = (pos(r), pos(&f));
        let rel_p = (pa - pb).norm() / pb.norm();
        let va = Vector3::from(r.v_ned_mps);
        let vb = Vector3::from(f.v_ned_mps);
        let rel_v = (va - vb).norm() / vb.norm().max(1.0);
        let ca = dcm_from_euler321(
            r.rpy_deg[0].to_radians(),
            r.rpy_deg[1].to_radians(),
            r.rpy_deg[2].to_radians(),
        );
        let cb = dcm_from_euler321(
            f.rpy_deg[0].to_radians(),
            f.rpy_deg[1].to_radians(),
            f.rpy_deg[2].to_radians(),
        );
        let att = padnav_frames::rot::attitude_error(&ca, &cb).norm();
        worst = worst.max(rel_p).max(rel_v);
        worst_att = worst_att.max(att);
        assert!(
            rel_p <= 1e-9 && rel_v <= 1e-9 && att <= 1e-9,
            "row {i}: position {rel_p:e}, velocity {rel_v:e} relative, attitude {att:e} rad"
        );
    }
    println!("worst attitude difference {worst_att:e} rad");
    println!("worst relative difference replay vs fly: {worst:e}");
}

#[test]
fn malformed_replay_file_names_the_line() {
    let scratch = Scratch::new("bad-replay");
    let dir = scratch.path();
    let imu = dir.join("bad.csv");
    std::fs::write(
        &imu,
        format!(
            "{}\n0.01,0,0,0,0,0,-0.098\n0.02,0,0,x,0,0,-0.098\n",
            padnav_sensor::replay::IMU_HEADER
        ),
    )
    .unwrap();
    let init = dir.join("init.toml");
    std::fs::write(&init, "lat_deg = 34.43\nlon_deg = 127.53\nh_m = 0.0\nv_ned_mps = [0.0, 0.0, 0.0]\nrpy_deg = [0.0, 0.0, 0.0]\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_padnav"))
        .arg("replay")
        .arg("--imu")
        .arg(&imu)
        .arg("--initial")
        .arg(&init)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.csv:3:") && err.contains("column 4"),
        "{err}"
    );
}
