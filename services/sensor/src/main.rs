//! `padnav-sensor` — the sensor process: a thin shell over [`padnav_sensor::node`].

use anyhow::{Context, Result};
use padnav_messages::status::ServiceId;
use padnav_runtime::detect::{Detections, FaultAccount};
use padnav_runtime::shell;

fn main() {
    shell::main("sensor", run);
}

fn run(args: &shell::Args) -> Result<()> {
    let bus = args.bus("sensor").context("creating the iceoryx2 node")?;
    let report = padnav_sensor::node::run(&bus, &args.scenario, args.mode)?;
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
