//! Flight: ideal-sensor mechanization accuracy, the error budget's linearity and its
//! physics (the gravity-model and gyro-bias rows against the first-order error model,
//! cross-range velocity and inclination from the azimuth error), and the replay path
//! reproducing `fly`.

mod common;
use common::{padnav, Scratch};
use nalgebra::{Matrix3, Vector3};
use padnav::chain::plain::{nav_row_msg, run_mission, HandoffSource};
use padnav::compare::nav_error;
use padnav::flight::{budget, separation_error, synthetic_handoff};
use padnav::replay::replay_rows;
use padnav_config::{Scenario, SwayKind, TruthGravity};
use padnav_frames::earth::{c_n_e, ecef_to_geodetic, gravity_e, w_ie_e};
use padnav_frames::rot::dcm_from_euler321;
use padnav_frames::units::ARCSEC;
use padnav_sensor::gravity::{Field, GravityModel};
use padnav_sensor::truth::TruthState;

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
    // default truth's richer field is the budget's "gravity model" row, tested below)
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

/// The navigation's first-order error model along the flown truth (Titterton & Weston §12.3 in
/// the Earth frame, written out here): with the estimate `Ĉ_B^E = (I + [φ×]) C_B^E`, an
/// uncompensated gyro bias `δb^B` (true − estimated) and a gravity-model error
/// `δg = g_model(r) − g_true(r)`,
/// `φ̇ = C_B^E δb − ω_ie × φ`, `δv̇ = φ × (C_B^E f^B) + G δr − 2 ω_ie × δv + δg`, `δṙ = δv`,
/// `G = ∂g_model/∂r` (J2 + centrifugal, by central differences). Integrated by Heun's method
/// on the 100 Hz truth from the liftoff state (zero error there: a perfect handoff); returns
/// δr and δv at the last sample in its NED frame (the budget's frame). On a still pad
/// (`f = −g`, φ growing as δb·t) the velocity row reduces to `g δb t²/2` and the position
/// to `g δb t³/6` (ALGORITHMS.md: velocity ∝ a·b_g·t², position ∝ t³); in flight `f` is the
/// thrust and the products are integrated along it.
fn linear_error(
    liftoff: &TruthState,
    truth: &[TruthState],
    dt_s: f64,
    db_b_radps: &Vector3<f64>,
    dg: impl Fn(&Vector3<f64>) -> Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let w = w_ie_e();
    let grad = |r: &Vector3<f64>| {
        let h = 10.0;
        let cols: Vec<Vector3<f64>> = (0..3)
            .map(|i| {
                let mut e = Vector3::zeros();
                e[i] = h;
                (gravity_e(&(r + e)) - gravity_e(&(r - e))) / (2.0 * h)
            })
            .collect();
        Matrix3::from_columns(&cols)
    };
    let f = |t: &TruthState, x: &[Vector3<f64>; 3]| -> [Vector3<f64>; 3] {
        let [phi, dv, dr] = x;
        [
            t.c_b_e * db_b_radps - w.cross(phi),
            phi.cross(&(t.c_b_e * t.f_b_mps2)) + grad(&t.r_e_m) * dr - 2.0 * w.cross(dv)
                + dg(&t.r_e_m),
            *dv,
        ]
    };
    let add = |x: &[Vector3<f64>; 3], d: &[Vector3<f64>; 3], h: f64| {
        [x[0] + d[0] * h, x[1] + d[1] * h, x[2] + d[2] * h]
    };
    let mut x = [Vector3::zeros(); 3];
    let mut prev = liftoff;
    for t in truth {
        let k1 = f(prev, &x);
        let k2 = f(t, &add(&x, &k1, dt_s));
        x = add(&add(&x, &k1, 0.5 * dt_s), &k2, 0.5 * dt_s);
        prev = t;
    }
    let g = ecef_to_geodetic(&prev.r_e_m);
    let c_e_n = c_n_e(g.lat_rad, g.lon_rad).transpose();
    (c_e_n * x[2], c_e_n * x[1])
}

/// The error model on a still pad against the closed form (ALGORITHMS.md: a gyro bias gives
/// velocity ∝ g·b_g·t², position ∝ g·b_g·t³): a north-axis bias δb tilts the estimate by
/// φ_N = δb·t, gravity's reaction then leaks east, `δv̇_E = g φ_N − ω_s² δp_E`, so with the
/// Schuler term `δv_E = g δb (1 − cos ω_s t)/ω_s²` and `δp_E = g δb (t/ω_s² − sin(ω_s t)/ω_s³)`
/// (`ω_s² = g/r`), which are `g δb t²/2` and `g δb t³/6` for `ω_s t ≪ 1` (0.96 and 0.98 of them
/// at 540 s). What the closed form leaves out — the earth-rate turn of φ and Coriolis move
/// `Ω sin L · t ≈ 2 %` into the other axes, and back into east only at second order,
/// (Ω sin L · t)² ≈ 5e-4 — bounds it: 1 %.
#[test]
fn error_model_on_a_still_pad_is_the_gyro_bias_closed_form() {
    let sc = mission();
    let site = padnav_frames::earth::Geodetic {
        lat_rad: sc.site.lat_deg.to_radians(),
        lon_rad: sc.site.lon_deg.to_radians(),
        h_m: sc.site.height_m,
    };
    let r = padnav_frames::earth::geodetic_to_ecef(&site);
    let c_b_e = c_n_e(site.lat_rad, site.lon_rad);
    let still = TruthState {
        t_s: 0.0,
        r_e_m: r,
        v_e_mps: Vector3::zeros(),
        a_e_mps2: Vector3::zeros(),
        c_b_e,
        f_b_mps2: -(c_b_e.transpose() * gravity_e(&r)),
    };
    let (dt, t) = (0.01, 540.0);
    let truth = vec![still; (t / dt) as usize];
    let db = 0.01 * padnav_frames::units::DEGPH;
    let (p, v) = linear_error(&still, &truth, dt, &Vector3::new(db, 0.0, 0.0), |_| {
        Vector3::zeros()
    });
    let g = gravity_e(&r).norm();
    let ws = (g / r.norm()).sqrt();
    let x = ws * t;
    let v_cf = g * db * (1.0 - x.cos()) / (ws * ws);
    let p_cf = g * db * (t / (ws * ws) - x.sin() / (ws * ws * ws));
    println!(
        "still pad, 0.01 deg/h north: δv_E {:.5} m/s vs {:.5} (g b t²/2 = {:.5}); δp_E {:.3} m vs {:.3} (g b t³/6 = {:.3}); other axes {:.1e} m/s, {:.1e} m",
        v.y, v_cf, g * db * t * t / 2.0, p.y, p_cf, g * db * t.powi(3) / 6.0,
        v.x.hypot(v.z), p.x.hypot(p.z)
    );
    assert!(
        (v.y / v_cf - 1.0).abs() < 0.01,
        "velocity {} vs {v_cf}",
        v.y
    );
    assert!(
        (p.y / p_cf - 1.0).abs() < 0.01,
        "position {} vs {p_cf}",
        p.y
    );
}

#[test]
fn error_budget_adds_up_and_its_rows_follow_the_linear_error_model() {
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

    // Two rows against the first-order error model flown along the same truth: the gravity
    // model row (issue 20: the navigation's J2 against the truth's EGM2008 zonal field) and
    // the residual gyro bias row. The model is exact to first order; what it leaves out —
    // second-order terms (|δr|/R ≈ 2e-6, |φ|² ≈ 1e-12), Heun's O(h²) and the mechanization's
    // own error, which both rows difference away — is of order 1e-6 relative; bound 0.1 % of
    // the row (the rows are 10 m / 0.04 m/s and 7 m / 0.03 m/s: a missing term, a wrong sign
    // or a factor of two is 50–100 %).
    let row = |name: &str| {
        rows.iter()
            .find(|r| r.source.starts_with(name))
            .unwrap_or_else(|| panic!("no {name} row"))
    };
    let pad = full.pad.as_ref().unwrap();
    let truth_field = Field::new(GravityModel::Egm2008Zonal);
    let zero = Vector3::zeros();
    let db = pad.facts.bias_gyro_b_radps - Vector3::from(full.handoff.bias_gyro_b_radps);
    for (name, db, with_dg) in [
        ("gravity model", zero, true),
        ("residual gyro bias", db, false),
    ] {
        let (p, v) = linear_error(&pad.truth_at_liftoff, &full.truth, full.dt_s, &db, |r| {
            if with_dg {
                gravity_e(r) - truth_field.gravity_e(r)
            } else {
                Vector3::zeros()
            }
        });
        let r = row(name);
        let (rp, rv) = (Vector3::from(r.pos_ned_m), Vector3::from(r.vel_ned_mps));
        println!(
            "{name}: row pos {rp:.3?} vel {rv:.4?}; linear model pos {p:.3?} vel {v:.4?} \
             (|Δ| {:.2e} m, {:.2e} m/s)",
            (rp - p).norm(),
            (rv - v).norm()
        );
        assert!(
            (rp - p).norm() <= 1e-3 * p.norm(),
            "{name}: position {rp:?} vs {p:?}"
        );
        assert!(
            (rv - v).norm() <= 1e-3 * v.norm(),
            "{name}: velocity {rv:?} vs {v:?}"
        );
    }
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
    let init = padnav::replay::initial_state(&out.handoff, &sc, t0);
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

/// `padnav replay` of `imu` from the initial state `init_text` (written to `<name>.toml` in
/// `dir`) into `<name>-nav.csv`: its exit code, its stderr, and whether it wrote the file.
fn replay(
    dir: &std::path::Path,
    name: &str,
    init_text: &str,
    imu: &std::path::Path,
) -> (Option<i32>, String, bool) {
    let init = dir.join(format!("{name}.toml"));
    std::fs::write(&init, init_text).unwrap();
    let out_csv = dir.join(format!("{name}-nav.csv"));
    let out = padnav()
        .arg("replay")
        .arg("--imu")
        .arg(imu)
        .arg("--initial")
        .arg(&init)
        .arg("--out")
        .arg(&out_csv)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        out_csv.exists(),
    )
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
    let init = "lat_deg = 34.43\nlon_deg = 127.53\nh_m = 0.0\nv_ned_mps = [0.0, 0.0, 0.0]\nrpy_deg = [0.0, 0.0, 0.0]\n";
    let (code, err, _) = replay(dir, "init", init, &imu);
    assert_ne!(code, Some(0));
    assert!(
        err.contains("bad.csv:3:") && err.contains("column 4"),
        "{err}"
    );
}

/// Issue 13: `padnav replay` validates its inputs as a scenario and the chain do — an
/// initial state with NaN latitude, latitude 1000°, `c_b_n` = 2·I or h = −10⁷ m, and an
/// IMU file with one 0.5 rad increment (2865 °/s over 0.01 s, beyond the navigation's
/// 400 °/s) are refused (exit 2, before anything is integrated: no output file), each
/// naming its key or line, on one stderr line.
#[test]
fn replay_refuses_bad_initial_states_and_implausible_increments() {
    let scratch = Scratch::new("bad-replay-values");
    let dir = scratch.path();
    let still = |bad_row: Option<usize>| {
        let mut t = format!("{}\n", padnav_sensor::replay::IMU_HEADER);
        for k in 1..=50 {
            let dth = if Some(k) == bad_row { 0.5 } else { 0.0 };
            t.push_str(&format!("{},{dth},0,0,0,0,-0.098\n", k as f64 * 0.01));
        }
        t
    };
    let good_imu = dir.join("still.csv");
    std::fs::write(&good_imu, still(None)).unwrap();
    let spike_imu = dir.join("spike.csv");
    std::fs::write(&spike_imu, still(Some(20))).unwrap();
    let state = |lat: &str, h: &str, extra: &str| {
        format!("lat_deg = {lat}\nlon_deg = 127.53\nh_m = {h}\nv_ned_mps = [0.0, 0.0, 0.0]\nrpy_deg = [0.0, 0.0, 0.0]\nt_s = 0.0\n{extra}")
    };
    let (code, err, wrote) = replay(dir, "good", &state("34.43", "0.0", ""), &good_imu);
    assert_eq!(code, Some(0), "{err}");
    assert!(wrote);
    let assert_refused = |name: &str, text: &str, imu: &std::path::Path, want: &str| {
        let (code, err, wrote) = replay(dir, name, text, imu);
        assert_eq!(code, Some(2), "{name}: {err}");
        assert!(err.contains(want), "{name}: {err}");
        assert_eq!(err.lines().count(), 1, "{name}: one error line: {err}");
        assert!(!wrote, "{name}: refused, yet a navigation file was written");
    };
    let twice_identity = "c_b_n = [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]]\n";
    for (name, text, want) in [
        ("nan-lat", state("nan", "0.0", ""), "lat_deg = NaN"),
        ("lat-1000", state("1000.0", "0.0", ""), "lat_deg = 1000"),
        (
            "twice-identity",
            state("34.43", "0.0", twice_identity),
            "c_b_n",
        ),
        ("deep", state("34.43", "-1e7", ""), "h_m = -10000000"),
    ] {
        assert_refused(name, &text, &good_imu, want);
    }
    // the header is line 1, row k is line k + 1
    let want = format!("{}:21:", spike_imu.display());
    assert_refused("spike", &state("34.43", "0.0", ""), &spike_imu, &want);
}

/// The velocity frames of the navigation and truth CSVs (INTERFACES.md, `NAV_HEADER`):
/// each file's velocity is in the local NED of its own position, so subtracting the files
/// differs from the reported error (in the true position's NED) by the rotation between
/// the two NED frames; `--nav-velocity-frame truth` rows subtract to the reported error.
///
/// Closed form: the two local NED frames at geodetic (φ₁, λ₁) and (φ₂, λ₂) differ by a
/// rotation of angle θ ≤ |Δφ| + |Δλ|·cos φ… (small angles: the angle between the
/// verticals plus the turn of north about them, ≤ |Δφ| + |Δλ|); a vector v resolved in the
/// two differs by at most θ·|v| (first order, |2 sin(θ/2)| ≤ θ).
#[test]
fn navigation_csv_velocity_in_own_and_in_truth_ned() {
    let mut sc = mission();
    sc.run.coarse_duration_s = 20.0;
    sc.run.pad_duration_s = 100.0;
    sc.run.flight_duration_s = 300.0;
    let out = run_mission(&sc, HandoffSource::Alignment, false).unwrap();
    assert_eq!(out.nav.len(), out.truth.len());
    let mut worst_own_vs_reported: f64 = 0.0;
    for (n, t) in out.nav.iter().zip(&out.truth) {
        let reported = Vector3::from(nav_error(n, t, 0.0).vel_ned_mps);
        let truth_row = padnav::chain::plain::truth_row(t);
        let in_truth = padnav::chain::plain::nav_row_msg_in_ned_of(0.0, n, &t.r_e_m);
        let own = nav_row_msg(0.0, n);
        let d_truth = Vector3::from(in_truth.v_ned_mps) - Vector3::from(truth_row.v_ned_mps);
        // rounding: a few ulps of 8 km/s
        assert!(
            (d_truth - reported).norm() < 1e-9,
            "truth-NED rows subtract to the reported error: {d_truth} vs {reported}"
        );
        // the own-NED rows differ from it by the NED rotation, bounded by θ·|v|
        let d_own = Vector3::from(own.v_ned_mps) - Vector3::from(truth_row.v_ned_mps);
        let theta = (own.lat_deg - truth_row.lat_deg).to_radians().abs()
            + (own.lon_deg - truth_row.lon_deg).to_radians().abs();
        let v = Vector3::from(n.v_e_mps).norm();
        assert!(
            (d_own - reported).norm() <= theta * v * 1.001 + 1e-9,
            "own-NED difference {} beyond θ·|v| = {}",
            (d_own - reported).norm(),
            theta * v
        );
        worst_own_vs_reported = worst_own_vs_reported.max((d_own - reported).norm());
    }
    // and the difference is real: over 300 s the navigation drifts metres from the truth at
    // km/s, so the two subtractions disagree by more than rounding
    assert!(
        worst_own_vs_reported > 1e-4,
        "own vs truth NED differ by {worst_own_vs_reported} m/s at most"
    );
    println!("own-NED CSV difference vs reported error: up to {worst_own_vs_reported:e} m/s");
}
