//! Finding and loading `config/iceoryx2.toml`.
//!
//! Lookup order: the file named by `PADNAV_ICEORYX2_CONFIG` (an error if it does not load),
//! else the first `config/iceoryx2.toml` found walking up from the current directory (so
//! every process started anywhere inside the workspace finds the workspace's file), else
//! the same walking up from the executable's folder (a `target/release/padnav` run from
//! anywhere), else the workspace's file built into the executable. The file found becomes
//! iceoryx2's global config, so iceoryx2 never prints "No config file was loaded".
//!
//! Every process of a run must load the same file: a different `global.root-path` or
//! `global.prefix` puts it in another iceoryx2 universe where it sees no one.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use iceoryx2::config::Config;
use iceoryx2::prelude::{FilePath, SemanticString};

use crate::BusError;

/// Environment variable naming the iceoryx2 config file explicitly.
pub const CONFIG_ENV: &str = "PADNAV_ICEORYX2_CONFIG";
/// Where the file is looked for, relative to the current directory and each ancestor.
pub const CONFIG_RELATIVE_PATH: &str = "config/iceoryx2.toml";

/// The config file this process would use: the env var's file, or the nearest
/// `config/iceoryx2.toml` up from the current directory, or `None`.
pub fn locate_iceoryx2_config() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os(CONFIG_ENV) {
        if !p.is_empty() {
            return Some(PathBuf::from(p));
        }
    }
    let cwd = std::env::current_dir().ok();
    let exe_dir = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf));
    cwd.iter()
        .chain(exe_dir.iter())
        .find_map(|d| find_upward(d))
}

/// The workspace's `config/iceoryx2.toml`, built in: what a process uses when no file is
/// found (an installed `padnav` run from anywhere), so every process of a run still loads
/// the same configuration and iceoryx2 never falls back to its own defaults.
const BUILT_IN: &str = include_str!("../../../config/iceoryx2.toml");

/// The built-in copy as a file iceoryx2 can load (iceoryx2 reads configs from files only):
/// in the temporary directory, named by a hash of its content, written once (to a
/// temporary name, then renamed, so concurrent processes never read half a file).
fn built_in_file() -> Result<PathBuf, BusError> {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    BUILT_IN.hash(&mut h);
    let path = std::env::temp_dir().join(format!("padnav-iceoryx2-{:016x}.toml", h.finish()));
    if std::fs::read_to_string(&path).is_ok_and(|t| t == BUILT_IN) {
        return Ok(path);
    }
    let tmp = path.with_extension(format!("toml.{}", std::process::id()));
    std::fs::write(&tmp, BUILT_IN)
        .and_then(|()| std::fs::rename(&tmp, &path))
        .map_err(|e| BusError::ConfigFile {
            path: path.display().to_string(),
            reason: format!("writing the built-in iceoryx2 config: {e}"),
        })?;
    Ok(path)
}

fn find_upward(start: &Path) -> Option<PathBuf> {
    start
        .ancestors()
        .map(|d| d.join(CONFIG_RELATIVE_PATH))
        .find(|p| p.is_file())
}

/// Load an iceoryx2 config file (not installing it globally).
pub fn load_iceoryx2_config(path: &Path) -> Result<Config, BusError> {
    let fp = file_path(path)?;
    Config::from_file(&fp).map_err(|e| BusError::ConfigFile {
        path: path.display().to_string(),
        reason: format!("{e:?}"),
    })
}

fn file_path(path: &Path) -> Result<FilePath, BusError> {
    let bytes = path.as_os_str().as_encoded_bytes();
    FilePath::new(bytes).map_err(|e| BusError::ConfigFile {
        path: path.display().to_string(),
        reason: format!("not an iceoryx2 file path: {e:?}"),
    })
}

/// The config every bus of this process uses (loaded once; see the module docs).
pub fn iceoryx2_config() -> Result<&'static Config, BusError> {
    static CONFIG: OnceLock<Result<&'static Config, BusError>> = OnceLock::new();
    CONFIG
        .get_or_init(|| {
            let path = match locate_iceoryx2_config() {
                Some(p) => p,
                None => {
                    let p = built_in_file()?;
                    tracing::debug!(
                        target: "padnav_bus",
                        "no {CONFIG_RELATIVE_PATH} above the current directory or the executable and no {CONFIG_ENV}: the built-in copy"
                    );
                    p
                }
            };
            let fp = file_path(&path)?;
            let cfg = Config::setup_global_config_from_file(&fp).map_err(|e| {
                BusError::ConfigFile {
                    path: path.display().to_string(),
                    reason: format!("{e:?}"),
                }
            })?;
            tracing::debug!(target: "padnav_bus", "iceoryx2 config {}", path.display());
            Ok(cfg)
        })
        .clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_workspace_file_from_a_nested_directory() {
        // the crate lives at <workspace>/shared/bus; the file at <workspace>/config/
        let here = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let found = find_upward(&here).expect("workspace config/iceoryx2.toml");
        assert!(found.ends_with(CONFIG_RELATIVE_PATH));
        load_iceoryx2_config(&found).unwrap();
    }

    #[test]
    fn a_missing_file_is_a_named_error() {
        let e = load_iceoryx2_config(Path::new("/nonexistent/iceoryx2.toml")).unwrap_err();
        assert!(matches!(e, BusError::ConfigFile { .. }), "{e}");
    }
}
