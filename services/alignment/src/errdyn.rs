//! The PI loops' linear error dynamics, one interval at a time (ALGORITHMS.md steps 2–6 with
//! the attitude and vertical channels decoupled per axis): what the gain schedule is designed
//! on ([`crate::schedule`]) and what the PI loops' covariance is propagated with
//! ([`crate::covariance`]). Plain 3 × 3 arrays: no allocation.

use crate::gains::Gains;

pub(crate) type M3 = [[f64; 3]; 3];

pub(crate) fn mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

pub(crate) fn mul_v(a: &M3, v: &[f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2])
}

/// `A P Aᵀ`.
pub(crate) fn sandwich(a: &M3, p: &M3) -> M3 {
    let ap = mul(a, p);
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = ap[i][0] * a[j][0] + ap[i][1] * a[j][1] + ap[i][2] * a[j][2];
        }
    }
    c
}

pub(crate) const I3: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// One interval of the attitude loop's error dynamics, per N axis, state
/// `[ε', δb, e_f]` (ε' the attitude error less the gyro quantization residual) and the
/// reference offset r as input, in the order the loop computes (ALGORITHMS.md steps 2–5):
/// `e_f ← (1−α) e_f + α (r − ε')`, `δb ← δb − K2 T e_f`, `ε' ← ε' − T δb + K1 T e_f`.
pub(crate) fn attitude_step(g: &Gains, alpha: f64, dt: f64) -> (M3, [f64; 3]) {
    let (k1t, k2t) = (g.k1 * dt, g.k2 * dt);
    let a = alpha;
    let ef = [-a, 0.0, 1.0 - a];
    let db = [k2t * a, 1.0, -k2t * (1.0 - a)];
    let eps = [
        1.0 - dt * db[0] + k1t * ef[0],
        -dt,
        -dt * db[2] + k1t * ef[2],
    ];
    let u_ef = a;
    let u_db = -k2t * a;
    let u_eps = -dt * u_db + k1t * u_ef;
    ([eps, db, ef], [u_eps, u_db, u_ef])
}

/// One interval of the vertical channel, state `[V̂_z, δb_av, ρ]` with ρ the previous
/// sample's velocity-count residual (m/s) and the new residual ρ' as input:
/// `V̂ ← (1 − K1v T) V̂ − T δb + ρ − ρ'`, `δb ← δb + K2v T V̂`, `ρ ← ρ'`.
pub(crate) fn vertical_step(g: &Gains, dt: f64) -> (M3, [f64; 3]) {
    let (k1t, k2t) = (g.k1v * dt, g.k2v * dt);
    let v = [1.0 - k1t, -dt, 1.0];
    let b = [k2t * v[0], 1.0 + k2t * v[1], k2t * v[2]];
    ([v, b, [0.0, 0.0, 0.0]], [-1.0, -k2t, 1.0])
}
