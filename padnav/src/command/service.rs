//! `padnav service <sensor|alignment|navigation|telemetry> <its arguments>`: one service of
//! the chain in this process — the node code a service crate's shell runs. flightctl starts
//! every child this way, so the five processes of a run are always one build.

use crate::cli::ServiceArgs;
use crate::Refused;
use anyhow::Result;
use padnav_runtime::shell;

/// The service's exit code (0 done, 1 failed, 2 bad arguments or scenario, 3 stopped).
pub fn run(a: &ServiceArgs) -> Result<i32> {
    let body: fn(&shell::Args) -> anyhow::Result<()> = match a.name.as_str() {
        "sensor" => padnav_sensor::shell::run,
        "alignment" => padnav_align::shell::run,
        "navigation" => padnav_nav::shell::run,
        "telemetry" => padnav_telemetry::shell::run,
        other => {
            return Err(Refused(format!(
                "`{other}` is not a service: sensor, alignment, navigation or telemetry"
            ))
            .into())
        }
    };
    Ok(shell::run(&a.name, &a.args, body))
}
