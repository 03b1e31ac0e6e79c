//! padnav-faults — seeded fault injection (ARCHITECTURE.md "Faults between services").
//!
//! The faults are declared in the scenario (`[[faults]]`, `--fault`; padnav-plan
//! [`FaultSpec`]). This crate is their pure logic: no I/O, no clock reads (except the
//! publish stamp in [`FaultyPublisher`], as the bus itself does), allocation-free per message
//! after construction, every random draw from a ChaCha stream of (scenario seed, fault
//! index) so a run is reproducible.
//!
//! | piece | faults | who calls it, where |
//! |---|---|---|
//! | [`FaultyPublisher`] over a [`BusInjector`] ([`Side::Publisher`]) | `drop`, `delay`, `duplicate`, `reorder`, `corrupt`, `freeze`, `nan`, `spike` on a topic | the publishing service's shell wraps its port: `FaultyPublisher::new(bus.publisher::<M>(&cfg)?, BusInjector::for_publisher(&sc.faults, sc.run.seed)?)`; at the end of the stream `release_held()` before the last `flush()` |
//! | [`FaultyReceiver`] over a [`BusInjector`] ([`Side::Subscriber`]) | the same, on `topic>subscriber` | the subscribing service's shell wraps its port: `FaultyReceiver::new(bus.subscriber::<M>(&cfg)?, BusInjector::for_subscriber(&sc.faults, sc.run.seed, "navigation")?)` |
//! | [`ImuFaults`] | `bias_step`, `stuck`, `saturation`, `scale_step` on `imu` | the sensor's `SensorSim::next_sample`, on the measured increments before quantization (see [`imu`]) |
//! | [`ProcessFaults`] | `kill` (and restart) of a service | flightctl's supervision loop, with the run's mission time: `while let Some(a) = plan.next_due(t_s) { … }` |
//!
//! Check a scenario's faults against the payloads and the topology once, before anything
//! starts: [`check`].
//!
//! **Counting.** Every fault counts what it did ([`FaultCounters`]): `injected` is the
//! number of messages (samples) it touched, so a test compares a receiver's detections with
//! it. With one fault kind per topic the two are equal by construction (every corrupted
//! message fails its CRC, every held one arrives after a newer one, …). With several, a later
//! fault can hide an earlier one (a duplicate of a message a later stage corrupts is counted
//! as corrupt by a receiver that checks the CRC first).

pub mod bus;
pub mod imu;
mod payload;
pub mod process;
pub mod wire;

pub use bus::{
    fault_rng, mission_time_s, BusInjector, FaultCounters, FaultReport, Side, MAX_HELD, STAGE_ORDER,
};
pub use imu::ImuFaults;
pub use padnav_plan::{ConfigError, FaultSpec};
pub use process::{ProcessAction, ProcessFaults};
pub use wire::{FaultyPublisher, FaultyReceiver};

use padnav_messages::schema::FieldType;
use padnav_messages::Topic;
use padnav_plan::faults::SpikeSize;
use padnav_plan::{FaultKind, FaultTarget};

/// Check every fault of a scenario (`origin` names it in errors) beyond what the config
/// crate can see: the fields a `nan`/`spike` names exist in the topic's payload with a
/// suitable type, and a directed target's subscriber really subscribes to the topic.
/// `subscribers_of` gives the service names subscribing to a topic (padnav-runtime
/// topology: `|t| t.subscribers().iter().map(|s| (*s).name()).collect()`).
pub fn check(
    faults: &[FaultSpec],
    origin: &str,
    subscribers_of: &dyn Fn(Topic) -> Vec<&'static str>,
) -> Result<(), ConfigError> {
    for (i, spec) in faults.iter().enumerate() {
        let f = spec.resolve(origin, i)?;
        let FaultTarget::Topic { topic, subscriber } = f.target else {
            continue;
        };
        let Some(t) = Topic::from_name(topic) else {
            return Err(bus::entry_error(
                origin,
                i,
                spec,
                "target",
                format!("`{topic}` is not a topic of the bus"),
            ));
        };
        if let Some(s) = subscriber {
            let subs = subscribers_of(t);
            if !subs.contains(&s) {
                return Err(bus::entry_error(
                    origin,
                    i,
                    spec,
                    "target",
                    format!(
                        "`{s}` does not subscribe to `{topic}`; its subscribers are {}",
                        subs.join(", ")
                    ),
                ));
            }
        }
        let fields = match &f.kind {
            FaultKind::Nan { field, .. } => Some(payload::value_fields(t, field.as_deref(), false)),
            FaultKind::Spike { field, .. } => {
                Some(payload::value_fields(t, field.as_deref(), true))
            }
            _ => None,
        };
        match fields {
            Some(Err(e)) => return Err(bus::entry_error(origin, i, spec, "field", e)),
            Some(Ok(fs)) => {
                if let FaultKind::Spike {
                    size: SpikeSize::Magnitude(a),
                    ..
                } = &f.kind
                {
                    if *a < 1.0 && fs.iter().any(|f| f.ty == FieldType::I64) {
                        return Err(bus::entry_error(
                            origin,
                            i,
                            spec,
                            "magnitude",
                            format!("{a} is below one count, the resolution of the count fields"),
                        ));
                    }
                }
            }
            None => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn subs(t: Topic) -> Vec<&'static str> {
        match t {
            Topic::ImuSamples => vec!["alignment", "navigation", "telemetry"],
            _ => vec!["telemetry"],
        }
    }

    fn specs(texts: &[&str]) -> Vec<FaultSpec> {
        texts
            .iter()
            .map(|t| FaultSpec::parse_cli(t).unwrap())
            .collect()
    }

    #[test]
    fn check_names_fields_and_subscribers_the_payload_and_topology_lack() {
        check(
            &specs(&[
                "imu/samples>navigation:drop:p=0.1",
                "nav/state:nan:field=c_b_e[0][1]",
                "imu/samples:spike:field=accel_counts,magnitude=3",
                "imu:stuck:axis=x,sensor=gyro",
                "sensor:kill:at_s=5",
            ]),
            "x.toml",
            &subs,
        )
        .unwrap();
        let e = check(&specs(&["sim/truth>navigation:drop"]), "x.toml", &subs)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.toml")
                && e.contains("faults[0].target")
                && e.contains("`navigation` does not subscribe to `sim/truth`")
                && e.contains("faults[0] = `sim/truth>navigation:drop`"),
            "{e}"
        );
        let e = check(
            &specs(&["imu/samples:drop", "align/state:nan:field=phase"]),
            "x.toml",
            &subs,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("faults[1].params.field") && e.contains("`phase` of `align/state` is a u32"),
            "{e}"
        );
    }
}
