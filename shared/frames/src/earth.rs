//! WGS-84 earth model: ellipsoid, geodetic ↔ ECEF, local NED frame, J2 gravity.
//!
//! The gravity model here is the flight software's (alignment and navigation): J2
//! gravitation plus the centrifugal term, expressed in the Earth-fixed frame. Since issue 20
//! the simulator's truth has its own, richer field (`padnav-sensor`'s `gravity`: EGM2008 zonal
//! harmonics to degree 6), so this model's truncation is part of every simulated error;
//! ALGORITHMS.md's "one model for truth and navigation alike" is `[truth] gravity = "wgs84-j2"`.

use nalgebra::{Matrix3, Vector3};

/// WGS-84 semi-major axis (m) — NIMA TR8350.2.
pub const A_M: f64 = 6_378_137.0;
/// WGS-84 flattening — NIMA TR8350.2.
pub const F: f64 = 1.0 / 298.257_223_563;
/// First eccentricity squared, e² = f(2 − f).
pub const E2: f64 = F * (2.0 - F);
/// Semi-minor axis (m), b = a(1 − f).
pub const B_M: f64 = A_M * (1.0 - F);
/// Earth's gravitational constant GM (m³/s²) — WGS-84 (incl. atmosphere).
pub const GM_M3PS2: f64 = 3.986_004_418e14;
/// Second zonal harmonic J2 — WGS-84 (ALGORITHMS.md).
pub const J2: f64 = 1.082_627e-3;
/// Earth rotation rate (rad/s) — WGS-84.
pub const W_IE_RADPS: f64 = 7.292_115e-5;
/// Somigliana normal gravity at the equator (m/s²) — NIMA TR8350.2 eq. 4-1.
pub const GAMMA_E_MPS2: f64 = 9.780_325_335_9;
/// Somigliana normal gravity at the poles (m/s²) — NIMA TR8350.2.
pub const GAMMA_P_MPS2: f64 = 9.832_184_937_8;
/// Somigliana's constant k = (bγ_p)/(aγ_e) − 1 — NIMA TR8350.2.
pub const SOMIGLIANA_K: f64 = 0.001_931_852_652_41;

/// Earth rotation vector in E (rad/s).
#[inline]
pub fn w_ie_e() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, W_IE_RADPS)
}

/// Earth rotation vector in the local NED frame at geodetic latitude `lat_rad`:
/// `W_ie [cos L, 0, −sin L]`.
#[inline]
pub fn w_ie_n(lat_rad: f64) -> Vector3<f64> {
    let (s, c) = lat_rad.sin_cos();
    Vector3::new(W_IE_RADPS * c, 0.0, -W_IE_RADPS * s)
}

/// Geodetic position on WGS-84.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    /// Geodetic latitude (rad).
    pub lat_rad: f64,
    /// Longitude (rad).
    pub lon_rad: f64,
    /// Height above the ellipsoid (m).
    pub h_m: f64,
}

/// Prime-vertical radius of curvature R_N(L) (m).
#[inline]
pub fn prime_vertical_radius_m(lat_rad: f64) -> f64 {
    let s = lat_rad.sin();
    A_M / (1.0 - E2 * s * s).sqrt()
}

/// Geodetic → ECEF position (m).
pub fn geodetic_to_ecef(g: &Geodetic) -> Vector3<f64> {
    let (sl, cl) = g.lat_rad.sin_cos();
    let (so, co) = g.lon_rad.sin_cos();
    let rn = A_M / (1.0 - E2 * sl * sl).sqrt();
    Vector3::new(
        (rn + g.h_m) * cl * co,
        (rn + g.h_m) * cl * so,
        (rn * (1.0 - E2) + g.h_m) * sl,
    )
}

/// Sines and cosines of a geodetic position's latitude and longitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeodeticTrig {
    pub sin_lat: f64,
    pub cos_lat: f64,
    pub sin_lon: f64,
    pub cos_lon: f64,
}

/// ECEF → geodetic, closed form (Vermeille 2002, "Direct transformation from geocentric
/// coordinates to geodetic coordinates", J. Geodesy 76): exact to rounding for every point
/// farther than ~43 km from the Earth's centre.
#[inline]
pub fn ecef_to_geodetic(r: &Vector3<f64>) -> Geodetic {
    ecef_to_geodetic_trig(r).0
}

/// [`ecef_to_geodetic`] that also returns the sines and cosines of latitude and longitude,
/// taken from the algorithm's own intermediate values (`tan φ = z/D`, `tan λ = y/x`) so a
/// caller building the local NED frame needs no further trigonometry.
pub fn ecef_to_geodetic_trig(r: &Vector3<f64>) -> (Geodetic, GeodeticTrig) {
    // constants of the ellipsoid, folded at compile time
    const E4: f64 = E2 * E2;
    const INV_A2: f64 = 1.0 / (A_M * A_M);
    const Q_K: f64 = (1.0 - E2) / (A_M * A_M);
    let (x, y, z) = (r.x, r.y, r.z);
    let e4 = E4;
    let rho2 = x * x + y * y;
    let p = rho2 * INV_A2;
    let q = Q_K * z * z;
    let rr = (p + q - e4) * (1.0 / 6.0);
    let s = e4 * p * q / (4.0 * rr * rr * rr);
    let t = (1.0 + s + (s * (2.0 + s)).sqrt()).cbrt();
    let u = rr * (1.0 + t + 1.0 / t);
    let v = (u * u + e4 * q).sqrt();
    let w = E2 * (u + v - q) / (2.0 * v);
    let k = (u + v + w * w).sqrt() - w;
    let rho = rho2.sqrt();
    let d = k * rho / (k + E2);
    let dz = (d * d + z * z).sqrt();
    let trig = if rho > 0.0 {
        let (idz, irho) = (1.0 / dz, 1.0 / rho);
        GeodeticTrig {
            sin_lat: z * idz,
            cos_lat: d * idz,
            sin_lon: y * irho,
            cos_lon: x * irho,
        }
    } else {
        // on the polar axis: longitude is arbitrary, take 0
        GeodeticTrig {
            sin_lat: z.signum(),
            cos_lat: 0.0,
            sin_lon: 0.0,
            cos_lon: 1.0,
        }
    };
    let g = Geodetic {
        lat_rad: z.atan2(d),
        lon_rad: y.atan2(x),
        h_m: (k + E2 - 1.0) / k * dz,
    };
    (g, trig)
}

/// ECEF → geodetic, one pass of Bowring's formula from a start that knows the height, for the
/// navigation's 100 Hz output: no cube root, half the square roots and divisions of
/// [`ecef_to_geodetic_trig`], the same return.
///
/// The exact relation `tan φ = z / (p (1 − e² R_N/(R_N + h)))`, `p = √(x² + y²)`, evaluated
/// with first-order estimates from the geocentric latitude ψ (`sin²ψ = z²/r²`),
/// `R_N ≈ a (1 + ½ e² sin²ψ)` and `h ≈ r − a (1 − f sin²ψ)`, gives a start `φ₀` good to
/// O(e⁴); one pass of Bowring's formula (Bowring 1976, "Transformation from spatial to
/// geographical coordinates", Survey Review 23(181)), which converges cubically, from its
/// parametric latitude `tan β = (1 − f) tan φ₀`,
/// `tan φ = (z + e'² b sin³β) / (p − e² a cos³β)`, then agrees with the exact solution to
/// rounding from below the pad to 2,000 km (tested against [`ecef_to_geodetic_trig`]).
/// Bowring's own start (the surface point, `tan β = a z / (b p)`) would need a second pass
/// above ~100 km (one leaves ~2e-9 rad at 1,600 km), and `R_N/(R_N + h) ≈ a/r` leaves 5e-14
/// rad on the pad. Height `h = p cos φ + z sin φ − a √(1 − e² sin²φ)`; the sines and cosines
/// of the latitude come from the formula's ratio, those of the longitude from `y/p`, `x/p`;
/// the angles from [`atan2_fdlibm`] (≤ 1 ulp from `f64::atan2`).
#[inline]
pub fn ecef_to_geodetic_bowring_trig(r: &Vector3<f64>) -> (Geodetic, GeodeticTrig) {
    // e'² b and e² a, e'² = e²/(1 − e²) the second eccentricity squared
    const EP2_B: f64 = E2 / (1.0 - E2) * B_M;
    const E2_A: f64 = E2 * A_M;
    let (x, y, z) = (r.x, r.y, r.z);
    let rho2 = x * x + y * y;
    let p = rho2.sqrt();
    if p == 0.0 {
        // on the polar axis: longitude is arbitrary, take 0
        let sin_lat = if z < 0.0 { -1.0 } else { 1.0 };
        return (
            Geodetic {
                lat_rad: sin_lat * std::f64::consts::FRAC_PI_2,
                lon_rad: 0.0,
                h_m: z.abs() - B_M,
            },
            GeodeticTrig {
                sin_lat,
                cos_lat: 0.0,
                sin_lon: 0.0,
                cos_lon: 1.0,
            },
        );
    }
    let r2 = rho2 + z * z;
    let sin2_psi = z * z / r2;
    let rn0 = A_M * (1.0 + 0.5 * E2 * sin2_psi);
    let rn0_h0 = rn0 + r2.sqrt() - A_M * (1.0 - F * sin2_psi);
    // (sin β, cos β) ∝ ((1 − f) z, p (1 − e² R_N/(R_N + h))), times R_N + h
    let (sb, cb) = ((1.0 - F) * z * rn0_h0, p * (rn0_h0 - E2 * rn0));
    let inv = 1.0 / (sb * sb + cb * cb).sqrt();
    let (sb, cb) = (sb * inv, cb * inv);
    let num = z + EP2_B * sb * sb * sb;
    let den = p - E2_A * cb * cb * cb;
    let inv = 1.0 / (num * num + den * den).sqrt();
    let (sin_lat, cos_lat) = (num * inv, den * inv);
    let inv_p = 1.0 / p;
    let trig = GeodeticTrig {
        sin_lat,
        cos_lat,
        sin_lon: y * inv_p,
        cos_lon: x * inv_p,
    };
    let g = Geodetic {
        lat_rad: atan2_fdlibm(num, den),
        lon_rad: atan2_fdlibm(y, x),
        h_m: p * cos_lat + z * sin_lat - A_M * (1.0 - E2 * sin_lat * sin_lat).sqrt(),
    };
    (g, trig)
}

// Inverse trigonometry of the 100 Hz navigation output (geodetic angles, Euler angles),
// inlined where glibc's calls cost ~140 (atan2) and ~65 (asin) instructions each. Ported from
// fdlibm (Sun Microsystems 1993: "Permission to use, copy, modify, and distribute this
// software is freely granted, provided that this notice is preserved."), error < 1 ulp, so
// within 1 ulp of the correctly rounded libm results (tested). Constants as their bit
// patterns, the hex words fdlibm lists beside each.

/// `atan(n/d)` for finite `n ≥ 0`, `d > 0` — fdlibm `s_atan.c`, with the argument reductions
/// of `x = n/d` written on `n` and `d` so that one division serves both.
#[inline(always)]
fn atan_ratio(n: f64, d: f64) -> f64 {
    // atan of the reduction points 0.5, 1, 1.5, ∞, split hi + lo — fdlibm s_atan.c
    const ATAN_HI: [f64; 4] = [
        f64::from_bits(0x3fdd_ac67_0561_bb4f),
        std::f64::consts::FRAC_PI_4,
        f64::from_bits(0x3fef_730b_d281_f69b),
        std::f64::consts::FRAC_PI_2,
    ];
    const ATAN_LO: [f64; 4] = [
        f64::from_bits(0x3c7a_2b7f_222f_65e2),
        f64::from_bits(0x3c81_a626_3314_5c07),
        f64::from_bits(0x3c70_0788_7af0_cbbd),
        f64::from_bits(0x3c91_a626_3314_5c07),
    ];
    // odd minimax polynomial of atan on |x| < 7/16 — fdlibm s_atan.c
    const AT: [f64; 11] = [
        f64::from_bits(0x3fd5_5555_5555_550d),
        f64::from_bits(0xbfc9_9999_9998_ebc4),
        f64::from_bits(0x3fc2_4924_9200_83ff),
        f64::from_bits(0xbfbc_71c6_fe23_1671),
        f64::from_bits(0x3fb7_45cd_c54c_206e),
        f64::from_bits(0xbfb3_b0f2_af74_9a6d),
        f64::from_bits(0x3fb1_0d66_a0d0_3d51),
        f64::from_bits(0xbfad_de2d_52de_fd9a),
        f64::from_bits(0x3fa9_7b4b_2476_0deb),
        f64::from_bits(0xbfa2_b444_2c6a_6c2f),
        f64::from_bits(0x3f90_ad3a_e322_da11),
    ];
    // beyond 2^66 atan x is π/2 to rounding — fdlibm s_atan.c
    const TWO_66: f64 = f64::from_bits(0x4410_0000_0000_0000);
    let (id, x) = if n < 0.4375 * d {
        (None, n / d)
    } else if n < 0.6875 * d {
        // (2x − 1)/(2 + x)
        (Some(0), (2.0 * n - d) / (2.0 * d + n))
    } else if n < 1.1875 * d {
        // (x − 1)/(x + 1)
        (Some(1), (n - d) / (n + d))
    } else if n < 2.4375 * d {
        // (x − 1.5)/(1 + 1.5 x)
        (Some(2), (n - 1.5 * d) / (d + 1.5 * n))
    } else if n < TWO_66 * d {
        // −1/x
        (Some(3), -d / n)
    } else {
        return ATAN_HI[3] + ATAN_LO[3];
    };
    let z = x * x;
    let w = z * z;
    // even and odd coefficients apart: two independent Horner chains
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    match id {
        None => x - x * (s1 + s2),
        Some(i) => ATAN_HI[i] - ((x * (s1 + s2) - ATAN_LO[i]) - x),
    }
}

/// `atan2(y, x)` (rad, in [−π, π]) — fdlibm `e_atan2.c`, within 1 ulp of `f64::atan2` for
/// finite arguments (their ratio may be anything); signed zeros as in `f64::atan2`; NaN in,
/// NaN out.
#[inline(always)]
pub fn atan2_fdlibm(y: f64, x: f64) -> f64 {
    // π split hi + lo — fdlibm e_atan2.c
    const PI_HI: f64 = std::f64::consts::PI;
    const PI_LO: f64 = f64::from_bits(0x3ca1_a626_3314_5c07);
    if x.is_nan() || y.is_nan() {
        return x + y;
    }
    if y == 0.0 {
        // atan2(±0, +x) = ±0, atan2(±0, −x) = ±π
        return if x.is_sign_negative() {
            PI_HI.copysign(y)
        } else {
            y
        };
    }
    if x == 0.0 {
        return std::f64::consts::FRAC_PI_2.copysign(y);
    }
    let z = atan_ratio(y.abs(), x.abs());
    let z = if x < 0.0 { PI_HI - (z - PI_LO) } else { z };
    z.copysign(y)
}

/// `asin(x)` (rad) — fdlibm `e_asin.c`, within 1 ulp of `f64::asin`; ±π/2 at ±1, NaN beyond
/// or for NaN.
#[inline(always)]
pub fn asin_fdlibm(x: f64) -> f64 {
    // π/2 split hi + lo, π/4 hi — fdlibm e_asin.c
    const PIO2_HI: f64 = std::f64::consts::FRAC_PI_2;
    const PIO2_LO: f64 = f64::from_bits(0x3c91_a626_3314_5c07);
    const PIO4_HI: f64 = std::f64::consts::FRAC_PI_4;
    // rational minimax (asin x − x)/x³ ≈ P(t)/Q(t), t = x² — fdlibm e_asin.c
    const PS: [f64; 6] = [
        f64::from_bits(0x3fc5_5555_5555_5555),
        f64::from_bits(0xbfd4_d612_03eb_6f7d),
        f64::from_bits(0x3fc9_c155_0e88_4455),
        f64::from_bits(0xbfa4_8228_b568_8f3b),
        f64::from_bits(0x3f49_efe0_7501_b288),
        f64::from_bits(0x3f02_3de1_0dfd_f709),
    ];
    const QS: [f64; 4] = [
        f64::from_bits(0xc003_3a27_1c8a_2d4b),
        f64::from_bits(0x4000_2ae5_9c59_8ac8),
        f64::from_bits(0xbfe6_066c_1b8d_0159),
        f64::from_bits(0x3fb3_b8c5_b12e_9282),
    ];
    // |x| from which the simpler form near 1 is accurate (high word 0x3fef3333) — fdlibm
    const NEAR_ONE: f64 = f64::from_bits(0x3fef_3333_0000_0000);
    let r = |t: f64| {
        let p = t * (PS[0] + t * (PS[1] + t * (PS[2] + t * (PS[3] + t * (PS[4] + t * PS[5])))));
        let q = 1.0 + t * (QS[0] + t * (QS[1] + t * (QS[2] + t * QS[3])));
        p / q
    };
    let ax = x.abs();
    if ax < 0.5 {
        // (below 2^-27 fdlibm returns x; x + x·R(x²) rounds to it there)
        return x + x * r(x * x);
    }
    if ax >= 1.0 || ax.is_nan() {
        return if ax == 1.0 {
            x * PIO2_HI + x * PIO2_LO
        } else {
            f64::NAN
        };
    }
    // asin|x| = π/2 − 2 asin √t, t = (1 − |x|)/2
    let t = (1.0 - ax) * 0.5;
    let s = t.sqrt();
    let a = if ax >= NEAR_ONE {
        PIO2_HI - (2.0 * (s + s * r(t)) - PIO2_LO)
    } else {
        // s = f + c with f the high half of s, c = (t − f²)/(s + f)
        let f = f64::from_bits(s.to_bits() & 0xffff_ffff_0000_0000);
        let c = (t - f * f) / (s + f);
        let p = 2.0 * s * r(t) - (PIO2_LO - 2.0 * c);
        let q = PIO4_HI - 2.0 * f;
        PIO4_HI - (p - q)
    };
    a.copysign(x)
}

/// `C_E^N` (ECEF → local NED) from the trigonometry of a geodetic position.
#[inline]
pub fn c_e_n_from_trig(t: &GeodeticTrig) -> Matrix3<f64> {
    let (sl, cl, so, co) = (t.sin_lat, t.cos_lat, t.sin_lon, t.cos_lon);
    Matrix3::new(
        -sl * co,
        -sl * so,
        cl,
        -so,
        co,
        0.0,
        -cl * co,
        -cl * so,
        -sl,
    )
}

/// `C_N^E`: local NED → ECEF at geodetic latitude/longitude (rad). Its columns are the
/// north, east and down unit vectors expressed in E.
pub fn c_n_e(lat_rad: f64, lon_rad: f64) -> Matrix3<f64> {
    let (sl, cl) = lat_rad.sin_cos();
    let (so, co) = lon_rad.sin_cos();
    Matrix3::new(
        -sl * co,
        -so,
        -cl * co,
        -sl * so,
        co,
        -cl * so,
        cl,
        0.0,
        -sl,
    )
}

/// J2 gravitational (mass) attraction in E (m/s²) at ECEF position `r` (m) —
/// Groves, *Principles of GNSS, Inertial, and Multisensor Integrated Navigation*, eq. 2.142.
#[inline]
pub fn gravitation_j2_e(r: &Vector3<f64>) -> Vector3<f64> {
    let r2 = r.norm_squared();
    let rn = r2.sqrt();
    let zr2 = r.z * r.z / r2;
    let k = 1.5 * J2 * A_M * A_M / r2;
    let c = -GM_M3PS2 / (r2 * rn);
    Vector3::new(
        c * r.x * (1.0 + k * (1.0 - 5.0 * zr2)),
        c * r.y * (1.0 + k * (1.0 - 5.0 * zr2)),
        c * r.z * (1.0 + k * (3.0 - 5.0 * zr2)),
    )
}

/// Gravity (gravitation + centrifugal) in E (m/s²) at ECEF position `r` (m): the acceleration
/// of free fall seen in the rotating Earth frame, apart from Coriolis.
#[inline]
pub fn gravity_e(r: &Vector3<f64>) -> Vector3<f64> {
    let w2 = W_IE_RADPS * W_IE_RADPS;
    gravitation_j2_e(r) + Vector3::new(w2 * r.x, w2 * r.y, 0.0)
}

/// Gravity in the local NED frame (m/s²) at a geodetic point.
pub fn gravity_n(g: &Geodetic) -> Vector3<f64> {
    c_n_e(g.lat_rad, g.lon_rad).transpose() * gravity_e(&geodetic_to_ecef(g))
}

/// Somigliana normal gravity magnitude on the ellipsoid (m/s²) at geodetic latitude (rad).
pub fn somigliana_mps2(lat_rad: f64) -> f64 {
    let s2 = lat_rad.sin().powi(2);
    GAMMA_E_MPS2 * (1.0 + SOMIGLIANA_K * s2) / (1.0 - E2 * s2).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::DEG;
    use proptest::prelude::*;

    /// J2-only gravitation truncates the normal field after degree 2; the next zonal term
    /// (J4 ≈ −2.37e-6, WGS-84) changes surface gravity by about GM/a²·|J4|·(5/2…15/4)
    /// ≈ 1e-4 m/s² at the poles and less at the equator. That is the physics bound for the test.
    const J2_TRUNCATION_MPS2: f64 = 1.5e-4;

    #[test]
    fn gravity_matches_somigliana_published_values() {
        for (lat_deg, published) in [(0.0, GAMMA_E_MPS2), (90.0, GAMMA_P_MPS2)] {
            let g = Geodetic {
                lat_rad: lat_deg * DEG,
                lon_rad: 0.3,
                h_m: 0.0,
            };
            let gn = gravity_n(&g);
            // Normal gravity is along the ellipsoid normal: no horizontal component.
            assert!(
                gn.x.abs() < 1e-5 && gn.y.abs() < 1e-9,
                "horizontal gravity {gn:?}"
            );
            let err = gn.z - published;
            assert!(
                err.abs() < J2_TRUNCATION_MPS2,
                "lat {lat_deg}: J2 {} vs Somigliana {published}: {err:e}",
                gn.z
            );
            assert!((somigliana_mps2(lat_deg * DEG) - published).abs() < 1e-10);
        }
    }

    #[test]
    fn gravity_on_the_pad_agrees_with_somigliana() {
        // ALGORITHMS.md says "about 1e-5 m/s²" on the pad; the physics says more: the J2-only
        // field misses the J4 term, which at 34.43° N is ≈ 4e-5 m/s² (4 mGal). The bound is
        // the J2 truncation scaled by the degree-4 Legendre factor at this latitude (≈ 0.5).
        let g = Geodetic {
            lat_rad: 34.43 * DEG,
            lon_rad: 127.53 * DEG,
            h_m: 0.0,
        };
        let gn = gravity_n(&g);
        let err = gn.z - somigliana_mps2(g.lat_rad);
        assert!(
            err.abs() < 0.5 * J2_TRUNCATION_MPS2,
            "pad gravity error {err:e}"
        );
        assert!(gn.x.abs() < 3e-5, "deflection {:e}", gn.x);
    }

    #[test]
    fn c_n_e_columns_point_north_east_down() {
        let (lat, lon) = (34.43 * DEG, 127.53 * DEG);
        let c = c_n_e(lat, lon);
        assert!((c.transpose() * c - Matrix3::identity()).norm() < 1e-15);
        let p0 = geodetic_to_ecef(&Geodetic {
            lat_rad: lat,
            lon_rad: lon,
            h_m: 0.0,
        });
        let up = geodetic_to_ecef(&Geodetic {
            lat_rad: lat,
            lon_rad: lon,
            h_m: 1.0,
        }) - p0;
        assert!((up + c.column(2)).norm() < 1e-9);
        let north = geodetic_to_ecef(&Geodetic {
            lat_rad: lat + 1e-7,
            lon_rad: lon,
            h_m: 0.0,
        }) - p0;
        assert!((north.normalize() - c.column(0)).norm() < 1e-6);
    }

    /// Bowring's two passes against Vermeille's closed form (`ecef_to_geodetic_trig`, exact to
    /// rounding) over the flight envelope and beyond: every latitude, from 1 km below the
    /// ellipsoid (the pad is at 0 m) to 2,000 km (the orbit's apogee is ~1,520 km). The bounds
    /// are the navigation's output resolution — 1e-10 rad is 0.6 mm on the ground, 1e-4 m in
    /// height — far below its metre-level errors; the trigonometry within 1e-12 as in the
    /// round-trip test below.
    #[test]
    fn bowring_agrees_with_the_exact_solution_over_the_flight_envelope() {
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        for i in 0..=720 {
            let lat = (-90.0 + 0.25 * f64::from(i)) * DEG;
            for j in 0..=220 {
                // 100 m steps about the ground, then 10 km steps up to 2,000 km
                let h = if j <= 20 {
                    -1000.0 + 100.0 * f64::from(j)
                } else {
                    10_000.0 * f64::from(j - 1) - 190_000.0
                };
                for lon in [127.53 * DEG, -2.9, 0.0] {
                    let r = geodetic_to_ecef(&Geodetic {
                        lat_rad: lat,
                        lon_rad: lon,
                        h_m: h,
                    });
                    let (ge, te) = ecef_to_geodetic_trig(&r);
                    let (gb, tb) = ecef_to_geodetic_bowring_trig(&r);
                    worst.0 = worst.0.max((gb.lat_rad - ge.lat_rad).abs());
                    worst.1 = worst.1.max((gb.h_m - ge.h_m).abs());
                    worst.2 = worst
                        .2
                        .max(crate::rot::wrap_pi(gb.lon_rad - ge.lon_rad).abs());
                    for (a, b) in [
                        (tb.sin_lat, te.sin_lat),
                        (tb.cos_lat, te.cos_lat),
                        (tb.sin_lon, te.sin_lon),
                        (tb.cos_lon, te.cos_lon),
                    ] {
                        assert!(
                            (a - b).abs() < 1e-12,
                            "lat {lat} h {h}: trig {tb:?} vs {te:?}"
                        );
                    }
                }
            }
        }
        assert!(worst.0 < 1e-10, "latitude differs by {:e} rad", worst.0);
        assert!(worst.1 < 1e-4, "height differs by {:e} m", worst.1);
        // both longitudes are atan2(y, x) within 1 ulp of π
        assert!(
            worst.2 <= 2.0 * f64::EPSILON * std::f64::consts::PI,
            "{:e}",
            worst.2
        );
    }

    #[test]
    fn bowring_on_the_polar_axis() {
        for (z, lat) in [
            (B_M + 500.0, std::f64::consts::FRAC_PI_2),
            (-B_M - 500.0, -std::f64::consts::FRAC_PI_2),
        ] {
            let (g, t) = ecef_to_geodetic_bowring_trig(&Vector3::new(0.0, 0.0, z));
            assert_eq!(g.lat_rad, lat);
            assert!((g.h_m - 500.0).abs() < 1e-9, "{g:?}");
            assert_eq!((t.sin_lat, t.cos_lat), (lat.signum(), 0.0));
        }
    }

    /// Units in the last place between two doubles of the same sign.
    fn ulps(a: f64, b: f64) -> u64 {
        assert_eq!(a.is_sign_negative(), b.is_sign_negative(), "{a} vs {b}");
        a.to_bits().abs_diff(b.to_bits())
    }

    /// fdlibm's and libm's atan2 are each within 1 ulp of the true angle, so they land on
    /// the same double or on the two neighbours around it: at most 1 ulp apart.
    #[test]
    fn atan2_fdlibm_is_within_one_ulp_of_libm() {
        // xorshift64, seeded: mantissas uniform, exponents over ±60 decades of 2, all signs
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut draw = move || {
            let u = next();
            let mant = 1.0 + (u >> 12) as f64 / (1u64 << 52) as f64;
            let exp = ((u & 0x7f) % 121) as i32 - 60;
            let sign = if u & 0x80 != 0 { -1.0 } else { 1.0 };
            sign * mant * 2f64.powi(exp)
        };
        for _ in 0..1_000_000 {
            let (y, x) = (draw(), draw());
            let (got, want) = (atan2_fdlibm(y, x), y.atan2(x));
            assert!(
                ulps(got, want) <= 1,
                "atan2({y:e}, {x:e}) = {got:e}, libm {want:e}"
            );
        }
        // the octant boundaries, the reduction intervals' ends and huge/tiny ratios
        for t in [
            0.0, 1e-300, 1e-20, 0.4375, 0.6875, 1.0, 1.1875, 2.4375, 1e10, 7.4e19, 1e300,
        ] {
            for (y, x) in [
                (t, 1.0),
                (1.0, t),
                (-t, 1.0),
                (t, -1.0),
                (-t, -1.0),
                (-1.0, -t),
            ] {
                assert!(
                    ulps(atan2_fdlibm(y, x), y.atan2(x)) <= 1,
                    "atan2({y:e}, {x:e})"
                );
            }
        }
    }

    /// As for atan2: both within 1 ulp of the true value, so at most 1 ulp apart.
    #[test]
    fn asin_fdlibm_is_within_one_ulp_of_libm() {
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        for _ in 0..1_000_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // uniform on (−1, 1) and, one draw in four, 1 − 2^−k close to ±1 or tiny
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            let x = match state & 3 {
                0 => 1.0 - u * 2f64.powi(-(((state >> 2) % 50) as i32)),
                1 => u * 2f64.powi(-(((state >> 2) % 60) as i32)),
                _ => 2.0 * u - 1.0,
            };
            for x in [x, -x] {
                let (got, want) = (asin_fdlibm(x), x.asin());
                assert!(ulps(got, want) <= 1, "asin({x:e}) = {got:e}, libm {want:e}");
            }
        }
        let near_one = f64::from_bits(0x3fef_3333_0000_0000);
        for x in [0.0, 0.5, near_one, near_one.next_down(), 0.975, 1.0, 1e-300] {
            for x in [x, -x] {
                assert!(ulps(asin_fdlibm(x), x.asin()) <= 1, "asin({x:e})");
            }
        }
        assert_eq!(asin_fdlibm(-0.0).to_bits(), (-0.0f64).to_bits());
        assert!(asin_fdlibm(1.0 + 1e-15).is_nan() && asin_fdlibm(f64::NAN).is_nan());
    }

    #[test]
    fn atan2_fdlibm_signed_zeros_axes_and_nan() {
        use std::f64::consts::{FRAC_PI_2, PI};
        assert_eq!(atan2_fdlibm(0.0, 2.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(atan2_fdlibm(-0.0, 2.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(atan2_fdlibm(0.0, -2.0), PI);
        assert_eq!(atan2_fdlibm(-0.0, -2.0), -PI);
        assert_eq!(atan2_fdlibm(0.0, -0.0), PI);
        assert_eq!(atan2_fdlibm(3.0, 0.0), FRAC_PI_2);
        assert_eq!(atan2_fdlibm(-3.0, -0.0), -FRAC_PI_2);
        assert!(atan2_fdlibm(f64::NAN, 1.0).is_nan() && atan2_fdlibm(1.0, f64::NAN).is_nan());
    }

    proptest! {
        #[test]
        fn geodetic_roundtrip(lat in -89.9f64..89.9, lon in -180.0f64..180.0, h in -1000.0f64..2.0e6) {
            let g = Geodetic { lat_rad: lat * DEG, lon_rad: lon * DEG, h_m: h };
            let back = ecef_to_geodetic(&geodetic_to_ecef(&g));
            // 1e-11 rad ≈ 0.06 mm on the surface
            prop_assert!((back.lat_rad - g.lat_rad).abs() < 1e-11);
            prop_assert!((crate::rot::wrap_pi(back.lon_rad - g.lon_rad)).abs() < 1e-11);
            prop_assert!((back.h_m - h).abs() < 1e-4);
            let fast = ecef_to_geodetic_bowring_trig(&geodetic_to_ecef(&g)).0;
            prop_assert!((fast.lat_rad - g.lat_rad).abs() < 1e-11);
            prop_assert!((crate::rot::wrap_pi(fast.lon_rad - g.lon_rad)).abs() < 1e-11);
            prop_assert!((fast.h_m - h).abs() < 1e-4);
            let (_, t) = ecef_to_geodetic_trig(&geodetic_to_ecef(&g));
            prop_assert!((t.sin_lat - g.lat_rad.sin()).abs() < 1e-12 && (t.cos_lat - g.lat_rad.cos()).abs() < 1e-12);
            prop_assert!((t.sin_lon - g.lon_rad.sin()).abs() < 1e-12 && (t.cos_lon - g.lon_rad.cos()).abs() < 1e-12);
            prop_assert!((c_e_n_from_trig(&t) - c_n_e(g.lat_rad, g.lon_rad).transpose()).abs().max() < 1e-12);
        }
    }
}
