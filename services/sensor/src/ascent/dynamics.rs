//! The ascent's dynamics: the RK4 propagation of the translational state in ECEF, the
//! attitude quaternion and the two IMU-increment accumulators, forced by the program of
//! [`super::profile`] (see the parent module for the equations of motion).

use super::profile::{AscentProfile, Compiled, FlightEvent, FlightPhase, Forcing, ProgramState};
use crate::gravity::{Field, GravityModel};
use crate::truth::{TrueSample, TruthState};
use nalgebra::{Matrix3, Vector3};
use padnav_config::Flight;
use padnav_frames::earth::{c_n_e, Geodetic, W_IE_RADPS};
use padnav_frames::rot::wrap_pi;
use padnav_frames::units::DEG;

/// RK4 state: translational, attitude and the two increment accumulators.
#[derive(Debug, Clone, Copy)]
struct State {
    r: Vector3<f64>,
    v: Vector3<f64>,
    /// `q_B^E` = (w, x, y, z), Hamilton, `C_B^E v = q v q*`.
    q: [f64; 4],
    /// `∫ ω_ib^B dt` since the last IMU sample.
    th: Vector3<f64>,
    /// `∫ f^B dt` since the last IMU sample.
    u: Vector3<f64>,
}

impl State {
    #[inline]
    fn add(&self, d: &State, h: f64) -> State {
        State {
            r: self.r + d.r * h,
            v: self.v + d.v * h,
            q: [
                self.q[0] + d.q[0] * h,
                self.q[1] + d.q[1] * h,
                self.q[2] + d.q[2] * h,
                self.q[3] + d.q[3] * h,
            ],
            // the increments do not feed the derivative: stage values are not needed
            th: self.th,
            u: self.u,
        }
    }
}

/// `C(q)` for a unit quaternion (w, x, y, z).
#[inline]
fn dcm_from_quat(q: &[f64; 4]) -> Matrix3<f64> {
    let [w, x, y, z] = *q;
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Unit quaternion of a rotation matrix (Shepperd's method: largest-pivot branch).
fn quat_from_dcm(c: &Matrix3<f64>) -> [f64; 4] {
    let tr = c[(0, 0)] + c[(1, 1)] + c[(2, 2)];
    let q = if tr > c[(0, 0)].max(c[(1, 1)]).max(c[(2, 2)]) {
        let w = 0.5 * (1.0 + tr).sqrt();
        let k = 0.25 / w;
        [
            w,
            (c[(2, 1)] - c[(1, 2)]) * k,
            (c[(0, 2)] - c[(2, 0)]) * k,
            (c[(1, 0)] - c[(0, 1)]) * k,
        ]
    } else if c[(0, 0)] >= c[(1, 1)] && c[(0, 0)] >= c[(2, 2)] {
        let x = 0.5 * (1.0 + 2.0 * c[(0, 0)] - tr).sqrt();
        let k = 0.25 / x;
        [
            (c[(2, 1)] - c[(1, 2)]) * k,
            x,
            (c[(0, 1)] + c[(1, 0)]) * k,
            (c[(0, 2)] + c[(2, 0)]) * k,
        ]
    } else if c[(1, 1)] >= c[(2, 2)] {
        let y = 0.5 * (1.0 + 2.0 * c[(1, 1)] - tr).sqrt();
        let k = 0.25 / y;
        [
            (c[(0, 2)] - c[(2, 0)]) * k,
            (c[(0, 1)] + c[(1, 0)]) * k,
            y,
            (c[(1, 2)] + c[(2, 1)]) * k,
        ]
    } else {
        let z = 0.5 * (1.0 + 2.0 * c[(2, 2)] - tr).sqrt();
        let k = 0.25 / z;
        [
            (c[(1, 0)] - c[(0, 1)]) * k,
            (c[(0, 2)] + c[(2, 0)]) * k,
            (c[(1, 2)] + c[(2, 1)]) * k,
            z,
        ]
    };
    normalized(q)
}

#[inline]
fn normalized(q: [f64; 4]) -> [f64; 4] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n > 0.0 && n.is_finite() {
        let k = 1.0 / n;
        [q[0] * k, q[1] * k, q[2] * k, q[3] * k]
    } else {
        [1.0, 0.0, 0.0, 0.0]
    }
}

/// The truth ascent generator.
#[derive(Debug, Clone)]
pub struct Ascent {
    profile: AscentProfile,
    /// The profile in its per-substep form.
    prog: Compiled,
    /// The truth's gravity field.
    gravity: Field,
    events: [FlightEvent; 5],
    /// Roll angle to turn (rad): target yaw minus the liftoff yaw in the launch-site N.
    roll_angle_rad: f64,
    /// Quaternion of the liftoff attitude `C_B^E(0)` (the program is relative to it).
    q0: [f64; 4],
    /// Truth substeps per IMU interval.
    n_sub: u32,
    /// Truth substep (s).
    h_s: f64,
    dt_imu_s: f64,
    /// Mission time of liftoff (s since power-on).
    t0_s: f64,
    /// IMU samples since liftoff.
    k: u64,
    /// Substeps since liftoff.
    n: u64,
    x: State,
    truth: TruthState,
}

impl Ascent {
    /// Naro-1-like ascent ([`AscentProfile::naro1`] at `flight.launch_azimuth_deg`) from the pad
    /// truth at the liftoff sample, truth integrated at `flight.truth_rate_hz` in the `gravity`
    /// field (the pad's: the thrust at release equals the weight in the same field).
    pub fn new(
        flight: &Flight,
        gravity: GravityModel,
        site: &Geodetic,
        dt_imu_s: f64,
        liftoff: &TruthState,
    ) -> Ascent {
        let release = Field::new(gravity).gravity_e(&liftoff.r_e_m).norm();
        let profile = AscentProfile::naro1(flight.launch_azimuth_deg * DEG, release);
        Ascent::with_profile(
            profile,
            gravity,
            site,
            dt_imu_s,
            flight.truth_rate_hz,
            liftoff,
        )
    }

    /// Any profile and gravity model. `truth_rate_hz` is rounded to a whole multiple of the IMU
    /// rate (at least one substep per interval); the configuration already enforces this.
    /// The roll program's angle is the profile's target yaw minus the yaw of `liftoff.c_b_e` in
    /// the NED frame at `site`.
    pub fn with_profile(
        profile: AscentProfile,
        gravity: GravityModel,
        site: &Geodetic,
        dt_imu_s: f64,
        truth_rate_hz: f64,
        liftoff: &TruthState,
    ) -> Ascent {
        let ratio = (truth_rate_hz * dt_imu_s).round();
        let n_sub = if ratio.is_finite() && ratio >= 1.0 {
            ratio.min(1.0e6) as u32
        } else {
            1
        };
        let c_b_n0 = c_n_e(site.lat_rad, site.lon_rad).transpose() * liftoff.c_b_e;
        let yaw0 = c_b_n0[(1, 0)].atan2(c_b_n0[(0, 0)]);
        let roll_angle_rad = match profile.roll {
            Some(r) => wrap_pi(r.target_yaw_rad - yaw0),
            None => 0.0,
        };
        let q0 = quat_from_dcm(&liftoff.c_b_e);
        let events = profile.events();
        let prog = Compiled::new(&profile, roll_angle_rad);
        let mut a = Ascent {
            profile,
            prog,
            gravity: Field::new(gravity),
            events,
            roll_angle_rad,
            q0,
            n_sub,
            h_s: dt_imu_s / n_sub as f64,
            dt_imu_s,
            t0_s: liftoff.t_s,
            k: 0,
            n: 0,
            x: State {
                r: liftoff.r_e_m,
                v: liftoff.v_e_mps,
                q: q0,
                th: Vector3::zeros(),
                u: Vector3::zeros(),
            },
            truth: *liftoff,
        };
        a.truth = a.truth_now();
        a
    }

    /// The truth's gravity field.
    pub fn gravity(&self) -> &Field {
        &self.gravity
    }
    /// The profile in use.
    pub fn profile(&self) -> &AscentProfile {
        &self.profile
    }
    /// The event timeline (fixed by the open-loop profile; known from liftoff).
    pub fn events(&self) -> &[FlightEvent] {
        &self.events
    }
    /// Phase at the current time.
    pub fn phase(&self) -> FlightPhase {
        self.profile.phase_at(self.t_since_liftoff_s())
    }
    /// Time since liftoff of the current state (s).
    pub fn t_since_liftoff_s(&self) -> f64 {
        self.n as f64 * self.h_s
    }
    /// Truth at the current time.
    pub fn truth(&self) -> &TruthState {
        &self.truth
    }
    /// Truth substeps per IMU interval.
    pub fn substeps_per_sample(&self) -> u32 {
        self.n_sub
    }
    /// Roll angle the roll program turns (rad).
    pub fn roll_angle_rad(&self) -> f64 {
        self.roll_angle_rad
    }
    /// Quaternion `q_B^E` of the liftoff attitude (w, x, y, z).
    pub fn liftoff_quaternion(&self) -> [f64; 4] {
        self.q0
    }

    /// Program angles, body rate and thrust at `t` (s after liftoff).
    pub fn program(&self, t: f64) -> ProgramState {
        self.prog.program(t)
    }

    /// The program's thrust and body rate at `t` (the per-substep part of [`Ascent::program`]).
    #[inline(always)]
    fn forcing(&self, t: f64) -> Forcing {
        self.prog.forcing(t)
    }

    /// Closed-form program attitude `C_B^E(0) R_z(ψ(t)) R_y(θ(t))` (what the integrated
    /// quaternion must follow).
    pub fn program_c_b_e(&self, t: f64) -> Matrix3<f64> {
        let p = self.program(t);
        let (sy, cy) = p.yaw_rad.sin_cos();
        let (sp, cp) = p.pitch_rad.sin_cos();
        let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
        let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
        dcm_from_quat(&self.q0) * rz * ry
    }

    /// State derivative for a given thrust and body rate.
    #[inline(always)]
    fn deriv(&self, x: &State, thrust: f64, w: &Vector3<f64>) -> State {
        let [qw, qx, qy, qz] = x.q;
        // nose (−z_B) in E: −third column of C_B^E
        let nose = Vector3::new(
            -2.0 * (qx * qz + qw * qy),
            -2.0 * (qy * qz - qw * qx),
            -(1.0 - 2.0 * (qx * qx + qy * qy)),
        );
        // C_E^B e_z: third row of C_B^E
        let ez_b = Vector3::new(
            2.0 * (qx * qz - qw * qy),
            2.0 * (qy * qz + qw * qx),
            1.0 - 2.0 * (qx * qx + qy * qy),
        );
        let cor = Vector3::new(2.0 * W_IE_RADPS * x.v.y, -2.0 * W_IE_RADPS * x.v.x, 0.0);
        State {
            r: x.v,
            v: nose * thrust + self.gravity.gravity_e(&x.r) + cor,
            q: [
                -0.5 * (qx * w.x + qy * w.y + qz * w.z),
                0.5 * (qw * w.x + qy * w.z - qz * w.y),
                0.5 * (qw * w.y + qz * w.x - qx * w.z),
                0.5 * (qw * w.z + qx * w.y - qy * w.x),
            ],
            th: w + ez_b * W_IE_RADPS,
            u: Vector3::new(0.0, 0.0, -thrust),
        }
    }

    /// The truth of the current state.
    fn truth_now(&self) -> TruthState {
        let t = self.t_since_liftoff_s();
        let p = self.program(t);
        let c = dcm_from_quat(&self.x.q);
        let d = self.deriv(&self.x, p.thrust_mps2, &p.w_eb_b_radps);
        TruthState {
            t_s: self.t0_s + self.k as f64 * self.dt_imu_s,
            r_e_m: self.x.r,
            v_e_mps: self.x.v,
            a_e_mps2: d.v,
            c_b_e: c,
            f_b_mps2: Vector3::new(0.0, 0.0, -p.thrust_mps2),
        }
    }

    /// Advance exactly one IMU interval `(t_{k-1}, t_k]`: the true increments over it and the
    /// truth at its end.
    pub fn step(&mut self) -> TrueSample {
        self.x.th = Vector3::zeros();
        self.x.u = Vector3::zeros();
        let h = self.h_s;
        let mut pa = self.forcing(self.n as f64 * h);
        for _ in 0..self.n_sub {
            let pm = self.forcing((self.n as f64 + 0.5) * h);
            let pb = self.forcing((self.n + 1) as f64 * h);
            let x = &self.x;
            let k1 = self.deriv(x, pa.thrust, &pa.w);
            let k2 = self.deriv(&x.add(&k1, 0.5 * h), pm.thrust, &pm.w);
            let k3 = self.deriv(&x.add(&k2, 0.5 * h), pm.thrust, &pm.w);
            let k4 = self.deriv(&x.add(&k3, h), pb.thrust, &pb.w);
            let h6 = h / 6.0;
            let mut y = State {
                r: x.r + (k1.r + (k2.r + k3.r) * 2.0 + k4.r) * h6,
                v: x.v + (k1.v + (k2.v + k3.v) * 2.0 + k4.v) * h6,
                q: [0.0; 4],
                th: x.th + (k1.th + (k2.th + k3.th) * 2.0 + k4.th) * h6,
                u: x.u + (k1.u + (k2.u + k3.u) * 2.0 + k4.u) * h6,
            };
            for i in 0..4 {
                y.q[i] = x.q[i] + (k1.q[i] + 2.0 * (k2.q[i] + k3.q[i]) + k4.q[i]) * h6;
            }
            self.x = y;
            self.n += 1;
            pa = pb;
        }
        // RK4 keeps |q| to O((ωh)^6) per substep plus roundoff, so once per sample suffices
        self.x.q = normalized(self.x.q);
        self.k += 1;
        self.truth = self.truth_now();
        TrueSample {
            dtheta_b_rad: self.x.th,
            dv_b_mps: self.x.u,
            truth: self.truth,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_dcm_roundtrip() {
        use padnav_frames::rot::dcm_from_euler321;
        for (r, p, y) in [
            (0.1, 0.2, 0.3),
            (3.0, -1.2, -2.9),
            (0.0, 1.5, 3.1),
            (-3.1, 0.0, 0.0),
        ] {
            let c = dcm_from_euler321(r, p, y);
            let back = dcm_from_quat(&quat_from_dcm(&c));
            assert!((back - c).norm() < 1e-15 * 10.0);
        }
    }
}
