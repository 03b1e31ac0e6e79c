//! The handoff covariance (issue 18, "honest uncertainty at the handoff"), against closed
//! forms on the paper's case: after 400 s of fine alignment every filter's attitude
//! uncertainty is the reference's — the horizontal accelerometer biases' tilt from the
//! datasheet, the theodolite's σ counted once — plus the gyro pulse quantization; the tilt
//! and the accelerometer bias errors cancel in the pad's specific force.

mod common;

use common::{paper, run_pad};
use nalgebra::{Matrix3, SMatrix};
use padnav_align::FilterKind;
use padnav_config::{SwayAxis, SwayKind};
use padnav_frames::units::{ARCSEC, UG};
use padnav_messages::AlignHandoff;

fn m(b: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| b[i][j])
}

/// The handoff's 9 × 9 covariance of `[ε^N, δb_g^B, δb_a^B]`.
fn p9(h: &AlignHandoff) -> SMatrix<f64, 9, 9> {
    let mut p = SMatrix::<f64, 9, 9>::zeros();
    let blocks = [
        (0, 0, m(&h.p_att_rad2)),
        (0, 3, m(&h.p_att_bg_rad2ps)),
        (3, 3, m(&h.p_bg_rad2ps2)),
        (0, 6, m(&h.p_att_ba_radmps2)),
        (3, 6, m(&h.p_bg_ba_radmps3)),
        (6, 6, m(&h.p_ba_m2ps4)),
    ];
    for (i, j, b) in blocks {
        p.fixed_view_mut::<3, 3>(i, j).copy_from(&b);
        p.fixed_view_mut::<3, 3>(j, i).copy_from(&b.transpose());
    }
    p
}

#[test]
fn every_filter_claims_the_references_errors_once_and_the_pulse_quantization() {
    for filter in [FilterKind::Pi, FilterKind::PiScheduled, FilterKind::Kf] {
        let sc = paper(SwayKind::Translation, SwayAxis::North, filter);
        let r = run_pad(&sc);
        let h = &r.handoff;
        let p = p9(h);
        let g = r.params.g_mps2();
        let ds = &sc.datasheet;
        // closed forms (default mounting: roll ↔ z_S, pitch ↔ y_S accelerometers; the
        // theodolite's σ from its message; q_g²/12 per axis from the 2″ pulse)
        let q2 = (sc.imu.gyro_quantum_arcsec * ARCSEC).powi(2) / 12.0;
        let roll = (ds.accel_bias_sigma_ug[2] * UG / g).powi(2) + q2;
        let pitch = (ds.accel_bias_sigma_ug[1] * UG / g).powi(2) + q2;
        let yaw = (sc.optical.azimuth_sigma_arcsec * ARCSEC).powi(2) + q2;
        let s = |v: f64| v.sqrt() / ARCSEC;
        println!(
            "{filter:?}: claimed 1σ roll {:.3}″ pitch {:.3}″ yaw {:.3}″ (closed form {:.3} {:.3} {:.3}); tilt σ rel {:.3}″",
            s(p[(0, 0)]), s(p[(1, 1)]), s(p[(2, 2)]), s(roll), s(pitch), s(yaw),
            h.tilt_sigma_rad / ARCSEC
        );
        // the PI loops' own part has decayed to nothing after 400 s (e^(−ζω_n 400 s) ≈ 1e-4
        // of a 100″ prior): 0.1 % of the variance; the Kalman filter adds its own P, which
        // its tuning (10″ tilt, 2″ azimuth per sample, an ARW floor) keeps at ~1″: 3 %
        let tol = if filter == FilterKind::Kf {
            0.06
        } else {
            0.002
        };
        for (k, want) in [roll, pitch, yaw].into_iter().enumerate() {
            assert!(
                (p[(k, k)] / want - 1.0).abs() < tol,
                "{filter:?} axis {k}: {} vs {}",
                s(p[(k, k)]),
                s(want)
            );
        }
        assert!((h.yaw_sigma_rad - p[(2, 2)].sqrt()).abs() < 1e-15);
        // the tilt and the unobserved accelerometer biases are one error: the pad's horizontal
        // specific-force error δf = ε × f^N − Ĉ δb_a, f^N = (0, 0, −g), has (almost) no
        // variance, against g²σ_ε² ≈ (5e-4 m/s²)² for each term alone
        let c = m(&h.c_b_n);
        let mut j = SMatrix::<f64, 2, 9>::zeros();
        // ε × (0,0,−g) = (−g ε_y, g ε_x, 0)
        j[(0, 1)] = -g;
        j[(1, 0)] = g;
        for a in 0..2 {
            for b in 0..3 {
                j[(a, 6 + b)] = -c[(a, b)];
            }
        }
        let df = j * p * j.transpose();
        let each = g * g * p[(0, 0)].min(p[(1, 1)]);
        println!(
            "{filter:?}: pad specific-force error 1σ N {:.2e} E {:.2e} m/s² against {:.2e} for the tilt alone",
            df[(0, 0)].sqrt(),
            df[(1, 1)].sqrt(),
            each.sqrt()
        );
        // what is left is the attitude's own part, relative to the reference and the pulse:
        // g² × tilt_sigma² at most (the larger axis); for the PI loops (0.58″ against 8–10″)
        // under 1 % of each term
        let own = (g * h.tilt_sigma_rad).powi(2);
        assert!(
            df[(0, 0)] <= own * (1.0 + 1e-9) && df[(1, 1)] <= own * (1.0 + 1e-9),
            "{df} vs {own}"
        );
        if filter != FilterKind::Kf {
            assert!(df[(0, 0)] < 0.01 * each && df[(1, 1)] < 0.01 * each, "{df}");
        }
        // a covariance: symmetric, positive semidefinite
        assert_eq!(p, p.transpose());
        let ev = p.symmetric_eigen().eigenvalues;
        let scale = p.abs().max();
        assert!(ev.iter().all(|e| *e > -1e-12 * scale), "{ev}");
        // the vertical accelerometer bias is observed: its error small against the datasheet
        let nu = (c.row(2) * m(&h.p_ba_m2ps4) * c.row(2).transpose())[(0, 0)];
        assert!(
            nu.sqrt() < 0.1 * ds.accel_bias_sigma_ug[0] * UG,
            "{}",
            nu.sqrt() / UG
        );
    }
}

/// Early in fine alignment the PI loops' covariance still carries the prior at fine start:
/// a handoff 10 s into fine alignment claims more than one after 400 s, and the scheduled
/// loop, which has removed more of it, claims less than the paper's loop at the same time.
#[test]
fn an_early_handoff_claims_the_prior_the_loop_has_not_removed() {
    let mut claims = Vec::new();
    for filter in [FilterKind::Pi, FilterKind::PiScheduled] {
        let mut sc = paper(SwayKind::None, SwayAxis::North, filter);
        sc.run.pad_duration_s = 30.0 + 60.0;
        let early = run_pad(&sc).handoff;
        sc.run.pad_duration_s = 430.0;
        let late = run_pad(&sc).handoff;
        let (e, l) = (early.p_att_rad2[2][2].sqrt(), late.p_att_rad2[2][2].sqrt());
        println!(
            "{filter:?}: yaw 1σ 60 s into fine alignment {:.2}″, after 400 s {:.2}″",
            e / ARCSEC,
            l / ARCSEC
        );
        assert!(e > l, "{filter:?}");
        claims.push(e);
    }
    assert!(claims[1] < claims[0], "{claims:?}");
}
