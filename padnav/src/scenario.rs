//! Scenario loading with the built-in defaults.

use anyhow::Result;
use padnav_config::Scenario;
use std::path::Path;

/// The built-in Naro-1 mission (`config/default.toml`).
pub const DEFAULT_MISSION: &str = include_str!("../../config/default.toml");
/// The built-in pad case (`config/scenarios/paper-sway-north.toml`).
pub const DEFAULT_PAD: &str = include_str!("../../config/scenarios/paper-sway-north.toml");

/// Load `path`, or parse the built-in `fallback` when no path is given. A file source
/// (`[sensor] source = "file"`) takes its timeline from its IMU file: the pad phase ends at
/// the liftoff (given or detected), the flight at the last row — so every process of the
/// run reads the same, consistent scenario.
pub fn load(path: Option<&Path>, fallback: &str, fallback_name: &str) -> Result<Scenario> {
    let mut sc = match path {
        Some(p) => Scenario::load(p)?,
        None => Scenario::from_toml(fallback, fallback_name)?,
    };
    if sc.sensor.source == padnav_config::SourceKind::File {
        let t = padnav_sensor::file::timeline(&sc)?;
        let dt = sc.dt_s();
        sc.run.pad_duration_s = t.liftoff_sample as f64 * dt;
        sc.run.flight_duration_s = (t.last_sample - t.liftoff_sample) as f64 * dt;
        // the sensor reads the same liftoff whether it was given or detected
        sc.sensor.liftoff_s = Some(sc.run.pad_duration_s);
        sc.validate(&format!(
            "{} (timeline of {})",
            path.map_or(fallback_name.to_string(), |p| p.display().to_string()),
            sc.sensor.imu_csv.as_deref().unwrap_or("?")
        ))?;
        let how = if t.liftoff_detected {
            "detected from the accelerometers"
        } else {
            "given"
        };
        crate::say!(
            "file source: {} IMU rows to sample {} ({:.2} s), liftoff at sample {} ({how}), {} optical rows, {}",
            t.imu_rows,
            t.last_sample,
            t.last_sample as f64 * dt,
            t.liftoff_sample,
            t.optical_rows,
            if t.truth_rows > 0 {
                format!("{} truth rows", t.truth_rows)
            } else {
                "no truth (errors against truth unavailable)".into()
            }
        );
        if !t.gaps.is_empty() {
            crate::say!(
                "file source: {} gaps, {} samples missing (first before line {} of {})",
                t.gap_count,
                t.missing_samples,
                t.gaps[0].line,
                sc.sensor.imu_csv.as_deref().unwrap_or("?")
            );
        }
    }
    Ok(sc)
}

/// [`load`], and the text it parsed (a campaign's shards carry it verbatim, so a merge
/// parses the very same scenario).
pub fn load_with_text(
    path: Option<&Path>,
    fallback: &str,
    fallback_name: &str,
) -> Result<(Scenario, String)> {
    let sc = load(path, fallback, fallback_name)?;
    let text = match path {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| anyhow::anyhow!("reading {}: {e}", p.display()))?;
            if Scenario::from_toml(&text, &p.display().to_string())
                .ok()
                .as_ref()
                != Some(&sc)
            {
                anyhow::bail!("{}: changed while it was being read", p.display());
            }
            text
        }
        None => fallback.to_string(),
    };
    Ok((sc, text))
}

/// What the alignment process is started with, made of the scenario: the flight software's
/// configuration and the simulated world's coarse-result test perturbation (the paper's
/// case); the navigation takes `sc.flight_software()` alone.
pub fn align_setup(sc: &Scenario) -> padnav_align::node::AlignSetup {
    padnav_align::node::AlignSetup {
        flight: sc.flight_software(),
        coarse_perturbation_rad: sc.coarse_perturbation_rad(),
    }
}
