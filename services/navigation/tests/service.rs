//! (d) The NavigationService handoff contract and its fault handling.
//!
//! IMU samples come from a closed-form motion (constant body rate relative to inertial
//! space, constant specific force in B — kinematics only, no dynamics), through the
//! default mounting `C_S^B` and the AF converter's cumulative counts
//! `floor(Θ_S(t)/q)` with the paper's quanta (2″, 1.7 mm/s).

use nalgebra::{Matrix3, Vector3};
use padnav_config::Scenario;
use padnav_frames::earth::{c_n_e, geodetic_to_ecef, Geodetic, W_IE_RADPS};
use padnav_frames::rot::{attitude_error, dcm_from_euler321, exp_so3};
use padnav_frames::units::{ARCSEC, DEG, DEGPH, UG};
use padnav_messages::{status, AlignHandoff, ImuSample, Message, NavState};
use padnav_nav::params::{mat_from_rows, rows_from_mat, MAX_CONSECUTIVE_IMPLAUSIBLE};
use padnav_nav::{
    HandoffReport, NavError, NavInit, NavParams, NavPhase, NavigationService, Navigator,
};

const T: f64 = 0.01;
/// The paper's AF-converter quanta.
const QG_RAD: f64 = 2.0 * ARCSEC;
const QA_MPS: f64 = 0.0017;
/// Constant body rate relative to inertial space (rad/s), ~6 °/s: a roll program's rate.
fn w_b() -> Vector3<f64> {
    Vector3::new(0.02, -0.05, 0.09)
}
/// Constant specific force in B (m/s²): ~2 g along the nose (−z_B) plus a side part.
fn f_b() -> Vector3<f64> {
    Vector3::new(0.5, -0.3, -20.0)
}

fn params() -> NavParams {
    NavParams::from_flight(&Scenario::default().flight_software())
}

fn pad() -> Geodetic {
    Geodetic {
        lat_rad: 34.43 * DEG,
        lon_rad: 127.53 * DEG,
        h_m: 12.5,
    }
}

/// Sample `seq` of the closed-form motion (cumulative counts since sample 0).
fn sample(seq: u64) -> ImuSample {
    let t = seq as f64 * T;
    let c_b_s = params().c_s_b.transpose();
    let th_s = c_b_s * w_b() * t;
    let v_s = c_b_s * f_b() * t;
    let mut s = ImuSample {
        gyro_counts: [0; 3],
        accel_counts: [0; 3],
        gyro_quantum_rad: QG_RAD,
        accel_quantum_mps: QA_MPS,
        ..Default::default()
    };
    for i in 0..3 {
        s.gyro_counts[i] = (th_s[i] / QG_RAD).floor() as i64;
        s.accel_counts[i] = (v_s[i] / QA_MPS).floor() as i64;
    }
    s.header.seq = seq;
    s.header.sample_seq = seq;
    s.header.t_sample_ns = (seq as i64) * 10_000_000;
    s.header.status = status::VALID;
    s.seal();
    s
}

fn c_b_n0() -> Matrix3<f64> {
    dcm_from_euler321(25.0 * ARCSEC, 50.0 * ARCSEC, -40.0 * ARCSEC)
}

fn handoff(sample_seq: u64) -> AlignHandoff {
    let g = pad();
    let mut h = AlignHandoff {
        c_b_n: rows_from_mat(&c_b_n0()),
        bias_gyro_b_radps: [0.2 * DEGPH, -0.4 * DEGPH, 0.5 * DEGPH],
        bias_accel_b_mps2: [0.0, 0.0, 40.0 * UG],
        bias_accel_vertical_mps2: 40.0 * UG,
        lat_rad: g.lat_rad,
        lon_rad: g.lon_rad,
        h_m: g.h_m,
        ..Default::default()
    };
    h.header.seq = 0;
    h.header.sample_seq = sample_seq;
    h.seal();
    h
}

/// Exact attitude truth of the motion: `C_B^E(t) = R_z(−W t) C_B^E(t_h) exp([ω_b (t − t_h) ×])`
/// (body rate relative to inertial space, E turning at W_ie), from the handoff sample `h`.
/// The handoff's gyro bias is subtracted by the navigator; the motion here has none, so
/// the truth body rate seen by the navigator is `ω_b − b̂_g`.
fn truth_c_b_e(h_seq: u64, seq: u64) -> Matrix3<f64> {
    let g = pad();
    let dt = (seq - h_seq) as f64 * T;
    let hb = handoff(h_seq);
    let w = w_b() - Vector3::from(hb.bias_gyro_b_radps);
    exp_so3(&Vector3::new(0.0, 0.0, -W_IE_RADPS * dt))
        * c_n_e(g.lat_rad, g.lon_rad)
        * c_b_n0()
        * exp_so3(&(w * dt))
}

fn collect(
    svc: &mut NavigationService,
    seqs: impl IntoIterator<Item = u64>,
    out: &mut Vec<NavState>,
) {
    for k in seqs {
        svc.on_imu(&sample(k), &mut |m: &NavState| out.push(*m));
    }
}

/// `svc.on_handoff(h, …)`, its states appended to `out`.
fn hand_over(
    svc: &mut NavigationService,
    h: &AlignHandoff,
    out: &mut Vec<NavState>,
) -> Result<HandoffReport, NavError> {
    svc.on_handoff(h, &mut |m: &NavState| out.push(*m))
}

/// The service given samples 0..=`h_seq` and then their handoff, and what it published.
fn handed_over(h_seq: u64) -> (NavigationService, Vec<NavState>) {
    let mut svc = NavigationService::with_params(&params());
    let mut out = Vec::new();
    collect(&mut svc, 0..=h_seq, &mut out);
    hand_over(&mut svc, &handoff(h_seq), &mut out).expect("good handoff");
    (svc, out)
}

/// The contract's reference: the handoff arrives right after its sample.
fn on_time_run(h_seq: u64, last: u64) -> (NavigationService, Vec<NavState>) {
    let (mut svc, mut out) = handed_over(h_seq);
    collect(&mut svc, h_seq + 1..=last, &mut out);
    (svc, out)
}

#[test]
fn initial_state_equals_the_handoff_bit_for_bit() {
    let h = handoff(300);
    let mut svc = NavigationService::new(&Scenario::default().flight_software());
    let mut out = Vec::new();
    collect(&mut svc, 0..=300, &mut out);
    assert!(out.is_empty(), "nothing is published on the pad");
    let rep = hand_over(&mut svc, &h, &mut out).expect("accepted");
    assert_eq!(
        (rep.start_seq, rep.caught_up, rep.samples_lost),
        (Some(300), 0, 0)
    );
    let snap = svc.navigator().expect("running").snapshot();
    let g = pad();
    // bit for bit: the same expressions, no filtering or re-derivation on the way
    assert_eq!(
        snap.c_b_e,
        c_n_e(g.lat_rad, g.lon_rad) * mat_from_rows(&h.c_b_n)
    );
    assert_eq!(snap.bias_gyro_b_radps, Vector3::from(h.bias_gyro_b_radps));
    assert_eq!(snap.bias_accel_b_mps2, Vector3::from(h.bias_accel_b_mps2));
    assert_eq!(snap.r_e_m, geodetic_to_ecef(&g));
    assert_eq!(snap.v_e_mps, Vector3::zeros());
    assert_eq!(NavInit::from_handoff(&h).c_b_e, snap.c_b_e);
    // the local-level view of it is the handoff's attitude to rounding
    let sol = svc.navigator().expect("running").solution();
    assert!((sol.c_b_n - c_b_n0()).abs().max() < 1e-15);
    assert!((sol.geodetic.h_m - g.h_m).abs() < 1e-6);
    // and the first published state is one navigator step from it, the S→B increments
    collect(&mut svc, [301], &mut out);
    assert_eq!(out.len(), 1);
    let mut nav = Navigator::new(&NavInit::from_handoff(&h), &params());
    let (s0, s1) = (sample(300), sample(301));
    let c_s_b = params().c_s_b;
    let d = |a: [i64; 3], b: [i64; 3], q: f64| {
        Vector3::new(
            (b[0] - a[0]) as f64 * q,
            (b[1] - a[1]) as f64 * q,
            (b[2] - a[2]) as f64 * q,
        )
    };
    nav.step(
        &(c_s_b * d(s0.gyro_counts, s1.gyro_counts, QG_RAD)),
        &(c_s_b * d(s0.accel_counts, s1.accel_counts, QA_MPS)),
        1,
    );
    assert_eq!(out[0].c_b_e, rows_from_mat(&nav.c_b_e()));
    assert_eq!(out[0].r_e_m, <[f64; 3]>::from(nav.r_e_m()));
    assert_eq!((out[0].header.sample_seq, out[0].header.seq), (301, 0));
    assert_eq!(svc.first_integrated_seq(), Some(301));
}

#[test]
fn late_handoff_integrates_every_buffered_sample_and_skips_none() {
    let (h_seq, last) = (500u64, 800u64);
    let mut svc = NavigationService::with_params(&params());
    let mut out = Vec::new();
    // the alignment's handoff arrives 2 s late: 200 samples after its own
    collect(&mut svc, 0..=700, &mut out);
    assert!(out.is_empty());
    assert_eq!(svc.buffered_len(), 701);
    let rep = hand_over(&mut svc, &handoff(h_seq), &mut out).expect("accepted");
    assert_eq!(
        (rep.start_seq, rep.caught_up, rep.samples_lost),
        (Some(h_seq), 200, 0)
    );
    assert_eq!(out.len(), 200, "catch-up publishes at once");
    collect(&mut svc, 701..=last, &mut out);
    assert_eq!(svc.first_integrated_seq(), Some(h_seq + 1));
    for (i, m) in out.iter().enumerate() {
        assert_eq!(
            m.header.sample_seq,
            h_seq + 1 + i as u64,
            "no sample skipped"
        );
        assert_eq!(m.header.seq, i as u64);
        assert_eq!(
            m.header.t_sample_ns,
            sample(m.header.sample_seq).header.t_sample_ns
        );
        assert!(m.crc_ok());
        assert_eq!(m.header.status, status::VALID | status::IN_FLIGHT);
        assert_eq!(m.samples_integrated, i as u64 + 1);
    }
    let c = svc.counters();
    assert_eq!(
        (c.integrated, c.before_handoff, c.missing, c.lost_at_handoff),
        (300, 500, 0, 0)
    );
    // identical, bit for bit, to the handoff arriving on time
    let (_, ref_out) = on_time_run(h_seq, last);
    assert_eq!(ref_out.len(), out.len());
    assert_eq!(ref_out.last(), out.last());
    // and the attitude follows the closed-form truth to the quantization level: the
    // cumulative angle is off by < 1 quantum per S axis at any sample (√3 q), plus the
    // coning terms of quantization noise (|Δθ| q / 12 per step, < 1e-3″ over 3 s)
    let m = out.last().expect("states");
    let err = attitude_error(&truth_c_b_e(h_seq, last), &mat_from_rows(&m.c_b_e)).norm();
    println!(
        "late handoff: 300 samples integrated; attitude vs closed-form truth {:.3}″ (bound √3·2″)",
        err / ARCSEC
    );
    assert!(
        err < 3f64.sqrt() * QG_RAD + 1e-3 * ARCSEC,
        "attitude error {}″",
        err / ARCSEC
    );
}

#[test]
fn early_handoff_waits_for_its_sample() {
    let mut svc = NavigationService::with_params(&params());
    let mut out = Vec::new();
    collect(&mut svc, 0..=40, &mut out);
    let rep = hand_over(&mut svc, &handoff(50), &mut out).expect("accepted");
    assert_eq!(rep.start_seq, None);
    assert_eq!(svc.phase(), NavPhase::AwaitingSample);
    collect(&mut svc, 41..=60, &mut out);
    assert_eq!(svc.first_integrated_seq(), Some(51));
    assert_eq!(out.len(), 10);
    let (_, ref_out) = on_time_run(50, 60);
    assert_eq!(ref_out.last(), out.last());
}

#[test]
fn handoff_sample_gone_from_the_history_is_degraded_and_counted() {
    let mut p = params();
    p.history_depth = 100;
    let mut svc = NavigationService::with_params(&p);
    let mut out = Vec::new();
    collect(&mut svc, 0..=399, &mut out);
    let rep = hand_over(&mut svc, &handoff(200), &mut out).expect("accepted");
    // the ring holds 300..=399: the increments of samples 201..=300 are lost
    assert_eq!(
        (rep.start_seq, rep.samples_lost, rep.caught_up),
        (Some(300), 100, 99)
    );
    assert!(svc.degraded());
    assert_eq!(svc.first_integrated_seq(), Some(301));
    let c = svc.counters();
    assert_eq!((c.lost_at_handoff, c.overwritten), (100, 300));
    assert!(out.iter().all(|m| m.header.status & status::DEGRADED != 0));
}

#[test]
fn a_lost_sample_is_bridged_by_the_cumulative_counts() {
    let (h_seq, last) = (100u64, 900u64);
    let (_, full) = on_time_run(h_seq, last);
    let (mut svc, mut out) = handed_over(h_seq);
    // one lost sample (600) and a burst of five (700..=704)
    let dropped = |k: u64| k == 600 || (700..=704).contains(&k);
    collect(
        &mut svc,
        (h_seq + 1..=last).filter(|&k| !dropped(k)),
        &mut out,
    );
    let c = svc.counters();
    assert_eq!((c.gaps, c.missing, c.integrated), (2, 6, 800 - 6));
    let after = out
        .iter()
        .find(|m| m.header.sample_seq == 601)
        .expect("601 published");
    assert_eq!(after.samples_missing, 1);
    assert!(out.iter().all(|m| !dropped(m.header.sample_seq)));

    // Bound on the difference to the full run, from the algorithm: a gap of n intervals
    // turns n steps into one. Attitude: the increments of a constant-rate motion are
    // parallel up to quantization (< √3 q per axis), so the split costs at most
    // |Δθ_n| √3 q_g (non-commutativity ½|a×b| plus the skipped 1/12 coning terms).
    // Velocity: one step over nT misses (1/6)|ω|²|f|(nT)³ of the exact rotating-frame
    // integral (Taylor series of ∫ exp([ω τ×]) f dτ), and the quantized split of Δv is
    // rotated by |Δθ_n| differently, ≤ √3 q_a |Δθ_n|.
    let (w, f) = (w_b().norm(), f_b().norm());
    let mut bound_att = 0.0;
    let mut bound_v = 0.0;
    for n in [2.0, 6.0] {
        let dth = w * n * T;
        bound_att += dth * 3f64.sqrt() * QG_RAD;
        bound_v += w * w * f * (n * T).powi(3) / 6.0 + 3f64.sqrt() * QA_MPS * dth;
    }
    let (a, b) = (full.last().expect("states"), out.last().expect("states"));
    assert_eq!(a.header.sample_seq, b.header.sample_seq);
    let att = attitude_error(&mat_from_rows(&a.c_b_e), &mat_from_rows(&b.c_b_e)).norm();
    // the velocity difference made at the gaps then persists; 2 s of Coriolis and gravity
    // gradient change it by < 1e-3 relative
    let dv = (Vector3::from(a.v_e_mps) - Vector3::from(b.v_e_mps)).norm();
    println!(
        "gaps of 1 and 5 samples bridged: attitude vs the full run {:.2e}″ (bound {:.2e}″; the 6 lost increments hold {:.1}″), velocity {:.2e} m/s (bound {:.2e})",
        att / ARCSEC,
        bound_att / ARCSEC,
        6.0 * w * T / ARCSEC,
        dv,
        bound_v
    );
    assert!(att < bound_att, "attitude {att:e} rad, bound {bound_att:e}");
    assert!(dv < bound_v, "velocity {dv:e} m/s, bound {bound_v:e}");
}

#[test]
fn duplicates_and_out_of_order_samples_are_ignored() {
    let (h_seq, last) = (200u64, 400u64);
    let (_, full) = on_time_run(h_seq, last);
    let mut svc = NavigationService::with_params(&params());
    let mut out = Vec::new();
    // on the pad: duplicates and a stale repeat of an old sample
    for k in 0..=h_seq {
        collect(&mut svc, [k, k], &mut out);
        if k % 50 == 0 && k > 10 {
            collect(&mut svc, [k - 10], &mut out);
        }
    }
    hand_over(&mut svc, &handoff(h_seq), &mut out).expect("accepted");
    // in flight: duplicates and stale repeats
    for k in h_seq + 1..=last {
        collect(&mut svc, [k, k], &mut out);
        if k % 30 == 0 {
            collect(&mut svc, [k - 3, h_seq], &mut out);
        }
    }
    let c = svc.counters();
    println!(
        "duplicates {} out-of-order {} ignored",
        c.duplicates, c.out_of_order
    );
    // one duplicate per sample; stale repeats: 4 on the pad (k = 50, 100, 150, 200), two at
    // each of the 7 multiples of 30 in 201..=400
    assert_eq!(c.duplicates, (h_seq + 1) + (last - h_seq));
    assert_eq!(c.out_of_order, 4 + 2 * 7);
    assert_eq!(out.len(), full.len());
    assert_eq!(out.last(), full.last(), "bit for bit the clean run");
}

#[test]
fn corrupt_or_implausible_handoffs_are_rejected() {
    let mut svc = NavigationService::with_params(&params());
    let mut out = Vec::new();
    collect(&mut svc, 0..=100, &mut out);
    let mut bad = handoff(100);
    bad.c_b_n[0][1] += 1e-3; // flipped in transit: CRC no longer matches
    let e = hand_over(&mut svc, &bad, &mut out);
    assert!(
        matches!(
            e,
            Err(NavError::HandoffCorrupt {
                sample_seq: 100,
                ..
            })
        ),
        "{e:?}"
    );
    assert!(e.unwrap_err().to_string().contains("checksum"));
    let mut skew = handoff(100);
    skew.c_b_n[0][1] += 1e-3;
    skew.seal(); // sealed garbage: passes the CRC, fails the contents check
    assert!(matches!(
        hand_over(&mut svc, &skew, &mut out),
        Err(NavError::HandoffImplausible { .. })
    ));
    let mut nan = handoff(100);
    nan.bias_gyro_b_radps[2] = f64::NAN;
    nan.seal();
    assert!(hand_over(&mut svc, &nan, &mut out).is_err());
    assert_eq!(svc.phase(), NavPhase::AwaitingHandoff);
    assert_eq!(svc.counters().handoffs_rejected, 3);
    hand_over(&mut svc, &handoff(100), &mut out).expect("the good one");
    assert!(matches!(
        hand_over(&mut svc, &handoff(150), &mut out),
        Err(NavError::AlreadyStarted {
            sample_seq: 150,
            started_at: 100
        })
    ));
    assert_eq!(svc.counters().handoffs_repeated, 1);
    assert_eq!(svc.phase(), NavPhase::Running);
}

/// Run from the handoff at 100 to 300, feeding `k`'s sample through `edit`.
fn run_with(edit: impl Fn(u64) -> Option<ImuSample>) -> (NavigationService, Vec<NavState>) {
    let (mut svc, mut out) = handed_over(100);
    for k in 101..=300 {
        if let Some(s) = edit(k) {
            svc.on_imu(&s, &mut |m: &NavState| out.push(*m));
        }
    }
    (svc, out)
}

#[test]
fn corrupt_and_spiked_samples_are_rejected_and_bridged() {
    let (_, dropped) = run_with(|k| (k != 150 && k != 220).then(|| sample(k)));
    // a bit flip in transit (CRC fails) and a spike (a sealed but absurd count)
    let (svc, out) = run_with(|k| {
        let mut s = sample(k);
        if k == 150 {
            s.accel_counts[1] ^= 1 << 20;
        }
        if k == 220 {
            s.gyro_counts[0] += 10_000_000; // 97 rad in 10 ms
            s.seal();
        }
        Some(s)
    });
    let c = svc.counters();
    assert_eq!((c.corrupt, c.implausible, c.gaps, c.missing), (1, 1, 2, 2));
    assert!(!svc.degraded());
    assert_eq!(
        out.last(),
        dropped.last(),
        "same as if the bad samples were lost"
    );

    // a persistent jump (a counter reset in the IMU, say) is accepted after the limit
    let (svc, out) = run_with(|k| {
        let mut s = sample(k);
        if k >= 200 {
            s.gyro_counts[2] -= 50_000_000;
            s.seal();
        }
        Some(s)
    });
    let c = svc.counters();
    assert_eq!(c.implausible, u64::from(MAX_CONSECUTIVE_IMPLAUSIBLE) + 1);
    assert_eq!(c.rereferenced, 1);
    assert!(svc.degraded());
    let lastm = out.last().expect("states");
    assert_eq!(lastm.header.sample_seq, 300);
    assert!(lastm.header.status & status::DEGRADED != 0);
}

#[test]
fn a_restarted_service_resumes_from_its_snapshot() {
    let (_, full) = on_time_run(100, 500);
    let (mut svc, mut out) = handed_over(100);
    collect(&mut svc, 101..=300, &mut out);
    let snap = svc.snapshot().expect("running");
    drop(svc);
    // the process restarts; samples 301..=305 pass while it is down
    let mut svc = NavigationService::with_params(&params());
    svc.resume(&snap);
    collect(&mut svc, 306..=500, &mut out);
    let (a, b) = (full.last().expect("states"), out.last().expect("states"));
    assert_eq!(b.header.sample_seq, 500);
    assert!(b.header.status & status::RESUMED != 0);
    assert_eq!(svc.counters().missing, 5);
    assert_eq!(
        b.header.seq,
        out.len() as u64 - 1,
        "header sequence continues"
    );
    let att = attitude_error(&mat_from_rows(&a.c_b_e), &mat_from_rows(&b.c_b_e)).norm();
    // same bound as a gap of 6 intervals (see a_lost_sample_is_bridged_by_the_cumulative_counts)
    assert!(
        att < w_b().norm() * 6.0 * T * 3f64.sqrt() * QG_RAD,
        "{att:e}"
    );
}

/// Issue 18: the handoff's covariance becomes the navigation's. The first states carry the
/// handoff's attitude 1σ (a rotation of the same covariance to the same NED) and no position
/// or velocity uncertainty (the surveyed pad at rest); a handoff without one publishes
/// infinite 1σ; the covariance goes through the checkpoint and the resumed service publishes
/// the same 1σ as the one that never stopped.
#[test]
fn the_handoffs_covariance_is_published_grown_and_checkpointed() {
    let s_att = [8.0 * ARCSEC, 10.0 * ARCSEC, 2.0 * ARCSEC];
    let mut h = handoff(100);
    h.p_att_rad2 = [
        [s_att[0] * s_att[0], 0.0, 0.0],
        [0.0, s_att[1] * s_att[1], 0.0],
        [0.0, 0.0, s_att[2] * s_att[2]],
    ];
    h.p_bg_rad2ps2 = [
        [(0.02 * DEGPH).powi(2), 0.0, 0.0],
        [0.0, (0.02 * DEGPH).powi(2), 0.0],
        [0.0, 0.0, (0.02 * DEGPH).powi(2)],
    ];
    h.p_ba_m2ps4 = [
        [(50.0 * UG).powi(2), 0.0, 0.0],
        [0.0, (50.0 * UG).powi(2), 0.0],
        [0.0, 0.0, (2.0 * UG).powi(2)],
    ];
    h.seal();
    let mut svc = NavigationService::new(&Scenario::default().flight_software());
    let mut out = Vec::new();
    collect(&mut svc, 0..=100, &mut out);
    hand_over(&mut svc, &h, &mut out).expect("accepted");
    collect(&mut svc, 101..=105, &mut out);
    let first = out.last().copied().expect("states");
    for (k, s) in s_att.iter().enumerate() {
        // no propagation yet (every 10 intervals): the handoff's own figures, to rounding
        assert!(
            (first.att_sigma_ned_rad[k] / s - 1.0).abs() < 1e-9,
            "{k}: {} vs {s}",
            first.att_sigma_ned_rad[k]
        );
        assert_eq!(first.pos_sigma_ned_m[k], 0.0);
        assert_eq!(first.vel_sigma_ned_mps[k], 0.0);
    }
    collect(&mut svc, 106..=300, &mut out);
    let later = out.last().copied().expect("states");
    // 2 s at 2 g with 50 µg and 10″ tilt errors: velocity σ of order (f σ_ε + σ_b) t ≈ 4e-3
    // m/s, strictly positive and below 0.1 m/s
    assert!(
        later.vel_sigma_ned_mps.iter().all(|v| *v > 0.0 && *v < 0.1),
        "{:?}",
        later.vel_sigma_ned_mps
    );

    // through the checkpoint: the resumed service publishes what the uninterrupted one does
    let snap = svc.snapshot().expect("running");
    let cp = padnav_nav::checkpoint::NavCheckpoint::new(&snap);
    let text = serde_json::to_string(&cp).expect("json");
    let back: padnav_nav::checkpoint::NavCheckpoint = serde_json::from_str(&text).expect("json");
    let mut resumed = NavigationService::new(&Scenario::default().flight_software());
    resumed.resume(&back.snapshot().expect("valid checkpoint"));
    let (mut a, mut b) = (Vec::new(), Vec::new());
    collect(&mut svc, 301..=400, &mut a);
    collect(&mut resumed, 301..=400, &mut b);
    let (a, b) = (a.last().unwrap(), b.last().unwrap());
    // to the JSON round trip's last digit (serde_json's parser may be 1 ulp off)
    let close =
        |x: &[f64; 3], y: &[f64; 3]| (0..3).all(|k| (x[k] - y[k]).abs() <= 1e-12 * x[k].abs());
    assert!(
        close(&a.pos_sigma_ned_m, &b.pos_sigma_ned_m),
        "{:?} {:?}",
        a.pos_sigma_ned_m,
        b.pos_sigma_ned_m
    );
    assert!(close(&a.vel_sigma_ned_mps, &b.vel_sigma_ned_mps));
    assert!(close(&a.att_sigma_ned_rad, &b.att_sigma_ned_rad));
    assert!(a.pos_sigma_ned_m.iter().all(|v| *v > 0.0));

    // a handoff without a covariance (coarse alignment's): no claim
    let mut svc = NavigationService::new(&Scenario::default().flight_software());
    let mut out = Vec::new();
    collect(&mut svc, 0..=100, &mut out);
    hand_over(&mut svc, &handoff(100), &mut out).expect("accepted");
    collect(&mut svc, 101..=120, &mut out);
    let s = out.last().unwrap();
    assert!(s
        .pos_sigma_ned_m
        .iter()
        .chain(&s.att_sigma_ned_rad)
        .all(|v| v.is_infinite()));
}

/// The handoff of [`handoff`] carrying the IMU counts of its own sample, as the alignment
/// sends it.
fn carrying(sample_seq: u64) -> AlignHandoff {
    let mut h = handoff(sample_seq);
    let s = sample(sample_seq);
    h.imu_gyro_counts = s.gyro_counts;
    h.imu_accel_counts = s.accel_counts;
    h.imu_gyro_quantum_rad = s.gyro_quantum_rad;
    h.imu_accel_quantum_mps = s.accel_quantum_mps;
    h.header.t_sample_ns = s.header.t_sample_ns;
    h.seal();
    h
}

/// Issue 13: with the counts of its sample in the handoff, a handoff sample that never
/// reached the navigation costs nothing — it references the decoder on the carried counts
/// and integrates every sample after it, the states equal the on-time run's bit for bit —
/// and so does a handoff that arrives before its sample (the sample is then the reference
/// itself: neither integrated nor counted a duplicate).
#[test]
fn a_handoff_carrying_its_counts_needs_not_its_sample() {
    let (_, reference) = on_time_run(50, 80);
    // the sample lost on the way: 0..=49 and 51..=60 buffered, the handoff, then 61..=80
    let mut svc = NavigationService::with_params(&params());
    let mut out = Vec::new();
    collect(&mut svc, (0..=60).filter(|&k| k != 50), &mut out);
    let rep = hand_over(&mut svc, &carrying(50), &mut out).expect("accepted");
    assert_eq!(
        (rep.start_seq, rep.samples_lost, rep.caught_up),
        (Some(50), 0, 10)
    );
    collect(&mut svc, 61..=80, &mut out);
    assert_eq!(svc.first_integrated_seq(), Some(51));
    assert!(!svc.degraded());
    assert_eq!(svc.counters().lost_at_handoff, 0);
    assert_eq!(out, reference);
    // the handoff before its sample: 0..=40 buffered, the handoff, then 41..=80
    let mut svc = NavigationService::with_params(&params());
    let mut out = Vec::new();
    collect(&mut svc, 0..=40, &mut out);
    let rep = hand_over(&mut svc, &carrying(50), &mut out).expect("accepted");
    assert_eq!(rep.start_seq, Some(50));
    assert_eq!(svc.phase(), NavPhase::Running);
    collect(&mut svc, 41..=80, &mut out);
    assert_eq!(out, reference);
    let c = svc.counters();
    assert_eq!((c.duplicates, c.out_of_order, c.integrated), (0, 0, 30));
    // 0..=49 before the handoff's sample, as in the on-time run
    assert_eq!(c.before_handoff, 50);
}
