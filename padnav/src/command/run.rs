//! `padnav run [--scenario F] [--fast|--realtime] [--out DIR]`: the whole chain as separate
//! processes on iceoryx2 — pad alignment, liftoff, flight — and its outcome.

use crate::chain::decode;
use crate::chain::processes::run_processes;
use crate::scenario;
use anyhow::Result;
use padnav_runtime::Mode;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

pub fn run(
    scenario_path: Option<&Path>,
    realtime: bool,
    out: Option<&Path>,
    faults: &[String],
) -> Result<()> {
    let mut sc = scenario::load(scenario_path, scenario::DEFAULT_MISSION, "built-in naro1")?;
    let origin = scenario_path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "built-in naro1".into());
    // every fault checked before anything starts
    crate::faults::prepare(&mut sc, &origin, faults)?;
    if let Some(b) = crate::faults::banner(&sc) {
        println!("{b}");
    }
    let mode = if realtime { Mode::Realtime } else { Mode::Fast };
    let root = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("out"));
    let run = run_processes(&sc, mode, &root, std::io::stderr().is_terminal())?;
    if let Some(t) = &run.recording.truncation {
        eprintln!(
            "warning: recording truncated: {t} ({} bytes unreadable)",
            run.recording.trailing_bytes
        );
    }
    let o = decode(&run.recording);
    let name = scenario_path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "built-in naro1".into());
    let s = crate::summary::build(&sc, &name, &o, &run, mode);
    crate::summary::write(&sc, &s, &run)?;
    crate::summary::print(&s, &o, &run);
    Ok(())
}
