//! `padnav service <sensor|alignment|navigation|telemetry> <its arguments>`: one service of
//! the chain in this process — the node code a service crate's shell runs. flightctl starts
//! every child this way, so the five processes of a run are always one build.

use crate::cli::ServiceArgs;
use crate::Refused;
use anyhow::Result;
use padnav_config::{RunPlan, Scenario};
use padnav_runtime::shell;
use std::path::Path;

/// The service's exit code (0 done, 1 failed, 2 bad arguments or scenario, 3 stopped). Each
/// service gets what it may know of the scenario: the simulator and the recorder the whole
/// of it, the alignment and the navigation their flight configuration; all of them the run's
/// plan.
pub fn run(a: &ServiceArgs) -> Result<i32> {
    let (name, argv) = (a.name.as_str(), &a.args);
    Ok(match name {
        "sensor" => shell::run(name, argv, whole, padnav_sensor::shell::run),
        "alignment" => shell::run(
            name,
            argv,
            |p| whole(p).map(|(sc, plan)| (crate::scenario::align_setup(&sc), plan)),
            padnav_align::shell::run,
        ),
        "navigation" => shell::run(
            name,
            argv,
            |p| whole(p).map(|(sc, plan)| (sc.flight_software(), plan)),
            padnav_nav::shell::run,
        ),
        "telemetry" => shell::run(name, argv, whole, padnav_telemetry::shell::run),
        other => {
            return Err(Refused(format!(
                "`{other}` is not a service: sensor, alignment, navigation or telemetry"
            ))
            .into())
        }
    })
}

/// The scenario file as flightctl wrote it into the run folder, and the run's plan.
fn whole(p: &Path) -> Result<(Scenario, RunPlan), String> {
    let sc = Scenario::load(p).map_err(|e| e.to_string())?;
    let plan = sc.run_plan();
    Ok((sc, plan))
}
