//! The navigation is flight software: it is built from the flight configuration
//! (`padnav_config::FlightSoftware`: datasheet, surveyed site, gains, envelope) and never
//! names the simulated world. Its only contact with the whole scenario is the node's
//! transport plumbing (fault injection and restarts, which padnav-runtime takes from the
//! scenario) and one call: `sc.flight_software()`.

use std::path::Path;

/// Names of the simulated world in padnav-config (true IMU errors, sway, truth, trajectory).
const WORLD: &[&str] = &[
    "Sway",
    "SwayKind",
    "SwayAxis",
    "TruthWorld",
    "TruthGravity",
    "padnav_config::Imu",
    "padnav_config::Pad",
    "padnav_config::Optical",
    "padnav_config::Flight",
    "padnav_config::Alignment",
    "initial_error",
    "gyro_bias_degph",
    "accel_bias_ug",
    "misalignment_arcsec",
    "scale_factor_ppm",
    "pad.sway",
    "sc.imu",
    "padnav_sensor",
];

fn sources() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = Vec::new();
    let mut stack = vec![dir];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push((
                    p.file_name().unwrap().to_string_lossy().into_owned(),
                    std::fs::read_to_string(&p).unwrap(),
                ));
            }
        }
    }
    assert!(out.len() > 5, "sources found: {}", out.len());
    out
}

/// Code lines only: comments removed (the docs may explain what the world is) and the
/// unit-test module at the end of a file (tests build their scenarios from a world).
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]\nmod tests").next().unwrap_or("");
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `w` in `c` as a whole name (not a prefix or suffix of a longer identifier).
fn names(c: &str, w: &str) -> bool {
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    c.match_indices(w).any(|(i, _)| {
        let before = c[..i].chars().next_back();
        let after = c[i + w.len()..].chars().next();
        let glued_before = w.starts_with(ident) && before.is_some_and(ident);
        let glued_after = w.ends_with(ident) && after.is_some_and(ident);
        !(glued_before || glued_after)
    })
}

#[test]
fn no_source_file_names_the_simulated_world() {
    for (name, text) in sources() {
        let c = code(&text);
        for w in WORLD {
            assert!(!names(&c, w), "{name} names the simulated world: `{w}`");
        }
        let uses_scenario = names(&c, "Scenario");
        assert!(
            !uses_scenario || name == "node.rs",
            "{name} takes the whole scenario; flight code takes FlightSoftware"
        );
        if name == "node.rs" {
            // every use of the scenario's contents: the flight part or the test hook
            for (i, _) in c.match_indices("sc.").filter(|(i, _)| {
                !c[..*i]
                    .chars()
                    .next_back()
                    .is_some_and(|ch| ch.is_alphanumeric() || ch == '_')
            }) {
                let rest = &c[i + 3..];
                assert!(
                    rest.starts_with("flight_software()"),
                    "node.rs reads `sc.{}`",
                    &rest[..rest.len().min(30)]
                );
            }
        }
    }
}
