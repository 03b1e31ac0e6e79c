//! The truth's gravity field: the simulated Earth, richer than the model the flight software
//! carries (issue 20). The navigation and the alignment use the WGS-84 J2 model of
//! `padnav-frames`; the truth's default is EGM2008's zonal harmonics to degree 6, so an error
//! of the navigation's gravity model shows as a flight error. This module is the truth's own
//! implementation (STYLE.md: models kept apart so that a bug cannot cancel itself out); from
//! `padnav-frames` it takes constants only (the rotation rate; WGS-84's for the J2 variant).
//!
//! Zonal field: potential `U = μ/r [1 − Σ_{n≥2} J_n (a/r)^n P_n(s)]`, `s = z/r`. With the
//! identity `P'_{n+1} = (n+1) P_n + s P'_n`, the gradient of each term is
//! `∇(r^{−(n+1)} P_n(s)) = r^{−(n+2)} [P'_n(s) e_z − P'_{n+1}(s) r̂]`, so
//! `g = −μ/r² [r̂ (1 − Σ J_n (a/r)^n P'_{n+1}(s)) + e_z Σ J_n (a/r)^n P'_n(s)]`, with the
//! `P'_n` written out as polynomials in `s` (no trigonometry, no recursion in the 4 kHz
//! path); plus the centrifugal term `ω²(x, y, 0)` of the Earth-fixed frame. At n = 2 this is
//! Groves eq. 2.142.
//!
//! Left out: the tesseral and sectoral terms. The largest, C̄22/S̄22, alone adds 8.6e-5 m/s²
//! east at the Naro pad (a 1.8″ deflection of the vertical, which a real pad carries as a
//! surveyed value the flight software would need) and longitude dependence that costs a
//! full Legendre recursion (~5× this field per evaluation).
//!
//! Size of what the zonal field adds to J2 (tests/gravity.rs prints it along the flight): at
//! the Naro pad (34.43° N) −8.0e-5 m/s² down (−8.1 µg: true gravity is weaker than the
//! model) and +6.4e-6 m/s² north (0.13″ of vertical deflection); near kick ignition (303 km,
//! ~27.5° N) −5.5e-5 m/s² down and −2.1e-5 north; near separation (~14.5° N) −4.5e-5 north.

use nalgebra::Vector3;
use padnav_frames::earth::{A_M, GM_M3PS2, J2, W_IE_RADPS};

/// Highest zonal degree of the EGM2008 field.
pub const ZONAL_DEGREE: usize = 6;

/// EGM2008 gravitational constant GM (m³/s²) — Pavlis et al. 2012, EGM2008 coefficient file header.
pub const EGM2008_GM_M3PS2: f64 = 3.986_004_415e14;
/// EGM2008 reference radius (m) — EGM2008 coefficient file header.
pub const EGM2008_A_M: f64 = 6_378_136.3;
/// EGM2008 fully normalized zonal coefficients C̄n0, n = 2..=6 (tide-free) — EGM2008_to2190_TideFree.
pub const EGM2008_CBAR_N0: [f64; ZONAL_DEGREE - 1] = [
    // C̄20 — EGM2008
    -0.484_165_143_790_815e-3,
    // C̄30 — EGM2008
    0.957_161_207_093_473e-6,
    // C̄40 — EGM2008
    0.539_965_866_638_991e-6,
    // C̄50 — EGM2008
    0.686_702_913_736_681e-7,
    // C̄60 — EGM2008
    -0.149_953_927_978_527e-6,
];

/// Gravity model of the truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GravityModel {
    /// EGM2008 zonal harmonics to degree 6 + centrifugal (the default truth).
    Egm2008Zonal,
    /// WGS-84 J2 + centrifugal: the navigation's own model (truth = model).
    J2,
    /// Point-mass gravitation + centrifugal (only to test against Kepler's closed form).
    PointMass,
}

impl From<padnav_config::TruthGravity> for GravityModel {
    fn from(g: padnav_config::TruthGravity) -> Self {
        match g {
            padnav_config::TruthGravity::Egm2008Zonal => GravityModel::Egm2008Zonal,
            padnav_config::TruthGravity::Wgs84J2 => GravityModel::J2,
        }
    }
}

/// A gravity field with its constants folded, evaluated 4× per truth substep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Field {
    model: GravityModel,
    /// `J_n aⁿ` for n = 2..=6 (zonal model; J2 model: only n = 2; m^n).
    j_an: [f64; ZONAL_DEGREE - 1],
    mu: f64,
}

impl Field {
    pub fn new(model: GravityModel) -> Field {
        let mut j_an = [0.0; ZONAL_DEGREE - 1];
        let mu = match model {
            GravityModel::Egm2008Zonal => {
                for (i, c) in EGM2008_CBAR_N0.iter().enumerate() {
                    let n = i + 2;
                    // J_n = −√(2n+1) C̄n0 (full normalization of the zonal terms)
                    j_an[i] = -((2 * n + 1) as f64).sqrt() * c * EGM2008_A_M.powi(n as i32);
                }
                EGM2008_GM_M3PS2
            }
            GravityModel::J2 => {
                j_an[0] = J2 * A_M * A_M;
                GM_M3PS2
            }
            GravityModel::PointMass => GM_M3PS2,
        };
        Field { model, j_an, mu }
    }

    pub fn model(&self) -> GravityModel {
        self.model
    }

    /// `J_n` (n = 2..=6) of the field, dimensionless at its reference radius (tests, reports).
    pub fn zonal_j(&self) -> [f64; ZONAL_DEGREE - 1] {
        let a = match self.model {
            GravityModel::Egm2008Zonal => EGM2008_A_M,
            _ => padnav_frames::earth::A_M,
        };
        std::array::from_fn(|i| self.j_an[i] / a.powi(i as i32 + 2))
    }

    /// Gravity (gravitation + centrifugal) in E (m/s²) at ECEF position `r` (m).
    #[inline(always)]
    pub fn gravity_e(&self, r: &Vector3<f64>) -> Vector3<f64> {
        let r2 = r.norm_squared();
        // the division and the square root do not wait for each other
        let inv_r2 = 1.0 / r2;
        let inv_r = r2.sqrt() * inv_r2;
        let c = -self.mu * inv_r2 * inv_r;
        let w2 = W_IE_RADPS * W_IE_RADPS;
        match self.model {
            GravityModel::J2 => {
                // Groves eq. 2.142 rearranged to one division and one independent square root
                // (the constants written out as before issue 20: a J2 truth stays bit for bit)
                let k = 1.5 * J2 * A_M * A_M * inv_r2;
                let zr2 = r.z * r.z * inv_r2;
                let cxy = c * (1.0 + k * (1.0 - 5.0 * zr2));
                Vector3::new(
                    cxy * r.x + w2 * r.x,
                    cxy * r.y + w2 * r.y,
                    c * r.z * (1.0 + k * (3.0 - 5.0 * zr2)),
                )
            }
            GravityModel::PointMass => {
                Vector3::new(c * r.x + w2 * r.x, c * r.y + w2 * r.y, c * r.z)
            }
            GravityModel::Egm2008Zonal => {
                let s = r.z * inv_r;
                let t = s * s;
                let (t2, w3) = (t * t, inv_r2 * inv_r);
                let (t3, w4) = (t2 * t, inv_r2 * inv_r2);
                let (w5, w6) = (w4 * inv_r, w4 * inv_r2);
                // P'_n(s), n = 2..=7, written out (Legendre P_n differentiated; the unit test
                // holds them to Bonnet's recursion, tests/ascent.rs's Jacobi integral to an
                // explicit potential)
                let d2 = 3.0 * s;
                let d3 = 7.5 * t - 1.5;
                let d4 = s * (17.5 * t - 7.5);
                let d5 = 39.375 * t2 - 26.25 * t + 1.875;
                let d6 = s * (86.625 * t2 - 78.75 * t + 13.125);
                let d7 = 187.6875 * t3 - 216.5625 * t2 + 59.0625 * t - 2.1875;
                // J_n aⁿ / rⁿ
                let [k2, k3, k4, k5, k6] = self.j_an;
                let (k2, k3, k4, k5, k6) = (k2 * inv_r2, k3 * w3, k4 * w4, k5 * w5, k6 * w6);
                // Σ J_n (a/r)^n P'_{n+1} and Σ J_n (a/r)^n P'_n
                let sum_r = (k2 * d3 + k3 * d4) + (k4 * d5 + k5 * d6) + k6 * d7;
                let sum_z = (k2 * d2 + k3 * d3) + (k4 * d4 + k5 * d5) + k6 * d6;
                // g = c [r (1 − Σ_r) + e_z r Σ_z], c = −μ/r³
                let cr = c * (1.0 - sum_r);
                Vector3::new(
                    cr * r.x + w2 * r.x,
                    cr * r.y + w2 * r.y,
                    cr * r.z + c * sum_z * (r2 * inv_r),
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use padnav_frames::earth::{geodetic_to_ecef, gravity_e, Geodetic};
    use padnav_frames::units::DEG;

    fn points() -> Vec<Vector3<f64>> {
        [
            (34.43, 0.0),
            (0.0, 300e3),
            (80.0, 1.5e6),
            (-60.0, 700e3),
            (89.9, 10.0),
        ]
        .iter()
        .map(|&(lat, h)| {
            geodetic_to_ecef(&Geodetic {
                lat_rad: lat * DEG,
                lon_rad: 2.2,
                h_m: h,
            })
        })
        .collect()
    }

    #[test]
    fn own_j2_matches_the_shared_model() {
        let f = Field::new(GravityModel::J2);
        for r in points() {
            let (a, b) = (f.gravity_e(&r), gravity_e(&r));
            // same formula, different rounding: a few ulps of |g|
            assert!((a - b).norm() < 1e-15 * b.norm() * 4.0, "{a:?} vs {b:?}");
        }
    }

    /// The zonal field reduced to J2 alone is Groves' closed form: the field's
    /// algebra (identity, powers, signs) checked to ulps against an independent formula.
    #[test]
    fn zonal_field_with_j2_alone_is_the_j2_closed_form() {
        let j2 = Field::new(GravityModel::J2);
        let mut z = Field::new(GravityModel::Egm2008Zonal);
        z.j_an = [j2.j_an[0], 0.0, 0.0, 0.0, 0.0];
        z.mu = j2.mu;
        for r in points() {
            let (a, b) = (z.gravity_e(&r), j2.gravity_e(&r));
            assert!((a - b).norm() < 1e-15 * b.norm() * 8.0, "{a:?} vs {b:?}");
        }
    }

    /// The written-out `P'_n` against Bonnet's recursion `P_{n+1} = ((2n+1) s P_n − n P_{n−1})/(n+1)`
    /// with `P'_{n+1} = (n+1) P_n + s P'_n`, through the whole field: a field whose `J_n` is
    /// one for a single degree isolates that degree's two polynomials.
    #[test]
    fn written_out_polynomials_match_bonnet_s_recursion() {
        let legendre_d = |s: f64| {
            let (mut p, mut dp) = ([0.0; 8], [0.0; 8]);
            p[0] = 1.0;
            p[1] = s;
            dp[1] = 1.0;
            for n in 1..7 {
                let nf = n as f64;
                p[n + 1] = ((2.0 * nf + 1.0) * s * p[n] - nf * p[n - 1]) / (nf + 1.0);
                dp[n + 1] = (nf + 1.0) * p[n] + s * dp[n];
            }
            dp
        };
        for n in 2..=ZONAL_DEGREE {
            let mut f = Field::new(GravityModel::Egm2008Zonal);
            f.j_an = [0.0; ZONAL_DEGREE - 1];
            f.j_an[n - 2] = 1.0;
            f.mu = 1.0;
            for s in [-0.97f64, -0.4, 0.0, 0.13, 0.5654, 0.99] {
                // on the unit sphere: g + centrifugal = −[r̂ (1 − P'_{n+1}) + e_z P'_n]
                let r = Vector3::new((1.0 - s * s).sqrt(), 0.0, s);
                let w2 = W_IE_RADPS * W_IE_RADPS;
                let g = f.gravity_e(&r) - Vector3::new(w2 * r.x, 0.0, 0.0);
                let dp = legendre_d(s);
                let want = -(r * (1.0 - dp[n + 1]) + Vector3::z() * dp[n]);
                assert!((g - want).norm() < 1e-12, "n {n} s {s}: {g:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn j_n_from_the_normalized_coefficients() {
        let j = Field::new(GravityModel::Egm2008Zonal).zonal_j();
        // J2 = 1.0826e-3, J3 = −2.53e-6, J4 = −1.62e-6 (the values every text quotes)
        assert!((j[0] - 1.082_626_17e-3).abs() < 1e-11);
        assert!((j[1] + 2.532_41e-6).abs() < 1e-11);
        assert!((j[2] + 1.619_90e-6).abs() < 1e-11);
    }
}
