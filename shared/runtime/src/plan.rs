//! The process plan of a run: which services run, in which order flightctl starts them,
//! which may be lost without stopping the flight (the recorder), which the scenario kills
//! or restarts, and the bus limits every process of the run must share. Detection and
//! restart both read it; neither owns it. It is read from the run's [`RunPlan`] (faults,
//! restart policy), never from the simulated world.

use padnav_messages::status::ServiceId;
use padnav_messages::Topic;
use padnav_plan::RunPlan;

/// The services flightctl starts, in start order (consumers first: each one's subscribers
/// are up before its publishers' first sample).
pub const SERVICES: [ServiceId; 4] = [
    ServiceId::Telemetry,
    ServiceId::Navigation,
    ServiceId::Alignment,
    ServiceId::Sensor,
];

/// Services whose loss must not stop the others: the recorder. Flight software keeps
/// flying when its telemetry dies; the recording then ends at its last complete record.
pub const OPTIONAL: [ServiceId; 1] = [ServiceId::Telemetry];

/// Number of optional subscribers of a topic (see [`OPTIONAL`]).
pub fn optional_subscribers(t: Topic) -> usize {
    t.subscribers()
        .iter()
        .filter(|s| OPTIONAL.contains(s))
        .count()
}

/// Services that a kill fault of the scenario targets.
pub fn killed_services(plan: &RunPlan) -> Vec<ServiceId> {
    services_of(plan, false)
}

/// Services that a kill fault of the scenario restarts.
pub fn restarted_services(plan: &RunPlan) -> Vec<ServiceId> {
    services_of(plan, true)
}

/// Services flightctl may restart after a crash (`[run] restart_crashed`): every one but the
/// sensor, the clock master, whose restart would break the mission's time.
pub const RESTARTABLE: [ServiceId; 3] = [
    ServiceId::Alignment,
    ServiceId::Navigation,
    ServiceId::Telemetry,
];

fn services_of(plan: &RunPlan, restarted: bool) -> Vec<ServiceId> {
    if plan.restart_crashed {
        return RESTARTABLE.to_vec();
    }
    // the scenario was checked before any process started; a bad entry here kills nothing
    let Ok(p) = padnav_faults::process::ProcessFaults::new(&plan.faults) else {
        return Vec::new();
    };
    let names = if restarted {
        p.restarted()
    } else {
        p.services()
    };
    names.into_iter().filter_map(ServiceId::named).collect()
}

/// Subscribers of `topic` whose loss a publisher must survive in this scenario: the optional
/// ones (telemetry) and the services a kill fault targets.
pub fn survivable_subscribers(plan: &RunPlan, topic: padnav_messages::Topic) -> usize {
    let killed = killed_services(plan);
    topic
        .subscribers()
        .iter()
        .filter(|s| OPTIONAL.contains(s) || killed.contains(s))
        .count()
}

/// The bus limits of a run: every process of the run must use the same. The `imu/samples`
/// history only when the scenario may restart a consumer; batched chunks only in fast runs
/// that kill and restart nothing (a killed publisher would take its staged samples along,
/// and the catch-up history counts samples).
pub fn qos(plan: &RunPlan, mode: crate::Mode) -> padnav_bus::ServiceQos {
    if !restarted_services(plan).is_empty() {
        padnav_bus::ServiceQos::PADNAV_WITH_CATCHUP
    } else if mode == crate::Mode::Fast && killed_services(plan).is_empty() {
        padnav_bus::ServiceQos::PADNAV_FAST
    } else {
        padnav_bus::ServiceQos::PADNAV
    }
}
