//! The chain as threads of one process on the crossbeam transport: the same nodes, the
//! same sequencer (the determinism contract's middle term).

use crate::flightctl::{sequence, End, ServiceThread, Threads};
use anyhow::{Context, Result};
use padnav_bus::{local::LocalBus, RunId};
use padnav_config::Scenario;
use padnav_messages::status::ServiceId;
use padnav_runtime::Mode;
use padnav_telemetry::reader::read_recording;
use padnav_telemetry::record::Recording;

/// Run the chain as threads of this process on the crossbeam transport (same nodes).
pub fn run_threads(sc: &Scenario, mode: Mode) -> Result<Recording> {
    let bus = LocalBus::new(RunId::unique("local"));
    let (tx, rx) = std::sync::mpsc::channel::<Vec<u8>>();
    let mut threads = Vec::new();
    let period_ns = (sc.dt_s() * 1e9).round() as u64;
    {
        let b = bus.clone();
        threads.push(ServiceThread {
            service: ServiceId::Telemetry,
            handle: Some(std::thread::spawn(move || {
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
            done: None,
        });
    }
    type NodeFn = fn(&LocalBus, &Scenario, Mode) -> Result<(), String>;
    let nodes: [(ServiceId, NodeFn); 3] = [
        (ServiceId::Navigation, |b, s, m| {
            padnav_nav::node::run(b, &s.flight_software(), &s.run_plan(), m)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }),
        (ServiceId::Alignment, |b, s, m| {
            padnav_align::node::run(b, &crate::scenario::align_setup(s), &s.run_plan(), m)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }),
        (ServiceId::Sensor, |b, s, m| {
            padnav_sensor::node::run(b, s, m)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }),
    ];
    let launched = std::time::Instant::now();
    for (id, f) in nodes {
        let (s, b) = (sc.clone(), bus.clone());
        threads.push(ServiceThread {
            service: id,
            handle: Some(std::thread::spawn(move || f(&b, &s, mode))),
            done: None,
        });
    }
    let mut children = Threads { threads, launched };
    let report = sequence(
        &bus,
        sc,
        mode,
        padnav_runtime::build::identity(),
        &mut children,
        &|| false,
        &mut |_, _, _| {},
    )?;
    if let End::Failed(why) = &report.end {
        anyhow::bail!("the in-process run failed: {why}");
    }
    let bytes = rx.recv().context("telemetry thread gave no recording")?;
    Ok(read_recording(&bytes[..])?)
}
