//! Scenario loading with the built-in defaults.

use anyhow::Result;
use padnav_config::Scenario;
use std::path::Path;

/// The built-in Naro-1 mission (`config/default.toml`).
pub const DEFAULT_MISSION: &str = include_str!("../../config/default.toml");
/// The built-in pad case (`config/scenarios/paper-sway-north.toml`).
pub const DEFAULT_PAD: &str = include_str!("../../config/scenarios/paper-sway-north.toml");

/// Load `path`, or parse the built-in `fallback` when no path is given.
pub fn load(path: Option<&Path>, fallback: &str, fallback_name: &str) -> Result<Scenario> {
    Ok(match path {
        Some(p) => Scenario::load(p)?,
        None => Scenario::from_toml(fallback, fallback_name)?,
    })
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
