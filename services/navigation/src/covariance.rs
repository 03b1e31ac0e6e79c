//! The navigation's error covariance: how good the navigated state is, grown from the
//! alignment handoff's covariance and the IMU datasheet.
//!
//! ## The error state (ECEF, 15 states)
//!
//! Errors are estimated − true, as the handoff's: `x = [δr^E, δv^E, ε^E, δb_g^B, δb_a^B]`,
//! with `Ĉ_B^E = (I + [ε×]) C_B^E` and `δb = b̂ − b` (the navigation subtracts `b̂` from the
//! increments, so the compensated rate is `ω − δb_g` and the specific force `f − δb_a`).
//! The first-order error dynamics of the Earth-fixed mechanization
//! ([`crate::mechanization`]; Titterton & Weston, 2nd ed., §12.2, Groves, *Principles of
//! GNSS, Inertial and Multisensor Integrated Navigation*, 2nd ed., §14.2.3, in this sign
//! convention) are
//!
//! ```text
//! δṙ = δv
//! δv̇ = G δr − 2 [ω_ie×] δv − [f^E×] ε − Ĉ δb_a
//! ε̇  = −[ω_ie×] ε − Ĉ δb_g
//! δḃ_g = 0,  δḃ_a = 0                     (turn-on biases: random constants)
//! ```
//!
//! with `f^E` the specific force in E and `G = ∂g/∂r` the gradient of gravity plus the
//! centrifugal term: `(μ/|r|³)(3 uuᵀ − I) + ω_ie² (I − e_z e_zᵀ)` (the J2 part of the
//! gradient is 1e-3 of the point mass's and left out). White noises: the gyro's angle random
//! walk on `ε` and the accelerometer's velocity random walk on `δv`, from the datasheet;
//! isotropic when the datasheet gives one density for the triad, as it does.
//!
//! ## Initial covariance (the handoff)
//!
//! The handoff carries the covariance of `[ε^N, δb_g^B, δb_a^B]` (alignment's
//! `covariance` module); `ε^E = C_N^E ε^N`. Position and velocity start on the surveyed pad
//! at rest with no error of their own: the survey is the site's truth, and the pad sway
//! (cm, mm/s) is three orders below what the biases build up by separation. The
//! correlation the handoff gives between the tilt and the horizontal accelerometer bias
//! errors is what keeps `δv` from growing on the pad: their specific-force errors cancel
//! there and stop cancelling as the vehicle pitches over.
//!
//! ## Propagation (allocation-free, at a tenth of the IMU rate)
//!
//! The step accumulates the specific-force increment in E over [`PROPAGATION_INTERVALS`]
//! nominal intervals (0.1 s at 100 Hz); every 0.1 s, `P ← Φ P Φᵀ + Q` with
//! `Φ = I + F Δt + (F Δt)²/2` at the interval's mean specific force, the latest attitude
//! and position, and `Q = Φ_q diag(0, q_v, q_ε, 0, 0) Φ_qᵀ Δt` (the trapezoidal
//! `½(Φ Q_c Φᵀ + Q_c) Δt`). `F Δt` is 0.1 s against the fastest error mode here, the Schuler
//! period of 84 min and the Earth rate: the second-order transition's truncation,
//! `(F Δt)³/6`, is below 1e-9 of the state. The vehicle turns the specific force slowly
//! (a few degrees a second in the pitch program): taking its 0.1 s mean is exact for the
//! `ε × f` term to the product of rate and interval squared (1e-5). Fixed-size matrices;
//! the cost is in the navigation bench.

use nalgebra::{Matrix3, SMatrix, Vector3};
use padnav_frames::earth::{GM_M3PS2, W_IE_RADPS};
use padnav_frames::rot::skew;

/// The navigation error state's covariance: `[δr^E, δv^E, ε^E, δb_g^B, δb_a^B]`.
pub type Mat15 = SMatrix<f64, 15, 15>;

/// Nominal IMU intervals between covariance propagations: 10 (0.1 s at 100 Hz; see the
/// module docs for why the error dynamics allow it).
pub const PROPAGATION_INTERVALS: u64 = 10;

/// The 1σ figures published on `nav/state`, in the local NED of the navigated position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavSigmas {
    pub pos_ned_m: Vector3<f64>,
    pub vel_ned_mps: Vector3<f64>,
    pub att_ned_rad: Vector3<f64>,
}

impl NavSigmas {
    /// Not known (no handoff yet, a handoff that carried no covariance, or a resumed
    /// navigation whose checkpoint carried none): infinite, no claim at all.
    pub const UNKNOWN: NavSigmas = NavSigmas {
        pos_ned_m: Vector3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY),
        vel_ned_mps: Vector3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY),
        att_ned_rad: Vector3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY),
    };
}

/// The datasheet's white noises as the covariance needs them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseDensities {
    /// Angle random walk (rad/√s).
    pub arw_rad_per_rts: f64,
    /// Velocity random walk (m/s/√s).
    pub vrw_mps_per_rts: f64,
}

/// The covariance and what its next propagation accumulates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavCovariance {
    p: Mat15,
    noise: NoiseDensities,
    /// Specific-force increment in E and time since the last propagation.
    acc_dv_e_mps: Vector3<f64>,
    acc_t_s: f64,
    acc_intervals: u64,
}

/// A row-major handoff block as a matrix.
fn m3(b: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| b[i][j])
}

impl NavCovariance {
    /// From the handoff's blocks (row-major, `[ε^N, δb_g^B, δb_a^B]`) and `C_N^E` of the pad.
    pub fn from_handoff(
        h: &padnav_messages::AlignHandoff,
        c_n_e: &Matrix3<f64>,
        noise: NoiseDensities,
    ) -> NavCovariance {
        let mut p9 = SMatrix::<f64, 9, 9>::zeros();
        let blocks = [
            (0, 0, m3(&h.p_att_rad2)),
            (0, 3, m3(&h.p_att_bg_rad2ps)),
            (3, 3, m3(&h.p_bg_rad2ps2)),
            (0, 6, m3(&h.p_att_ba_radmps2)),
            (3, 6, m3(&h.p_bg_ba_radmps3)),
            (6, 6, m3(&h.p_ba_m2ps4)),
        ];
        for (i, j, b) in blocks {
            p9.fixed_view_mut::<3, 3>(i, j).copy_from(&b);
            if i != j {
                p9.fixed_view_mut::<3, 3>(j, i).copy_from(&b.transpose());
            }
        }
        // ε^E = C_N^E ε^N, the biases stay in B
        let mut t = SMatrix::<f64, 9, 9>::identity();
        t.fixed_view_mut::<3, 3>(0, 0).copy_from(c_n_e);
        let p9 = t * p9 * t.transpose();
        let mut p = Mat15::zeros();
        p.fixed_view_mut::<9, 9>(6, 6).copy_from(&p9);
        NavCovariance::from_matrix(&p, noise)
    }

    /// From a whole covariance (a checkpoint, tests).
    pub fn from_matrix(p: &Mat15, noise: NoiseDensities) -> NavCovariance {
        NavCovariance {
            p: (p + p.transpose()) * 0.5,
            noise,
            acc_dv_e_mps: Vector3::zeros(),
            acc_t_s: 0.0,
            acc_intervals: 0,
        }
    }

    pub fn matrix(&self) -> &Mat15 {
        &self.p
    }

    pub fn noise(&self) -> NoiseDensities {
        self.noise
    }

    /// One navigation step of `t_s` seconds (`intervals` nominal ones) whose
    /// specific-force increment in E was `dv_e_mps`, ending at `r_e_m` with `c_b_e`: the
    /// increment is accumulated, and every [`PROPAGATION_INTERVALS`] the covariance is
    /// propagated. Returns whether it was (the published σ's change then).
    #[inline]
    pub fn step(
        &mut self,
        dv_e_mps: &Vector3<f64>,
        t_s: f64,
        intervals: u64,
        r_e_m: &Vector3<f64>,
        c_b_e: &Matrix3<f64>,
    ) -> bool {
        self.acc_dv_e_mps += dv_e_mps;
        self.acc_t_s += t_s;
        self.acc_intervals += intervals;
        if self.acc_intervals < PROPAGATION_INTERVALS {
            return false;
        }
        let dt = self.acc_t_s;
        let f_e = self.acc_dv_e_mps / dt;
        self.propagate(&f_e, dt, r_e_m, c_b_e);
        self.acc_dv_e_mps = Vector3::zeros();
        self.acc_t_s = 0.0;
        self.acc_intervals = 0;
        true
    }

    /// `P ← Φ P Φᵀ + Q` over `dt` at the specific force `f_e` (module docs). The biases
    /// are constants, so the bottom six rows of `F` are zero and those of `Φ` are `[0 I]`:
    /// only the top nine rows of `Φ` are formed and multiplied (4,500 multiply-adds where
    /// the dense products take 17,000), and the white noises enter the top-left 9 × 9 only.
    pub fn propagate(
        &mut self,
        f_e: &Vector3<f64>,
        dt: f64,
        r_e_m: &Vector3<f64>,
        c_b_e: &Matrix3<f64>,
    ) {
        let fd = error_dynamics(f_e, r_e_m, c_b_e) * dt;
        let f9: SMatrix<f64, 9, 15> = fd.fixed_rows::<9>(0).into_owned();
        // (F Δt)² has the same zero rows: its top rows are F₉,₉ F₉
        let mut phi9 = f9 + f9.fixed_columns::<9>(0) * f9 * 0.5;
        for i in 0..9 {
            phi9[(i, i)] += 1.0;
        }
        let x = phi9 * self.p; // top rows of Φ P
        let tl = x * phi9.transpose(); // 9 × 9
        let mut p = self.p;
        p.fixed_view_mut::<9, 9>(0, 0).copy_from(&tl);
        let tr: SMatrix<f64, 9, 6> = x.fixed_columns::<6>(9).into_owned();
        p.fixed_view_mut::<9, 6>(0, 9).copy_from(&tr);
        p.fixed_view_mut::<6, 9>(9, 0).copy_from(&tr.transpose());
        let (qv, qe) = (
            self.noise.vrw_mps_per_rts.powi(2) * dt,
            self.noise.arw_rad_per_rts.powi(2) * dt,
        );
        if qv > 0.0 || qe > 0.0 {
            // ½ (Φ Q_c Φᵀ + Q_c), Q_c = diag(0, q_v I, q_ε I, 0, 0)
            let q = |k: usize| if k < 6 { qv } else { qe };
            for i in 0..9 {
                for j in 0..9 {
                    let mut v = 0.0;
                    for k in 3..9 {
                        v += phi9[(i, k)] * q(k) * phi9[(j, k)];
                    }
                    p[(i, j)] += 0.5 * v;
                }
                if i >= 3 {
                    p[(i, i)] += 0.5 * q(i);
                }
            }
        }
        self.p = (p + p.transpose()) * 0.5;
    }

    /// The 1σ of position, velocity and attitude in the NED of `c_e_n` (`C_E^N`).
    pub fn sigmas(&self, c_e_n: &Matrix3<f64>) -> NavSigmas {
        let block = |i: usize| {
            let b = self.p.fixed_view::<3, 3>(i, i);
            let n = c_e_n * b * c_e_n.transpose();
            Vector3::new(n[(0, 0)], n[(1, 1)], n[(2, 2)]).map(|v| v.max(0.0).sqrt())
        };
        NavSigmas {
            pos_ned_m: block(0),
            vel_ned_mps: block(3),
            att_ned_rad: block(6),
        }
    }

    /// What is accumulated since the last propagation (checkpoints).
    pub fn pending(&self) -> (Vector3<f64>, f64, u64) {
        (self.acc_dv_e_mps, self.acc_t_s, self.acc_intervals)
    }

    /// Restore the accumulation (checkpoints).
    pub fn set_pending(&mut self, dv_e_mps: Vector3<f64>, t_s: f64, intervals: u64) {
        self.acc_dv_e_mps = dv_e_mps;
        self.acc_t_s = t_s;
        self.acc_intervals = intervals;
    }
}

/// The continuous error-dynamics matrix `F` (module docs) at the specific force `f_e`, the
/// position `r_e_m` and the attitude `c_b_e`.
pub fn error_dynamics(f_e: &Vector3<f64>, r_e_m: &Vector3<f64>, c_b_e: &Matrix3<f64>) -> Mat15 {
    let w = Vector3::new(0.0, 0.0, W_IE_RADPS);
    let w_x = skew(&w);
    let r = r_e_m.norm();
    let u = r_e_m / r;
    let ez = Vector3::z();
    let g = (3.0 * u * u.transpose() - Matrix3::identity()) * (GM_M3PS2 / (r * r * r))
        + (Matrix3::identity() - ez * ez.transpose()) * (W_IE_RADPS * W_IE_RADPS);
    let mut f = Mat15::zeros();
    f.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&Matrix3::identity());
    f.fixed_view_mut::<3, 3>(3, 0).copy_from(&g);
    f.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-2.0 * w_x));
    f.fixed_view_mut::<3, 3>(3, 6).copy_from(&(-skew(f_e)));
    f.fixed_view_mut::<3, 3>(3, 12).copy_from(&(-c_b_e));
    f.fixed_view_mut::<3, 3>(6, 6).copy_from(&(-w_x));
    f.fixed_view_mut::<3, 3>(6, 9).copy_from(&(-c_b_e));
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use padnav_frames::earth::{c_n_e, geodetic_to_ecef, Geodetic};

    fn pad() -> (Vector3<f64>, Matrix3<f64>) {
        let (lat, lon) = (34.43f64.to_radians(), 127.53f64.to_radians());
        let r = geodetic_to_ecef(&Geodetic {
            lat_rad: lat,
            lon_rad: lon,
            h_m: 0.0,
        });
        (r, c_n_e(lat, lon))
    }

    /// The block-structured propagation is the dense `Φ P Φᵀ + ½(Φ Q_c Φᵀ + Q_c)` to rounding.
    #[test]
    fn the_block_propagation_is_the_dense_one() {
        let (r, c_ne) = pad();
        let c = c_ne * padnav_frames::rot::exp_so3(&Vector3::new(0.3, -0.7, 0.2));
        let f_e = c * Vector3::new(0.4, -0.2, -25.0);
        let a = Mat15::from_fn(|i, j| {
            ((i * 7 + j * 3) % 11) as f64 * 1e-3 + if i == j { 1.0 } else { 0.0 }
        });
        let p0 = a * a.transpose();
        let noise = NoiseDensities {
            arw_rad_per_rts: 3e-5,
            vrw_mps_per_rts: 2e-3,
        };
        let mut cov = NavCovariance::from_matrix(&p0, noise);
        cov.propagate(&f_e, 0.1, &r, &c);
        let fd = error_dynamics(&f_e, &r, &c) * 0.1;
        let phi = Mat15::identity() + fd + fd * fd * 0.5;
        let mut qc = Mat15::zeros();
        for i in 0..3 {
            qc[(3 + i, 3 + i)] = 4e-6 * 0.1;
            qc[(6 + i, 6 + i)] = 9e-10 * 0.1;
        }
        let want = phi * p0 * phi.transpose() + (phi * qc * phi.transpose() + qc) * 0.5;
        let d = (cov.matrix() - want).abs().max() / want.abs().max();
        assert!(d < 1e-14, "{d:e}");
    }

    const QUIET: NoiseDensities = NoiseDensities {
        arw_rad_per_rts: 0.0,
        vrw_mps_per_rts: 0.0,
    };

    /// A vertical accelerometer bias error alone on a still pad: the vertical channel is
    /// unstable, `δḧ = k² δh − δb` with `k² = 2μ/r³` (the gradient's radial part, 3.1e-6
    /// /s²; the centrifugal ω_ie² cos²φ adds 0.2 % to k², 5e-6 to the result at kt = 0.18),
    /// so `σ_h = σ_b (cosh kt − 1)/k²`, `σ_v = σ_b sinh(kt)/k`.
    #[test]
    fn a_vertical_accel_bias_grows_the_vertical_position_by_its_closed_form() {
        let (r, c_ne) = pad();
        let mut p = Mat15::zeros();
        // 1e-4 m/s² (10 µg) along B's down = N's down on the level pad (C_B^E = C_N^E)
        let sb = 1e-4;
        let d_b = Vector3::z();
        let pb = d_b * d_b.transpose() * (sb * sb);
        p.fixed_view_mut::<3, 3>(12, 12).copy_from(&pb);
        let mut cov = NavCovariance::from_matrix(&p, QUIET);
        let g_n = padnav_frames::earth::gravity_e(&r);
        // on the pad the accelerometers sense −g
        let f_e = -g_n;
        for _ in 0..1000 {
            cov.propagate(&f_e, 0.1, &r, &c_ne);
        }
        let s = cov.sigmas(&c_ne.transpose());
        let rr = r.norm();
        let k = (2.0 * GM_M3PS2 / (rr * rr * rr)).sqrt();
        let t = 100.0;
        let want_h = sb * ((k * t).cosh() - 1.0) / (k * k);
        let want_v = sb * (k * t).sinh() / k;
        assert!(
            (s.pos_ned_m.z / want_h - 1.0).abs() < 2e-3,
            "{} vs {want_h}",
            s.pos_ned_m.z
        );
        assert!(
            (s.vel_ned_mps.z / want_v - 1.0).abs() < 2e-3,
            "{} vs {want_v}",
            s.vel_ned_mps.z
        );
        // horizontally only the Coriolis coupling of the vertical velocity,
        // 2 ω_ie cos φ ∫δv_D ≈ 2 ω_ie t/3 · δh ≈ 5e-3 δh
        assert!(s.pos_ned_m.x < 0.01 * s.pos_ned_m.z && s.pos_ned_m.y < 0.01 * s.pos_ned_m.z);
    }

    /// A tilt whose specific-force error the horizontal accelerometer bias error cancels
    /// (what the pad alignment leaves, fully correlated) builds no velocity error on the pad;
    /// the tilt alone builds `g σ_ε t` (Schuler: 1 − cos(ω_s t) ≈ (ω_s t)²/2, 2 % at 100 s).
    #[test]
    fn the_pads_tilt_and_accel_bias_errors_cancel_and_alone_do_not() {
        let (r, c_ne) = pad();
        let g_n = padnav_frames::earth::gravity_e(&r);
        let g = g_n.norm();
        let f_e = -g_n;
        let se = 10.0 * std::f64::consts::PI / 180.0 / 3600.0; // 10″ about north
        let e_n = c_ne * Vector3::x();
        // the tilt's specific-force error ε × f^E, cancelled by Ĉ δb_a = ε × f^E
        let df = e_n.cross(&f_e);
        let mut x = SMatrix::<f64, 15, 1>::zeros();
        x.fixed_view_mut::<3, 1>(6, 0).copy_from(&(e_n * se));
        x.fixed_view_mut::<3, 1>(12, 0)
            .copy_from(&(c_ne.transpose() * df * se));
        let p = x * x.transpose();
        let mut both = NavCovariance::from_matrix(&p, QUIET);
        let mut p_tilt = Mat15::zeros();
        p_tilt
            .fixed_view_mut::<3, 3>(6, 6)
            .copy_from(&(e_n * e_n.transpose() * se * se));
        let mut tilt = NavCovariance::from_matrix(&p_tilt, QUIET);
        for _ in 0..1000 {
            both.propagate(&f_e, 0.1, &r, &c_ne);
            tilt.propagate(&f_e, 0.1, &r, &c_ne);
        }
        let (sb, st) = (
            both.sigmas(&c_ne.transpose()),
            tilt.sigmas(&c_ne.transpose()),
        );
        let want = g * se * 100.0;
        // the tilt about north moves the east velocity
        assert!(
            (st.vel_ned_mps.y / want - 1.0).abs() < 0.03,
            "{} vs {want}",
            st.vel_ned_mps.y
        );
        // cancelled: only the Earth-rate coupling of the tilt is left (ω_ie t ≈ 7e-3)
        assert!(sb.vel_ned_mps.norm() < 0.01 * want, "{}", sb.vel_ned_mps);
    }

    /// A gyro bias error about east on a still pad: ε grows as δb t and the north velocity
    /// as g δb t²/2 (Schuler, 1 %); ARW alone grows ε as arw √t.
    #[test]
    fn a_gyro_bias_and_the_angle_random_walk_grow_the_attitude() {
        let (r, c_ne) = pad();
        let g_n = padnav_frames::earth::gravity_e(&r);
        let f_e = -g_n;
        let sb = 1e-7; // rad/s, 0.02 deg/h
                       // about east of B = N on the level pad
        let e_b = Vector3::y();
        let mut p = Mat15::zeros();
        p.fixed_view_mut::<3, 3>(9, 9)
            .copy_from(&(e_b * e_b.transpose() * sb * sb));
        let mut cov = NavCovariance::from_matrix(&p, QUIET);
        let arw = 1e-5;
        let mut rw = NavCovariance::from_matrix(
            &Mat15::zeros(),
            NoiseDensities {
                arw_rad_per_rts: arw,
                vrw_mps_per_rts: 0.0,
            },
        );
        for _ in 0..1000 {
            cov.propagate(&f_e, 0.1, &r, &c_ne);
            rw.propagate(&f_e, 0.1, &r, &c_ne);
        }
        let s = cov.sigmas(&c_ne.transpose());
        let t: f64 = 100.0;
        assert!(
            (s.att_ned_rad.y / (sb * t) - 1.0).abs() < 0.01,
            "{}",
            s.att_ned_rad.y
        );
        let want_v = g_n.norm() * sb * t * t / 2.0;
        assert!(
            (s.vel_ned_mps.x / want_v - 1.0).abs() < 0.02,
            "{} vs {want_v}",
            s.vel_ned_mps.x
        );
        let a = rw.sigmas(&c_ne.transpose()).att_ned_rad;
        for k in 0..3 {
            assert!((a[k] / (arw * t.sqrt()) - 1.0).abs() < 0.01, "{a}");
        }
    }
}
