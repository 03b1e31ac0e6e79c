//! The flight-software boundary in the sources (issue 15): a flight crate's `src/` never
//! names the simulated world nor takes the whole scenario — its node is started from the
//! flight configuration (padnav-flight) and the run's plan (padnav-plan). Shared by the
//! alignment's and the navigation's `tests/boundary.rs`, beside the crate-graph check
//! ([`crate::graph`]: the crate cannot even reach padnav-config).

use std::path::Path;

/// Names of the simulated world in padnav-config (true IMU errors, sway, truth, trajectory),
/// the scenario crate itself and the simulator.
pub const WORLD: &[&str] = &[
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
    "padnav_config",
];

fn sources(dir: &Path) -> Vec<(String, String)> {
    let dir = dir.to_path_buf();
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

/// Assert the boundary for the crate whose sources are in `src`: no file names a [`WORLD`]
/// name or the whole `Scenario`.
pub fn assert_flight_only(src: &Path) {
    for (name, text) in sources(src) {
        let c = code(&text);
        for w in WORLD {
            assert!(!names(&c, w), "{name} names the simulated world: `{w}`");
        }
        assert!(
            !names(&c, "Scenario"),
            "{name} takes the whole scenario; flight code takes FlightSoftware and the RunPlan"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crate_with(file: &str, text: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("padnav-boundary-{}-{file}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        for i in 0..6 {
            std::fs::write(d.join(format!("m{i}.rs")), "pub fn f() {}\n").unwrap();
        }
        std::fs::write(d.join(file), text).unwrap();
        d
    }

    #[test]
    #[should_panic(expected = "names the simulated world: `SwayKind`")]
    fn a_world_name_in_flight_code_is_caught() {
        assert_flight_only(&crate_with("lib.rs", "use padnav_config::SwayKind;\n"));
    }

    #[test]
    #[should_panic(expected = "node.rs takes the whole scenario")]
    fn a_node_taking_the_whole_scenario_is_caught() {
        assert_flight_only(&crate_with(
            "node.rs",
            "fn n(sc: &Scenario) { let _ = sc.run.seed; }\n",
        ));
    }

    #[test]
    fn a_comment_about_the_world_is_not_code() {
        assert_flight_only(&crate_with(
            "lib.rs",
            "// the sway (SwayKind) is the world's\n",
        ));
    }
}
