//! The reference attitude `C_ref` of fine alignment (ALGORITHMS.md step 1): tilt from the
//! specific force summed over a sliding window of Δv, azimuth from the optical measurement.
//!
//! `C_ref = M · R_z(ψ) · L(d^B)` where
//! - `L = R_y(θ) R_x(φ)` is the levelling rotation built *directly* from the unit vector
//!   `d^B = −f̄/|f̄|` (the local vertical, down, in B): the third row of `C_B^N` is `d^Bᵀ`, so
//!   `sin θ = −d_x`, `cos θ = √(d_y² + d_z²)`, `sin φ = d_y / cos θ`, `cos φ = d_z / cos θ` —
//!   two square roots and two divisions, no atan2/sincos in the 100 Hz path;
//! - `R_z(ψ)` is the optical azimuth (its sin/cos computed once per new measurement);
//! - `M` is the fixed small rotation that takes the N down axis to the direction of local
//!   gravity `g^N/|g^N|` (the J2 model's 0.45″ deflection at Naro): with it, the estimate
//!   whose `Ĉ f̄` is antiparallel to `g^N` is level in the geodetic N frame. (The azimuth is
//!   applied before `M`, so for a body tilted by τ the Euler yaw of `C_ref` differs from
//!   ψ by ≈ |M|·τ: 2e-6 rad × τ, i.e. 1e-9 rad for a pad tilt of 100″, 0.016″ at 2°.)

use nalgebra::{Matrix3, Vector3};
use padnav_frames::rot::exp_so3;

/// Sliding window of Δv increments in B, as a ring of `(Δv, intervals)`, so a lost sample
/// (one increment spanning several intervals) keeps the window's time span consistent.
#[derive(Debug, Clone)]
pub(crate) struct TiltWindow {
    dv: Vec<Vector3<f64>>,
    intervals: Vec<u64>,
    head: usize,
    len: usize,
    sum_dv: Vector3<f64>,
    sum_intervals: u64,
    window: u64,
}

impl TiltWindow {
    /// A window spanning `window` nominal sample intervals (allocates once, here).
    pub(crate) fn new(window: u64) -> Self {
        let window = window.max(1);
        // Every entry spans ≥ 1 interval: `window` entries plus the one being pushed.
        let cap = usize::try_from(window).unwrap_or(usize::MAX / 64) + 1;
        TiltWindow {
            dv: vec![Vector3::zeros(); cap],
            intervals: vec![0; cap],
            head: 0,
            len: 0,
            sum_dv: Vector3::zeros(),
            sum_intervals: 0,
            window,
        }
    }

    /// The window's length (nominal intervals).
    pub(crate) fn span(&self) -> u64 {
        self.window
    }

    /// Empty the window (after a restore it refills before the loop uses it again).
    pub(crate) fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
        self.sum_dv = Vector3::zeros();
        self.sum_intervals = 0;
    }

    #[inline]
    fn pop_oldest(&mut self) {
        self.sum_dv -= self.dv[self.head];
        self.sum_intervals -= self.intervals[self.head];
        // wrap by comparison: an integer `%` costs more than the rest of the push
        self.head += 1;
        if self.head == self.dv.len() {
            self.head = 0;
        }
        self.len -= 1;
    }

    /// Add one increment spanning `n ≥ 1` intervals; drop the oldest entries while the
    /// rest still span the window.
    #[inline]
    pub(crate) fn push(&mut self, dv_b_mps: &Vector3<f64>, n: u64) {
        let cap = self.dv.len();
        if self.len == cap {
            self.pop_oldest();
        }
        let mut idx = self.head + self.len;
        if idx >= cap {
            idx -= cap;
        }
        self.dv[idx] = *dv_b_mps;
        self.intervals[idx] = n;
        self.len += 1;
        self.sum_dv += dv_b_mps;
        self.sum_intervals += n;
        while self.len > 1 && self.sum_intervals - self.intervals[self.head] >= self.window {
            self.pop_oldest();
        }
    }

    /// Whether the window spans its full length.
    #[inline]
    pub(crate) fn full(&self) -> bool {
        self.sum_intervals >= self.window
    }

    /// Summed Δv (m/s, B) over exactly the window's length (once full), and the number of
    /// intervals it spans. When the oldest entry spans several intervals (a lost sample) and
    /// only part of it falls inside the window, that part is taken as the matching fraction
    /// of its Δv (the velocity interpolated linearly across the gap), so the window keeps
    /// its exact length — which is what nulls a sway whose period divides it.
    #[inline]
    pub(crate) fn sum(&self) -> (Vector3<f64>, u64) {
        let oldest_n = self.intervals[self.head];
        if self.len > 1 && oldest_n > 1 && self.sum_intervals > self.window {
            let inside = self.window - (self.sum_intervals - oldest_n);
            let outside = (oldest_n - inside) as f64 / oldest_n as f64;
            (self.sum_dv - self.dv[self.head] * outside, self.window)
        } else {
            (self.sum_dv, self.sum_intervals)
        }
    }
}

/// Levelling rotation `L = R_y(θ) R_x(φ)` (B → the level frame with B's heading) from a
/// specific force (or its sum; only its direction matters). `None` if it is zero, not
/// finite, or has no component in the y_B–z_B plane (x_B vertical: roll undefined, the
/// 3-2-1 singularity — not a pad attitude).
///
/// With `d = −f/|f|` the third row of `C_B^N`: `sin θ = f_x/|f|`, `cos θ = ρ/|f|`,
/// `sin φ = −f_y/ρ`, `cos φ = −f_z/ρ`, `ρ = √(f_y² + f_z²)`. The two square roots are
/// independent and one division serves both reciprocals, which keeps the dependency chain
/// (and the 100 Hz step) short.
#[inline]
pub(crate) fn level_from_specific_force(f_b: &Vector3<f64>) -> Option<Matrix3<f64>> {
    let rho2 = f_b.y * f_b.y + f_b.z * f_b.z;
    let n2 = f_b.x * f_b.x + rho2;
    let (rho, n) = (rho2.sqrt(), n2.sqrt());
    let inv = 1.0 / (rho * n);
    // ρ = 0 (x_B vertical) makes inv infinite; NaN fails the comparison too
    if !(inv.is_finite() && rho > 1e-9 * n) {
        return None;
    }
    let (inv_rho, inv_n) = (n * inv, rho * inv);
    let (sp, cp) = (f_b.x * inv_n, rho * inv_n);
    let (sr, cr) = (-f_b.y * inv_rho, -f_b.z * inv_rho);
    Some(Matrix3::new(
        cp,
        sr * sp,
        cr * sp,
        0.0,
        cr,
        -sr,
        -sp,
        sr * cp,
        cr * cp,
    ))
}

/// `R_z(ψ)` as a `C_B^N` (pure yaw) from its cosine and sine.
#[inline]
fn yaw_dcm(c: f64, s: f64) -> Matrix3<f64> {
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The fixed part of the reference: deflection rotation `M` and the optical azimuth.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RefFrame {
    /// `M`: N down axis → local gravity direction.
    m: Matrix3<f64>,
    /// `M · R_z(ψ)`, recomputed when a new azimuth arrives.
    a: Matrix3<f64>,
    yaw_rad: Option<f64>,
}

impl RefFrame {
    pub(crate) fn new(g_n_mps2: &Vector3<f64>) -> Self {
        let m = deflection_rotation(g_n_mps2);
        RefFrame {
            m,
            a: m,
            yaw_rad: None,
        }
    }

    /// Set the azimuth reference (rad). Non-finite values are ignored (returns false).
    pub(crate) fn set_yaw(&mut self, yaw_rad: f64) -> bool {
        if !yaw_rad.is_finite() {
            return false;
        }
        if self.yaw_rad != Some(yaw_rad) {
            let (s, c) = yaw_rad.sin_cos();
            self.a = self.m * yaw_dcm(c, s);
            self.yaw_rad = Some(yaw_rad);
        }
        true
    }

    pub(crate) fn yaw(&self) -> Option<f64> {
        self.yaw_rad
    }

    /// `C_ref = M R_z(ψ) L` for the set azimuth (requires one).
    #[inline]
    pub(crate) fn c_ref(&self, level: &Matrix3<f64>) -> Matrix3<f64> {
        self.a * level
    }

    /// `M R_z(ψ) L` for an explicit azimuth (coarse alignment, reports).
    pub(crate) fn c_with_yaw(&self, yaw_rad: f64, level: &Matrix3<f64>) -> Matrix3<f64> {
        let (s, c) = yaw_rad.sin_cos();
        self.m * yaw_dcm(c, s) * level
    }
}

/// Rotation taking the N down axis `e_z` to `u = g/|g|` about the axis `e_z × u`.
fn deflection_rotation(g_n: &Vector3<f64>) -> Matrix3<f64> {
    let n = g_n.norm();
    if !(n > 0.0 && n.is_finite()) {
        return Matrix3::identity();
    }
    let u = g_n / n;
    let axis = Vector3::z().cross(&u);
    let s = axis.norm();
    if s == 0.0 {
        return Matrix3::identity();
    }
    exp_so3(&(axis * (s.atan2(u.z) / s)))
}

/// Attitude error `e = vee((E − Eᵀ)/2)`, `E = C_ref Ĉᵀ` (ALGORITHMS.md), computing only the
/// three needed off-diagonal pairs of `E` (18 multiply-adds).
#[inline]
pub(crate) fn attitude_error_fast(c_ref: &Matrix3<f64>, c_est: &Matrix3<f64>) -> Vector3<f64> {
    let e = |i: usize, j: usize| {
        c_ref[(i, 0)] * c_est[(j, 0)]
            + c_ref[(i, 1)] * c_est[(j, 1)]
            + c_ref[(i, 2)] * c_est[(j, 2)]
    };
    Vector3::new(
        0.5 * (e(2, 1) - e(1, 2)),
        0.5 * (e(0, 2) - e(2, 0)),
        0.5 * (e(1, 0) - e(0, 1)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use padnav_frames::rot::{attitude_error, dcm_from_euler321, euler321_from_dcm};
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn level_matches_euler_roll_pitch(r in -1.4f64..1.4, p in -1.4f64..1.4, y in -3.0f64..3.0, g in 9.0f64..10.0) {
            let c = dcm_from_euler321(r, p, y);
            // f^B = C_N^B (−g e_z) for a stationary body
            let f = c.transpose() * Vector3::new(0.0, 0.0, -g);
            let l = level_from_specific_force(&f).unwrap();
            let frame = RefFrame::new(&Vector3::new(0.0, 0.0, g));
            let c2 = frame.c_with_yaw(y, &l);
            prop_assert!((c2 - c).abs().max() < 1e-12);
        }

        #[test]
        fn fast_error_equals_shared_definition(a in -0.01f64..0.01, b in -0.01f64..0.01, cz in -0.01f64..0.01, y in -3.0f64..3.0) {
            let c_est = dcm_from_euler321(0.1, -0.2, y);
            let c_ref = exp_so3(&Vector3::new(a, b, cz)) * c_est;
            prop_assert!((attitude_error_fast(&c_ref, &c_est) - attitude_error(&c_ref, &c_est)).norm() < 1e-16);
        }
    }

    #[test]
    fn deflection_is_compensated() {
        // Gravity tilted 2e-6 rad toward north: a body level in N sees f with a north part;
        // the reference built from it must be level in N (not in the gravity frame).
        let g = Vector3::new(9.8 * 2e-6, 0.0, 9.8);
        let frame = RefFrame::new(&g);
        let f = -g; // B = N
        let l = level_from_specific_force(&f).unwrap();
        let (r, p, _) = euler321_from_dcm(&frame.c_with_yaw(0.0, &l));
        assert!(r.abs() < 1e-15 && p.abs() < 1e-15, "{r:e} {p:e}");
        // without M the pitch would read the deflection
        let (_, p_raw, _) = euler321_from_dcm(&l);
        assert!((p_raw + 2e-6).abs() < 1e-12);
    }

    #[test]
    fn window_keeps_its_time_span_across_gaps() {
        let mut w = TiltWindow::new(100);
        for _ in 0..150 {
            w.push(&Vector3::new(1.0, 0.0, 0.0), 1);
        }
        assert_eq!(w.sum().1, 100);
        assert!((w.sum().0.x - 100.0).abs() < 1e-12);
        // a gap of 5 intervals carrying 5 intervals' worth of Δv
        w.push(&Vector3::new(5.0, 0.0, 0.0), 5);
        assert_eq!(w.sum().1, 100);
        assert!((w.sum().0.x - 100.0).abs() < 1e-12);
        // when the gap entry is the oldest, only its share inside the window counts
        for _ in 0..97 {
            w.push(&Vector3::new(1.0, 0.0, 0.0), 1);
        }
        let (s, n) = w.sum();
        assert_eq!(n, 100);
        assert!((s.x - 100.0).abs() < 1e-12);
        // one increment longer than the whole window: it alone is the window
        w.push(&Vector3::new(300.0, 0.0, 0.0), 300);
        assert_eq!(w.sum().1, 300);
        assert!(w.full());
        w.clear();
        assert!(!w.full());
    }
}
