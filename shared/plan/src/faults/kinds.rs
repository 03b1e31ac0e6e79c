//! The fault kinds, one row each: its name, the class of target it takes and the reader of
//! its parameters. The names, the order of the documentation's table and the
//! CLI's list of kinds all come from [`KINDS`].

use super::params::{invalid, parse_target, Label, Params, Problem};
use super::spec::FaultSpec;
use super::*;
use crate::{topic_list, ConfigError};

/// What a kind may be aimed at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Class {
    /// The IMU model, before quantization (`imu`).
    Imu,
    /// A service process.
    Service,
    /// A topic, or one subscriber of it.
    Topic,
}

/// One kind: name, target class, parameter reader.
pub(super) struct Kind {
    pub name: &'static str,
    pub class: Class,
    read: fn(&mut Read) -> Result<FaultKind, Problem>,
}

/// Every kind, in the order of the module's table.
pub(super) const KINDS: [Kind; 13] = [
    Kind {
        name: "drop",
        class: Class::Topic,
        read: read_drop,
    },
    Kind {
        name: "delay",
        class: Class::Topic,
        read: read_delay,
    },
    Kind {
        name: "duplicate",
        class: Class::Topic,
        read: read_duplicate,
    },
    Kind {
        name: "reorder",
        class: Class::Topic,
        read: read_reorder,
    },
    Kind {
        name: "corrupt",
        class: Class::Topic,
        read: read_corrupt,
    },
    Kind {
        name: "freeze",
        class: Class::Topic,
        read: read_freeze,
    },
    Kind {
        name: "nan",
        class: Class::Topic,
        read: read_nan,
    },
    Kind {
        name: "spike",
        class: Class::Topic,
        read: read_spike,
    },
    Kind {
        name: "bias_step",
        class: Class::Imu,
        read: read_bias_step,
    },
    Kind {
        name: "stuck",
        class: Class::Imu,
        read: read_stuck,
    },
    Kind {
        name: "saturation",
        class: Class::Imu,
        read: read_saturation,
    },
    Kind {
        name: "scale_step",
        class: Class::Imu,
        read: read_scale_step,
    },
    Kind {
        name: "kill",
        class: Class::Service,
        read: read_kill,
    },
];

/// The kinds' names, in table order.
pub(super) const fn names() -> [&'static str; KINDS.len()] {
    let mut n = [""; KINDS.len()];
    let mut i = 0;
    while i < KINDS.len() {
        n[i] = KINDS[i].name;
        i += 1;
    }
    n
}

/// What a kind's reader sees: the entry's parameters, its target, the entry itself and the
/// run's end; it sets the entry's `count`.
pub(super) struct Read<'a> {
    pr: Params<'a>,
    target: &'a FaultTarget,
    spec: &'a FaultSpec,
    run_end_s: f64,
    max_events: Option<u64>,
}

impl Read<'_> {
    /// `count`: most events over the run.
    fn count(&mut self) -> Result<(), Problem> {
        self.max_events = self
            .pr
            .int(
                "count",
                1,
                MAX_EVENT_COUNT,
                "(most events; default unlimited)",
            )?
            .map(|c| c as u64);
        Ok(())
    }
}

impl FaultSpec {
    /// Check the entry and give the typed fault. `origin` names the scenario in errors,
    /// `index` the entry (`faults[index]`).
    pub fn resolve(&self, origin: &str, index: usize) -> Result<Fault, ConfigError> {
        self.check(&Label::Entry(index), origin, MAX_MISSION_TIME_S)
    }

    pub(super) fn check(
        &self,
        label: &Label,
        origin: &str,
        run_end_s: f64,
    ) -> Result<Fault, ConfigError> {
        typed(self, run_end_s).map_err(|p| p.into_error(origin, label, &self.to_string()))
    }
}

/// Check `spec` and give its typed fault (`run_end_s`: the latest window start or kill).
pub(super) fn typed(spec: &FaultSpec, run_end_s: f64) -> Result<Fault, Problem> {
    let target = parse_target(&spec.target)?;
    let Some(k) = KINDS.iter().find(|k| k.name == spec.kind) else {
        return Err(invalid(
            "kind",
            format!(
                "unknown fault kind `{}`; kinds are {}",
                spec.kind,
                FAULT_KINDS.join(", ")
            ),
        ));
    };
    let kind = k.name;
    let fits = matches!(
        (k.class, &target),
        (Class::Imu, FaultTarget::Imu)
            | (Class::Service, FaultTarget::Service(_))
            | (Class::Topic, FaultTarget::Topic { .. })
    );
    if !fits {
        let needs = match k.class {
            Class::Imu => "the target `imu`".to_string(),
            Class::Service => format!("a service target ({})", KILLABLE_SERVICES.join(", ")),
            Class::Topic => format!("a topic target ({})", topic_list()),
        };
        return Err(invalid(
            "target",
            format!(
                "`{}` cannot take a {kind} fault: {kind} needs {needs}",
                spec.target
            ),
        ));
    }
    let mut r = Read {
        pr: Params::new(kind, &spec.params),
        target: &target,
        spec,
        run_end_s,
        max_events: None,
    };
    let fk = (k.read)(&mut r)?;
    let (pr, max_events) = (r.pr, r.max_events);
    pr.finish()?;
    let start_s = match spec.start_s {
        None => 0.0,
        Some(s) if s.is_finite() && (0.0..=run_end_s).contains(&s) => s,
        Some(s) => {
            return Err(Problem::Range {
                key: "start_s".into(),
                value: s.to_string(),
                allowed: format!("must be in [0, {run_end_s}] s of mission time (within the run)"),
            });
        }
    };
    let end_s = match spec.end_s {
        None => f64::INFINITY,
        Some(e) if e.is_finite() && e > start_s && e <= MAX_MISSION_TIME_S => e,
        Some(e) => {
            return Err(Problem::Range {
                key: "end_s".into(),
                value: e.to_string(),
                allowed: format!(
                    "must be in ({start_s}, {MAX_MISSION_TIME_S}] s of mission time (after start_s)"
                ),
            });
        }
    };
    Ok(Fault {
        target,
        kind: fk,
        start_s,
        end_s,
        max_events,
    })
}

/// `one_of` returned neither value: it cannot, but say so instead of panicking.
fn unreachable_none<T>(kind: &str) -> Result<T, Problem> {
    Err(invalid("params", format!("{kind}: no size given")))
}

/// A fault of probability `p` with one whole parameter `key` in `1..=max`, default 1 (of
/// `unit`), and a `count`: `drop`'s burst, `reorder`'s depth, `corrupt`'s bits.
fn read_p_and_n(
    r: &mut Read,
    (key, max, unit): (&'static str, i64, &str),
    kind: impl FnOnce(f64, u32) -> FaultKind,
) -> Result<FaultKind, Problem> {
    let p = r.pr.p()?;
    let n = r.pr.int(key, 1, max, unit)?.unwrap_or(1) as u32;
    r.count()?;
    Ok(kind(p, n))
}

fn read_drop(r: &mut Read) -> Result<FaultKind, Problem> {
    let burst = ("burst", MAX_DROP_BURST, "(messages lost per event)");
    read_p_and_n(r, burst, |p, burst| FaultKind::Drop { p, burst })
}

fn read_delay(r: &mut Read) -> Result<FaultKind, Problem> {
    let samples =
        r.pr.int("samples", 1, MAX_DELAY_SAMPLES, "(later messages)")?;
    let ms =
        r.pr.num("ms", 0.0, MAX_DELAY_MS, true, "ms of mission time")?;
    Ok(match (samples, ms) {
        (Some(n), None) => FaultKind::Delay(DelayBy::Samples(n as u32)),
        (None, Some(ms)) => FaultKind::Delay(DelayBy::Ms(ms)),
        (Some(_), Some(_)) => {
            return Err(invalid("ms", "give either `samples` or `ms`, not both"));
        }
        (None, None) => {
            return Err(invalid("params", "delay needs `samples` or `ms`"));
        }
    })
}

fn read_duplicate(r: &mut Read) -> Result<FaultKind, Problem> {
    let p = r.pr.p()?;
    r.count()?;
    Ok(FaultKind::Duplicate { p })
}

fn read_reorder(r: &mut Read) -> Result<FaultKind, Problem> {
    let depth = ("depth", MAX_REORDER_DEPTH, "(later messages sent first)");
    read_p_and_n(r, depth, |p, depth| FaultKind::Reorder { p, depth })
}

fn read_corrupt(r: &mut Read) -> Result<FaultKind, Problem> {
    let bits = (
        "bits",
        MAX_CORRUPT_BITS,
        "(distinct bits flipped per message)",
    );
    read_p_and_n(r, bits, |p, bits| FaultKind::Corrupt { p, bits })
}

fn read_freeze(r: &mut Read) -> Result<FaultKind, Problem> {
    let p = r.pr.p()?;
    let duration_s =
        r.pr.num(
            "duration_s",
            0.0,
            MAX_FREEZE_S,
            false,
            "s (0 = one message)",
        )?
        .unwrap_or(0.0);
    r.count()?;
    Ok(FaultKind::Freeze { p, duration_s })
}

fn read_nan(r: &mut Read) -> Result<FaultKind, Problem> {
    let p = r.pr.p()?;
    let field = r.pr.text("field")?.map(str::to_string);
    let inf = r.pr.boolean("inf")?.unwrap_or(false);
    r.count()?;
    Ok(FaultKind::Nan { p, field, inf })
}

fn read_spike(r: &mut Read) -> Result<FaultKind, Problem> {
    let p = r.pr.p()?;
    let field = r.pr.text("field")?.map(str::to_string);
    let (m, s) = r.pr.one_of(
        ("magnitude", 0.0, 1e15, true, "in the field's unit"),
        ("sigma", 0.0, 1e15, true, "in the field's unit"),
    )?;
    r.count()?;
    let size = match (m, s) {
        (Some(m), _) => SpikeSize::Magnitude(m),
        (_, Some(s)) => SpikeSize::Sigma(s),
        (None, None) => unreachable_none("spike")?,
    };
    Ok(FaultKind::Spike { p, field, size })
}

fn read_bias_step(r: &mut Read) -> Result<FaultKind, Problem> {
    let axis = r.pr.axis()?;
    let (g, a) = r.pr.one_of(
        (
            "gyro_degph",
            -MAX_GYRO_BIAS_STEP_DEGPH,
            MAX_GYRO_BIAS_STEP_DEGPH,
            false,
            "deg/h",
        ),
        (
            "accel_ug",
            -MAX_ACCEL_BIAS_STEP_UG,
            MAX_ACCEL_BIAS_STEP_UG,
            false,
            "µg",
        ),
    )?;
    let step = match (g, a) {
        (Some(g), _) => BiasStep::GyroDegph(g),
        (_, Some(a)) => BiasStep::AccelUg(a),
        (None, None) => unreachable_none("bias_step")?,
    };
    Ok(FaultKind::BiasStep { axis, step })
}

fn read_stuck(r: &mut Read) -> Result<FaultKind, Problem> {
    let axis = r.pr.axis()?;
    let sensor = match r.pr.text("sensor")? {
        Some("gyro") => ImuSensor::Gyro,
        Some("accel") => ImuSensor::Accel,
        Some(other) => {
            return Err(invalid(
                "sensor",
                format!("`{other}` is not a sensor: gyro or accel"),
            ));
        }
        None => return Err(invalid("sensor", "is required: gyro or accel")),
    };
    let g = r.pr.num(
        "gyro_degps",
        -MAX_STUCK_GYRO_DEGPS,
        MAX_STUCK_GYRO_DEGPS,
        false,
        "deg/s",
    )?;
    let a = r.pr.num(
        "accel_mps2",
        -MAX_STUCK_ACCEL_MPS2,
        MAX_STUCK_ACCEL_MPS2,
        false,
        "m/s²",
    )?;
    let at = match (sensor, g, a) {
        (_, Some(_), Some(_)) => {
            return Err(invalid(
                "accel_mps2",
                "give the stuck value of one sensor only",
            ));
        }
        (ImuSensor::Accel, Some(_), None) => {
            return Err(invalid(
                "gyro_degps",
                "a stuck accel takes `accel_mps2`, not `gyro_degps`",
            ));
        }
        (ImuSensor::Gyro, None, Some(_)) => {
            return Err(invalid(
                "accel_mps2",
                "a stuck gyro takes `gyro_degps`, not `accel_mps2`",
            ));
        }
        (_, Some(g), None) => StuckAt::GyroDegps(g),
        (_, None, Some(a)) => StuckAt::AccelMps2(a),
        (_, None, None) => StuckAt::Last,
    };
    Ok(FaultKind::Stuck { axis, sensor, at })
}

fn read_saturation(r: &mut Read) -> Result<FaultKind, Problem> {
    let g =
        r.pr.num("gyro_degps", 0.0, MAX_GYRO_LIMIT_DEGPS, true, "deg/s")?;
    let a =
        r.pr.num("accel_mps2", 0.0, MAX_ACCEL_LIMIT_MPS2, true, "m/s²")?;
    if g.is_none() && a.is_none() {
        return Err(invalid(
            "params",
            "saturation needs `gyro_degps` and/or `accel_mps2` (the limits)",
        ));
    }
    Ok(FaultKind::Saturation {
        gyro_degps: g,
        accel_mps2: a,
    })
}

fn read_scale_step(r: &mut Read) -> Result<FaultKind, Problem> {
    let axis = r.pr.axis()?;
    let l = (-MAX_SCALE_STEP_PPM, MAX_SCALE_STEP_PPM, false, "ppm");
    let (g, a) = r.pr.one_of(
        ("gyro_ppm", l.0, l.1, l.2, l.3),
        ("accel_ppm", l.0, l.1, l.2, l.3),
    )?;
    let (sensor, ppm) = match (g, a) {
        (Some(g), _) => (ImuSensor::Gyro, g),
        (_, Some(a)) => (ImuSensor::Accel, a),
        (None, None) => unreachable_none("scale_step")?,
    };
    Ok(FaultKind::ScaleStep { axis, sensor, ppm })
}

fn read_kill(r: &mut Read) -> Result<FaultKind, Problem> {
    if let FaultTarget::Service(s) = r.target {
        if !KILLABLE_SERVICES.contains(s) {
            return Err(invalid(
                "target",
                format!(
                    "`{s}` cannot be killed (it carries the kill out); services are {}",
                    KILLABLE_SERVICES.join(", ")
                ),
            ));
        }
    }
    if r.spec.start_s.is_some() || r.spec.end_s.is_some() {
        let key = if r.spec.start_s.is_some() {
            "start_s"
        } else {
            "end_s"
        };
        return Err(invalid(key, "a kill happens at `at_s`; it has no window"));
    }
    let Some(at_s) = r.pr.num(
        "at_s",
        0.0,
        r.run_end_s,
        false,
        "s of mission time (within the run)",
    )?
    else {
        return Err(invalid(
            "at_s",
            "is required: the mission time of the kill (s)",
        ));
    };
    let restart = r.pr.boolean("restart")?.unwrap_or(false);
    let after =
        r.pr.num("restart_after_s", 0.0, MAX_RESTART_AFTER_S, false, "s")?;
    if after.is_some() && !restart {
        return Err(invalid("restart_after_s", "only with restart = true"));
    }
    Ok(FaultKind::Kill {
        at_s,
        restart,
        restart_after_s: after.unwrap_or(0.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The module's table of kinds (its documentation) lists the kinds of [`KINDS`], in
    /// order, each once, with the target class the table gives.
    #[test]
    fn the_documented_table_is_the_table_of_kinds() {
        let doc = include_str!("mod.rs");
        let rows: Vec<(&str, &str)> = doc
            .lines()
            .filter_map(|l| l.strip_prefix("//! | `"))
            .filter_map(|l| {
                let (name, rest) = l.split_once('`')?;
                let target = rest.trim_start_matches(" | ").split(" |").next()?;
                Some((name, target.trim()))
            })
            .collect();
        let want: Vec<(&str, &str)> = KINDS
            .iter()
            .map(|k| {
                let t = match k.class {
                    Class::Imu => "`imu`",
                    Class::Service => "service",
                    Class::Topic => "topic",
                };
                (k.name, t)
            })
            .collect();
        assert_eq!(rows, want);
    }
}
