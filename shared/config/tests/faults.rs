//! The `[[faults]]` entries (padnav-plan's `faults`) as a scenario file carries them: the
//! readers' errors name the file, the entry and the key.

use padnav_config::faults::*;
use padnav_config::Scenario;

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
    let e = scenario_err("[[faults]]\ntarget = \"nav/state\"\nkind = \"nan\"\nparam = { p = 1 }\n");
    contains_all(&e, &["param", "x.toml"]);
    let e = scenario_err("[[faults]]\ntarget = \"nav/state\"\nkind = \"explode\"\n");
    contains_all(&e, &["faults[0].kind", "explode", "kinds are"]);
    // start and kill times must fall inside the run (430 s pad + 540 s flight by default)
    let e = scenario_err("[[faults]]\ntarget = \"nav/state\"\nkind = \"nan\"\nstart_s = 5000\n");
    contains_all(&e, &["faults[0].start_s", "= 5000", "[0, 970]"]);
    let e = scenario_err(
        "[[faults]]\ntarget = \"telemetry\"\nkind = \"kill\"\nparams = { at_s = 1000 }\n",
    );
    contains_all(&e, &["faults[0].params.at_s", "= 1000", "[0, 970]"]);
}
