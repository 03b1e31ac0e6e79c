//! `padnav service sensor` — the sensor process: a thin shell over [`crate::node`].

use anyhow::{Context, Result};
use padnav_config::Scenario;
use padnav_messages::status::ServiceId;
use padnav_runtime::detect::{Detections, FaultAccount};
use padnav_runtime::shell;

/// The service process's body: `padnav service <name> …` runs it under the common shell
/// (`padnav_runtime::shell::run`).
pub fn run(args: &shell::Args<Scenario>) -> Result<()> {
    let bus = args.bus("sensor").context("creating the iceoryx2 node")?;
    let report = crate::node::run(&bus, &args.config, args.mode)?;
    tracing::info!(
        samples = report.samples,
        misses = report.deadline_misses,
        "sensor done"
    );
    if let Some(dir) = &args.out {
        if !report.injected.is_empty() {
            let mut a = FaultAccount::new(ServiceId::Sensor, &Detections::new(ServiceId::Sensor));
            a.injected = report.injected.clone();
            a.write(dir).context("writing the sensor's fault account")?;
        }
        if !report.lateness_ns.is_empty() {
            let text: String = report
                .lateness_ns
                .iter()
                .map(|l| format!("{l}\n"))
                .collect();
            std::fs::write(dir.join("sensor-lateness-ns.txt"), text)
                .context("writing the lateness log")?;
        }
    }
    Ok(())
}
