//! The pad-phase state machine: coarse alignment over the first `coarse_samples`, then fine
//! alignment by the PI loop (the paper's) or the Kalman baseline, every sample, on
//! increments already in B.

use crate::coarse::{CoarseReport, CoarseSums};
use crate::covariance::{compose, LoopCovariance, Mat7, Mat9, ReferenceErrors};
use crate::kf::{self, Kf, Vec10, KF_STATES};
use crate::params::{AlignParams, FilterKind};
use crate::reference::{attitude_error_fast, level_from_specific_force, RefFrame, TiltWindow};
use crate::schedule::{GainSchedule, Gains};
use nalgebra::{Matrix3, Vector3};
use padnav_frames::rot::{dcm_from_euler321, euler321_from_dcm, exp_so3, orthonormalize};

/// Plausibility limit on the pad angular rate (rad/s): 1 rad/s is ~300× the rocking sway's
/// peak rate (A/H · 2πf ≈ 3e-3 rad/s) yet rejects spikes and NaN injected on the bus.
pub const PAD_MAX_RATE_RADPS: f64 = 1.0;
/// Plausibility limit on the pad specific force (m/s²): 5 g covers gravity, sway (0.4 m/s²)
/// and the first liftoff samples (thrust/weight ≈ 1.5) and rejects spikes.
pub const PAD_MAX_SPECIFIC_FORCE_MPS2: f64 = 5.0 * padnav_frames::units::G0_MPS2;
/// Plausibility floor on the pad specific force (m/s²): a vehicle standing on the pad
/// reads gravity's reaction, 1 g ± sway (≤ 0.4 m/s² for the paper's 1 cm at 1 Hz) and one
/// 1.7 mm/s pulse per 10 ms (0.17 m/s²); below 0.5 g it would be falling. A frozen stream
/// (unchanged counts: zero specific force) is refused at its first sample.
pub const PAD_MIN_SPECIFIC_FORCE_MPS2: f64 = 0.5 * padnav_frames::units::G0_MPS2;
/// Longest interval one increment may span (s): a gap beyond a minute is a stalled or
/// restarted producer, not lost samples; the increment is refused rather than integrated
/// as one step (a pad attitude is still well defined after 60 s of earth rate, 0.25°).
pub const MAX_STEP_S: f64 = 60.0;
/// Averaging time of the PI loop's quality figure (mean of `e_f`, s): a few periods of the
/// reference's quantization ripple (3–5 s), well below the loop's 200 s natural period.
const QUALITY_TAU_S: f64 = 10.0;
/// Orthonormality tolerance of a restored DCM: a published state is orthonormal to ~1e-15;
/// anything worse than 1e-6 is corrupt, not rounding.
const RESTORE_ORTHO_TOL: f64 = 1e-6;

/// Alignment phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Coarse,
    Fine,
}

/// The estimator's state at a sample, and what a restarted service resumes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignSnapshot {
    pub phase: Phase,
    pub filter: FilterKind,
    /// Estimated `C_B^N` (during coarse: the running coarse estimate, identity before any sample).
    pub c_b_n: Matrix3<f64>,
    pub bias_gyro_b_radps: Vector3<f64>,
    /// `b̂_av · Ĉ(3,:)ᵀ`: the horizontal components (unobservable) are zero on the pad.
    pub bias_accel_b_mps2: Vector3<f64>,
    /// Vertical (down-axis) accelerometer bias estimate `b̂_av` (m/s²).
    pub bias_accel_vertical_mps2: f64,
    /// Vertical velocity estimate (m/s, down positive).
    pub vz_mps: f64,
    /// Filtered error `e_f` (PI) or the last filtered measurement (KF), N (rad).
    pub err_filtered_rad: Vector3<f64>,
    /// Increments consumed since power-on, and the nominal intervals they spanned.
    pub samples_used: u64,
    pub intervals_used: u64,
    /// Intervals consumed in fine alignment.
    pub fine_intervals: u64,
    /// The azimuth reference in use (optical, or the gyrocompass if none had arrived).
    pub yaw_ref_rad: Option<f64>,
    /// Whether the tilt window is full (the loop is being corrected).
    pub reference_ready: bool,
    /// KF covariance diagonal (`[δV_z, γ_NED, b_g^B, b_a^B]`), fine phase with the KF only.
    pub kf_p_diag: Option<[f64; KF_STATES]>,
}

/// Why a snapshot cannot be restored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RestoreError {
    #[error("snapshot is from the {snapshot:?} filter, this aligner runs {running:?}")]
    FilterMismatch {
        snapshot: FilterKind,
        running: FilterKind,
    },
    #[error("snapshot field {field} is not finite")]
    NotFinite { field: &'static str },
    #[error("snapshot attitude is not a rotation (orthonormality error {error:.2e})")]
    NotRotation { error: f64 },
}

/// Quality figures at handoff (1σ, rad), from the handoff covariance ([`crate::covariance`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quality {
    /// 1σ of the tilt relative to the accelerometers' level, the larger horizontal axis: how
    /// well the estimate sits on its reference (the filter's own error and the gyro
    /// quantization). The unobservable accel-bias tilt is in the covariance, with its
    /// correlation to the accelerometer bias error.
    pub tilt_sigma_rad: f64,
    /// 1σ of the azimuth error, the theodolite's error included (counted once).
    pub yaw_sigma_rad: f64,
    /// `|e_f|` (rad).
    pub residual_rad: f64,
}

/// The pulse weights of the IMU the covariance needs (from its samples).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulses {
    pub gyro_quantum_rad: f64,
    pub accel_quantum_mps: f64,
}

/// The alignment's uncertainty at a sample: the handoff covariance and its parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Uncertainty {
    /// Covariance of `[ε^N, δb_g^B, δb_a^B]`, estimated − true ([`crate::covariance`]).
    pub p: Mat9,
    /// The relative part `[ε_rel^N, δb_rel^N, ν]` (before the reference's errors).
    pub p_rel: Mat7,
    /// The estimate's sensitivity to the reference's offsets (attitude, bias; 1 and 0 settled).
    pub s_att: f64,
    pub s_bias: f64,
}

/// The shared estimate of both filters.
#[derive(Debug, Clone, Copy)]
struct Estimate {
    c_b_n: Matrix3<f64>,
    bias_gyro_b: Vector3<f64>,
    /// PI: `b̂_av`.
    bias_av: f64,
    /// KF: the full accelerometer bias estimate in B (horizontal part stays ≈ 0).
    bias_accel_b: Vector3<f64>,
    vz: f64,
    e_f: Vector3<f64>,
}

impl Estimate {
    fn zero() -> Self {
        Estimate {
            c_b_n: Matrix3::identity(),
            bias_gyro_b: Vector3::zeros(),
            bias_av: 0.0,
            bias_accel_b: Vector3::zeros(),
            vz: 0.0,
            e_f: Vector3::zeros(),
        }
    }
}

/// The pad alignment.
#[derive(Debug, Clone)]
pub struct Aligner {
    // constants
    dt: f64,
    coarse_samples: u64,
    /// Gains per fine interval: constant (the paper's loop) or scheduled (`pi-scheduled`).
    schedule: GainSchedule,
    lpf_tau: f64,
    alpha1: f64,
    g_z: f64,
    w_ie_n: Vector3<f64>,
    e_w1: Matrix3<f64>,
    earth_rate_comp: bool,
    bias_integrator: bool,
    /// Test mode only ([`Aligner::set_coarse_perturbation_for_test`]): added to the coarse
    /// result; zero in flight.
    test_coarse_perturbation: Vector3<f64>,
    filter: FilterKind,
    /// 1σ of the theodolite (rad): its message's, or the configured one before any.
    optical_sigma: f64,
    /// The PI loops' error covariance along their schedule (`None` for the KF).
    loop_cov: Option<LoopCovariance>,
    /// Datasheet accelerometer-bias covariance in B, gravity magnitude (m/s²).
    p_ba_b: Matrix3<f64>,
    g_mps2: f64,
    quality_beta1: f64,
    // state
    phase: Phase,
    window: TiltWindow,
    frame: RefFrame,
    coarse: CoarseSums,
    coarse_report: Option<CoarseReport>,
    est: Estimate,
    kf: Kf,
    samples_used: u64,
    intervals_used: u64,
    fine_intervals: u64,
    mean_ef: Vector3<f64>,
    ref_ready: bool,
}

impl Aligner {
    /// A new aligner at power-on (allocates the tilt window once).
    pub fn new(p: &AlignParams) -> Aligner {
        let dt = p.dt_s;
        let alpha1 = if p.lpf_tau_s > 0.0 {
            1.0 - (-dt / p.lpf_tau_s).exp()
        } else {
            1.0
        };
        let e_w1 = if p.earth_rate_compensation {
            exp_so3(&(-p.w_ie_n_radps * dt))
        } else {
            Matrix3::identity()
        };
        let schedule = schedule(p);
        let loop_cov = match p.filter {
            FilterKind::Pi | FilterKind::PiScheduled => Some(LoopCovariance::new(p, &schedule)),
            FilterKind::Kf => None,
        };
        Aligner {
            dt,
            coarse_samples: p.coarse_samples.max(1),
            schedule,
            loop_cov,
            p_ba_b: crate::params::ImuSigmas::cov_b(&p.c_s_b, &p.datasheet.accel_bias_s_mps2),
            g_mps2: p.g_mps2(),
            lpf_tau: p.lpf_tau_s,
            alpha1,
            g_z: p.g_n_mps2.z,
            w_ie_n: p.w_ie_n_radps,
            e_w1,
            earth_rate_comp: p.earth_rate_compensation,
            bias_integrator: p.bias_integrator,
            test_coarse_perturbation: Vector3::zeros(),
            filter: p.filter,
            optical_sigma: p.optical_sigma_rad,
            quality_beta1: (dt / QUALITY_TAU_S).min(1.0),
            phase: Phase::Coarse,
            window: TiltWindow::new(p.tilt_window_samples),
            frame: RefFrame::new(&p.g_n_mps2),
            coarse: CoarseSums::default(),
            coarse_report: None,
            est: Estimate::zero(),
            kf: Kf::new(&p.kf),
            samples_used: 0,
            intervals_used: 0,
            fine_intervals: 0,
            mean_ef: Vector3::zeros(),
            ref_ready: false,
        }
    }

    /// **Test mode of the simulated chain**: roll, pitch, yaw (rad) added to what coarse
    /// alignment hands fine alignment — the paper's simulation case starts fine alignment
    /// from a chosen error (the world's `[alignment] initial_error_arcsec`). Flight
    /// configuration never sets it (zero unless this is called); it acts at the end of
    /// coarse alignment only.
    pub fn set_coarse_perturbation_for_test(&mut self, roll_pitch_yaw_rad: [f64; 3]) {
        self.test_coarse_perturbation = Vector3::from(roll_pitch_yaw_rad);
    }

    /// The optical (theodolite) azimuth of B (rad). Non-finite values are ignored
    /// (returns false).
    pub fn set_optical_yaw(&mut self, yaw_rad: f64) -> bool {
        self.frame.set_yaw(yaw_rad)
    }

    /// An optical azimuth (rad) with its 1σ (rad), as the theodolite's message carries them;
    /// the σ is kept (for the covariance) when it is finite and ≥ 0 and the azimuth accepted.
    pub fn set_optical(&mut self, yaw_rad: f64, sigma_rad: f64) -> bool {
        let ok = self.frame.set_yaw(yaw_rad);
        if ok && sigma_rad.is_finite() && sigma_rad >= 0.0 {
            self.optical_sigma = sigma_rad;
        }
        ok
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn filter(&self) -> FilterKind {
        self.filter
    }

    /// The coarse result, once coarse alignment has ended.
    pub fn coarse_report(&self) -> Option<CoarseReport> {
        self.coarse_report
    }

    /// One IMU increment in B: `dtheta_b_rad` (rad), `dv_b_mps` (m/s) over `intervals`
    /// nominal sample intervals (1 normally; more after lost samples; 0 is taken as 1).
    /// Returns false (and changes nothing) for a non-finite or implausible increment.
    pub fn step(
        &mut self,
        dtheta_b_rad: &Vector3<f64>,
        dv_b_mps: &Vector3<f64>,
        intervals: u64,
    ) -> bool {
        let n = intervals.max(1);
        let dt = n as f64 * self.dt;
        if dt > MAX_STEP_S || !plausible(dtheta_b_rad, dv_b_mps, dt) {
            return false;
        }
        self.samples_used += 1;
        self.intervals_used += n;
        if n < self.window.span() {
            // the tilt window takes the increment whole: its sum stays the exact cumulative
            // specific force over its span, whatever was lost inside it
            self.window.push(dv_b_mps, n);
        } else {
            // a gap as long as the window: what the sway did inside it is unknown, so the
            // reference stops (the loop coasts on the gyros) until the window has refilled
            // with measured samples
            self.window.clear();
        }
        match self.phase {
            Phase::Coarse => {
                if self.filter == FilterKind::Kf && self.window.full() {
                    // the KF's measurement LPF runs from here (kf.rs)
                    let a = self.alpha(n);
                    self.kf.prefilter_reference(&self.window.sum().0, a);
                }
                self.coarse.add(dtheta_b_rad, dv_b_mps, n);
                if self.coarse.intervals >= self.coarse_samples {
                    self.finish_coarse();
                }
            }
            Phase::Fine if n == 1 => self.fine(dtheta_b_rad, dv_b_mps),
            Phase::Fine => {
                // an increment over n intervals (lost or refused samples in between): the
                // loop runs its n nominal steps on the increment spread evenly (the pad is
                // at rest to within the sway), as with every sample present; one long step
                // with the gains at n·T would kick a 200 s-period loop
                let k = 1.0 / n as f64;
                let (dth, dv) = (dtheta_b_rad * k, dv_b_mps * k);
                for _ in 0..n {
                    self.fine(&dth, &dv);
                }
            }
        }
        true
    }

    /// One nominal interval of fine alignment.
    #[inline]
    fn fine(&mut self, dtheta_b_rad: &Vector3<f64>, dv_b_mps: &Vector3<f64>) {
        let dt = self.dt;
        self.fine_intervals += 1;
        match self.filter {
            FilterKind::Pi | FilterKind::PiScheduled => self.fine_pi(dtheta_b_rad, dv_b_mps, 1, dt),
            FilterKind::Kf => self.fine_kf(dtheta_b_rad, dv_b_mps, 1, dt),
        }
    }

    fn finish_coarse(&mut self) {
        let Some((c, report)) = self.coarse.solve(&self.frame, self.dt) else {
            // specific force unusable (not a pad attitude): keep averaging
            return;
        };
        if self.frame.yaw().is_none() {
            // no optical azimuth yet: track the gyrocompass one until it arrives
            self.frame.set_yaw(report.gyrocompass_yaw_rad);
        }
        let (r, p, y) = euler321_from_dcm(&c);
        let d = self.test_coarse_perturbation;
        self.est = Estimate::zero();
        self.est.c_b_n = dcm_from_euler321(r + d.x, p + d.y, y + d.z);
        self.kf.reset();
        if let Some(level) = self
            .kf
            .prefiltered_reference()
            .and_then(|dv| level_from_specific_force(&dv))
        {
            // the KF's measurement LPF carries on from the coarse phase (kf.rs)
            let e0 = attitude_error_fast(&self.frame.c_ref(&level), &self.est.c_b_n);
            self.kf.start_attitude_filter(&e0);
        }
        self.coarse_report = Some(report);
        self.phase = Phase::Fine;
        self.fine_intervals = 0;
        self.mean_ef = Vector3::zeros();
    }

    /// `C_ref` if the tilt window is full and an azimuth is set.
    #[inline]
    fn c_ref(&mut self) -> Option<Matrix3<f64>> {
        self.ref_ready = false;
        if !self.window.full() || self.frame.yaw().is_none() {
            return None;
        }
        let level = level_from_specific_force(&self.window.sum().0)?;
        self.ref_ready = true;
        Some(self.frame.c_ref(&level))
    }

    #[inline]
    fn earth_rate_step(&self, n: u64) -> Matrix3<f64> {
        if n == 1 || !self.earth_rate_comp {
            self.e_w1
        } else {
            exp_so3(&(-self.w_ie_n * (n as f64 * self.dt)))
        }
    }

    #[inline]
    fn alpha(&self, n: u64) -> f64 {
        if n == 1 || self.lpf_tau <= 0.0 {
            self.alpha1
        } else {
            1.0 - (-(n as f64) * self.dt / self.lpf_tau).exp()
        }
    }

    /// PI loop, ALGORITHMS.md steps 1–6, with the gains of this fine interval (the paper's,
    /// or the schedule's).
    #[inline]
    fn fine_pi(&mut self, dtheta: &Vector3<f64>, dv: &Vector3<f64>, n: u64, dt: f64) {
        let Gains { k1, k2, k1v, k2v } = self.schedule.at(self.fine_intervals - 1);
        let c_ref = self.c_ref();
        let c = self.est.c_b_n;
        // 6 (its input): vertical specific-force increment with the attitude at the
        // start of the interval, (Ĉ Δṽ)_z
        let fz_dt = c[(2, 0)] * dv.x + c[(2, 1)] * dv.y + c[(2, 2)] * dv.z;
        let mut corr = Vector3::zeros();
        if let Some(c_ref) = c_ref {
            // 2. error, 3. LPF
            let e = attitude_error_fast(&c_ref, &c);
            let a = self.alpha(n);
            self.est.e_f += (e - self.est.e_f) * a;
            let u = c.tr_mul(&self.est.e_f);
            // 4. gyro-bias integrator (body frame)
            if self.bias_integrator {
                self.est.bias_gyro_b -= u * (k2 * dt);
            }
            corr = u * (k1 * dt);
            self.update_quality(n);
        }
        // 5. attitude: Ĉ ← exp(−[w_ie T×]) Ĉ exp([(Δθ − b̂_g T + K1 T Ĉᵀ e_f)×])
        let phi = dtheta - self.est.bias_gyro_b * dt + corr;
        let c_new = self.earth_rate_step(n) * c * exp_so3(&phi);
        self.est.c_b_n = orthonormalize(&c_new);
        // 6. vertical channel
        let vz = self.est.vz;
        let vz = vz + fz_dt + dt * (self.g_z - self.est.bias_av) - k1v * dt * vz;
        self.est.vz = vz;
        self.est.bias_av += k2v * dt * vz;
    }

    /// Kalman baseline: mechanize, propagate P, four scalar updates, closed-loop feedback.
    #[inline]
    fn fine_kf(&mut self, dtheta: &Vector3<f64>, dv: &Vector3<f64>, n: u64, dt: f64) {
        let c_ref = self.c_ref();
        let c = self.est.c_b_n;
        // mechanization: vertical velocity with the bias estimate, attitude with earth rate removed
        let c3 = Vector3::new(c[(2, 0)], c[(2, 1)], c[(2, 2)]);
        self.est.vz += c3.dot(dv) + dt * (self.g_z - c3.dot(&self.est.bias_accel_b));
        let c = self.earth_rate_step(n) * c * exp_so3(&(dtheta - self.est.bias_gyro_b * dt));
        self.kf.propagate(&c, &self.w_ie_n, dt);
        let mut x = Vec10::zeros();
        // zero-velocity measurement (the pad does not move vertically)
        self.kf.update(0, self.est.vz, &mut x);
        if let Some(c_ref) = c_ref {
            // the reference error through the PI loop's LPF (kf.rs: the sway-aware measurement)
            let e = attitude_error_fast(&c_ref, &c);
            let z = self.kf.filtered_attitude_error(&e, self.alpha(n));
            self.kf.update(1, z.x, &mut x);
            self.kf.update(2, z.y, &mut x);
            self.kf.update(3, z.z, &mut x);
            self.est.e_f = z;
        }
        // closed-loop feedback; the error state returns to zero
        let (dvz, gamma, dbg, dba) = kf::split(&x);
        self.kf.follow_feedback(&gamma);
        self.est.vz -= dvz;
        self.est.c_b_n = orthonormalize(&(exp_so3(&gamma) * c));
        self.est.bias_gyro_b += dbg;
        self.est.bias_accel_b += dba;
        let c = &self.est.c_b_n;
        let c3 = Vector3::new(c[(2, 0)], c[(2, 1)], c[(2, 2)]);
        self.est.bias_av = c3.dot(&self.est.bias_accel_b);
        if self.ref_ready {
            self.update_quality(n);
        }
    }

    #[inline]
    fn update_quality(&mut self, n: u64) {
        let b = (self.quality_beta1 * n as f64).min(1.0);
        self.mean_ef += (self.est.e_f - self.mean_ef) * b;
    }

    /// The current state.
    pub fn snapshot(&self) -> AlignSnapshot {
        let (c, yaw) = match self.phase {
            Phase::Coarse => (
                self.coarse
                    .solve(&self.frame, self.dt)
                    .map_or_else(Matrix3::identity, |(c, _)| c),
                self.frame.yaw(),
            ),
            Phase::Fine => (self.est.c_b_n, self.frame.yaw()),
        };
        let c3 = Vector3::new(c[(2, 0)], c[(2, 1)], c[(2, 2)]);
        let kf_p_diag = match (self.phase, self.filter) {
            (Phase::Fine, FilterKind::Kf) => Some(self.kf.diagonal()),
            _ => None,
        };
        AlignSnapshot {
            phase: self.phase,
            filter: self.filter,
            c_b_n: c,
            bias_gyro_b_radps: self.est.bias_gyro_b,
            bias_accel_b_mps2: c3 * self.est.bias_av,
            bias_accel_vertical_mps2: self.est.bias_av,
            vz_mps: self.est.vz,
            err_filtered_rad: self.est.e_f,
            samples_used: self.samples_used,
            intervals_used: self.intervals_used,
            fine_intervals: self.fine_intervals,
            yaw_ref_rad: yaw,
            reference_ready: self.ref_ready,
            kf_p_diag,
        }
    }

    /// The uncertainty of the current estimate (`None` during coarse alignment), with the
    /// IMU's pulse weights: the relative part from the filter (the KF's covariance, or the PI
    /// loops' error dynamics at this fine interval), composed with the reference's errors
    /// ([`crate::covariance`]).
    pub fn uncertainty(&self, pulses: &Pulses) -> Option<Uncertainty> {
        if self.phase != Phase::Fine {
            return None;
        }
        let c = &self.est.c_b_n;
        let (p_rel, s_att, s_bias) = match &self.loop_cov {
            Some(lc) => lc.relative(
                &self.schedule,
                self.fine_intervals,
                c,
                pulses.accel_quantum_mps,
            ),
            None => (kf_relative(&self.kf, c), 1.0, 0.0),
        };
        let refs = ReferenceErrors {
            p_ba_b: self.p_ba_b,
            optical_sigma_rad: self.optical_sigma,
            gyro_quantum_rad: pulses.gyro_quantum_rad,
            g_mps2: self.g_mps2,
            w_ie_n_radps: self.w_ie_n,
        };
        Some(Uncertainty {
            p: compose(c, &p_rel, s_att, s_bias, &refs),
            p_rel,
            s_att,
            s_bias,
        })
    }

    /// Quality figures for the handoff (1σ from [`Aligner::uncertainty`]; infinite during
    /// coarse alignment).
    pub fn quality(&self, pulses: &Pulses) -> Quality {
        let residual = self.est.e_f.norm();
        match self.uncertainty(pulses) {
            Some(u) => {
                let q2 = pulses.gyro_quantum_rad.powi(2) / 12.0;
                let tilt = u.p_rel[(0, 0)].max(u.p_rel[(1, 1)]) + q2;
                Quality {
                    tilt_sigma_rad: tilt.max(0.0).sqrt(),
                    yaw_sigma_rad: u.p[(2, 2)].max(0.0).sqrt(),
                    residual_rad: residual,
                }
            }
            None => Quality {
                tilt_sigma_rad: f64::INFINITY,
                yaw_sigma_rad: f64::INFINITY,
                residual_rad: residual,
            },
        }
    }

    /// Resume from a saved state (a restarted service). The tilt window restarts empty:
    /// the loop coasts on the gyros (no corrections) until it spans its length again. A
    /// snapshot taken during coarse alignment restarts the coarse averaging. The KF
    /// covariance is rebuilt from its diagonal.
    pub fn restore(&mut self, s: &AlignSnapshot) -> Result<(), RestoreError> {
        if s.filter != self.filter {
            return Err(RestoreError::FilterMismatch {
                snapshot: s.filter,
                running: self.filter,
            });
        }
        let finite = |field, ok: bool| {
            if ok {
                Ok(())
            } else {
                Err(RestoreError::NotFinite { field })
            }
        };
        finite("c_b_n", s.c_b_n.iter().all(|v| v.is_finite()))?;
        finite(
            "bias_gyro_b_radps",
            s.bias_gyro_b_radps.iter().all(|v| v.is_finite()),
        )?;
        finite(
            "bias_accel_vertical_mps2",
            s.bias_accel_vertical_mps2.is_finite(),
        )?;
        finite("vz_mps", s.vz_mps.is_finite())?;
        finite(
            "err_filtered_rad",
            s.err_filtered_rad.iter().all(|v| v.is_finite()),
        )?;
        finite("yaw_ref_rad", s.yaw_ref_rad.is_none_or(f64::is_finite))?;
        if let Some(d) = &s.kf_p_diag {
            finite("kf_p_diag", d.iter().all(|v| v.is_finite() && *v >= 0.0))?;
        }
        let ortho = (s.c_b_n.transpose() * s.c_b_n - Matrix3::identity())
            .abs()
            .max();
        if ortho > RESTORE_ORTHO_TOL || s.c_b_n.determinant() < 0.0 {
            return Err(RestoreError::NotRotation { error: ortho });
        }
        self.window.clear();
        self.coarse = CoarseSums::default();
        self.samples_used = s.samples_used;
        self.intervals_used = s.intervals_used;
        self.fine_intervals = s.fine_intervals;
        self.ref_ready = false;
        if let Some(y) = s.yaw_ref_rad {
            self.frame.set_yaw(y);
        }
        self.mean_ef = s.err_filtered_rad;
        self.est = Estimate::zero();
        match s.phase {
            Phase::Coarse => {
                self.phase = Phase::Coarse;
                self.kf.reset();
            }
            Phase::Fine => {
                self.phase = Phase::Fine;
                let c = orthonormalize(&s.c_b_n);
                let c3 = Vector3::new(c[(2, 0)], c[(2, 1)], c[(2, 2)]);
                self.est = Estimate {
                    c_b_n: c,
                    bias_gyro_b: s.bias_gyro_b_radps,
                    bias_av: s.bias_accel_vertical_mps2,
                    bias_accel_b: c3 * s.bias_accel_vertical_mps2,
                    vz: s.vz_mps,
                    e_f: s.err_filtered_rad,
                };
                match &s.kf_p_diag {
                    Some(d) => self.kf.set_diagonal(d),
                    None => self.kf.reset(),
                }
            }
        }
        Ok(())
    }
}

/// The Kalman filter's covariance as the relative part `[ε_rel^N, δb_rel^N, ν]`: its states
/// are true − estimated (`γ`, `x_bg`, `x_ba` in B), the handoff's estimated − true, so every
/// block keeps its sign; the biases go to N with `Ĉ`, ν is the accelerometer bias error along
/// the down axis `Ĉ(3,:)`.
fn kf_relative(kf: &Kf, c_b_n: &Matrix3<f64>) -> Mat7 {
    let p = crate::kf::Mat10::from_fn(|i, j| kf.p(i, j));
    let mut t = nalgebra::SMatrix::<f64, 7, KF_STATES>::zeros();
    for i in 0..3 {
        t[(i, 1 + i)] = 1.0;
        for j in 0..3 {
            t[(3 + i, 4 + j)] = c_b_n[(i, j)];
        }
        t[(6, 7 + i)] = c_b_n[(2, i)];
    }
    t * p * t.transpose()
}

/// The gains of the fine loop: the paper's, or scheduled from them (`pi-scheduled`). A
/// schedule that cannot be designed (non-positive K2: refused by the scenario's validation
/// first) falls back to the paper's loop, with a warning.
fn schedule(p: &AlignParams) -> GainSchedule {
    let end = Gains {
        k1: p.k1,
        k2: p.k2,
        k1v: p.k1v,
        k2v: p.k2v,
    };
    if p.filter != FilterKind::PiScheduled {
        return GainSchedule::constant(end);
    }
    GainSchedule::design(&p.schedule_design()).unwrap_or_else(|e| {
        tracing::warn!(error = %e, "alignment: no gain schedule; running the paper's loop");
        GainSchedule::constant(end)
    })
}

#[inline]
fn plausible(dtheta: &Vector3<f64>, dv: &Vector3<f64>, dt: f64) -> bool {
    let th = dtheta.norm_squared();
    let v = dv.norm_squared();
    let th_max = PAD_MAX_RATE_RADPS * dt;
    let v_max = PAD_MAX_SPECIFIC_FORCE_MPS2 * dt;
    // NaN compares false: rejected as well
    th <= th_max * th_max && v <= v_max * v_max
}
