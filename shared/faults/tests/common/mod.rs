//! What the tests of the fault wrappers share: fault lists in the CLI form and a subscriber
//! behind its injector.

// Each test binary compiles this module on its own and uses only part of it.
#![allow(dead_code)]

use padnav_bus::local::{LocalBus, LocalSub};
use padnav_bus::{Bus, SubConfig};
use padnav_faults::{BusInjector, FaultSpec, FaultyReceiver};
use padnav_messages::ImuSample;

/// The faults `texts`, each in the `--fault` form.
pub fn specs(texts: &[&str]) -> Vec<FaultSpec> {
    texts
        .iter()
        .map(|t| FaultSpec::parse_cli(t).unwrap())
        .collect()
}

/// A subscriber of `imu/samples` on `bus` behind the injector of what `faults` aim at the
/// subscriber `who`, seeded with `seed`.
pub fn faulty_subscriber(
    bus: &LocalBus,
    faults: &[FaultSpec],
    seed: u64,
    who: &str,
) -> FaultyReceiver<LocalSub<ImuSample>, ImuSample> {
    let port = bus.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
    FaultyReceiver::new(
        port,
        BusInjector::for_subscriber(faults, seed, who).unwrap(),
    )
}
