//! Stuck gyro axis on the pad (issue 6): the real sensor simulation with a `stuck` fault
//! injected before the AF converter, through the alignment service's messages. The flag
//! must show as IMU_FAULT within 1 s (100 samples) of the onset and name the axis; a
//! fault-free pad phase must never raise it.

mod common;

use common::{paper, service};
use nalgebra::{Matrix3, Vector3};
use padnav_align::{FilterKind, StuckBudget};
use padnav_config::{FaultSpec, Scenario, SwayAxis, SwayKind};
use padnav_frames::earth::{c_n_e, w_ie_n, W_IE_RADPS};
use padnav_frames::units::{ARCSEC, DEG};
use padnav_messages::status;
use padnav_sensor::SensorSim;

/// What one pad run shows, sample by sample (fine and coarse alike).
struct Run {
    /// `(sample seq, IMU_FAULT in the state, flagged axis)` for every published state.
    states: Vec<(u64, bool, Option<usize>)>,
    /// Largest `|Σ measured − Σ expected|` over decided windows, any axis (rad).
    max_residual_rad: f64,
    /// Per sample `k`: bound on the error of the expected rate on `axis` (rad/s), with
    /// the true gyro rate on that axis before any fault (rad/s).
    rate_err_bound_radps: Vec<f64>,
    true_rate_radps: Vec<f64>,
    stuck_detections: u64,
    threshold_rad: f64,
}

fn with_fault(mut sc: Scenario, spec: &str) -> Scenario {
    sc.faults
        .push(FaultSpec::parse_cli(spec).expect("fault spec"));
    sc
}

/// The first sample the fault stage sees active: it runs at `t_s = k·T` and is active
/// for `t_s ≥ start_s` (padnav-faults `ImuFaults::apply`).
fn first_sample_at(sc: &Scenario, t_s: f64) -> u64 {
    let dt = sc.dt_s();
    (0..).find(|&k| k as f64 * dt >= t_s).expect("k")
}

/// Run the pad phase of `sc`, watching gyro axis `axis` (S).
fn run(sc: &Scenario, axis: usize) -> Run {
    let mut sim = SensorSim::new(sc).expect("scenario");
    let mut svc = service(sc);
    let c_b_s = sim.c_s_b().transpose();
    let b_s = sim.model().bias_gyro_s_radps;
    let site = sim.site();
    let c_e_n = c_n_e(site.lat_rad, site.lon_rad).transpose();
    let dt = sc.dt_s();
    let n_pad = sc.pad_samples();
    let mut out = Run {
        states: Vec::new(),
        max_residual_rad: 0.0,
        rate_err_bound_radps: vec![0.0; n_pad as usize + 1],
        true_rate_radps: vec![0.0; n_pad as usize + 1],
        stuck_detections: 0,
        threshold_rad: svc.stuck_monitor().threshold_rad(),
    };
    // the estimate the service holds before sample k (published with sample k − 1)
    let mut c_est = Matrix3::identity();
    let mut bg_est_b = Vector3::zeros();
    while let Some(o) = sim.next_sample() {
        let k = o.imu.header.seq;
        if k > n_pad {
            break;
        }
        if let Some(opt) = &o.optical {
            svc.on_optical(opt);
        }
        // the gyro's rate on `axis` without the fault: true increment in S plus bias
        let w_true = (c_b_s * o.true_sample.dtheta_b_rad)[axis] / dt + b_s[axis];
        out.true_rate_radps[k as usize] = w_true;
        // the expected rate errs by the attitude error (Earth rate resolved along a
        // misestimated direction) and by the bias in it: zero before the loop has settled
        // (error |b|), the estimate after (error |b̂ − b|); bound both
        let c_true = c_e_n * o.truth.c_b_e;
        let e = c_true * c_est.transpose();
        let att_err = Vector3::new(
            e[(2, 1)] - e[(1, 2)],
            e[(0, 2)] - e[(2, 0)],
            e[(1, 0)] - e[(0, 1)],
        )
        .norm()
            / 2.0;
        let bg_est_s = c_b_s * bg_est_b;
        let bias_err = b_s[axis].abs().max((bg_est_s[axis] - b_s[axis]).abs());
        out.rate_err_bound_radps[k as usize] = W_IE_RADPS * att_err + bias_err;
        let Some(st) = svc.on_imu(&o.imu) else {
            continue;
        };
        c_est = Matrix3::from_fn(|i, j| st.c_b_n[i][j]);
        bg_est_b = Vector3::from(st.bias_gyro_b_radps);
        let fault = st.header.status & status::IMU_FAULT != 0;
        out.states
            .push((k, fault, svc.stuck_axis().map(|s| s.axis)));
        if let Some(r) = svc.stuck_monitor().window_residual_rad() {
            out.max_residual_rad = r.iter().fold(out.max_residual_rad, |a, v| a.max(v.abs()));
        }
    }
    out.stuck_detections = svc.counters().stuck_detections;
    out
}

/// The gyro rate each S axis reads on the default pad: B = N (true attitude zero,
/// ALGORITHMS.md "Frames"), so `w^S = C_B^S w_ie^N + b_g^S`.
fn pad_rates_s(sc: &Scenario) -> Vector3<f64> {
    let c_s_b = Matrix3::from_fn(|i, j| sc.imu.mounting[i][j]);
    let b_s = Vector3::from(sc.imu.gyro_bias_degph) * padnav_frames::units::DEGPH;
    c_s_b.transpose() * w_ie_n(sc.site.lat_deg * DEG) + b_s
}

/// Index of the largest |component|.
fn argmax_abs(v: &Vector3<f64>) -> usize {
    (0..3)
        .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
        .expect("3 axes")
}

/// The axis to stick: the one with the largest Earth-rate component on the default pad.
/// With `x_S` up, `y_S` north, `z_S` west (ALGORITHMS.md default mounting) the Earth rate
/// `W_ie [cos L, 0, −sin L]` (NED) reads `[W_ie sin L, W_ie cos L, 0]` in S:
/// 8.5, 12.4 and 0 deg/h at 34.43° N (biases 0.2, −0.4, 0.5 deg/h on top): `y_S`.
fn stuck_axis_of_default_pad() -> usize {
    let sc = Scenario::default();
    let w = pad_rates_s(&sc);
    let a = argmax_abs(&w);
    assert_eq!(
        a, 1,
        "y_S (north) has the largest Earth-rate component: {w:?}"
    );
    a
}

/// First state with IMU_FAULT at or after `from`, and the axis it names.
fn first_fault(r: &Run, from: u64) -> Option<(u64, Option<usize>)> {
    r.states
        .iter()
        .find(|(k, f, _)| *k >= from && *f)
        .map(|&(k, _, a)| (k, a))
}

/// A gyro stuck at 0 on `axis` from `start_s` (to the end of the pad phase at
/// `start_s + 5 s`): the first IMU_FAULT comes within 1 s (100 samples) of the onset,
/// names the axis, and within the latency bound.
///
/// Bound: with `j` of the window's 100 samples stuck, the window's measured angle is the
/// healthy part `(100 − j) T w` within one pulse `q` (cumulative counts differenced at the
/// window's ends), the expected one `100 T (w + δ)` with `|δ|` the expected-rate error,
/// so `|residual| ≥ j T |w| − q − T_w |δ|`: flagged by
/// `j_max = ⌊(h + q + T_w |δ|)/(T |w|)⌋ + 1` stuck samples.
fn check_stuck_at_zero(filter: FilterKind, start_s: f64) -> u64 {
    let axis = stuck_axis_of_default_pad();
    let mut sc = paper(SwayKind::Translation, SwayAxis::North, filter);
    sc.run.pad_duration_s = start_s + 5.0;
    let sc = with_fault(
        sc,
        &format!("imu:stuck:axis=y,sensor=gyro,gyro_degps=0,start_s={start_s}"),
    );
    let r = run(&sc, axis);
    let onset = first_sample_at(&sc, start_s);
    let dt = sc.dt_s();
    let q = sc.imu.gyro_quantum_arcsec * ARCSEC;
    let window = 100u64;
    let t_w = window as f64 * dt;
    assert!(
        first_fault(&r, 0).is_none_or(|(k, _)| k >= onset),
        "no IMU_FAULT before the onset"
    );
    let (k, named) = first_fault(&r, onset).expect("stuck axis flagged");
    let j = k - onset + 1;
    let lo = onset.saturating_sub(window) as usize;
    let delta = r.rate_err_bound_radps[lo..=k as usize]
        .iter()
        .fold(0.0_f64, |a, v| a.max(*v));
    let w = r.true_rate_radps[onset as usize - 1];
    let j_max = ((r.threshold_rad + q + t_w * delta) / (dt * w.abs())).floor() as u64 + 1;
    println!(
        "{filter:?} stuck y_S at 0 from {start_s} s: flagged after {j} samples (bound {j_max}); \
         w = {:.3}″/s, h = {:.3}″, |δ|·T_w ≤ {:.3}″",
        w / ARCSEC,
        r.threshold_rad / ARCSEC,
        delta * t_w / ARCSEC
    );
    assert_eq!(named, Some(axis), "names the stuck axis");
    assert!(j <= j_max, "{j} samples > bound {j_max}");
    assert!(j <= window, "{j} samples > 1 s");
    assert_eq!(r.stuck_detections, 1, "one onset, held to the end");
    // the flag stays up while the fault lasts (held bias: the loop cannot absorb it)
    assert!(
        r.states.iter().filter(|s| s.0 >= k).all(|s| s.1),
        "IMU_FAULT held while stuck"
    );
    j
}

#[test]
fn stuck_at_zero_after_settling_is_flagged_within_one_second_pi() {
    // 270 s into fine alignment: past the 182 s settling (the bias estimate in use)
    check_stuck_at_zero(FilterKind::Pi, 300.005);
}

#[test]
fn stuck_at_zero_early_in_fine_alignment_is_flagged_within_one_second_pi() {
    // 5 s into fine alignment: no bias in the expected rate yet, the loop in its transient
    check_stuck_at_zero(FilterKind::Pi, 35.005);
}

#[test]
fn stuck_at_zero_is_flagged_within_one_second_kf() {
    check_stuck_at_zero(FilterKind::Kf, 300.005);
}

/// Stuck at 0 for 3 s, then healthy: the flag drops once the stuck samples have left the
/// window (100 samples after the fault ends) and a full window of decisions has found
/// every axis healthy (100 more): by `end + 199`; one detection, no second one.
#[test]
fn the_flag_drops_after_the_fault_ends() {
    let axis = stuck_axis_of_default_pad();
    let mut sc = paper(SwayKind::Translation, SwayAxis::North, FilterKind::Pi);
    sc.run.pad_duration_s = 320.0;
    let sc = with_fault(
        sc,
        "imu:stuck:axis=y,sensor=gyro,gyro_degps=0,start_s=300.005,end_s=303.005",
    );
    let r = run(&sc, axis);
    let onset = first_sample_at(&sc, 300.005);
    let end = first_sample_at(&sc, 303.005);
    let (k, _) = first_fault(&r, onset).expect("flagged");
    assert!(k - onset < 100);
    let cleared = r
        .states
        .iter()
        .find(|s| s.0 > k && !s.1)
        .map(|s| s.0)
        .expect("flag cleared");
    println!("flag raised at {k} (onset {onset}), cleared at {cleared} (fault end {end})");
    assert!(
        cleared >= end && cleared <= end + 199,
        "{cleared} vs end {end}"
    );
    assert!(
        r.states.iter().filter(|s| s.0 >= cleared).all(|s| !s.1),
        "stays clear"
    );
    assert_eq!(r.stuck_detections, 1);
}

/// Under rocking sway a gyro stuck at its *last* rate holds a sway rate: detectable.
/// Rocking north turns B about −y_N (padnav-sensor `PadTruth`), which the default mounting
/// puts on `z_S`; at t = 300 s with phase 0 the rate is at its peak `A/H · 2πf` (648″/s).
/// Once the whole window is stuck its measured angle is `w_held · T_w` (the true sway sums
/// to zero over the 1 s period) within a pulse, far above the threshold.
#[test]
fn stuck_at_the_last_rate_under_rocking_sway_is_flagged() {
    let mut sc = paper(SwayKind::Rocking, SwayAxis::North, FilterKind::Pi);
    sc.run.pad_duration_s = 305.0;
    let c_b_s = Matrix3::from_fn(|i, j| sc.imu.mounting[i][j]).transpose();
    let axis = argmax_abs(&(c_b_s * -Vector3::y()));
    assert_eq!(axis, 2, "rocking about east is about z_S (west)");
    let sc = with_fault(sc, "imu:stuck:axis=z,sensor=gyro,start_s=300.005");
    let r = run(&sc, axis);
    let onset = first_sample_at(&sc, 300.005);
    let q = sc.imu.gyro_quantum_arcsec * ARCSEC;
    let t_w = 100.0 * sc.dt_s();
    // the held rate: the last one before the window
    let held = r.true_rate_radps[onset as usize - 1];
    let delta = r.rate_err_bound_radps[onset as usize];
    assert!(
        held.abs() * t_w - q - delta * t_w > r.threshold_rad,
        "held {}″/s",
        held / ARCSEC
    );
    assert!(first_fault(&r, 0).is_none_or(|(k, _)| k >= onset));
    let (k, named) = first_fault(&r, onset).expect("flagged");
    println!(
        "rocking, z_S stuck at its last rate {:.1}″/s: flagged after {} samples",
        held / ARCSEC,
        k - onset + 1
    );
    assert_eq!(named, Some(axis));
    assert!(k - onset < 100);
}

/// The whole fault-free pad phase (430 s) of the paper's cases and the rocking sway, PI and
/// KF: never a flag, and the healthy window residual stays inside its physical bound
/// `q + T_w·max|b^S| + |w_ie|·T_w·δ_att` (quantization < 1 pulse; the expected rate's bias
/// error is |b| before the loop has settled and ≤ 0.02 deg/h after, ALGORITHMS.md; the
/// attitude error is within 3σ = 300″ of the KF prior, inside the budget's 6σ; the rocking sway
/// sums to zero over the 1 s window) — well below the threshold.
#[test]
fn a_fault_free_pad_phase_raises_no_flag() {
    let cases = [
        (SwayKind::Translation, SwayAxis::North, FilterKind::Pi),
        (SwayKind::Translation, SwayAxis::East, FilterKind::Pi),
        (SwayKind::None, SwayAxis::North, FilterKind::Pi),
        (SwayKind::Rocking, SwayAxis::North, FilterKind::Pi),
        (SwayKind::Rocking, SwayAxis::East, FilterKind::Pi),
        (SwayKind::Translation, SwayAxis::North, FilterKind::Kf),
        (SwayKind::Rocking, SwayAxis::North, FilterKind::Kf),
    ];
    for (kind, axis, filter) in cases {
        let sc = paper(kind, axis, filter);
        assert_eq!(sc.run.pad_duration_s, 430.0);
        let r = run(&sc, 1);
        let q = sc.imu.gyro_quantum_arcsec * ARCSEC;
        let t_w = 100.0 * sc.dt_s();
        let b_max = sc
            .imu
            .gyro_bias_degph
            .iter()
            .fold(0.0_f64, |a, v| a.max(v.abs()))
            * padnav_frames::units::DEGPH;
        let att = 3.0 * sc.alignment.kf.init_attitude_arcsec * ARCSEC;
        let bound = q + t_w * b_max + W_IE_RADPS * t_w * att;
        let budget = StuckBudget::from_flight(&sc.flight_software()).threshold();
        println!(
            "{kind:?} {axis:?} {filter:?}: max healthy residual {:.3}″ (bound {:.3}″, threshold {:.3}″)",
            r.max_residual_rad / ARCSEC,
            bound / ARCSEC,
            budget.total_rad / ARCSEC
        );
        assert_eq!(r.states.len() as u64, sc.pad_samples() + 1, "every sample");
        assert!(
            r.states.iter().all(|s| !s.1 && s.2.is_none()),
            "{kind:?} {axis:?} {filter:?}: IMU_FAULT raised"
        );
        assert_eq!(r.stuck_detections, 0);
        assert!(r.max_residual_rad > 0.0, "windows were decided");
        assert!(
            r.max_residual_rad < bound,
            "{kind:?} {axis:?} {filter:?}: {}″ ≥ {}″",
            r.max_residual_rad / ARCSEC,
            bound / ARCSEC
        );
        assert!(bound < budget.total_rad);
    }
}

/// Issue 13: the budget holds for every configuration the validation accepts. At its
/// edges — true gyro biases at 6σ of the datasheet on every axis (the validation's limit),
/// the coarse-result perturbation at 6σ of the a-priori attitude (its limit), with the
/// default datasheet and with a 10× worse unit whose datasheet says so, and a large
/// perturbation with the a-priori attitude raised to cover it — a fault-free pad phase
/// raises no flag. Why: before the bias estimate is used the residual is the quantization
/// (< 1 pulse) plus the true bias (≤ the budget's bias term) plus the Earth rate resolved
/// through the attitude error (≤ the projection term); the wait for the estimate covers the
/// loop's transient of the largest allowed initial error (`stuck::bias_settle_intervals`).
#[test]
fn the_budget_holds_at_the_edges_of_the_validation() {
    let edge = |sigma_degph: f64, init_att_arcsec: f64, filter: FilterKind| {
        let mut sc = paper(SwayKind::Translation, SwayAxis::North, filter);
        sc.datasheet.gyro_bias_sigma_degph = [sigma_degph; 3];
        // 6σ, signs that add on no axis in particular
        sc.imu.gyro_bias_degph = [6.0 * sigma_degph, -6.0 * sigma_degph, 6.0 * sigma_degph];
        sc.alignment.kf.init_attitude_arcsec = init_att_arcsec;
        // |e| = 6σ: 0.6, 0.64, −0.48 of it (0.36 + 0.4096 + 0.2304 = 1)
        let e = 6.0 * init_att_arcsec;
        sc.alignment.initial_error_arcsec = [0.6 * e, 0.64 * e, -0.48 * e];
        sc.validate("edge").expect("the edge is accepted");
        sc
    };
    let cases = [
        ("default datasheet, PI", edge(0.5, 100.0, FilterKind::Pi)),
        ("default datasheet, KF", edge(0.5, 100.0, FilterKind::Kf)),
        ("5 deg/h datasheet, PI", edge(5.0, 100.0, FilterKind::Pi)),
        (
            "1000″ a-priori attitude, PI",
            edge(0.5, 1000.0, FilterKind::Pi),
        ),
    ];
    for (label, sc) in cases {
        let r = run(&sc, 1);
        println!(
            "{label}: max healthy residual {:.3}″, threshold {:.3}″",
            r.max_residual_rad / ARCSEC,
            r.threshold_rad / ARCSEC
        );
        assert_eq!(r.states.len() as u64, sc.pad_samples() + 1, "{label}");
        assert!(r.max_residual_rad > 0.0, "{label}: windows were decided");
        assert_eq!(r.stuck_detections, 0, "{label}: false stuck_axis");
        assert!(
            r.states.iter().all(|s| !s.1 && s.2.is_none()),
            "{label}: IMU_FAULT raised"
        );
    }
}
