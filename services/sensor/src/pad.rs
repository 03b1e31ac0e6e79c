//! Pad truth: the vehicle standing on the pad at the survey point, on the rotating Earth,
//! with the wind-induced sway of ALGORITHMS.md (translation, or rigid rocking about the
//! pad base). The true attitude is B = N apart from the rocking angle.
//!
//! Gravity on the pad is the truth's field ([`crate::gravity`]), the same Earth the ascent
//! flies in: EGM2008's zonal field by default, whose gravity at the Naro pad is 8.0e-5 m/s²
//! (8.1 µg) weaker than the WGS-84 J2 model the alignment carries, and 6.4e-6 m/s² more to the
//! north (0.13″). A still pad cannot tell a vertical accelerometer bias from a gravity-model
//! error: the alignment's vertical channel balances `f_z + g_model − b̂_av`, so its estimate
//! settles on `b_av + (g_model − g_true)_D` (+8.1 µg here) — the effective bias that, handed to
//! the navigation, cancels the model's error at the pad (and only there). The tilt reference
//! levels on the true plumb line, 0.13″ north of the model's (pitch moves by that much). A
//! real pad would carry a surveyed gravity and deflection for both.

use crate::gravity::{Field, GravityModel};
use crate::truth::{TrueSample, TruthState};
use nalgebra::{Matrix3, Vector3};
use padnav_config::{Sway, SwayAxis, SwayKind};
use padnav_frames::earth::{c_n_e, geodetic_to_ecef, w_ie_n, Geodetic};
use padnav_frames::rot::exp_so3;
use padnav_frames::units::DEG;
use std::f64::consts::TAU;

/// 4-point Gauss–Legendre nodes on [0, 1] and weights (exact for degree-7 polynomials).
const GL4_NODES: [f64; 4] = [
    0.069_431_844_202_973_7,
    0.330_009_478_207_571_9,
    0.669_990_521_792_428_1,
    0.930_568_155_797_026_3,
];
const GL4_WEIGHTS: [f64; 4] = [
    0.173_927_422_568_727,
    0.326_072_577_431_273,
    0.326_072_577_431_273,
    0.173_927_422_568_727,
];

/// Instantaneous pad kinematics in N (relative to the nominal IMU point).
#[derive(Debug, Clone, Copy)]
struct PadKinematics {
    /// IMU displacement from the survey point (m, N).
    p_n: Vector3<f64>,
    v_n: Vector3<f64>,
    a_n: Vector3<f64>,
    /// `C_B^N`.
    c_b_n: Matrix3<f64>,
    /// Body rate relative to N, in B (rad/s).
    w_nb_b: Vector3<f64>,
}

/// Truth generator for the pad phase.
#[derive(Debug, Clone)]
pub struct PadTruth {
    site: Geodetic,
    r0_e: Vector3<f64>,
    c_n_e: Matrix3<f64>,
    /// Gravity (gravitation + centrifugal) at the pad in N (m/s²).
    g_n: Vector3<f64>,
    w_ie_n: Vector3<f64>,
    sway: Sway,
    omega: f64,
    phase: f64,
    /// Horizontal direction of the displacement in N.
    dir_n: Vector3<f64>,
    /// Rocking axis in N (rotation that moves the IMU along `dir_n`).
    rock_axis_n: Vector3<f64>,
    dt_s: f64,
    k: u64,
}

impl PadTruth {
    /// The pad at `site` in the `gravity` field.
    pub fn new(site: Geodetic, sway: &Sway, gravity: GravityModel, dt_s: f64) -> Self {
        let r0_e = geodetic_to_ecef(&site);
        let c_n_e = c_n_e(site.lat_rad, site.lon_rad);
        let (dir_n, rock_axis_n) = match sway.axis {
            // displacement north ⇒ rotation about east by −d/H (nose tips north)
            SwayAxis::North => (Vector3::x(), -Vector3::y()),
            // displacement east ⇒ rotation about north by +d/H
            SwayAxis::East => (Vector3::y(), Vector3::x()),
        };
        PadTruth {
            site,
            r0_e,
            c_n_e,
            g_n: c_n_e.transpose() * Field::new(gravity).gravity_e(&r0_e),
            w_ie_n: w_ie_n(site.lat_rad),
            sway: sway.clone(),
            omega: TAU * sway.frequency_hz,
            phase: sway.phase_deg * DEG,
            dir_n,
            rock_axis_n,
            dt_s,
            k: 0,
        }
    }

    /// The pad survey point.
    pub fn site(&self) -> &Geodetic {
        &self.site
    }

    /// The truth's gravity at the pad in N (m/s²).
    pub fn gravity_n(&self) -> &Vector3<f64> {
        &self.g_n
    }

    fn kinematics(&self, t: f64) -> PadKinematics {
        let a = self.sway.amplitude_m;
        let (s, c) = (self.omega * t + self.phase).sin_cos();
        match self.sway.kind {
            SwayKind::None => PadKinematics {
                p_n: Vector3::zeros(),
                v_n: Vector3::zeros(),
                a_n: Vector3::zeros(),
                c_b_n: Matrix3::identity(),
                w_nb_b: Vector3::zeros(),
            },
            SwayKind::Translation => PadKinematics {
                p_n: self.dir_n * (a * s),
                v_n: self.dir_n * (a * self.omega * c),
                a_n: self.dir_n * (-a * self.omega * self.omega * s),
                c_b_n: Matrix3::identity(),
                w_nb_b: Vector3::zeros(),
            },
            SwayKind::Rocking => {
                // Rigid rotation by β(t) = (A/H) sin(ωt+φ) about a horizontal axis through the
                // pad base; the IMU sits at height H on the body's −z axis.
                let h = self.sway.pivot_height_m;
                let beta = a / h * s;
                let beta_dot = a / h * self.omega * c;
                let beta_ddot = -a / h * self.omega * self.omega * s;
                let axis = self.rock_axis_n;
                let c_b_n = exp_so3(&(axis * beta));
                let lever_n = c_b_n * Vector3::new(0.0, 0.0, -h);
                let w = axis * beta_dot;
                let wd = axis * beta_ddot;
                PadKinematics {
                    p_n: lever_n - Vector3::new(0.0, 0.0, -h),
                    v_n: w.cross(&lever_n),
                    a_n: wd.cross(&lever_n) + w.cross(&w.cross(&lever_n)),
                    c_b_n,
                    // the axis is fixed, so its body components equal its N components
                    w_nb_b: axis * beta_dot,
                }
            }
        }
    }

    /// Body rate `ω_ib^B` and specific force `f^B` at time t.
    fn rates(&self, t: f64) -> (Vector3<f64>, Vector3<f64>, PadKinematics) {
        let k = self.kinematics(t);
        let c_n_b = k.c_b_n.transpose();
        let w_ib_b = k.w_nb_b + c_n_b * self.w_ie_n;
        // f = a_rel + 2 ω_ie × v_rel − g (g includes the centrifugal term)
        let f_n = k.a_n + 2.0 * self.w_ie_n.cross(&k.v_n) - self.g_n;
        (w_ib_b, c_n_b * f_n, k)
    }

    /// Truth at time `t`.
    pub fn truth_at(&self, t: f64) -> TruthState {
        let (_, f_b, k) = self.rates(t);
        TruthState {
            t_s: t,
            r_e_m: self.r0_e + self.c_n_e * k.p_n,
            v_e_mps: self.c_n_e * k.v_n,
            a_e_mps2: self.c_n_e * k.a_n,
            c_b_e: self.c_n_e * k.c_b_n,
            f_b_mps2: f_b,
        }
    }

    /// Advance one interval `(t_{k-1}, t_k]` and return the true increments and the truth at `t_k`.
    pub fn step(&mut self) -> TrueSample {
        let t0 = self.k as f64 * self.dt_s;
        self.k += 1;
        let t1 = self.k as f64 * self.dt_s;
        let mut dth = Vector3::zeros();
        let mut dv = Vector3::zeros();
        for (x, w) in GL4_NODES.iter().zip(GL4_WEIGHTS) {
            let (wb, fb, _) = self.rates(t0 + x * self.dt_s);
            dth += wb * (w * self.dt_s);
            dv += fb * (w * self.dt_s);
        }
        TrueSample {
            dtheta_b_rad: dth,
            dv_b_mps: dv,
            truth: self.truth_at(t1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use padnav_config::Scenario;
    use padnav_frames::earth::gravity_n;

    fn site() -> Geodetic {
        let s = Scenario::default().site;
        Geodetic {
            lat_rad: s.lat_deg * DEG,
            lon_rad: s.lon_deg * DEG,
            h_m: s.height_m,
        }
    }

    /// The pad at [`site`] swaying as `kind` with the default sway's amplitude and
    /// frequency, at 100 Hz; and that sway.
    fn swaying(kind: SwayKind, gravity: GravityModel) -> (PadTruth, Sway) {
        let sway = Sway {
            kind,
            ..Default::default()
        };
        (PadTruth::new(site(), &sway, gravity, 0.01), sway)
    }

    #[test]
    fn still_pad_senses_earth_rate_and_minus_gravity() {
        let (mut p, _) = swaying(SwayKind::None, GravityModel::J2);
        let s = p.step();
        let w = w_ie_n(site().lat_rad) * 0.01;
        assert!((s.dtheta_b_rad - w).norm() < 1e-18);
        assert!((s.dv_b_mps + gravity_n(&site()) * 0.01).norm() < 1e-15);
    }

    #[test]
    fn translation_sway_increments_integrate_to_the_velocity_change() {
        let (mut p, sway) = swaying(SwayKind::Translation, GravityModel::Egm2008Zonal);
        let g = *p.gravity_n();
        let w_ie = w_ie_n(site().lat_rad);
        let mut sum_dv = Vector3::zeros();
        for _ in 0..137 {
            sum_dv += p.step().dv_b_mps;
        }
        let t = 1.37;
        let v = p.c_n_e.transpose() * p.truth_at(t).v_e_mps;
        // ∫2ω×v dt = 2ω×(p(t) − p(0)) exactly, ω constant
        let disp = p.c_n_e.transpose() * (p.truth_at(t).r_e_m - p.truth_at(0.0).r_e_m);
        let coriolis = 2.0 * w_ie.cross(&disp);
        let v0 = Vector3::new(sway.amplitude_m * TAU * sway.frequency_hz, 0.0, 0.0);
        // ∫f = Δv_rel − g t + ∫2ω×v
        let err = sum_dv - (v - v0 - g * t) - coriolis;
        assert!(err.norm() < 1e-9, "{err:?}");
        // 1 Hz, 1 cm: acceleration amplitude A(2πf)² ≈ 0.39 m/s² (ALGORITHMS.md)
        let amp = sway.amplitude_m * (TAU * sway.frequency_hz).powi(2);
        assert!((amp - 0.3948).abs() < 1e-3);
    }

    #[test]
    fn rocking_attitude_follows_the_displacement() {
        let sway = Sway {
            kind: SwayKind::Rocking,
            axis: SwayAxis::East,
            ..Default::default()
        };
        let p = PadTruth::new(site(), &sway, GravityModel::Egm2008Zonal, 0.01);
        let t = 0.25; // sin(2π·0.25) = 1: maximum displacement east
        let k = p.kinematics(t);
        assert!((k.p_n.y - sway.amplitude_m).abs() < 1e-6);
        // the nose (−z_B) leans east by A/H
        let nose_n = k.c_b_n * Vector3::new(0.0, 0.0, -1.0);
        assert!((nose_n.y - sway.amplitude_m / sway.pivot_height_m).abs() < 1e-9);
    }
}
