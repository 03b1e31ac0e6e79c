//! Fault campaigns (`padnav faults campaign`).

use super::merge::Merged;
use super::shard::Manifest;
use anyhow::{bail, Result};
use padnav_config::Scenario;
use std::path::{Path, PathBuf};

/// The kind of a fault campaign's shards.
pub const KIND: &str = "faults";

pub fn merge(_sc: &Scenario, _shards: &[(PathBuf, Manifest)], _out: &Path) -> Result<Merged> {
    bail!("not yet")
}
