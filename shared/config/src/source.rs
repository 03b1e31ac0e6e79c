//! `[sensor]`: where the sensor service's samples come from — the simulator (default) or a
//! recording (INTERFACES.md "File source for the sensor service").

use serde::{Deserialize, Serialize};

/// The sensor service's data source.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SourceKind {
    /// The simulated world (`[imu]`, `[pad.sway]`, `[flight]`, `[truth]`).
    #[default]
    Sim,
    /// A recorded IMU stream (`imu_csv`), with its optional optical and truth files.
    File,
}

/// `[sensor]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensor {
    pub source: SourceKind,
    /// The IMU replay CSV (`t_s,dtheta_x_rad,…,dv_z_mps`, increments over `(t_{k−1}, t_k]`
    /// in S, pad and flight from power-on); required with `source = "file"`. A relative path
    /// is relative to the scenario file (resolved when the file is loaded).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imu_csv: Option<String>,
    /// Optional theodolite readings `t_s,azimuth_deg,sigma_arcsec[,azimuth_rad]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub optical_csv: Option<String>,
    /// Optional truth `t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub truth_csv: Option<String>,
    /// Optional GPS fixes (the `gps/fix` columns, INTERFACES.md "GPS file"), each
    /// published with the first IMU sample at or after its fix time.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gps_csv: Option<String>,
    /// Liftoff time from power-on (s); absent: detected from the accelerometers.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub liftoff_s: Option<f64>,
}

impl Sensor {
    /// Make the relative paths relative to `dir` (the scenario file's folder).
    pub fn resolve_paths(&mut self, dir: &std::path::Path) {
        for p in [
            &mut self.imu_csv,
            &mut self.optical_csv,
            &mut self.truth_csv,
            &mut self.gps_csv,
        ]
        .into_iter()
        .flatten()
        {
            let path = std::path::Path::new(p.as_str());
            if path.is_relative() {
                *p = dir.join(path).display().to_string();
            }
        }
    }

    pub(crate) fn validate(&self, o: &str) -> Result<(), crate::ConfigError> {
        let invalid = |key: &str, message: &str| crate::ConfigError::Invalid {
            origin: o.into(),
            key: key.into(),
            message: message.into(),
        };
        match self.source {
            SourceKind::Sim => {
                if self.imu_csv.is_some()
                    || self.optical_csv.is_some()
                    || self.truth_csv.is_some()
                    || self.gps_csv.is_some()
                {
                    return Err(invalid(
                        "sensor.source",
                        "files are given but the source is \"sim\": set source = \"file\"",
                    ));
                }
            }
            SourceKind::File => {
                if self.imu_csv.is_none() {
                    return Err(invalid(
                        "sensor.imu_csv",
                        "source = \"file\" needs the IMU replay file",
                    ));
                }
            }
        }
        if let Some(t) = self.liftoff_s {
            if !(t.is_finite() && t > 0.0) {
                return Err(invalid("sensor.liftoff_s", "must be a positive time (s)"));
            }
        }
        Ok(())
    }
}
