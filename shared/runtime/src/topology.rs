//! Who publishes and who subscribes every topic (ARCHITECTURE.md "Processes and topics").
//! Handshakes and fast-mode delivery checks take their counts from here, so adding a
//! consumer is a change in one place.

use padnav_messages::status::ServiceId;
use padnav_messages::Topic;
use ServiceId::*;

/// The publishers of a topic.
pub fn publishers_of(t: Topic) -> &'static [ServiceId] {
    match t {
        Topic::ImuSamples | Topic::OpticalAzimuth | Topic::SimTruth => &[Sensor],
        Topic::AlignState | Topic::AlignHandoff => &[Alignment],
        Topic::NavState => &[Navigation],
        Topic::HealthHeartbeat => &[Sensor, Alignment, Navigation, Telemetry],
        Topic::SequenceEvents => &[Sensor, Alignment, Navigation, Flightctl],
        Topic::ControlCommand => &[Flightctl],
    }
}

/// The subscribers of a topic.
pub fn subscribers_of(t: Topic) -> &'static [ServiceId] {
    match t {
        Topic::ImuSamples => &[Alignment, Navigation, Telemetry],
        Topic::OpticalAzimuth => &[Alignment, Telemetry],
        Topic::SimTruth => &[Telemetry],
        Topic::AlignState => &[Telemetry],
        Topic::AlignHandoff => &[Navigation, Telemetry],
        Topic::NavState => &[Telemetry],
        Topic::HealthHeartbeat => &[Flightctl, Telemetry],
        Topic::SequenceEvents => &[Flightctl, Telemetry],
        Topic::ControlCommand => &[Sensor, Alignment, Navigation, Telemetry],
    }
}

/// Number of publishers of a topic.
pub fn publishers(t: Topic) -> usize {
    publishers_of(t).len()
}

/// Number of subscribers of a topic.
pub fn subscribers(t: Topic) -> usize {
    subscribers_of(t).len()
}

/// Services whose loss must not stop the others: the recorder. Flight software keeps
/// flying when its telemetry dies; the recording then ends at its last complete record.
pub const OPTIONAL: [ServiceId; 1] = [Telemetry];

/// Number of optional subscribers of a topic (see [`OPTIONAL`]).
pub fn optional_subscribers(t: Topic) -> usize {
    subscribers_of(t)
        .iter()
        .filter(|s| OPTIONAL.contains(s))
        .count()
}

/// The service binaries flightctl starts, in start order.
pub const SERVICES: [(ServiceId, &str); 4] = [
    (Telemetry, "padnav-telemetry"),
    (Navigation, "padnav-nav"),
    (Alignment, "padnav-align"),
    (Sensor, "padnav-sensor"),
];

/// Name of a service id.
pub fn name(s: ServiceId) -> &'static str {
    match s {
        All => "all",
        Sensor => "sensor",
        Alignment => "alignment",
        Navigation => "navigation",
        Telemetry => "telemetry",
        Flightctl => "flightctl",
        Operator => "operator",
    }
}

/// The service with this name (`sensor`, `alignment`, …; not `all`).
pub fn service_named(n: &str) -> Option<ServiceId> {
    [Sensor, Alignment, Navigation, Telemetry, Flightctl]
        .into_iter()
        .find(|s| name(*s) == n)
}
