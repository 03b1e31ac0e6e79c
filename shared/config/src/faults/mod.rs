//! `[[faults]]`: the faults a scenario injects (ARCHITECTURE.md "Faults between services").
//!
//! Off unless asked: a scenario without `[[faults]]` entries and without `--fault` options
//! injects nothing. Each entry names a target, a kind, the kind's parameters and an optional
//! window of mission time (s since sensor power-on, the messages' `t_sample_ns`):
//!
//! ```toml
//! [[faults]]
//! target = "imu/samples"            # a topic; "imu/samples>navigation": only that subscriber
//! kind = "drop"
//! params = { p = 0.01, burst = 10 } # 1 % of the messages start a burst of 10 lost ones
//! start_s = 40.0                    # optional; default: from power-on
//! end_s = 400.0                     # optional; default: to the end of the run
//! ```
//!
//! The same on the command line: `--fault 'imu/samples:drop:p=0.01,burst=10,start_s=40,end_s=400'`
//! (`<target>:<kind>[:key=value,...]`, see [`FaultSpec::parse_cli`]).
//!
//! # Targets
//!
//! - a topic name (`padnav_messages::topics`): bus faults on every subscriber of the topic (applied on
//!   the publisher's side, after the bus stamped `seq`/`t_pub_ns` and sealed the CRC);
//! - `<topic>><subscriber>` (e.g. `imu/samples>navigation`): bus faults only that
//!   subscriber sees (applied on its receiving side);
//! - `imu`: sensor-level faults in the IMU model, before quantization;
//! - a service name ([`SERVICE_NAMES`]): process faults.
//!
//! # Kinds and their parameters
//!
//! Every bus kind but `delay` takes `p` (probability per message that an event starts, in
//! \[0, 1\], default 1: every message of the window) and `count` (most events of this fault
//! over the run, ≥ 1; default unlimited). A window is `start_s <= t < end_s`.
//!
//! | kind | target | parameters | effect |
//! |---|---|---|---|
//! | `drop` | topic | `p`, `burst` (messages per event, 1..=[`MAX_DROP_BURST`], default 1), `count` | each event loses `burst` consecutive messages (a started burst runs to its end, even past `end_s`) |
//! | `delay` | topic | `samples` (1..=[`MAX_DELAY_SAMPLES`]) or `ms` ((0, [`MAX_DELAY_MS`]] of mission time), exactly one | every message of the window is held back `samples` later messages, or until a message `ms` later in mission time |
//! | `duplicate` | topic | `p`, `count` | the message is sent twice (same `seq`) |
//! | `reorder` | topic | `p`, `depth` (1..=[`MAX_REORDER_DEPTH`], default 1), `count` | the message is held back and sent after `depth` later ones |
//! | `corrupt` | topic | `p`, `bits` (distinct bits flipped, 1..=[`MAX_CORRUPT_BITS`], default 1), `count` | bits of the sealed message flipped: the CRC check fails |
//! | `freeze` | topic | `p`, `duration_s` ([0, [`MAX_FREEZE_S`]], default 0 = one message), `count` | for `duration_s` from an event, messages keep their own header but carry the body of the last message before the event (re-sealed): a stuck producer |
//! | `nan` | topic | `p`, `field` (an `f64` field of the payload, or an array's name for any of its elements; default any `f64` field), `inf` (bool, default false: NaN; true: ±Inf), `count` | the field set to NaN or ±Inf, CRC re-sealed |
//! | `spike` | topic | `p`, `field` (an `f64` field or a `count` field, as for `nan`), `magnitude` (± this, in the field's unit) or `sigma` (1σ of a Gaussian, in the field's unit), exactly one; `count` | the value shifted, CRC re-sealed |
//! | `bias_step` | `imu` | `axis` (`x`/`y`/`z`/`all` of S, or 0..=2), `gyro_degph` (±[`MAX_GYRO_BIAS_STEP_DEGPH`]) or `accel_ug` (±[`MAX_ACCEL_BIAS_STEP_UG`]), exactly one | a bias added during the window |
//! | `stuck` | `imu` | `axis`, `sensor` (`gyro`/`accel`), optional `gyro_degps` / `accel_mps2` (the value it sticks at; default the axis's last output before the window) | the axis outputs a constant rate during the window |
//! | `saturation` | `imu` | `gyro_degps` ((0, [`MAX_GYRO_LIMIT_DEGPS`]]) and/or `accel_mps2` ((0, [`MAX_ACCEL_LIMIT_MPS2`]]) | per-axis outputs clipped to ±limit during the window; the sample's status gets `SATURATED` |
//! | `scale_step` | `imu` | `axis`, `gyro_ppm` or `accel_ppm` (±[`MAX_SCALE_STEP_PPM`]), exactly one | a scale-factor error added during the window |
//! | `kill` | service | `at_s` (mission time, s), `restart` (bool, default false), `restart_after_s` ([0, [`MAX_RESTART_AFTER_S`]], default 0, only with `restart = true`) | SIGKILL at `at_s`, restarted `restart_after_s` later; takes no `start_s`/`end_s` |
//!
//! # The module
//!
//! [`spec`]: an entry as written (TOML or `--fault`) and the CLI form's parser; [`model`]:
//! the typed fault; [`kinds`]: the table of kinds — each kind's name, target class and
//! parameter reader in one row; [`params`]: the parameter reader and the errors that name
//! an entry's keys.

mod kinds;
mod model;
mod params;
mod spec;

pub use model::{
    BiasStep, DelayBy, Fault, FaultKind, FaultTarget, ImuAxis, ImuSensor, SpikeSize, StuckAt,
};
pub use params::FaultParam;
pub use spec::{CampaignCase, FaultSpec};

use crate::ConfigError;

/// Service names a process fault or a directed bus fault may name.
pub const SERVICE_NAMES: [&str; 5] = [
    "sensor",
    "alignment",
    "navigation",
    "telemetry",
    "flightctl",
];
/// Services a `kill` may target: flightctl is the supervisor that carries the kill out.
pub const KILLABLE_SERVICES: [&str; 4] = ["sensor", "alignment", "navigation", "telemetry"];
/// Every fault kind, in the order of the table above (the names of [`kinds::KINDS`]).
pub const FAULT_KINDS: [&str; kinds::KINDS.len()] = kinds::names();

/// Longest drop burst: 1000 s of 100 Hz data, far beyond any recovery a receiver attempts.
pub const MAX_DROP_BURST: i64 = 100_000;
/// Longest delay in messages: 10 s at 100 Hz; the injector holds them in a fixed ring.
pub const MAX_DELAY_SAMPLES: i64 = 1000;
/// Longest delay in mission time: 1 s; at the highest IMU rate (1 kHz) 1000 messages,
/// within the injector's fixed ring (padnav-faults `MAX_HELD`).
pub const MAX_DELAY_MS: f64 = 1000.0;
/// Deepest reorder: 64 messages, 0.64 s at 100 Hz; the held messages sit in a fixed ring.
pub const MAX_REORDER_DEPTH: i64 = 64;
/// Most bits one corruption flips: 64; CRC-32 catches every error of up to 3 bits and the
/// injector re-draws in the 2⁻³² case a larger pattern would pass.
pub const MAX_CORRUPT_BITS: i64 = 64;
/// Longest single freeze: one hour of mission time, longer than any padnav run phase.
pub const MAX_FREEZE_S: f64 = 3600.0;
/// Largest gyro bias step: 10⁵ deg/h (28 deg/s), far outside any navigation-grade gyro.
pub const MAX_GYRO_BIAS_STEP_DEGPH: f64 = 1e5;
/// Largest accelerometer bias step: 10⁶ µg (1 g₀).
pub const MAX_ACCEL_BIAS_STEP_UG: f64 = 1e6;
/// Largest stuck gyro output: 10⁴ deg/s, beyond any strapdown gyro's range.
pub const MAX_STUCK_GYRO_DEGPS: f64 = 1e4;
/// Largest stuck accelerometer output: 10⁴ m/s² (~1000 g₀).
pub const MAX_STUCK_ACCEL_MPS2: f64 = 1e4;
/// Largest gyro saturation limit: 10⁴ deg/s (a limit above every rate the vehicle reaches).
pub const MAX_GYRO_LIMIT_DEGPS: f64 = 1e4;
/// Largest accelerometer saturation limit: 10⁴ m/s².
pub const MAX_ACCEL_LIMIT_MPS2: f64 = 1e4;
/// Largest scale-factor step: 10⁶ ppm (a 100 % error).
pub const MAX_SCALE_STEP_PPM: f64 = 1e6;
/// Longest wait before a restart: 10 minutes of mission time, a whole flight.
pub const MAX_RESTART_AFTER_S: f64 = 600.0;
/// Most events a `count` may allow: 10⁹ (unlimited is the default).
pub const MAX_EVENT_COUNT: i64 = 1_000_000_000;
/// Latest mission time a window or a kill may name when no run length is known: 10⁶ s.
pub const MAX_MISSION_TIME_S: f64 = 1e6;

/// Check every entry of a scenario (`origin` names it); `run_end_s` is the run's last
/// mission time, the latest `start_s`/`at_s` allowed.
pub fn validate_faults(
    faults: &[FaultSpec],
    origin: &str,
    run_end_s: f64,
) -> Result<(), ConfigError> {
    for (i, f) in faults.iter().enumerate() {
        f.check(&params::Label::Entry(i), origin, run_end_s)?;
    }
    Ok(())
}

/// The typed faults of a scenario, in entry order (index = position).
pub fn resolve_faults(faults: &[FaultSpec], origin: &str) -> Result<Vec<Fault>, ConfigError> {
    faults
        .iter()
        .enumerate()
        .map(|(i, f)| f.resolve(origin, i))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;

    fn scenario_err(toml_text: &str) -> String {
        match Scenario::from_toml(toml_text, "x.toml") {
            Ok(_) => panic!("accepted:\n{toml_text}"),
            Err(e) => e.to_string(),
        }
    }

    fn cli_err(text: &str) -> String {
        match FaultSpec::parse_cli(text) {
            Ok(s) => panic!("accepted `{text}` as {s:?}"),
            Err(e) => e.to_string(),
        }
    }

    fn contains_all(e: &str, parts: &[&str]) {
        for p in parts {
            assert!(e.contains(p), "`{p}` missing from: {e}");
        }
    }

    #[test]
    fn no_faults_unless_asked() {
        let s = Scenario::from_toml("", "x.toml").unwrap();
        assert!(s.faults.is_empty());
    }

    #[test]
    fn toml_entries_parse_into_typed_faults() {
        let s = Scenario::from_toml(
            r#"
[[faults]]
target = "imu/samples"
kind = "drop"
params = { p = 0.01, burst = 10 }
start_s = 40.0
end_s = 400

[[faults]]
target = "imu/samples>navigation"
kind = "delay"
params = { ms = 25 }

[[faults]]
target = "imu"
kind = "stuck"
params = { axis = "y", sensor = "gyro" }
start_s = 100

[[faults]]
target = "alignment"
kind = "kill"
params = { at_s = 200, restart = true, restart_after_s = 2.5 }
"#,
            "x.toml",
        )
        .unwrap();
        let f = resolve_faults(&s.faults, "x.toml").unwrap();
        assert_eq!(f.len(), 4);
        assert_eq!(
            f[0],
            Fault {
                target: FaultTarget::Topic {
                    topic: "imu/samples",
                    subscriber: None
                },
                kind: FaultKind::Drop { p: 0.01, burst: 10 },
                start_s: 40.0,
                end_s: 400.0,
                max_events: None,
            }
        );
        assert_eq!(
            f[1].target,
            FaultTarget::Topic {
                topic: "imu/samples",
                subscriber: Some("navigation")
            }
        );
        assert_eq!(f[1].kind, FaultKind::Delay(DelayBy::Ms(25.0)));
        assert_eq!(f[1].end_s, f64::INFINITY);
        assert_eq!(
            f[2].kind,
            FaultKind::Stuck {
                axis: ImuAxis::Y,
                sensor: ImuSensor::Gyro,
                at: StuckAt::Last
            }
        );
        assert_eq!(
            f[3].kind,
            FaultKind::Kill {
                at_s: 200.0,
                restart: true,
                restart_after_s: 2.5
            }
        );
    }

    #[test]
    fn cli_form_parses_and_round_trips() {
        let s = FaultSpec::parse_cli("imu/samples:drop:p=0.01,burst=10").unwrap();
        assert_eq!(s.target, "imu/samples");
        assert_eq!(s.kind, "drop");
        assert_eq!(s.params.get("p"), Some(&FaultParam::Float(0.01)));
        assert_eq!(s.params.get("burst"), Some(&FaultParam::Int(10)));
        assert_eq!((s.start_s, s.end_s), (None, None));
        let s = FaultSpec::parse_cli(
            "nav/state:nan:field=c_b_e[1][2],inf=true,p=0.5,start_s=430,end_s=500.5",
        )
        .unwrap();
        assert_eq!((s.start_s, s.end_s), (Some(430.0), Some(500.5)));
        let f = s.resolve("cli", 0).unwrap();
        assert_eq!(
            f.kind,
            FaultKind::Nan {
                p: 0.5,
                field: Some("c_b_e[1][2]".into()),
                inf: true
            }
        );
        // the Display form is the CLI form and reads back to the same fault
        let again = FaultSpec::parse_cli(&s.to_string()).unwrap();
        assert_eq!(again.resolve("cli", 0).unwrap(), f);
        // no parameters at all
        let s = FaultSpec::parse_cli("sim/truth:duplicate").unwrap();
        assert_eq!(
            s.resolve("cli", 0).unwrap().kind,
            FaultKind::Duplicate { p: 1.0 }
        );
        // a TOML entry prints in the CLI form
        let sc = Scenario::from_toml(
            "[[faults]]\ntarget = \"imu\"\nkind = \"bias_step\"\nparams = { axis = 0, gyro_degph = 10 }\nstart_s = 50\n",
            "x.toml",
        )
        .unwrap();
        assert_eq!(
            sc.faults[0].to_string(),
            "imu:bias_step:axis=0,gyro_degph=10,start_s=50"
        );
    }

    #[test]
    fn every_kind_accepts_its_documented_parameters() {
        for text in [
            "imu/samples:drop:p=0.01,burst=10,count=3",
            "imu/samples:delay:samples=5",
            "imu/samples:delay:ms=20.5",
            "align/state:duplicate:p=0.1",
            "imu/samples:reorder:p=0.01,depth=3",
            "imu/samples:corrupt:p=0.01,bits=3",
            "imu/samples:freeze:duration_s=1.5,count=1,start_s=100",
            "nav/state:nan:p=0.01",
            "nav/state:nan:field=v_ned_mps,inf=true",
            "imu/samples:spike:field=gyro_counts[2],magnitude=500",
            "nav/state:spike:sigma=3.5",
            "imu:bias_step:axis=x,gyro_degph=10",
            "imu:bias_step:axis=all,accel_ug=-300",
            "imu:stuck:axis=z,sensor=accel",
            "imu:stuck:axis=1,sensor=gyro,gyro_degps=0.5",
            "imu:saturation:gyro_degps=300",
            "imu:saturation:gyro_degps=300,accel_mps2=50",
            "imu:scale_step:axis=y,gyro_ppm=500",
            "imu:scale_step:axis=y,accel_ppm=-200",
            "navigation:kill:at_s=450",
            "sensor:kill:at_s=450,restart=true,restart_after_s=1",
        ] {
            if let Err(e) = FaultSpec::parse_cli(text) {
                panic!("`{text}` rejected: {e}");
            }
        }
    }

    #[test]
    fn unknown_target_kind_and_parameter_are_named() {
        let e = cli_err("imu/sample:drop:p=0.1");
        contains_all(
            &e,
            &[
                "--fault 'imu/sample:drop:p=0.1'",
                "target",
                "imu/sample",
                "imu/samples",
            ],
        );
        let e = cli_err("imu/samples>guidance:drop");
        contains_all(&e, &["guidance", "subscriber", "navigation"]);
        let e = cli_err("imu/samples:dorp:p=0.1");
        contains_all(&e, &["kind", "dorp", "drop, delay"]);
        let e = cli_err("imu/samples:drop:q=0.1");
        contains_all(&e, &["`q`", "unknown parameter of drop", "p, burst, count"]);
        let e = cli_err("imu:drop:p=0.1");
        contains_all(&e, &["`imu` cannot take a drop fault", "topic target"]);
        let e = cli_err("imu/samples:stuck:axis=x,sensor=gyro");
        contains_all(&e, &["cannot take a stuck fault", "`imu`"]);
        let e = cli_err("flightctl:kill:at_s=3");
        contains_all(&e, &["flightctl", "cannot be killed"]);
        let e = cli_err("imu/samples");
        contains_all(&e, &["kind", "missing", "<target>:<kind>"]);
        let e = cli_err("imu/samples:drop:p");
        contains_all(&e, &["`p`", "key=value"]);
        let e = cli_err("imu/samples:drop:p=0.1,p=0.2");
        contains_all(&e, &["`p`", "given twice"]);
    }

    #[test]
    fn out_of_range_values_name_key_and_range() {
        let e = cli_err("imu/samples:drop:p=1.5");
        contains_all(&e, &["`p` = 1.5", "[0, 1]", "probability"]);
        let e = cli_err("imu/samples:drop:burst=0");
        contains_all(&e, &["`burst` = 0", "[1, 100000]"]);
        let e = cli_err("imu/samples:delay:samples=5000");
        contains_all(&e, &["`samples` = 5000", "[1, 1000]"]);
        let e = cli_err("imu/samples:delay:ms=0");
        contains_all(&e, &["`ms` = 0", "(0, 1000]", "ms"]);
        let e = cli_err("imu/samples:delay");
        contains_all(&e, &["delay needs `samples` or `ms`"]);
        let e = cli_err("imu/samples:delay:samples=2,ms=5");
        contains_all(&e, &["either `samples` or `ms`"]);
        let e = cli_err("imu/samples:reorder:depth=100");
        contains_all(&e, &["`depth` = 100", "[1, 64]"]);
        let e = cli_err("imu/samples:corrupt:bits=65");
        contains_all(&e, &["`bits` = 65", "[1, 64]"]);
        let e = cli_err("imu/samples:freeze:duration_s=-1");
        contains_all(&e, &["`duration_s` = -1", "[0, 3600]"]);
        let e = cli_err("nav/state:nan:inf=yes");
        contains_all(&e, &["`inf`", "true or false", "yes"]);
        let e = cli_err("nav/state:spike:magnitude=0");
        contains_all(&e, &["`magnitude` = 0", "(0,"]);
        let e = cli_err("nav/state:spike");
        contains_all(&e, &["spike needs `magnitude` or `sigma`"]);
        let e = cli_err("imu/samples:drop:count=0");
        contains_all(&e, &["`count` = 0", "[1, 1000000000]"]);
        let e = cli_err("imu:bias_step:axis=w,gyro_degph=1");
        contains_all(&e, &["`axis`", "`w` is not an axis", "x, y, z, all"]);
        let e = cli_err("imu:bias_step:gyro_degph=1");
        contains_all(&e, &["`axis`", "required"]);
        let e = cli_err("imu:bias_step:axis=x,gyro_degph=1e6");
        contains_all(&e, &["`gyro_degph` = 1000000", "[-100000, 100000] deg/h"]);
        let e = cli_err("imu:bias_step:axis=x,gyro_degph=1,accel_ug=2");
        contains_all(&e, &["either `gyro_degph` or `accel_ug`"]);
        let e = cli_err("imu:stuck:axis=x");
        contains_all(&e, &["`sensor`", "gyro or accel"]);
        let e = cli_err("imu:stuck:axis=x,sensor=mag");
        contains_all(&e, &["`mag` is not a sensor"]);
        let e = cli_err("imu:stuck:axis=x,sensor=accel,gyro_degps=1");
        contains_all(&e, &["`gyro_degps`", "stuck accel takes `accel_mps2`"]);
        let e = cli_err("imu:saturation");
        contains_all(&e, &["saturation needs `gyro_degps` and/or `accel_mps2`"]);
        let e = cli_err("imu:saturation:gyro_degps=-5");
        contains_all(&e, &["`gyro_degps` = -5", "(0, 10000] deg/s"]);
        let e = cli_err("imu:scale_step:axis=x,gyro_ppm=2e6");
        contains_all(&e, &["`gyro_ppm` = 2000000", "ppm"]);
        let e = cli_err("navigation:kill");
        contains_all(&e, &["`at_s`", "required"]);
        let e = cli_err("navigation:kill:at_s=-1");
        contains_all(&e, &["`at_s` = -1", "[0,"]);
        let e = cli_err("navigation:kill:at_s=5,restart_after_s=2");
        contains_all(&e, &["`restart_after_s`", "only with restart = true"]);
        let e = cli_err("navigation:kill:at_s=5,start_s=1");
        contains_all(&e, &["`start_s`", "no window"]);
        let e = cli_err("imu/samples:drop:start_s=10,end_s=5");
        contains_all(&e, &["`end_s` = 5", "(10,", "after start_s"]);
        let e = cli_err("imu/samples:drop:start_s=-3");
        contains_all(&e, &["`start_s` = -3", "[0,"]);
        let e = cli_err("imu/samples:drop:start_s=soon");
        contains_all(&e, &["`start_s`", "`soon` is not a number"]);
        let e = cli_err("imu/samples:drop:p=high");
        contains_all(&e, &["`p`", "must be a number", "high"]);
        let e = cli_err("imu/samples:drop:burst=2.5");
        contains_all(&e, &["`burst`", "whole number", "2.5"]);
    }

    #[test]
    fn scenario_errors_name_the_entry_index_text_and_key() {
        let e = scenario_err(
            "[[faults]]\ntarget = \"imu/samples\"\nkind = \"drop\"\n\n[[faults]]\ntarget = \"imu/samples\"\nkind = \"drop\"\nparams = { p = 2.0, burst = 10 }\n",
        );
        contains_all(
            &e,
            &[
                "x.toml",
                "faults[1].params.p",
                "= 2",
                "[0, 1]",
                "faults[1] = `imu/samples:drop:burst=10,p=2`",
            ],
        );
        let e = scenario_err("[[faults]]\ntarget = \"nav/sate\"\nkind = \"nan\"\n");
        contains_all(
            &e,
            &["faults[0].target", "nav/sate", "faults[0] = `nav/sate:nan`"],
        );
        let e =
            scenario_err("[[faults]]\ntarget = \"nav/state\"\nkind = \"nan\"\nparam = { p = 1 }\n");
        contains_all(&e, &["param", "x.toml"]);
        let e = scenario_err("[[faults]]\ntarget = \"nav/state\"\nkind = \"explode\"\n");
        contains_all(&e, &["faults[0].kind", "explode", "kinds are"]);
        // start and kill times must fall inside the run (430 s pad + 540 s flight by default)
        let e =
            scenario_err("[[faults]]\ntarget = \"nav/state\"\nkind = \"nan\"\nstart_s = 5000\n");
        contains_all(&e, &["faults[0].start_s", "= 5000", "[0, 970]"]);
        let e = scenario_err(
            "[[faults]]\ntarget = \"telemetry\"\nkind = \"kill\"\nparams = { at_s = 1000 }\n",
        );
        contains_all(&e, &["faults[0].params.at_s", "= 1000", "[0, 970]"]);
    }
}
