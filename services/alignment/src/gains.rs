//! PI gain design, both directions (ALGORITHMS.md "Fine alignment: PI loop").
//!
//! Without the LPF the single-axis error dynamics are `s² + K1 s + K2`, so `K1 = 2ζω_n`,
//! `K2 = ω_n²`. The first-order LPF (time constant τ) on the error makes the loop
//! `τs³ + s² + K1 s + K2`, stable only for `τ < K1/K2` (Routh). To keep ζ and ω_n exactly
//! with τ > 0, place the poles at `−p` and the desired pair:
//! `τ(s + p)(s² + 2ζω_n s + ω_n²)`, which matches the `s²` coefficient 1 for
//! `p = 1/τ − 2ζω_n`, giving `K1' = τ(ω_n² + 2ζω_n p)` and `K2' = τ p ω_n²`.

use nalgebra::{Complex, Matrix2, Matrix3};
use std::f64::consts::TAU;
use std::fmt;

/// Errors of the gain design.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GainError {
    #[error("{name} = {value} must be finite and > 0")]
    NotPositive { name: &'static str, value: f64 },
    #[error("lpf tau = {tau_s} s must be finite and ≥ 0")]
    BadTau { tau_s: f64 },
    #[error(
        "lpf tau = {tau_s} s is too long to keep the design: the compensated form needs \
         tau < 1/(2 zeta wn) = {limit_s:.3} s (real pole 1/tau − 2 zeta wn must be > 0)"
    )]
    TauTooLong { tau_s: f64, limit_s: f64 },
}

/// How the loop bandwidth is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bandwidth {
    /// Natural period `2π/ω_n` (s).
    PeriodS(f64),
    /// Natural frequency ω_n (rad/s).
    WnRadps(f64),
}

/// A gain design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainDesign {
    pub wn_radps: f64,
    pub zeta: f64,
    pub period_s: f64,
    pub tau_s: f64,
    /// Uncompensated gains `K1 = 2ζω_n` (1/s), `K2 = ω_n²` (1/s²).
    pub k1: f64,
    pub k2: f64,
    /// τ-compensated gains (equal to K1, K2 when τ = 0).
    pub k1_comp: f64,
    pub k2_comp: f64,
    /// Real pole `−p` of the compensated loop (rad/s; `None` for τ = 0).
    pub real_pole_radps: Option<f64>,
}

/// Design K1, K2 (and the τ-compensated K1', K2') from bandwidth, damping and LPF τ.
pub fn design(bw: Bandwidth, zeta: f64, tau_s: f64) -> Result<GainDesign, GainError> {
    let wn = match bw {
        Bandwidth::PeriodS(p) => {
            positive("period_s", p)?;
            TAU / p
        }
        Bandwidth::WnRadps(w) => w,
    };
    positive("wn", wn)?;
    positive("zeta", zeta)?;
    if !(tau_s.is_finite() && tau_s >= 0.0) {
        return Err(GainError::BadTau { tau_s });
    }
    let k1 = 2.0 * zeta * wn;
    let k2 = wn * wn;
    let (k1c, k2c, pole) = if tau_s == 0.0 {
        (k1, k2, None)
    } else {
        let p = 1.0 / tau_s - 2.0 * zeta * wn;
        if p <= 0.0 {
            return Err(GainError::TauTooLong {
                tau_s,
                limit_s: 1.0 / (2.0 * zeta * wn),
            });
        }
        (
            tau_s * (wn * wn + 2.0 * zeta * wn * p),
            tau_s * p * wn * wn,
            Some(-p),
        )
    };
    Ok(GainDesign {
        wn_radps: wn,
        zeta,
        period_s: TAU / wn,
        tau_s,
        k1,
        k2,
        k1_comp: k1c,
        k2_comp: k2c,
        real_pole_radps: pole,
    })
}

fn positive(name: &'static str, value: f64) -> Result<(), GainError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(GainError::NotPositive { name, value })
    }
}

/// A closed-loop pole with its damping and natural frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pole {
    pub s: Complex<f64>,
    /// `−Re(s)/|s|`.
    pub zeta: f64,
    /// `|s|` (rad/s).
    pub wn_radps: f64,
}

/// Analysis of given gains.
#[derive(Debug, Clone, PartialEq)]
pub struct GainReport {
    pub k1: f64,
    pub k2: f64,
    pub tau_s: f64,
    /// Of the ideal second-order loop `s² + K1 s + K2`: `ζ = K1/(2√K2)`, `ω_n = √K2`.
    pub zeta: f64,
    pub wn_radps: f64,
    /// `2π/ω_n` (s).
    pub period_s: f64,
    /// `4/(ζω_n)` (s).
    pub settling_2pct_s: f64,
    /// Stability limit of the LPF time constant, `K1/K2` (s).
    pub tau_limit_s: f64,
    /// Poles of `τs³ + s² + K1 s + K2` (of `s² + K1 s + K2` when τ = 0), from the
    /// eigenvalues of the companion matrix, sorted by imaginary part (descending).
    pub poles: Vec<Pole>,
    /// Whether every pole is in the open left half plane.
    pub stable: bool,
}

impl GainReport {
    /// The complex pair with positive imaginary part, if any.
    pub fn complex_pair(&self) -> Option<Pole> {
        self.poles.iter().copied().find(|p| p.s.im > 0.0)
    }
    /// The real pole, if any (τ > 0 with an oscillatory pair).
    pub fn real_pole(&self) -> Option<Pole> {
        self.poles.iter().copied().find(|p| p.s.im == 0.0)
    }
}

/// Analyse gains K1, K2 with LPF time constant τ (0 = no LPF).
pub fn analyze(k1: f64, k2: f64, tau_s: f64) -> Result<GainReport, GainError> {
    positive("k1", k1)?;
    positive("k2", k2)?;
    if !(tau_s.is_finite() && tau_s >= 0.0) {
        return Err(GainError::BadTau { tau_s });
    }
    let zeta = k1 / (2.0 * k2.sqrt());
    let wn = k2.sqrt();
    let eig: Vec<Complex<f64>> = if tau_s > 0.0 {
        // s³ + (1/τ)s² + (K1/τ)s + K2/τ: companion matrix
        let (a2, a1, a0) = (1.0 / tau_s, k1 / tau_s, k2 / tau_s);
        let c = Matrix3::new(-a2, -a1, -a0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        c.complex_eigenvalues().iter().copied().collect()
    } else {
        let c = Matrix2::new(-k1, -k2, 1.0, 0.0);
        c.complex_eigenvalues().iter().copied().collect()
    };
    let mut poles: Vec<Pole> = eig
        .into_iter()
        .map(|s| {
            // a real pole's imaginary part comes out as an exact 0 or rounding noise
            let s = if s.im.abs() < 1e-12 * s.norm().max(1e-300) {
                Complex::new(s.re, 0.0)
            } else {
                s
            };
            let m = s.norm();
            Pole {
                s,
                zeta: if m > 0.0 { -s.re / m } else { 1.0 },
                wn_radps: m,
            }
        })
        .collect();
    poles.sort_by(|a, b| b.s.im.total_cmp(&a.s.im));
    let stable = poles.iter().all(|p| p.s.re < 0.0);
    Ok(GainReport {
        k1,
        k2,
        tau_s,
        zeta,
        wn_radps: wn,
        period_s: TAU / wn,
        settling_2pct_s: 4.0 / (zeta * wn),
        tau_limit_s: k1 / k2,
        poles,
        stable,
    })
}

impl fmt::Display for GainDesign {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "design: wn = {:.6} rad/s (period {:.1} s), zeta = {:.3}, lpf tau = {} s",
            self.wn_radps, self.period_s, self.zeta, self.tau_s
        )?;
        writeln!(f, "  K1 = 2 zeta wn  = {:.6} 1/s", self.k1)?;
        writeln!(f, "  K2 = wn^2       = {:.8} 1/s^2", self.k2)?;
        if let Some(p) = self.real_pole_radps {
            writeln!(
                f,
                "  tau-compensated: K1' = {:.6} 1/s, K2' = {:.8} 1/s^2 (real pole {:.5} rad/s)",
                self.k1_comp, self.k2_comp, p
            )?;
        }
        Ok(())
    }
}

impl fmt::Display for GainReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "gains K1 = {} 1/s, K2 = {} 1/s^2, lpf tau = {} s",
            self.k1, self.k2, self.tau_s
        )?;
        writeln!(f, "  second-order loop s^2 + K1 s + K2 (no LPF):")?;
        writeln!(f, "    damping zeta          {:.3}", self.zeta)?;
        writeln!(f, "    natural freq wn       {:.6} rad/s", self.wn_radps)?;
        writeln!(f, "    natural period        {:.1} s", self.period_s)?;
        writeln!(f, "    2% settling 4/(z wn)  {:.1} s", self.settling_2pct_s)?;
        writeln!(
            f,
            "  tau stability limit     {:.1} s (K1/K2)",
            self.tau_limit_s
        )?;
        if self.tau_s > 0.0 {
            writeln!(
                f,
                "  closed-loop poles of tau s^3 + s^2 + K1 s + K2 ({}):",
                if self.stable { "stable" } else { "UNSTABLE" }
            )?;
        } else {
            writeln!(
                f,
                "  closed-loop poles ({}):",
                if self.stable { "stable" } else { "UNSTABLE" }
            )?;
        }
        for p in &self.poles {
            writeln!(
                f,
                "    {:+.6} {:+.6}i  (zeta {:.3}, wn {:.6} rad/s)",
                p.s.re, p.s.im, p.zeta, p.wn_radps
            )?;
        }
        if self.tau_s > 0.0 {
            if let Some(p) = self.complex_pair() {
                writeln!(
                    f,
                    "  with the LPF: zeta {:.3}, wn {:.6} rad/s (period {:.1} s)",
                    p.zeta,
                    p.wn_radps,
                    TAU / p.wn_radps
                )?;
            }
        }
        Ok(())
    }
}

/// Gains of one interval of a fine alignment: attitude K1, K2 (τ-compensated where
/// scheduled) and vertical K1v, K2v.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    pub k1: f64,
    pub k2: f64,
    pub k1v: f64,
    pub k2v: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn design_roundtrips_through_analysis() {
        let d = design(Bandwidth::PeriodS(200.0), 0.7, 0.0).unwrap();
        let a = analyze(d.k1, d.k2, 0.0).unwrap();
        assert!((a.zeta - 0.7).abs() < 1e-12 && (a.period_s - 200.0).abs() < 1e-9);
        let pair = a.complex_pair().unwrap();
        assert!((pair.zeta - 0.7).abs() < 1e-9 && (pair.wn_radps - d.wn_radps).abs() < 1e-12);
        assert!(design(Bandwidth::WnRadps(-1.0), 0.7, 0.0).is_err());
        assert!(matches!(
            design(Bandwidth::PeriodS(200.0), 0.7, 30.0),
            Err(GainError::TauTooLong { .. })
        ));
    }

    #[test]
    fn lpf_beyond_the_routh_limit_is_unstable() {
        // τ < K1/K2 ⇔ stable (Routh on τs³ + s² + K1 s + K2)
        let (k1, k2) = (0.04397, 0.00098651);
        let lim = k1 / k2;
        assert!(analyze(k1, k2, 0.99 * lim).unwrap().stable);
        assert!(!analyze(k1, k2, 1.01 * lim).unwrap().stable);
    }
}
