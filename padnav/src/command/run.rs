//! `padnav run [--scenario F] [--fast|--realtime] [--out DIR] [--fault SPEC]…`: the whole
//! chain as separate processes on iceoryx2 — pad alignment, liftoff, flight — its products
//! and its verdict (the exit status: 0 NOMINAL, 4 DEGRADED, 5 FAILED).

use crate::chain::processes::run_processes_with;
use crate::cli::RunArgs;
use crate::flightctl::ServiceExe;
use crate::{scenario, Refused};
use anyhow::Result;
use padnav_runtime::Mode;
use std::io::IsTerminal;
use std::path::PathBuf;

pub fn run(a: &RunArgs) -> Result<i32> {
    let path = a.scenario.as_deref();
    let mut sc = scenario::load(path, scenario::DEFAULT_MISSION, "built-in naro1")
        .map_err(|e| Refused(format!("{e:#}")))?;
    let origin = path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "built-in naro1".into());
    // every fault checked before anything starts
    crate::faults::prepare(&mut sc, &origin, &a.faults).map_err(|e| Refused(format!("{e:#}")))?;
    let exe = ServiceExe::find()?
        .with_overrides(&a.service_exe)
        .map_err(|e| Refused(format!("{e:#}")))?;
    if let Some(b) = crate::faults::banner(&sc) {
        crate::say!("{b}");
    }
    let mode = if a.realtime {
        Mode::Realtime
    } else {
        Mode::Fast
    };
    let root = a.out.clone().unwrap_or_else(|| PathBuf::from("out"));
    // a recording that cannot fit is refused now, not when the disk fills
    crate::chain::space::check(&sc, &root).map_err(Refused)?;
    // the report's filter comparison needs only the scenario: in fast mode it is flown while
    // the chain runs (in real time it waits: nothing competes with the measured loop)
    let ahead = (mode == Mode::Fast).then(|| crate::report::filters::Ahead::start(&sc));
    let mut run = run_processes_with(&sc, mode, &root, std::io::stderr().is_terminal(), exe)?;
    let (s, o) = crate::summary::conclude(&sc, &origin, &mut run, ahead)?;
    crate::summary::print(&s, o.as_ref(), &run);
    if s.verdict != crate::verdict::Verdict::Nominal {
        // for scripts that read stderr: the one line that says what went wrong
        eprintln!(
            "padnav: run {}",
            crate::summary::verdict_line(&s).trim_start_matches("verdict: ")
        );
    }
    if let Some(n) = a.keep {
        crate::output::retain_runs(&root, n)?;
    }
    Ok(s.verdict.exit_code())
}
