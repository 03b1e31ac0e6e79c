//! `[run.realtime]` (padnav-plan's `realtime`) as a scenario file carries it.

use padnav_config::Scenario;

/// The error the scenario `toml_text` (file `x.toml`) is refused with.
fn refusal(toml_text: &str) -> String {
    Scenario::from_toml(toml_text, "x.toml")
        .unwrap_err()
        .to_string()
}

#[test]
fn defaults_order_the_services_and_lock_memory() {
    let s = Scenario::from_toml("", "x").unwrap();
    let r = s.run.realtime;
    assert_eq!(r.policy.name(), "fifo");
    let p = r.priority;
    assert!(p.sensor > p.alignment && p.alignment == p.navigation && p.navigation > p.telemetry);
    assert!(p.telemetry > 0 && r.lock_memory && r.cpu_of("sensor").is_none());
}

#[test]
fn the_shipped_mission_documents_the_defaults() {
    for (name, text) in [
        (
            "config/default.toml",
            include_str!("../../../config/default.toml"),
        ),
        (
            "config/scenarios/naro1.toml",
            include_str!("../../../config/scenarios/naro1.toml"),
        ),
    ] {
        let s = Scenario::from_toml(text, name).unwrap();
        assert_eq!(s.run.realtime, padnav_config::Realtime::default(), "{name}");
    }
}

#[test]
fn dotted_keys_parse_and_round_trip() {
    let text = "[run.realtime]\npolicy = \"rr\"\npriority.sensor = 70\ncpu.navigation = 1\nlock_memory = false\n";
    let s = Scenario::from_toml(text, "x").unwrap();
    let r = s.run.realtime;
    assert_eq!((r.policy.name(), r.priority.sensor), ("rr", 70));
    assert_eq!(
        (r.cpu_of("navigation"), r.cpu_of("sensor")),
        (Some(1), None)
    );
    assert!(!r.lock_memory);
    let back = Scenario::from_toml(&toml::to_string(&s).unwrap(), "y").unwrap();
    assert_eq!(back, s);
}

#[test]
fn bad_values_name_the_key_and_the_range() {
    let m = refusal("[run.realtime]\npriority.sensor = 100\n");
    assert!(
        m.contains("run.realtime.priority.sensor") && m.contains("[0, 99]"),
        "{m}"
    );
    let m = refusal("[run.realtime]\ncpu.telemetry = -1\n");
    assert!(
        m.contains("run.realtime.cpu.telemetry") && m.contains("[0, 1023]"),
        "{m}"
    );
    let m = refusal("[run.realtime]\npriority.nav = 3\n");
    assert!(m.contains("nav"), "{m}");
    let m = refusal("[run.realtime]\npolicy = \"deadline\"\n");
    assert!(m.contains("deadline"), "{m}");
}

#[test]
fn poll_at_real_time_priority_is_refused() {
    let m = refusal("[run]\nwait = \"poll\"\n");
    assert!(m.contains("run.wait") && m.contains("other"), "{m}");
    // normal scheduling, or every priority 0: the spin is at normal priority
    for ok in [
            "[run]\nwait = \"poll\"\n[run.realtime]\npolicy = \"other\"\n",
            "[run]\nwait = \"poll\"\n[run.realtime.priority]\nsensor = 0\nalignment = 0\nnavigation = 0\ntelemetry = 0\n",
        ] {
            Scenario::from_toml(ok, "x.toml").unwrap();
        }
}
