//! The ascent's program: the event timeline, the thrust-acceleration and attitude-program
//! functions of time, and the Naro-1-like numbers with their public sources
//! ([`AscentProfile::naro1`]). Pure functions of time since liftoff; the state propagation
//! that integrates them is [`super::dynamics`].

use nalgebra::Vector3;
use padnav_frames::rot::wrap_pi;
use padnav_frames::units::{DEG, G0_MPS2};
use std::f64::consts::PI;

/// Number of pitch-program segments in a profile.
pub const N_PITCH_SEGMENTS: usize = 4;

/// Tolerance on event times (s): times are built from integer substep counts, so anything
/// within a nanosecond of an event is at the event.
const T_EPS_S: f64 = 1e-9;

/// Kind of a flight event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlightEventKind {
    /// Stage-1 thrust reaches zero (end of the shutdown transient).
    Stage1Cutoff,
    /// Stage-1 separation (no dynamic effect in this model: no separation impulse).
    Stage1Separation,
    /// Kick motor ignition (thrust starts rising).
    KickIgnition,
    /// Kick motor burnout (thrust reaches zero after tail-off).
    KickBurnout,
    /// Satellite separation (no dynamic effect: the IMU rides on the upper stage).
    SatelliteSeparation,
}

/// One event of the timeline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightEvent {
    pub kind: FlightEventKind,
    /// Time of the event after liftoff (s).
    pub t_since_liftoff_s: f64,
}

/// Flight phase at the current time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlightPhase {
    /// Nose up, no program rates (before the roll program and between roll and pitch-over).
    VerticalRise,
    /// Rotation about the nose aligning the pitch plane with the launch azimuth.
    RollProgram,
    /// Kick-turn: the first pitch segment, tilting the nose toward the launch azimuth.
    PitchOver,
    /// Rest of the stage-1 burn (pitch program continuing).
    Stage1Burn,
    /// Coast from stage-1 cutoff to kick ignition (re-orientation for the kick burn).
    Coast1,
    /// Kick motor burning.
    KickBurn,
    /// Coast from kick burnout to satellite separation.
    Coast2,
    /// After satellite separation (free flight continues if stepped).
    Done,
}

/// A smooth rate pulse about one program axis: rate 0 outside `[t_start, t_end]`, smoothstep
/// ramps `3x² − 2x³` of `ramp_s` at both ends and a constant rate `q_c` between, integrating to
/// `angle_rad`. Rate and angular acceleration are continuous (peak `1.5 q_c/ramp`); the jerk is
/// bounded (`6 q_c/ramp²`). (Polynomial rather than raised-cosine ramps: same smoothness, no
/// trigonometry in the 1 kHz loop.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateSegment {
    /// Start (s after liftoff).
    pub t_start_s: f64,
    /// End (s after liftoff).
    pub t_end_s: f64,
    /// Ramp duration at each end (s), at most half the segment.
    pub ramp_s: f64,
    /// Total angle turned (rad).
    pub angle_rad: f64,
}

impl RateSegment {
    /// A segment that does nothing.
    pub const NONE: RateSegment = RateSegment {
        t_start_s: 0.0,
        t_end_s: 0.0,
        ramp_s: 0.0,
        angle_rad: 0.0,
    };

    /// Peak (plateau) rate (rad/s).
    pub fn peak_rate_radps(&self) -> f64 {
        Seg::new(self).qc
    }

    /// `(angle (rad), rate (rad/s))` at time `t` (s after liftoff).
    pub fn eval(&self, t: f64) -> (f64, f64) {
        Seg::new(self).eval(t)
    }
}

/// A [`RateSegment`] with its constants precomputed (the per-substep form).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Seg {
    t0: f64,
    t1: f64,
    /// ramp (s)
    r: f64,
    /// 1 / r (∞ without ramps)
    inv_r: f64,
    /// plateau rate
    qc: f64,
    angle: f64,
    active: bool,
}

impl Seg {
    fn new(s: &RateSegment) -> Seg {
        let d = s.t_end_s - s.t_start_s;
        let active = d > 0.0 && s.angle_rad != 0.0 && s.angle_rad.is_finite();
        let r = if active {
            s.ramp_s.clamp(0.0, 0.5 * d)
        } else {
            0.0
        };
        Seg {
            t0: s.t_start_s,
            t1: s.t_end_s,
            r,
            // r = 0: no ramp, the rate path's min(…, 1) then gives the plateau at once
            inv_r: if r > 0.0 { 1.0 / r } else { f64::INFINITY },
            qc: if active { s.angle_rad / (d - r) } else { 0.0 },
            angle: if active { s.angle_rad } else { 0.0 },
            active,
        }
    }

    /// Rate only (rad/s): the per-substep path.
    #[inline(always)]
    fn rate(&self, t: f64) -> f64 {
        if !self.active || t <= self.t0 || t >= self.t1 {
            return 0.0;
        }
        let x = ((t - self.t0).min(self.t1 - t) * self.inv_r).min(1.0);
        self.qc * x * x * (3.0 - 2.0 * x)
    }

    #[inline(always)]
    fn eval(&self, t: f64) -> (f64, f64) {
        if !self.active || t <= self.t0 {
            return (0.0, 0.0);
        }
        if t >= self.t1 {
            return (self.angle, 0.0);
        }
        let tau = t - self.t0;
        let s = self.t1 - t;
        if tau < self.r {
            let x = tau * self.inv_r;
            let x2 = x * x;
            (
                self.qc * self.r * x2 * x * (1.0 - 0.5 * x),
                self.qc * x2 * (3.0 - 2.0 * x),
            )
        } else if s < self.r {
            let x = s * self.inv_r;
            let x2 = x * x;
            (
                self.angle - self.qc * self.r * x2 * x * (1.0 - 0.5 * x),
                self.qc * x2 * (3.0 - 2.0 * x),
            )
        } else {
            (self.qc * (0.5 * self.r + (tau - self.r)), self.qc)
        }
    }
}

/// The roll program: a yaw rotation of B (about the nose axis `z_B`) that brings the yaw of B
/// in the launch-site NED frame to `target_yaw_rad`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollProgram {
    pub t_start_s: f64,
    pub t_end_s: f64,
    pub ramp_s: f64,
    /// Yaw of B in the launch-site N at the end of the roll (rad).
    pub target_yaw_rad: f64,
}

/// One propulsive phase: thrust acceleration `a(t)` along the nose.
///
/// `a = min_smooth(a0 / (1 − τ/τ_b), a_max)` with `τ = t − t_ignition` and `τ_b = v_e / a0`:
/// constant thrust and mass flow (the rocket equation's `F/m(t)`), throttled (stage 1) or
/// grain-tailored (kick motor) to hold at most `a_max`. The start blends from
/// `start_accel_mps2` over `buildup_s`, the end falls to zero over `tailoff_s`, ending at
/// `t_cutoff_s`; both with smoothstep ramps (continuous acceleration and its slope).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustStage {
    /// Ignition / release (s after liftoff).
    pub t_ignition_s: f64,
    /// Thrust reaches zero (s after liftoff).
    pub t_cutoff_s: f64,
    /// Thrust acceleration at `t_ignition_s` (m/s²): weight at release for stage 1, 0 for the kick motor.
    pub start_accel_mps2: f64,
    /// Build-up to the full-thrust curve (s).
    pub buildup_s: f64,
    /// Shutdown transient / tail-off (s).
    pub tailoff_s: f64,
    /// Full-thrust acceleration at ignition, `F/m0` (m/s²).
    pub accel0_mps2: f64,
    /// Effective exhaust velocity `I_sp g0` (m/s).
    pub exhaust_velocity_mps: f64,
    /// Acceleration limit (m/s²).
    pub accel_max_mps2: f64,
    /// Half-width of the quadratic blend into the limit (m/s²).
    pub blend_mps2: f64,
}

impl ThrustStage {
    /// A stage that never burns.
    pub const OFF: ThrustStage = ThrustStage {
        t_ignition_s: 0.0,
        t_cutoff_s: 0.0,
        start_accel_mps2: 0.0,
        buildup_s: 0.0,
        tailoff_s: 0.0,
        accel0_mps2: 0.0,
        exhaust_velocity_mps: 1.0,
        accel_max_mps2: 0.0,
        blend_mps2: 0.0,
    };

    /// Thrust acceleration (m/s²) at `t` (s after liftoff).
    pub fn accel_mps2(&self, t: f64) -> f64 {
        Thr::new(self).accel(t)
    }
}

/// A [`ThrustStage`] with its constants precomputed (the per-substep form).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Thr {
    active: bool,
    t0: f64,
    t1: f64,
    a0: f64,
    /// a0 / v_e (1/s)
    k: f64,
    amax: f64,
    blend: f64,
    /// time after ignition from which the curve is at or above `amax + blend` (limit holds)
    tau_limit: f64,
    start: f64,
    buildup: f64,
    inv_buildup: f64,
    tailoff: f64,
    inv_tailoff: f64,
}

impl Thr {
    fn new(s: &ThrustStage) -> Thr {
        let inv = |x: f64| if x > 0.0 { 1.0 / x } else { 0.0 };
        let k = s.accel0_mps2 / s.exhaust_velocity_mps;
        let k = if k.is_finite() { k.max(0.0) } else { 0.0 };
        let top = s.accel_max_mps2 + s.blend_mps2.max(0.0);
        // a0/(1 − kτ) ≥ top ⇔ τ ≥ (1 − a0/top)/k
        let tau_limit = if k > 0.0 && top > 0.0 && s.accel0_mps2 > 0.0 {
            ((1.0 - s.accel0_mps2 / top) / k).max(0.0)
        } else {
            f64::INFINITY
        };
        Thr {
            active: s.accel0_mps2 > 0.0 && s.t_cutoff_s > s.t_ignition_s,
            t0: s.t_ignition_s,
            t1: s.t_cutoff_s,
            a0: s.accel0_mps2,
            k,
            amax: s.accel_max_mps2,
            blend: s.blend_mps2,
            tau_limit,
            start: s.start_accel_mps2,
            buildup: s.buildup_s.max(0.0),
            inv_buildup: inv(s.buildup_s),
            tailoff: s.tailoff_s.max(0.0),
            inv_tailoff: inv(s.tailoff_s),
        }
    }

    #[inline(always)]
    fn accel(&self, t: f64) -> f64 {
        if !self.active || t < self.t0 || t > self.t1 {
            return 0.0;
        }
        let tau = t - self.t0;
        let mut a = if tau >= self.tau_limit {
            self.amax
        } else {
            // unthrottled rocket-equation curve F/m(t); it may pass "zero mass" only while the
            // limit holds the acceleration (the real, throttled mass stays positive): guard it
            let frac = (1.0 - tau * self.k).max(1e-3);
            smooth_min(self.a0 / frac, self.amax, self.blend)
        };
        if tau < self.buildup {
            let w = ramp(tau * self.inv_buildup);
            a = self.start + (a - self.start) * w;
        }
        let to_end = self.t1 - t;
        if to_end < self.tailoff {
            a *= ramp(to_end * self.inv_tailoff);
        }
        a
    }
}

/// Smoothstep ramp 0 → 1 on `x ∈ [0, 1]`, `3x² − 2x³` (zero slope at both ends, peak slope 1.5).
#[inline]
fn ramp(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// `min(x, m)` with a quadratic blend of half-width `d` (continuous first derivative).
#[inline]
fn smooth_min(x: f64, m: f64, d: f64) -> f64 {
    if d <= 0.0 {
        x.min(m)
    } else if x <= m - d {
        x
    } else if x >= m + d {
        m
    } else {
        x - (x - m + d) * (x - m + d) * (0.25 / d)
    }
}

/// Thrust-acceleration and attitude-program parameters of an ascent.
///
/// The attitude program is a 3-2-1 Euler sequence relative to the attitude at liftoff:
/// `C_B^E(t) = C_B^E(0) · R_z(ψ(t)) · R_y(θ(t))`, `ψ` the roll program (about the nose, which is
/// `z_B`), `θ` the sum of the pitch segments; body rate `ω_eb^B = [−ψ̇ sin θ, θ̇, ψ̇ cos θ]`.
/// With the roll target `ψ = Az − 180°`, a positive pitch tilts the nose (`−z_B`) toward the
/// launch azimuth `Az` (`x_B` rises toward the vertical: 3-2-1 pitch reaches 90° when the nose
/// is horizontal).
#[derive(Debug, Clone, PartialEq)]
pub struct AscentProfile {
    /// Launch azimuth of the pitch plane (rad from north).
    pub launch_azimuth_rad: f64,
    pub stage1: ThrustStage,
    pub kick: ThrustStage,
    /// Stage-1 separation (s after liftoff).
    pub t_stage1_separation_s: f64,
    /// Satellite separation (s after liftoff).
    pub t_satellite_separation_s: f64,
    /// Roll program (None: no roll).
    pub roll: Option<RollProgram>,
    /// Pitch segments: [0] kick-turn, [1] stage-1 gravity-turn-like program, [2] coast
    /// re-orientation for the kick burn, [3] slow pitch during the kick burn.
    pub pitch: [RateSegment; N_PITCH_SEGMENTS],
}

impl AscentProfile {
    /// Naro-1-like profile (ALGORITHMS.md "Strapdown navigation (flight)" timeline), pitch plane
    /// at `launch_azimuth_rad`. `release_accel_mps2` is the thrust acceleration at release (the
    /// vehicle's weight per unit mass at the pad, so the specific force is continuous at liftoff).
    ///
    /// Public figures used (Wikipedia "Naro-1"; Yonhap/Dong-A launch coverage 2009–2013):
    /// liftoff mass 140 t, stage-1 RD-191 derivative 1670 kN (170 tf) at sea level,
    /// Isp 338 s (vacuum); kick motor 86.2 kN, Isp 288 s; ALGORITHMS.md timeline: ~20 s vertical
    /// rise to ~900 m, cutoff 229 s at 193 km / 303 km downrange, separation 232 s, kick motor
    /// 395–453 s ignited at ~303 km, satellite separation 540 s, orbit 300 × 1500 km, 80°.
    /// The stage-1 limit, the four pitch angles and the kick-motor initial acceleration were
    /// tuned open loop (a Nelder–Mead search on cutoff altitude/downrange, ignition altitude,
    /// perigee and apogee) and rounded; tests/ascent.rs prints what they achieve (cutoff
    /// 193.4 km / 312 km, ignition 303.8 km, orbit 304 × 1517 km at 79.6°).
    pub fn naro1(launch_azimuth_rad: f64, release_accel_mps2: f64) -> AscentProfile {
        let stage1 = ThrustStage {
            // liftoff at t = 0; cutoff (thrust zero) at 229 s — ALGORITHMS.md timeline
            t_ignition_s: 0.0,
            t_cutoff_s: 229.0,
            start_accel_mps2: release_accel_mps2,
            // hold-down release to full thrust; RD-191-class start transients last ~1 s
            buildup_s: 1.0,
            // liquid-engine shutdown transient ~0.5 s (reasoning: valve closing + tail-off)
            tailoff_s: 0.5,
            // F/m0 = 1.45 g. Public T/W is 1.22 (1670 kN / 140 t), which reaches only ~550 m at
            // 20 s; 1.45 g meets the spec's "~900 m at ~20 s" (ALGORITHMS.md) and, with no drag in
            // this model, gives the stage the Δv the 229 s / 193 km / 303 km cutoff needs
            accel0_mps2: 1.45 * G0_MPS2,
            // Isp ≈ 326 s: mean of RD-191 sea-level 311 s and vacuum 338 s (Wikipedia) over the burn
            exhaust_velocity_mps: 326.0 * G0_MPS2,
            // throttle limit 5.6 g (reached at ~168 s): the brief's "≤ ~6 g". Holding it to 229 s
            // takes the engine down to ~35 % of full thrust (burnout mass 9 % of liftoff, 12.7 t;
            // stage Δv 7.7 km/s); the RD-191 throttles to 30 % of nominal (NPO Energomash)
            accel_max_mps2: 5.6 * G0_MPS2,
            // blend into the throttle limit over ±0.2 g (reasoning: smooth throttle-down)
            blend_mps2: 0.2 * G0_MPS2,
        };
        let kick = ThrustStage {
            // 395–453 s — ALGORITHMS.md timeline
            t_ignition_s: 395.0,
            t_cutoff_s: 453.0,
            start_accel_mps2: 0.0,
            // solid-motor ignition transient ~0.5 s (reasoning: igniter + chamber fill)
            buildup_s: 0.5,
            // solid-motor tail-off ~2 s (reasoning: sliver burn-out)
            tailoff_s: 2.0,
            // 86.2 kN (Wikipedia) on ~2.76 t (kick stage + 100 kg STSAT-2 + adapter) = 3.18 g; the
            // mass is tuned so the kick Δv (≈ 2.5 km/s) gives the 300 × 1500 km orbit
            accel0_mps2: 3.18 * G0_MPS2,
            // Isp 288 s — Wikipedia "Naro-1" (second stage)
            exhaust_velocity_mps: 288.0 * G0_MPS2,
            // regressive grain caps the acceleration at 5 g (the brief's "~3–5 g"), from ~33 s
            // on; burnout thrust ≈ 65 % of initial, propellant ≈ 1.6 t, Δv ≈ 2.5 km/s
            accel_max_mps2: 5.0 * G0_MPS2,
            blend_mps2: 0.2 * G0_MPS2,
        };
        AscentProfile {
            launch_azimuth_rad,
            stage1,
            kick,
            // ALGORITHMS.md timeline
            t_stage1_separation_s: 232.0,
            // ALGORITHMS.md timeline
            t_satellite_separation_s: 540.0,
            // after tower clearance (~5 s for a 33 m vehicle at ~0.4 g net), 10 s roll program
            roll: Some(RollProgram {
                t_start_s: 5.0,
                t_end_s: 15.0,
                ramp_s: 5.0,
                // pitch plane: nose tilts toward −x_B, so x_B points opposite to the azimuth;
                // for Az = 170° this is a −10° roll (the smallest rotation that aligns the plane)
                target_yaw_rad: wrap_pi(launch_azimuth_rad - PI),
            }),
            pitch: [
                // kick-turn 20–30 s toward the azimuth (ALGORITHMS.md "~20 s vertical rise to
                // ~900 m, kick-turn south"), peak 0.3°/s
                RateSegment {
                    t_start_s: 20.0,
                    t_end_s: 30.0,
                    ramp_s: 5.0,
                    angle_rad: 1.5 * DEG,
                },
                // gravity-turn-like program through stage 1: one smoothstep-ramped pulse 25–220 s,
                // peak 0.95°/s at 122.5 s; angle tuned (open loop) for 193 km altitude, ~303 km
                // downrange and ~1 km/s climb at cutoff, so the coast reaches ~303 km at 395 s.
                // It ends 1.5° past the launch-frame horizontal, ~1° below the local one (lofted,
                // then flattened, as upper-stage-coast trajectories are)
                RateSegment {
                    t_start_s: 25.0,
                    t_end_s: 220.0,
                    ramp_s: 97.5,
                    angle_rad: 92.2 * DEG,
                },
                // coast: re-orient for the kick burn, 240–300 s (peak 0.32°/s); tuned with the
                // kick-motor mass for a 300 km perigee: ~6° below the local horizontal at ignition,
                // which cancels the residual ~270 m/s climb rate during the burn
                RateSegment {
                    t_start_s: 240.0,
                    t_end_s: 300.0,
                    ramp_s: 20.0,
                    angle_rad: 12.7 * DEG,
                },
                // kick burn: pitch on with the local horizontal (it turns ~3.5° over the burn)
                RateSegment {
                    t_start_s: 395.0,
                    t_end_s: 453.0,
                    ramp_s: 10.0,
                    angle_rad: 5.1 * DEG,
                },
            ],
        }
    }

    /// No thrust, no attitude motion: free flight (for tests of the integrator).
    pub fn coast() -> AscentProfile {
        AscentProfile {
            launch_azimuth_rad: 0.0,
            stage1: ThrustStage::OFF,
            kick: ThrustStage::OFF,
            t_stage1_separation_s: 0.0,
            t_satellite_separation_s: 0.0,
            roll: None,
            pitch: [RateSegment::NONE; N_PITCH_SEGMENTS],
        }
    }

    /// Thrust acceleration along the nose (m/s²) at `t` (s after liftoff).
    #[inline]
    pub fn thrust_accel_mps2(&self, t: f64) -> f64 {
        self.stage1.accel_mps2(t) + self.kick.accel_mps2(t)
    }

    /// The event timeline.
    pub fn events(&self) -> [FlightEvent; 5] {
        let e = |kind, t| FlightEvent {
            kind,
            t_since_liftoff_s: t,
        };
        [
            e(FlightEventKind::Stage1Cutoff, self.stage1.t_cutoff_s),
            e(
                FlightEventKind::Stage1Separation,
                self.t_stage1_separation_s,
            ),
            e(FlightEventKind::KickIgnition, self.kick.t_ignition_s),
            e(FlightEventKind::KickBurnout, self.kick.t_cutoff_s),
            e(
                FlightEventKind::SatelliteSeparation,
                self.t_satellite_separation_s,
            ),
        ]
    }

    /// Flight phase at `t` (s after liftoff).
    pub fn phase_at(&self, t: f64) -> FlightPhase {
        let at = |x: f64| t >= x - T_EPS_S;
        if at(self.t_satellite_separation_s) && self.t_satellite_separation_s > 0.0 {
            FlightPhase::Done
        } else if self.kick.accel0_mps2 > 0.0 && at(self.kick.t_cutoff_s) {
            FlightPhase::Coast2
        } else if self.kick.accel0_mps2 > 0.0 && at(self.kick.t_ignition_s) {
            FlightPhase::KickBurn
        } else if at(self.stage1.t_cutoff_s) {
            FlightPhase::Coast1
        } else if at(self.pitch[0].t_end_s) && self.pitch[0].angle_rad != 0.0 {
            FlightPhase::Stage1Burn
        } else if at(self.pitch[0].t_start_s) && self.pitch[0].angle_rad != 0.0 {
            FlightPhase::PitchOver
        } else if matches!(self.roll, Some(r) if at(r.t_start_s) && !at(r.t_end_s)) {
            FlightPhase::RollProgram
        } else {
            FlightPhase::VerticalRise
        }
    }
}

/// Program attitude angles and rates at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProgramState {
    /// Roll-program angle ψ (rad), relative to the liftoff attitude.
    pub yaw_rad: f64,
    /// Pitch angle θ (rad), relative to the liftoff attitude.
    pub pitch_rad: f64,
    /// `ω_eb^B` (rad/s).
    pub w_eb_b_radps: Vector3<f64>,
    /// Thrust acceleration along the nose (m/s²).
    pub thrust_mps2: f64,
}

/// `ω_eb^B = [−ψ̇ sin θ, θ̇, ψ̇ cos θ]` of the 3-2-1 program (roll 0).
#[inline(always)]
fn body_rate(yaw_rate: f64, pitch: f64, pitch_rate: f64) -> Vector3<f64> {
    if yaw_rate != 0.0 && pitch != 0.0 {
        let (sp, cp) = pitch.sin_cos();
        Vector3::new(-yaw_rate * sp, pitch_rate, yaw_rate * cp)
    } else {
        Vector3::new(0.0, pitch_rate, yaw_rate)
    }
}

/// Thrust along the nose (m/s²) and body rate `ω_eb^B` (rad/s) at one time.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Forcing {
    pub(crate) thrust: f64,
    pub(crate) w: Vector3<f64>,
}

/// The program with its constants precomputed (the per-substep form of an [`AscentProfile`]
/// whose roll angle is known: it depends on the liftoff attitude).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Compiled {
    roll: Seg,
    pitch: [Seg; N_PITCH_SEGMENTS],
    stage1: Thr,
    kick: Thr,
}

impl Compiled {
    /// `profile` with its roll program turning `roll_angle_rad`.
    pub(crate) fn new(profile: &AscentProfile, roll_angle_rad: f64) -> Compiled {
        let roll = match profile.roll {
            Some(r) => Seg::new(&RateSegment {
                t_start_s: r.t_start_s,
                t_end_s: r.t_end_s,
                ramp_s: r.ramp_s,
                angle_rad: roll_angle_rad,
            }),
            None => Seg::new(&RateSegment::NONE),
        };
        Compiled {
            roll,
            pitch: profile.pitch.map(|s| Seg::new(&s)),
            stage1: Thr::new(&profile.stage1),
            kick: Thr::new(&profile.kick),
        }
    }

    /// Program angles, body rate and thrust at `t` (s after liftoff).
    pub(crate) fn program(&self, t: f64) -> ProgramState {
        let p = self;
        let (yaw, yaw_rate) = p.roll.eval(t);
        let mut pitch = 0.0;
        let mut pitch_rate = 0.0;
        for s in &p.pitch {
            let (a, r) = s.eval(t);
            pitch += a;
            pitch_rate += r;
        }
        ProgramState {
            yaw_rad: yaw,
            pitch_rad: pitch,
            w_eb_b_radps: body_rate(yaw_rate, pitch, pitch_rate),
            thrust_mps2: p.stage1.accel(t) + p.kick.accel(t),
        }
    }

    /// The program's thrust and body rate at `t` (the per-substep part of
    /// [`Compiled::program`]).
    #[inline(always)]
    pub(crate) fn forcing(&self, t: f64) -> Forcing {
        let p = self;
        let yaw_rate = p.roll.rate(t);
        let mut pitch_rate = 0.0;
        for s in &p.pitch {
            pitch_rate += s.rate(t);
        }
        // the pitch angle matters only while the roll program turns
        let pitch = if yaw_rate != 0.0 {
            p.pitch.iter().map(|s| s.eval(t).0).sum()
        } else {
            0.0
        };
        Forcing {
            thrust: p.stage1.accel(t) + p.kick.accel(t),
            w: body_rate(yaw_rate, pitch, pitch_rate),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_segment_integrates_to_its_angle_and_is_continuous() {
        let s = RateSegment {
            t_start_s: 10.0,
            t_end_s: 30.0,
            ramp_s: 5.0,
            angle_rad: 0.7,
        };
        // numerical integral of the rate (Simpson, 1 ms) equals the closed-form angle
        let n = 40_000;
        let h = 40.0 / n as f64;
        let mut acc = 0.0;
        for i in 0..n {
            let t = 5.0 + i as f64 * h;
            acc += h / 6.0 * (s.eval(t).1 + 4.0 * s.eval(t + 0.5 * h).1 + s.eval(t + h).1);
            let (a_cf, _) = s.eval(t + h);
            assert!((acc - a_cf).abs() < 1e-12, "t {t}: {acc} vs {a_cf}");
        }
        assert!((s.eval(100.0).0 - 0.7).abs() < 1e-15);
    }

    #[test]
    fn fast_paths_agree_with_the_plain_formulas() {
        // rate-only path vs (angle, rate), with and without ramps
        for ramp in [0.0, 2.0, 10.0] {
            let seg = Seg::new(&RateSegment {
                t_start_s: 3.0,
                t_end_s: 23.0,
                ramp_s: ramp,
                angle_rad: -0.4,
            });
            for i in 0..3000 {
                let t = i as f64 * 0.01;
                assert!(
                    (seg.rate(t) - seg.eval(t).1).abs() < 1e-16,
                    "ramp {ramp} t {t}"
                );
            }
        }
        // throttle shortcut vs the smooth min of the rocket curve
        let p = AscentProfile::naro1(170.0 * DEG, 9.8);
        for st in [p.stage1, p.kick] {
            let thr = Thr::new(&st);
            for i in 0..60_000 {
                let t = i as f64 * 0.01;
                let plain = if t < st.t_ignition_s || t > st.t_cutoff_s {
                    0.0
                } else {
                    let tau = t - st.t_ignition_s;
                    let frac = (1.0 - tau * st.accel0_mps2 / st.exhaust_velocity_mps).max(1e-3);
                    let mut a = smooth_min(st.accel0_mps2 / frac, st.accel_max_mps2, st.blend_mps2);
                    if tau < st.buildup_s {
                        a = st.start_accel_mps2
                            + (a - st.start_accel_mps2) * ramp(tau / st.buildup_s);
                    }
                    if st.t_cutoff_s - t < st.tailoff_s {
                        a *= ramp((st.t_cutoff_s - t) / st.tailoff_s);
                    }
                    a
                };
                assert!(
                    (thr.accel(t) - plain).abs() <= 1e-13 * plain.abs().max(1.0),
                    "t {t}"
                );
            }
        }
    }

    #[test]
    fn smooth_min_is_c1() {
        let (m, d) = (5.0, 0.5);
        for x in [4.5, 5.5] {
            let e = 1e-7;
            let a = (smooth_min(x + e, m, d) - smooth_min(x - e, m, d)) / (2.0 * e);
            let expect = if x < m { 1.0 } else { 0.0 };
            assert!((a - expect).abs() < 1e-6);
        }
        assert!((smooth_min(5.5, m, d) - 5.0).abs() < 1e-15);
    }
}
