//! `[gps]`: the simulated GPS receiver the sensor service publishes on `gps/fix` — the flight
//! test's reference (the paper's Figs. 17–20 compare the INS with a GPS whose position
//! error is under 100 m RMS). The navigation does not use it: the paper's INS flies unaided.
//!
//! Error model, per axis of the true position's local NED, drawn at every fix epoch from
//! the run's seed (its own stream): position = truth + b + w, velocity = truth + u, with
//! `w ~ N(0, position_noise_m²)` and `u ~ N(0, velocity_noise_mps²)` white, and `b` a
//! stationary first-order Gauss-Markov bias, `b₀ ~ N(0, position_bias_m²)`,
//! `b_{k+1} = φ b_k + √(1−φ²) position_bias_m n_k`, `φ = exp(−Δt/position_bias_tau_s)`.
//! Its 1σ per axis is `√(position_noise_m² + position_bias_m²)` (the receiver's claimed
//! position 1σ); the default gives √(10² + 20²) = 22.4 m per axis, 38.7 m 3-D RMS: inside the
//! paper's < 100 m. The draws go on through an outage (the errors after one do not depend
//! on it); during an outage the receiver publishes no-fix messages.

use crate::ConfigError;
use serde::{Deserialize, Serialize};

/// Highest fix rate: 10 Hz, a high-dynamics receiver's (the 1–10 Hz).
pub const MAX_GPS_RATE_HZ: f64 = 10.0;
/// Longest latency from the fix epoch to its publication: 1 s (a receiver outputs its
/// solution within one epoch; the sensor holds the pending fixes in a fixed ring of
/// [`MAX_PENDING_FIXES`]).
pub const MAX_GPS_LATENCY_S: f64 = 1.0;
/// Pending fixes the sensor holds: `MAX_GPS_RATE_HZ · MAX_GPS_LATENCY_S + 1` = 11, rounded up.
pub const MAX_PENDING_FIXES: usize = 16;

/// `[gps]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gps {
    /// Simulate the receiver (the sim source); off: nothing on `gps/fix`.
    pub enabled: bool,
    /// Fix rate (Hz), in [1, 10]; `imu.rate_hz` must be a whole multiple (the fix epochs
    /// lie on the IMU's sample grid). Default 1 Hz: a standard receiver's navigation rate
    /// (the NMEA default), and what Figs. 17–20 need over a 540 s ascent.
    pub rate_hz: f64,
    /// From the fix epoch to its publication (s), in [0, 1].
    pub latency_s: f64,
    /// 1σ of the white position noise per axis N, E, D (m).
    pub position_noise_m: f64,
    /// 1σ of the white velocity noise per axis N, E, D (m/s).
    pub velocity_noise_mps: f64,
    /// 1σ of the slowly varying (first-order Gauss-Markov) position bias per axis (m).
    pub position_bias_m: f64,
    /// Correlation time of that bias (s).
    pub position_bias_tau_s: f64,
    /// Satellites the fixes report (a fix needs at least 4).
    pub satellites: u32,
    /// Outages: windows `[start_s, end_s)` of mission time (s since power-on) without a fix.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub outages: Vec<[f64; 2]>,
}

impl Default for Gps {
    fn default() -> Self {
        Gps {
            enabled: true,
            rate_hz: 1.0,
            latency_s: 0.1,
            position_noise_m: 10.0,
            velocity_noise_mps: 0.1,
            position_bias_m: 20.0,
            position_bias_tau_s: 300.0,
            satellites: 8,
            outages: Vec::new(),
        }
    }
}

impl Gps {
    /// The receiver's claimed 1σ of its position error per axis (m).
    pub fn position_sigma_m(&self) -> f64 {
        self.position_noise_m.hypot(self.position_bias_m)
    }

    /// Whether mission time `t_s` lies in an outage.
    pub fn in_outage(&self, t_s: f64) -> bool {
        self.outages.iter().any(|w| t_s >= w[0] && t_s < w[1])
    }

    pub(crate) fn validate(&self, o: &str, imu_rate_hz: f64) -> Result<(), ConfigError> {
        crate::range(o, "gps.rate_hz", self.rate_hz, 1.0, MAX_GPS_RATE_HZ, "Hz")?;
        let ratio = imu_rate_hz / self.rate_hz;
        if (ratio - ratio.round()).abs() > 1e-9 {
            return Err(ConfigError::Invalid {
                origin: o.into(),
                key: "gps.rate_hz".into(),
                message: format!(
                    "imu.rate_hz ({imu_rate_hz} Hz) must be a whole multiple of it (the fix epochs lie on the IMU's sample grid)"
                ),
            });
        }
        crate::range(
            o,
            "gps.latency_s",
            self.latency_s,
            0.0,
            MAX_GPS_LATENCY_S,
            "s",
        )?;
        crate::range(
            o,
            "gps.position_noise_m",
            self.position_noise_m,
            0.0,
            1000.0,
            "m",
        )?;
        crate::range(
            o,
            "gps.velocity_noise_mps",
            self.velocity_noise_mps,
            0.0,
            100.0,
            "m/s",
        )?;
        crate::range(
            o,
            "gps.position_bias_m",
            self.position_bias_m,
            0.0,
            1000.0,
            "m",
        )?;
        crate::range(
            o,
            "gps.position_bias_tau_s",
            self.position_bias_tau_s,
            1.0,
            1e6,
            "s",
        )?;
        crate::range(
            o,
            "gps.satellites",
            f64::from(self.satellites),
            4.0,
            32.0,
            "(a fix needs 4)",
        )?;
        for (i, w) in self.outages.iter().enumerate() {
            if !(w[0].is_finite() && w[1].is_finite() && w[0] >= 0.0 && w[1] > w[0]) {
                return Err(ConfigError::Invalid {
                    origin: o.into(),
                    key: format!("gps.outages[{i}]"),
                    message: format!(
                        "[{}, {}] is not a window [start_s, end_s) with 0 <= start_s < end_s",
                        w[0], w[1]
                    ),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::load_error;

    #[test]
    fn bad_values_name_their_key() {
        for (text, key) in [
            ("[gps]\nrate_hz = 0.5\n", "gps.rate_hz"),
            ("[gps]\nrate_hz = 3.0\n", "gps.rate_hz"),
            ("[gps]\nlatency_s = 2.0\n", "gps.latency_s"),
            ("[gps]\nposition_noise_m = -1.0\n", "gps.position_noise_m"),
            (
                "[gps]\nvelocity_noise_mps = 1e9\n",
                "gps.velocity_noise_mps",
            ),
            (
                "[gps]\nposition_bias_tau_s = 0.0\n",
                "gps.position_bias_tau_s",
            ),
            ("[gps]\nsatellites = 3\n", "gps.satellites"),
            ("[gps]\noutages = [[5.0, 2.0]]\n", "gps.outages[0]"),
            ("[gps]\nrate = 1.0\n", "rate"),
        ] {
            let e = load_error(text, "t");
            assert!(e.contains(key), "{text}: {e}");
        }
        // the default: √(10² + 20²) = 22.4 m per axis, 38.7 m 3-D RMS, inside the paper's
        // < 100 m
        let g = super::Gps::default();
        assert!((3.0f64.sqrt() * g.position_sigma_m() - 38.73).abs() < 0.01);
    }
}
