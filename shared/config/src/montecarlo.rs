//! `[montecarlo]`: the distributions a `padnav montecarlo` campaign draws each run from.
//!
//! Every σ is a 1σ value in edge units (deg/h, µg, arcsec); a draw is the scenario's own
//! value plus a zero-mean Gaussian of that σ, so the scenario's `[imu]` biases and
//! `[alignment] initial_error_arcsec` are the means of the campaign (set them to 0 for a
//! zero-mean population). Sway direction and phase are drawn uniformly or kept fixed.
//! The sensor noise levels are the `[imu]` ARW/VRW keys; each run draws its own noise
//! realization (and its own optical error) from its own seed.
//!
//! ```toml
//! [montecarlo]
//! seed = 1                                        # campaign seed
//! gyro_bias_sigma_degph = [0.2, 0.4, 0.5]         # 1σ per S axis (deg/h)
//! accel_bias_sigma_ug = [50.0, 50.0, 40.0]        # 1σ per S axis (µg)
//! initial_error_sigma_arcsec = [25.0, 50.0, 40.0] # 1σ roll, pitch, yaw at fine start (arcsec)
//! optical_azimuth_sigma_arcsec = 2.0              # 1σ; default: [optical] azimuth_sigma_arcsec
//! sway_direction = "uniform"                      # "uniform" (N, E, S, W) | "fixed"
//! sway_phase = "uniform"                          # "uniform" in [0°, 360°) | "fixed"
//! ```

use crate::{range, ConfigError};
use serde::{Deserialize, Serialize};

/// How a sway parameter varies over the campaign.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Spread {
    /// The scenario's `[pad.sway]` value in every run.
    Fixed,
    /// Drawn uniformly each run.
    Uniform,
}

/// `[montecarlo]`: 1σ values of the per-run draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MonteCarlo {
    /// Campaign seed: run `i` draws from a ChaCha stream of (seed, i).
    pub seed: u64,
    /// 1σ of the gyro bias per S axis, about `[imu] gyro_bias_degph` (deg/h).
    pub gyro_bias_sigma_degph: [f64; 3],
    /// 1σ of the accelerometer bias per S axis, about `[imu] accel_bias_ug` (µg).
    pub accel_bias_sigma_ug: [f64; 3],
    /// 1σ of the roll, pitch, yaw error applied at the start of fine alignment, about
    /// `[alignment] initial_error_arcsec` (arcsec).
    pub initial_error_sigma_arcsec: [f64; 3],
    /// 1σ of the theodolite azimuth error (arcsec); absent: `[optical] azimuth_sigma_arcsec`.
    pub optical_azimuth_sigma_arcsec: Option<f64>,
    /// Sway direction: `uniform` over north, east, south, west (the sway model moves along
    /// north or east; the sign is half a period of phase), or the scenario's `[pad.sway] axis`.
    pub sway_direction: Spread,
    /// Sway phase at power-on: `uniform` in [0°, 360°), or the scenario's `[pad.sway] phase_deg`.
    pub sway_phase: Spread,
}

impl Default for MonteCarlo {
    fn default() -> Self {
        // The paper's error magnitudes (ALGORITHMS.md "The paper's simulation") taken as 1σ:
        // b_g^S = (0.2, −0.4, 0.5) deg/h, b_a^S = (50, 50, 40) µg, initial error
        // (25, 50, −40) arcsec; theodolite σ 2 arcsec (ALGORITHMS.md "Coarse alignment").
        MonteCarlo {
            seed: 1,
            gyro_bias_sigma_degph: [0.2, 0.4, 0.5],
            accel_bias_sigma_ug: [50.0, 50.0, 40.0],
            initial_error_sigma_arcsec: [25.0, 50.0, 40.0],
            optical_azimuth_sigma_arcsec: None,
            sway_direction: Spread::Uniform,
            sway_phase: Spread::Uniform,
        }
    }
}

impl MonteCarlo {
    /// Check every σ against its allowed range; errors name the key.
    pub fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        let o = origin;
        for k in 0..3 {
            range(
                o,
                &format!("montecarlo.gyro_bias_sigma_degph[{k}]"),
                self.gyro_bias_sigma_degph[k],
                0.0,
                10.0,
                "deg/h (1σ)",
            )?;
            range(
                o,
                &format!("montecarlo.accel_bias_sigma_ug[{k}]"),
                self.accel_bias_sigma_ug[k],
                0.0,
                1000.0,
                "µg (1σ)",
            )?;
            range(
                o,
                &format!("montecarlo.initial_error_sigma_arcsec[{k}]"),
                self.initial_error_sigma_arcsec[k],
                0.0,
                3600.0,
                "arcsec (1σ)",
            )?;
        }
        if let Some(s) = self.optical_azimuth_sigma_arcsec {
            range(
                o,
                "montecarlo.optical_azimuth_sigma_arcsec",
                s,
                0.0,
                3600.0,
                "arcsec (1σ)",
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::Scenario;

    #[test]
    fn defaults_are_the_papers_magnitudes() {
        let s = Scenario::from_toml("", "t").unwrap();
        assert_eq!(s.montecarlo.accel_bias_sigma_ug, [50.0, 50.0, 40.0]);
        assert_eq!(s.montecarlo.optical_azimuth_sigma_arcsec, None);
        let s = Scenario::from_toml(
            "[montecarlo]\nsway_phase = \"fixed\"\noptical_azimuth_sigma_arcsec = 3.0\n",
            "t",
        )
        .unwrap();
        assert_eq!(s.montecarlo.sway_phase, super::Spread::Fixed);
        assert_eq!(s.montecarlo.optical_azimuth_sigma_arcsec, Some(3.0));
    }

    #[test]
    fn section_round_trips_through_toml() {
        // `padnav run` hands the services the scenario as TOML text
        let mut s = Scenario::default();
        s.montecarlo.optical_azimuth_sigma_arcsec = Some(1.5);
        s.montecarlo.sway_direction = super::Spread::Fixed;
        let text = toml::to_string(&s).unwrap();
        assert_eq!(Scenario::from_toml(&text, "t").unwrap(), s);
        let text = toml::to_string(&Scenario::default()).unwrap();
        assert_eq!(
            Scenario::from_toml(&text, "t").unwrap(),
            Scenario::default()
        );
    }

    #[test]
    fn unknown_key_and_negative_sigma_name_the_key() {
        let e = Scenario::from_toml("[montecarlo]\ngyro_sigma = 1.0\n", "mc.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("gyro_sigma") && e.contains("mc.toml"), "{e}");
        let e = Scenario::from_toml(
            "[montecarlo]\naccel_bias_sigma_ug = [50.0, -1.0, 40.0]\n",
            "mc.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("montecarlo.accel_bias_sigma_ug[1]") && e.contains("[0, 1000]"),
            "{e}"
        );
        let e = Scenario::from_toml(
            "[montecarlo]\noptical_azimuth_sigma_arcsec = -2.0\n",
            "mc.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("montecarlo.optical_azimuth_sigma_arcsec"), "{e}");
        let e = Scenario::from_toml("[montecarlo]\nsway_phase = \"random\"\n", "mc.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("random"), "{e}");
    }
}
