//! Error metrics shared by `fly`, `replay`, Monte Carlo, the run summary and the fault
//! matrix: estimated − true attitude in Euler angles, navigation − truth in the true
//! position's NED, errors at the flight's events, and run-to-run differences.

use crate::output::NavRow;
use nalgebra::{Matrix3, Vector3};
use padnav_frames::earth::{c_n_e, ecef_to_geodetic};
use padnav_frames::rot::{attitude_error, euler321_from_dcm, wrap_pi};
use padnav_frames::units::ARCSEC;
use padnav_messages::{AlignHandoff, NavState};
use padnav_nav::orbit::OrbitalElements;
use padnav_sensor::truth::TruthState;

/// Error of an estimated C_B^N against the truth, per 3-2-1 Euler angle (arcsec).
pub fn euler_error_arcsec(c_est: &Matrix3<f64>, c_true: &Matrix3<f64>) -> [f64; 3] {
    let (r, p, y) = euler321_from_dcm(c_est);
    let (rt, pt, yt) = euler321_from_dcm(c_true);
    [
        wrap_pi(r - rt) / ARCSEC,
        wrap_pi(p - pt) / ARCSEC,
        wrap_pi(y - yt) / ARCSEC,
    ]
}

/// Navigation − truth at one sample, resolved in the local NED of the truth.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NavError {
    pub t_since_liftoff_s: f64,
    /// Position error N, E, D (m).
    pub pos_ned_m: [f64; 3],
    /// Velocity error N, E, D (m/s).
    pub vel_ned_mps: [f64; 3],
    /// Attitude error vector in local NED (arcsec): the rotation from estimate to truth, negated (estimated − true).
    pub att_arcsec: [f64; 3],
    pub pos_m: f64,
    pub vel_mps: f64,
    pub att_total_arcsec: f64,
    /// The navigation's claimed 1σ (its error covariance, on nav/state) of the position
    /// N, E, D (m), velocity (m/s) and attitude about N, E, D (arcsec); infinite when it
    /// claims none.
    pub pos_sigma_ned_m: [f64; 3],
    pub vel_sigma_ned_mps: [f64; 3],
    pub att_sigma_arcsec: [f64; 3],
}

/// Attitude error vector, estimated − true (rad, in the left frame of both):
/// `Ĉ ≈ (I + [ε×]) C`.
pub fn attitude_error_vector(c_est: &Matrix3<f64>, c_true: &Matrix3<f64>) -> Vector3<f64> {
    attitude_error(c_est, c_true)
}

/// Error of a nav/state message against the truth.
pub fn nav_error(n: &NavState, t: &TruthState, t_since_liftoff_s: f64) -> NavError {
    let g = ecef_to_geodetic(&t.r_e_m);
    let c_e_n = c_n_e(g.lat_rad, g.lon_rad).transpose();
    let dp = c_e_n * (Vector3::from(n.r_e_m) - t.r_e_m);
    let dv = c_e_n * (Vector3::from(n.v_e_mps) - t.v_e_mps);
    let c_est = c_e_n * Matrix3::from_fn(|i, j| n.c_b_e[i][j]);
    let c_true = c_e_n * t.c_b_e;
    // e takes the estimate to the truth; estimated − true is −e
    let e = -attitude_error(&c_true, &c_est) / ARCSEC;
    NavError {
        t_since_liftoff_s,
        pos_ned_m: dp.into(),
        vel_ned_mps: dv.into(),
        att_arcsec: e.into(),
        pos_m: dp.norm(),
        vel_mps: dv.norm(),
        att_total_arcsec: e.norm(),
        pos_sigma_ned_m: n.pos_sigma_ned_m,
        vel_sigma_ned_mps: n.vel_sigma_ned_mps,
        att_sigma_arcsec: n.att_sigma_ned_rad.map(|v| v / ARCSEC),
    }
}

/// Row-by-row comparison of two navigation tables matched on time.
#[derive(Debug, Clone, Copy, Default)]
pub struct RowComparison {
    pub matched: usize,
    pub max_pos_m: f64,
    pub max_vel_mps: f64,
    pub max_att_arcsec: f64,
    pub final_pos_m: f64,
    pub final_vel_mps: f64,
    pub final_att_arcsec: f64,
}

/// Compare navigation rows against truth rows with the same `t_s` (to 1 µs).
pub fn compare_rows(nav: &[NavRow], truth: &[NavRow]) -> RowComparison {
    use padnav_frames::earth::{geodetic_to_ecef, Geodetic};
    use padnav_frames::rot::dcm_from_euler321;
    let mut c = RowComparison::default();
    let mut j = 0;
    for n in nav {
        while j < truth.len() && truth[j].t_s < n.t_s - 1e-6 {
            j += 1;
        }
        if j >= truth.len() || (truth[j].t_s - n.t_s).abs() > 1e-6 {
            continue;
        }
        let t = &truth[j];
        let pos = |r: &NavRow| {
            geodetic_to_ecef(&Geodetic {
                lat_rad: r.lat_deg.to_radians(),
                lon_rad: r.lon_deg.to_radians(),
                h_m: r.h_m,
            })
        };
        let dp = (pos(n) - pos(t)).norm();
        let dv = (Vector3::from(n.v_ned_mps) - Vector3::from(t.v_ned_mps)).norm();
        let cn = dcm_from_euler321(
            n.rpy_deg[0].to_radians(),
            n.rpy_deg[1].to_radians(),
            n.rpy_deg[2].to_radians(),
        );
        let ct = dcm_from_euler321(
            t.rpy_deg[0].to_radians(),
            t.rpy_deg[1].to_radians(),
            t.rpy_deg[2].to_radians(),
        );
        let da = attitude_error(&ct, &cn).norm() / ARCSEC;
        c.matched += 1;
        c.max_pos_m = c.max_pos_m.max(dp);
        c.max_vel_mps = c.max_vel_mps.max(dv);
        c.max_att_arcsec = c.max_att_arcsec.max(da);
        (c.final_pos_m, c.final_vel_mps, c.final_att_arcsec) = (dp, dv, da);
    }
    c
}

pub fn handoff_diff_arcsec(a: &Option<AlignHandoff>, b: &Option<AlignHandoff>) -> Option<f64> {
    let (a, b) = (a.as_ref()?, b.as_ref()?);
    let m = |h: &AlignHandoff| Matrix3::from_fn(|i, j| h.c_b_n[i][j]);
    Some(
        euler_error_arcsec(&m(a), &m(b))
            .iter()
            .fold(0.0f64, |x, y| x.max(y.abs())),
    )
}

pub fn nav_diff(a: &Option<NavState>, b: &Option<NavState>) -> Option<(f64, f64)> {
    let (a, b) = (a.as_ref()?, b.as_ref()?);
    Some((
        (Vector3::from(a.r_e_m) - Vector3::from(b.r_e_m)).norm(),
        (Vector3::from(a.v_e_mps) - Vector3::from(b.v_e_mps)).norm(),
    ))
}

/// Orbit elements in the products' units (km, deg): `summary.json`'s and `padnav fly`'s.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Orbit {
    pub a_km: f64,
    pub e: f64,
    pub inclination_deg: f64,
    pub raan_deg: f64,
    pub perigee_km: f64,
    pub apogee_km: f64,
}

impl From<&OrbitalElements> for Orbit {
    fn from(o: &OrbitalElements) -> Self {
        Orbit {
            a_km: o.a_m / 1e3,
            e: o.e,
            inclination_deg: o.incl_rad.to_degrees(),
            raan_deg: o.raan_rad.to_degrees(),
            perigee_km: o.perigee_alt_m / 1e3,
            apogee_km: o.apogee_alt_m / 1e3,
        }
    }
}
