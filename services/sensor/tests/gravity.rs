//! The truth's EGM2008 zonal field against the gradient of its potential in spherical
//! coordinates (an independent formulation: the field is written with Cartesian Legendre
//! derivatives), and the size of what it adds to the navigation's WGS-84 J2 model where the
//! vehicle goes (`cargo test -p padnav-sensor --test gravity -- --nocapture`).

use nalgebra::Vector3;
use padnav_frames::earth::{c_n_e, geodetic_to_ecef, gravity_e, Geodetic, W_IE_RADPS};
use padnav_frames::units::{DEG, UG};
use padnav_sensor::gravity::{Field, GravityModel, EGM2008_A_M, EGM2008_CBAR_N0, EGM2008_GM_M3PS2};

/// `P_n(x)` and `dP_n/dx` by their defining polynomials (Rodrigues' formula worked out).
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let x2 = x * x;
    match n {
        0 => (1.0, 0.0),
        2 => (1.5 * x2 - 0.5, 3.0 * x),
        3 => ((2.5 * x2 - 1.5) * x, 7.5 * x2 - 1.5),
        4 => ((4.375 * x2 - 3.75) * x2 + 0.375, (17.5 * x2 - 7.5) * x),
        5 => (
            ((7.875 * x2 - 8.75) * x2 + 1.875) * x,
            (39.375 * x2 - 26.25) * x2 + 1.875,
        ),
        6 => (
            ((14.4375 * x2 - 19.6875) * x2 + 6.5625) * x2 - 0.3125,
            ((86.625 * x2 - 78.75) * x2 + 13.125) * x,
        ),
        _ => unreachable!(),
    }
}

/// Gravitation of `U = Σ_n −(μ/r) J_n (a/r)^n P_n(sin ψ)` (J_0 = −1) in spherical
/// coordinates: `g_r = ∂U/∂r = Σ (n+1)(μ/r²) J_n (a/r)^n P_n`,
/// `g_ψ = (1/r) ∂U/∂ψ = −Σ (μ/r²) J_n (a/r)^n P_n'(sin ψ) cos ψ`, from `n_from` up, in E.
fn spherical(r: &Vector3<f64>, n_from: usize) -> Vector3<f64> {
    let rn = r.norm();
    let rho = (r.x * r.x + r.y * r.y).sqrt();
    let (sin_psi, cos_psi) = (r.z / rn, rho / rn);
    let r_hat = r / rn;
    // e_ψ: toward the north pole, tangent to the sphere
    let e_psi = Vector3::new(-sin_psi * r.x / rho, -sin_psi * r.y / rho, cos_psi);
    let mu_r2 = EGM2008_GM_M3PS2 / (rn * rn);
    let mut g = Vector3::zeros();
    for n in [0, 2, 3, 4, 5, 6] {
        if n < n_from {
            continue;
        }
        let j = if n == 0 {
            -1.0
        } else {
            -((2 * n + 1) as f64).sqrt() * EGM2008_CBAR_N0[n - 2]
        };
        let (p, dp) = legendre(n, sin_psi);
        let u = (EGM2008_A_M / rn).powi(n as i32);
        g += r_hat * ((n + 1) as f64 * mu_r2 * j * u * p) - e_psi * (mu_r2 * j * u * dp * cos_psi);
    }
    g
}

fn points() -> Vec<(&'static str, Geodetic)> {
    let at = |lat: f64, lon: f64, h: f64| Geodetic {
        lat_rad: lat * DEG,
        lon_rad: lon * DEG,
        h_m: h,
    };
    vec![
        ("Naro pad", at(34.43, 127.53, 0.0)),
        // near the Naro-1-like ground track (approximate: south along 170°)
        ("~stage-1 cutoff", at(31.7, 128.1, 193e3)),
        ("~kick ignition", at(27.5, 128.9, 303e3)),
        ("~satellite separation", at(14.5, 131.0, 305e3)),
        ("equator", at(0.0, 0.0, 0.0)),
        ("80° N, 1500 km", at(80.0, -40.0, 1.5e6)),
    ]
}

/// The field equals the spherical closed form (plus the centrifugal term) to rounding
/// (1e-14 relative of |g|), everywhere the vehicle can be.
#[test]
fn zonal_field_is_the_gradient_of_its_potential() {
    let field = Field::new(GravityModel::Egm2008Zonal);
    let w2 = W_IE_RADPS * W_IE_RADPS;
    for (name, p) in points() {
        let r = geodetic_to_ecef(&p);
        let g = field.gravity_e(&r);
        let want = spherical(&r, 0) + Vector3::new(w2 * r.x, w2 * r.y, 0.0);
        let err = (g - want).norm() / want.norm();
        assert!(err < 1e-14, "{name}: relative {err:e}");
    }
}

/// What the truth has that the navigation's model has not, in N (m/s² and µg): the terms
/// beyond J2 carry almost all of it (J2 and GM of EGM2008 and WGS-84 differ by ~1e-8 m/s²).
#[test]
fn what_the_zonal_field_adds_to_the_navigation_model() {
    let field = Field::new(GravityModel::Egm2008Zonal);
    for (name, p) in points() {
        let r = geodetic_to_ecef(&p);
        let c_e_n = c_n_e(p.lat_rad, p.lon_rad).transpose();
        let d = c_e_n * (field.gravity_e(&r) - gravity_e(&r));
        let beyond_j2 = c_e_n * spherical(&r, 3);
        println!(
            "{name:>22}: truth − model N {:+.2e} E {:+.2e} D {:+.2e} m/s² (D {:+.2} µg; tilt {:+.3}″); J3–J6 alone D {:+.2e}",
            d.x,
            d.y,
            d.z,
            d.z / UG,
            d.x / 9.8 / padnav_frames::units::ARCSEC,
            beyond_j2.z
        );
        // the rest is the J2/GM difference of the two coefficient sets: ~1e-8 m/s²
        assert!(
            (d - beyond_j2).norm() < 5e-8,
            "{name}: {:e}",
            (d - beyond_j2).norm()
        );
        // zonal terms have no east component
        assert!(d.y.abs() < 1e-12, "{name}: east {}", d.y);
    }
}
