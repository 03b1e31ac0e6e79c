//! The chain as threads of one process on the crossbeam transport: the same nodes, the
//! same sequencer (the determinism contract's middle term).

use crate::flightctl::{sequence, Threads};
use anyhow::{Context, Result};
use padnav_bus::{local::LocalBus, RunId};
use padnav_config::Scenario;
use padnav_messages::status::ServiceId;
use padnav_runtime::Mode;
use padnav_telemetry::record::{read_recording, Recording};

/// Run the chain as threads of this process on the crossbeam transport (same nodes).
pub fn run_threads(sc: &Scenario, mode: Mode) -> Result<Recording> {
    let bus = LocalBus::new(RunId::unique("local"));
    let (tx, rx) = std::sync::mpsc::channel::<Vec<u8>>();
    let mut handles = Vec::new();
    let period_ns = (sc.dt_s() * 1e9).round() as u64;
    {
        let b = bus.clone();
        handles.push((
            ServiceId::Telemetry,
            "telemetry".to_string(),
            Some(std::thread::spawn(move || {
                let (_, w) = padnav_telemetry::node::run(
                    &b,
                    mode,
                    period_ns,
                    Vec::with_capacity(64 << 20),
                    None,
                )
                .map_err(|e| e.to_string())?;
                tx.send(w).map_err(|e| e.to_string())
            })),
            None,
        ));
    }
    type NodeFn = fn(&LocalBus, &Scenario, Mode) -> Result<(), String>;
    let nodes: [(ServiceId, &str, NodeFn); 3] = [
        (ServiceId::Navigation, "navigation", |b, s, m| {
            padnav_nav::node::run(b, s, m)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }),
        (ServiceId::Alignment, "alignment", |b, s, m| {
            padnav_align::node::run(b, s, m)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }),
        (ServiceId::Sensor, "sensor", |b, s, m| {
            padnav_sensor::node::run(b, s, m)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }),
    ];
    for (id, name, f) in nodes {
        let (s, b) = (sc.clone(), bus.clone());
        handles.push((
            id,
            name.to_string(),
            Some(std::thread::spawn(move || f(&b, &s, mode))),
            None,
        ));
    }
    let mut children = Threads { handles };
    sequence(&bus, sc, mode, &mut children, &|| false, &mut |_, _, _| {})?;
    let bytes = rx.recv().context("telemetry thread gave no recording")?;
    Ok(read_recording(&bytes[..])?)
}
