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

use crate::{topic_list, ConfigError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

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
/// Every fault kind, in the order of the table above.
pub const FAULT_KINDS: [&str; 13] = [
    "drop",
    "delay",
    "duplicate",
    "reorder",
    "corrupt",
    "freeze",
    "nan",
    "spike",
    "bias_step",
    "stuck",
    "saturation",
    "scale_step",
    "kill",
];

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

/// One parameter value as written (TOML value or CLI text).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum FaultParam {
    Bool(bool),
    Int(i64),
    Float(f64),
    Text(String),
}

impl core::fmt::Display for FaultParam {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            FaultParam::Bool(v) => write!(f, "{v}"),
            FaultParam::Int(v) => write!(f, "{v}"),
            // `{}` of an f64 is the shortest text that reads back to the same value
            FaultParam::Float(v) => write!(f, "{v}"),
            FaultParam::Text(v) => write!(f, "{v}"),
        }
    }
}

impl FaultParam {
    /// Read CLI text: `true`/`false`, an integer, a number, else text.
    fn from_cli(text: &str) -> FaultParam {
        match text {
            "true" => FaultParam::Bool(true),
            "false" => FaultParam::Bool(false),
            _ => {
                if let Ok(i) = text.parse::<i64>() {
                    FaultParam::Int(i)
                } else if let Ok(x) = text.parse::<f64>() {
                    FaultParam::Float(x)
                } else {
                    FaultParam::Text(text.to_string())
                }
            }
        }
    }
}

/// One `[[faults]]` entry, as written. [`FaultSpec::resolve`] checks it and gives the typed
/// [`Fault`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// A topic (`imu/samples`), a topic and one subscriber (`imu/samples>navigation`),
    /// `imu`, or a service name.
    pub target: String,
    /// One of [`FAULT_KINDS`].
    pub kind: String,
    /// The kind's parameters (see the module docs).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub params: BTreeMap<String, FaultParam>,
    /// Start of the window, mission time (s); default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_s: Option<f64>,
    /// End of the window (exclusive), mission time (s); default the end of the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_s: Option<f64>,
}

/// One `[[campaign]]` case of a fault campaign: a fault in the CLI form
/// (`target:kind[:key=value,...]`), and optionally its twin (the same fault aimed so that
/// the navigation's own response shows apart, e.g. `imu/samples>alignment:…`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignCase {
    pub fault: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub twin: Option<String>,
}

impl core::fmt::Display for FaultSpec {
    /// The CLI form, `target:kind[:k=v,...]`, with `start_s`/`end_s` as keys.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}:{}", self.target, self.kind)?;
        let mut sep = ':';
        for (k, v) in &self.params {
            write!(f, "{sep}{k}={v}")?;
            sep = ',';
        }
        for (k, v) in [("start_s", self.start_s), ("end_s", self.end_s)] {
            if let Some(v) = v {
                write!(f, "{sep}{k}={v}")?;
                sep = ',';
            }
        }
        Ok(())
    }
}

/// What a fault acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultTarget {
    /// Messages of `topic`; all subscribers, or only `subscriber`.
    Topic {
        topic: &'static str,
        subscriber: Option<&'static str>,
    },
    /// The IMU model of the sensor service.
    Imu,
    /// A service process.
    Service(&'static str),
}

/// Sensor-frame axes a sensor-level fault acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImuAxis {
    X,
    Y,
    Z,
    All,
}

impl ImuAxis {
    /// Whether S axis `i` (0..3) is affected.
    pub fn includes(self, i: usize) -> bool {
        match self {
            ImuAxis::X => i == 0,
            ImuAxis::Y => i == 1,
            ImuAxis::Z => i == 2,
            ImuAxis::All => i < 3,
        }
    }
}

/// The IMU's two sensor triads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImuSensor {
    Gyro,
    Accel,
}

/// How long a `delay` holds a message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DelayBy {
    /// Until this many later messages have arrived.
    Samples(u32),
    /// Until a message this much later in mission time arrives (ms).
    Ms(f64),
}

/// Size of a `spike`, in the field's unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpikeSize {
    /// ± this (sign drawn per event).
    Magnitude(f64),
    /// A zero-mean Gaussian draw of this 1σ.
    Sigma(f64),
}

/// A bias step, in edge units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BiasStep {
    GyroDegph(f64),
    AccelUg(f64),
}

/// Where a `stuck` axis sticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StuckAt {
    /// The axis's last output rate before the window.
    Last,
    /// This gyro rate (deg/s).
    GyroDegps(f64),
    /// This specific force (m/s²).
    AccelMps2(f64),
}

/// A checked fault kind with its parameters (units in the names, edge units as written).
#[derive(Debug, Clone, PartialEq)]
pub enum FaultKind {
    Drop {
        p: f64,
        burst: u32,
    },
    Delay(DelayBy),
    Duplicate {
        p: f64,
    },
    Reorder {
        p: f64,
        depth: u32,
    },
    Corrupt {
        p: f64,
        bits: u32,
    },
    Freeze {
        p: f64,
        duration_s: f64,
    },
    Nan {
        p: f64,
        field: Option<String>,
        inf: bool,
    },
    Spike {
        p: f64,
        field: Option<String>,
        size: SpikeSize,
    },
    BiasStep {
        axis: ImuAxis,
        step: BiasStep,
    },
    Stuck {
        axis: ImuAxis,
        sensor: ImuSensor,
        at: StuckAt,
    },
    Saturation {
        gyro_degps: Option<f64>,
        accel_mps2: Option<f64>,
    },
    ScaleStep {
        axis: ImuAxis,
        sensor: ImuSensor,
        ppm: f64,
    },
    Kill {
        at_s: f64,
        restart: bool,
        restart_after_s: f64,
    },
}

impl FaultKind {
    /// The kind's name as written (`drop`, `bias_step`, …).
    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::Drop { .. } => "drop",
            FaultKind::Delay(_) => "delay",
            FaultKind::Duplicate { .. } => "duplicate",
            FaultKind::Reorder { .. } => "reorder",
            FaultKind::Corrupt { .. } => "corrupt",
            FaultKind::Freeze { .. } => "freeze",
            FaultKind::Nan { .. } => "nan",
            FaultKind::Spike { .. } => "spike",
            FaultKind::BiasStep { .. } => "bias_step",
            FaultKind::Stuck { .. } => "stuck",
            FaultKind::Saturation { .. } => "saturation",
            FaultKind::ScaleStep { .. } => "scale_step",
            FaultKind::Kill { .. } => "kill",
        }
    }
}

/// A checked fault.
#[derive(Debug, Clone, PartialEq)]
pub struct Fault {
    pub target: FaultTarget,
    pub kind: FaultKind,
    /// Window, mission time (s): active for `start_s <= t < end_s`; `end_s` is
    /// `f64::INFINITY` when not given. For `kill`: 0 and infinity (it uses `at_s`).
    pub start_s: f64,
    pub end_s: f64,
    /// Most events over the run (`count`); `None` = unlimited.
    pub max_events: Option<u64>,
}

/// What is wrong with one entry, before it is named.
enum Problem {
    Range {
        key: String,
        value: String,
        allowed: String,
    },
    Invalid {
        key: String,
        message: String,
    },
}

fn invalid(key: &str, message: impl Into<String>) -> Problem {
    Problem::Invalid {
        key: key.to_string(),
        message: message.into(),
    }
}

/// How an entry is named in errors.
enum Label<'a> {
    /// `[[faults]]` entry `index` of a scenario: keys are `faults[i].params.k`.
    Entry(usize),
    /// A `--fault` option: keys are the CLI keys.
    Cli(&'a str),
}

impl Problem {
    fn into_error(self, origin: &str, label: &Label, entry: &str) -> ConfigError {
        let (origin, prefix, tail) = match label {
            Label::Entry(i) => (
                origin.to_string(),
                format!("faults[{i}]."),
                format!("; in faults[{i}] = `{entry}`"),
            ),
            Label::Cli(text) => (format!("--fault '{text}'"), String::new(), String::new()),
        };
        // a parameter is written `params.k` in a scenario, `k` on the command line
        let name = |key: String| {
            let is_field = matches!(
                key.as_str(),
                "target" | "kind" | "params" | "start_s" | "end_s"
            );
            match label {
                Label::Entry(_) if !is_field => format!("{prefix}params.{key}"),
                _ => format!("{prefix}{key}"),
            }
        };
        match self {
            Problem::Range {
                key,
                value,
                allowed,
            } => ConfigError::Range {
                origin,
                key: name(key),
                value,
                allowed: format!("{allowed}{tail}"),
            },
            Problem::Invalid { key, message } => ConfigError::Invalid {
                origin,
                key: name(key),
                message: format!("{message}{tail}"),
            },
        }
    }
}

/// Reads the parameters of one entry, remembering which keys were used.
struct Params<'a> {
    kind: &'a str,
    map: &'a BTreeMap<String, FaultParam>,
    used: Vec<&'static str>,
}

impl<'a> Params<'a> {
    fn new(kind: &'a str, map: &'a BTreeMap<String, FaultParam>) -> Self {
        Params {
            kind,
            map,
            used: Vec::new(),
        }
    }

    fn get(&mut self, key: &'static str) -> Option<&'a FaultParam> {
        self.used.push(key);
        self.map.get(key)
    }

    /// A number in `[lo, hi]` (`(lo, hi]` when `lo_open`).
    fn num(
        &mut self,
        key: &'static str,
        lo: f64,
        hi: f64,
        lo_open: bool,
        unit: &str,
    ) -> Result<Option<f64>, Problem> {
        let v = match self.get(key) {
            None => return Ok(None),
            Some(FaultParam::Float(x)) => *x,
            Some(FaultParam::Int(i)) => *i as f64,
            Some(other) => {
                return Err(invalid(
                    key,
                    format!("must be a number ({unit}), got `{other}`"),
                ));
            }
        };
        let ok = v.is_finite() && v <= hi && if lo_open { v > lo } else { v >= lo };
        if ok {
            Ok(Some(v))
        } else {
            let open = if lo_open { "(" } else { "[" };
            Err(Problem::Range {
                key: key.to_string(),
                value: v.to_string(),
                allowed: format!("must be in {open}{lo}, {hi}] {unit}"),
            })
        }
    }

    /// A whole number in `[lo, hi]`.
    fn int(
        &mut self,
        key: &'static str,
        lo: i64,
        hi: i64,
        unit: &str,
    ) -> Result<Option<i64>, Problem> {
        let v = match self.get(key) {
            None => return Ok(None),
            Some(FaultParam::Int(i)) => *i,
            Some(FaultParam::Float(x)) if x.fract() == 0.0 && x.abs() < 9e15 => *x as i64,
            Some(other) => {
                return Err(invalid(
                    key,
                    format!("must be a whole number ({unit}), got `{other}`"),
                ));
            }
        };
        if (lo..=hi).contains(&v) {
            Ok(Some(v))
        } else {
            Err(Problem::Range {
                key: key.to_string(),
                value: v.to_string(),
                allowed: format!("must be in [{lo}, {hi}] {unit}"),
            })
        }
    }

    fn boolean(&mut self, key: &'static str) -> Result<Option<bool>, Problem> {
        match self.get(key) {
            None => Ok(None),
            Some(FaultParam::Bool(b)) => Ok(Some(*b)),
            Some(other) => Err(invalid(
                key,
                format!("must be true or false, got `{other}`"),
            )),
        }
    }

    fn text(&mut self, key: &'static str) -> Result<Option<&'a str>, Problem> {
        match self.get(key) {
            None => Ok(None),
            Some(FaultParam::Text(s)) if !s.is_empty() => Ok(Some(s.as_str())),
            Some(other) => Err(invalid(key, format!("must be a name, got `{other}`"))),
        }
    }

    /// `p`, default 1.
    fn p(&mut self) -> Result<f64, Problem> {
        Ok(self
            .num("p", 0.0, 1.0, false, "(probability per message)")?
            .unwrap_or(1.0))
    }

    fn axis(&mut self) -> Result<ImuAxis, Problem> {
        let allowed = "x, y, z, all (sensor frame S) or 0, 1, 2";
        match self.get("axis") {
            None => Err(invalid("axis", format!("is required: {allowed}"))),
            Some(FaultParam::Int(0)) => Ok(ImuAxis::X),
            Some(FaultParam::Int(1)) => Ok(ImuAxis::Y),
            Some(FaultParam::Int(2)) => Ok(ImuAxis::Z),
            Some(FaultParam::Text(s)) if s == "x" => Ok(ImuAxis::X),
            Some(FaultParam::Text(s)) if s == "y" => Ok(ImuAxis::Y),
            Some(FaultParam::Text(s)) if s == "z" => Ok(ImuAxis::Z),
            Some(FaultParam::Text(s)) if s == "all" => Ok(ImuAxis::All),
            Some(other) => Err(invalid(
                "axis",
                format!("`{other}` is not an axis: {allowed}"),
            )),
        }
    }

    /// Exactly one of two keys.
    fn one_of(
        &mut self,
        a: (&'static str, f64, f64, bool, &str),
        b: (&'static str, f64, f64, bool, &str),
    ) -> Result<(Option<f64>, Option<f64>), Problem> {
        let va = self.num(a.0, a.1, a.2, a.3, a.4)?;
        let vb = self.num(b.0, b.1, b.2, b.3, b.4)?;
        match (va, vb) {
            (Some(_), Some(_)) => Err(invalid(
                b.0,
                format!("give either `{}` or `{}`, not both", a.0, b.0),
            )),
            (None, None) => Err(invalid(
                "params",
                format!("{} needs `{}` or `{}`", self.kind, a.0, b.0),
            )),
            v => Ok(v),
        }
    }

    /// Every key given must have been read.
    fn finish(self) -> Result<(), Problem> {
        for k in self.map.keys() {
            if !self.used.iter().any(|u| u == k) {
                let mut allowed: Vec<&str> = self.used.clone();
                allowed.dedup();
                return Err(invalid(
                    k,
                    format!(
                        "unknown parameter of {}; its parameters are {}",
                        self.kind,
                        allowed.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }
}

fn parse_target(target: &str) -> Result<FaultTarget, Problem> {
    let what = || {
        format!(
            "targets are a topic ({}), `<topic>><subscriber>`, `imu`, or a service ({})",
            topic_list(),
            SERVICE_NAMES.join(", ")
        )
    };
    if target == "imu" {
        return Ok(FaultTarget::Imu);
    }
    if let Some(s) = SERVICE_NAMES.iter().find(|s| **s == target) {
        return Ok(FaultTarget::Service(s));
    }
    let (topic, sub) = match target.split_once('>') {
        Some((t, s)) => (t, Some(s)),
        None => (target, None),
    };
    let Some(topic) = padnav_messages::Topic::from_name(topic).map(padnav_messages::Topic::name)
    else {
        return Err(invalid(
            "target",
            format!("unknown target `{target}`; {}", what()),
        ));
    };
    let subscriber = match sub {
        None => None,
        Some(s) => match SERVICE_NAMES.iter().find(|n| **n == s) {
            Some(n) => Some(*n),
            None => {
                return Err(invalid(
                    "target",
                    format!(
                        "unknown subscriber `{s}` in `{target}`; subscribers are {}",
                        SERVICE_NAMES.join(", ")
                    ),
                ));
            }
        },
    };
    Ok(FaultTarget::Topic { topic, subscriber })
}

impl FaultSpec {
    /// Parse the CLI form `<target>:<kind>[:key=value,key=value...]` (keys `start_s` and
    /// `end_s` set the window) and check it like a scenario entry. Errors name the option.
    pub fn parse_cli(text: &str) -> Result<FaultSpec, ConfigError> {
        let err = |key: &str, message: String| ConfigError::Invalid {
            origin: format!("--fault '{text}'"),
            key: key.to_string(),
            message,
        };
        let form = "the form is <target>:<kind>[:key=value,...]";
        let mut parts = text.trim().splitn(3, ':');
        let target = parts.next().unwrap_or("").trim();
        let kind = parts.next().unwrap_or("").trim();
        if target.is_empty() {
            return Err(err("target", format!("missing; {form}")));
        }
        if kind.is_empty() {
            return Err(err(
                "kind",
                format!("missing; {form}; kinds are {}", FAULT_KINDS.join(", ")),
            ));
        }
        let mut spec = FaultSpec {
            target: target.to_string(),
            kind: kind.to_string(),
            params: BTreeMap::new(),
            start_s: None,
            end_s: None,
        };
        if let Some(rest) = parts.next() {
            for item in rest.split(',') {
                let item = item.trim();
                let Some((k, v)) = item.split_once('=') else {
                    return Err(err(item, format!("expected key=value; {form}")));
                };
                let (k, v) = (k.trim(), v.trim());
                if k.is_empty() || v.is_empty() {
                    return Err(err(item, format!("expected key=value; {form}")));
                }
                let dup = spec.params.contains_key(k)
                    || (k == "start_s" && spec.start_s.is_some())
                    || (k == "end_s" && spec.end_s.is_some());
                if dup {
                    return Err(err(k, "given twice".into()));
                }
                match k {
                    "start_s" | "end_s" => {
                        let Ok(x) = v.parse::<f64>() else {
                            return Err(err(k, format!("`{v}` is not a number (s)")));
                        };
                        if k == "start_s" {
                            spec.start_s = Some(x);
                        } else {
                            spec.end_s = Some(x);
                        }
                    }
                    _ => {
                        spec.params.insert(k.to_string(), FaultParam::from_cli(v));
                    }
                }
            }
        }
        spec.check(&Label::Cli(text), "--fault", MAX_MISSION_TIME_S)?;
        Ok(spec)
    }

    /// Check the entry and give the typed fault. `origin` names the scenario in errors,
    /// `index` the entry (`faults[index]`).
    pub fn resolve(&self, origin: &str, index: usize) -> Result<Fault, ConfigError> {
        self.check(&Label::Entry(index), origin, MAX_MISSION_TIME_S)
    }

    fn check(&self, label: &Label, origin: &str, run_end_s: f64) -> Result<Fault, ConfigError> {
        self.typed(run_end_s)
            .map_err(|p| p.into_error(origin, label, &self.to_string()))
    }

    fn typed(&self, run_end_s: f64) -> Result<Fault, Problem> {
        let target = parse_target(&self.target)?;
        let kind = self.kind.as_str();
        let Some(kind) = FAULT_KINDS.iter().find(|k| **k == kind) else {
            return Err(invalid(
                "kind",
                format!(
                    "unknown fault kind `{}`; kinds are {}",
                    self.kind,
                    FAULT_KINDS.join(", ")
                ),
            ));
        };
        let class = match *kind {
            "bias_step" | "stuck" | "saturation" | "scale_step" => "imu",
            "kill" => "service",
            _ => "topic",
        };
        let fits = matches!(
            (class, &target),
            ("imu", FaultTarget::Imu)
                | ("service", FaultTarget::Service(_))
                | ("topic", FaultTarget::Topic { .. })
        );
        if !fits {
            let needs = match class {
                "imu" => "the target `imu`".to_string(),
                "service" => format!("a service target ({})", KILLABLE_SERVICES.join(", ")),
                _ => format!("a topic target ({})", topic_list()),
            };
            return Err(invalid(
                "target",
                format!(
                    "`{}` cannot take a {kind} fault: {kind} needs {needs}",
                    self.target
                ),
            ));
        }
        let mut pr = Params::new(kind, &self.params);
        let mut max_events = None;
        let mut count = |pr: &mut Params| -> Result<(), Problem> {
            max_events = pr
                .int(
                    "count",
                    1,
                    MAX_EVENT_COUNT,
                    "(most events; default unlimited)",
                )?
                .map(|c| c as u64);
            Ok(())
        };
        let fk = match *kind {
            "drop" => {
                let p = pr.p()?;
                let burst = pr
                    .int("burst", 1, MAX_DROP_BURST, "(messages lost per event)")?
                    .unwrap_or(1) as u32;
                count(&mut pr)?;
                FaultKind::Drop { p, burst }
            }
            "delay" => {
                let samples = pr.int("samples", 1, MAX_DELAY_SAMPLES, "(later messages)")?;
                let ms = pr.num("ms", 0.0, MAX_DELAY_MS, true, "ms of mission time")?;
                match (samples, ms) {
                    (Some(n), None) => FaultKind::Delay(DelayBy::Samples(n as u32)),
                    (None, Some(ms)) => FaultKind::Delay(DelayBy::Ms(ms)),
                    (Some(_), Some(_)) => {
                        return Err(invalid("ms", "give either `samples` or `ms`, not both"));
                    }
                    (None, None) => {
                        return Err(invalid("params", "delay needs `samples` or `ms`"));
                    }
                }
            }
            "duplicate" => {
                let p = pr.p()?;
                count(&mut pr)?;
                FaultKind::Duplicate { p }
            }
            "reorder" => {
                let p = pr.p()?;
                let depth = pr
                    .int("depth", 1, MAX_REORDER_DEPTH, "(later messages sent first)")?
                    .unwrap_or(1) as u32;
                count(&mut pr)?;
                FaultKind::Reorder { p, depth }
            }
            "corrupt" => {
                let p = pr.p()?;
                let bits = pr
                    .int(
                        "bits",
                        1,
                        MAX_CORRUPT_BITS,
                        "(distinct bits flipped per message)",
                    )?
                    .unwrap_or(1) as u32;
                count(&mut pr)?;
                FaultKind::Corrupt { p, bits }
            }
            "freeze" => {
                let p = pr.p()?;
                let duration_s = pr
                    .num(
                        "duration_s",
                        0.0,
                        MAX_FREEZE_S,
                        false,
                        "s (0 = one message)",
                    )?
                    .unwrap_or(0.0);
                count(&mut pr)?;
                FaultKind::Freeze { p, duration_s }
            }
            "nan" => {
                let p = pr.p()?;
                let field = pr.text("field")?.map(str::to_string);
                let inf = pr.boolean("inf")?.unwrap_or(false);
                count(&mut pr)?;
                FaultKind::Nan { p, field, inf }
            }
            "spike" => {
                let p = pr.p()?;
                let field = pr.text("field")?.map(str::to_string);
                let (m, s) = pr.one_of(
                    ("magnitude", 0.0, 1e15, true, "in the field's unit"),
                    ("sigma", 0.0, 1e15, true, "in the field's unit"),
                )?;
                count(&mut pr)?;
                let size = match (m, s) {
                    (Some(m), _) => SpikeSize::Magnitude(m),
                    (_, Some(s)) => SpikeSize::Sigma(s),
                    (None, None) => unreachable_none("spike")?,
                };
                FaultKind::Spike { p, field, size }
            }
            "bias_step" => {
                let axis = pr.axis()?;
                let (g, a) = pr.one_of(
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
                FaultKind::BiasStep { axis, step }
            }
            "stuck" => {
                let axis = pr.axis()?;
                let sensor = match pr.text("sensor")? {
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
                let g = pr.num(
                    "gyro_degps",
                    -MAX_STUCK_GYRO_DEGPS,
                    MAX_STUCK_GYRO_DEGPS,
                    false,
                    "deg/s",
                )?;
                let a = pr.num(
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
                FaultKind::Stuck { axis, sensor, at }
            }
            "saturation" => {
                let g = pr.num("gyro_degps", 0.0, MAX_GYRO_LIMIT_DEGPS, true, "deg/s")?;
                let a = pr.num("accel_mps2", 0.0, MAX_ACCEL_LIMIT_MPS2, true, "m/s²")?;
                if g.is_none() && a.is_none() {
                    return Err(invalid(
                        "params",
                        "saturation needs `gyro_degps` and/or `accel_mps2` (the limits)",
                    ));
                }
                FaultKind::Saturation {
                    gyro_degps: g,
                    accel_mps2: a,
                }
            }
            "scale_step" => {
                let axis = pr.axis()?;
                let r = (-MAX_SCALE_STEP_PPM, MAX_SCALE_STEP_PPM, false, "ppm");
                let (g, a) = pr.one_of(
                    ("gyro_ppm", r.0, r.1, r.2, r.3),
                    ("accel_ppm", r.0, r.1, r.2, r.3),
                )?;
                let (sensor, ppm) = match (g, a) {
                    (Some(g), _) => (ImuSensor::Gyro, g),
                    (_, Some(a)) => (ImuSensor::Accel, a),
                    (None, None) => unreachable_none("scale_step")?,
                };
                FaultKind::ScaleStep { axis, sensor, ppm }
            }
            "kill" => {
                if let FaultTarget::Service(s) = target {
                    if !KILLABLE_SERVICES.contains(&s) {
                        return Err(invalid(
                            "target",
                            format!(
                                "`{s}` cannot be killed (it carries the kill out); services are {}",
                                KILLABLE_SERVICES.join(", ")
                            ),
                        ));
                    }
                }
                if self.start_s.is_some() || self.end_s.is_some() {
                    let key = if self.start_s.is_some() {
                        "start_s"
                    } else {
                        "end_s"
                    };
                    return Err(invalid(key, "a kill happens at `at_s`; it has no window"));
                }
                let Some(at_s) = pr.num(
                    "at_s",
                    0.0,
                    run_end_s,
                    false,
                    "s of mission time (within the run)",
                )?
                else {
                    return Err(invalid(
                        "at_s",
                        "is required: the mission time of the kill (s)",
                    ));
                };
                let restart = pr.boolean("restart")?.unwrap_or(false);
                let after = pr.num("restart_after_s", 0.0, MAX_RESTART_AFTER_S, false, "s")?;
                if after.is_some() && !restart {
                    return Err(invalid("restart_after_s", "only with restart = true"));
                }
                FaultKind::Kill {
                    at_s,
                    restart,
                    restart_after_s: after.unwrap_or(0.0),
                }
            }
            other => return Err(invalid("kind", format!("`{other}` has no parameter table"))),
        };
        pr.finish()?;
        let start_s = match self.start_s {
            None => 0.0,
            Some(s) if s.is_finite() && (0.0..=run_end_s).contains(&s) => s,
            Some(s) => {
                return Err(Problem::Range {
                    key: "start_s".into(),
                    value: s.to_string(),
                    allowed: format!(
                        "must be in [0, {run_end_s}] s of mission time (within the run)"
                    ),
                });
            }
        };
        let end_s = match self.end_s {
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
}

/// `one_of` returned neither value: it cannot, but say so instead of panicking.
fn unreachable_none<T>(kind: &str) -> Result<T, Problem> {
    Err(invalid("params", format!("{kind}: no size given")))
}

/// Check every entry of a scenario (`origin` names it); `run_end_s` is the run's last
/// mission time, the latest `start_s`/`at_s` allowed.
pub fn validate_faults(
    faults: &[FaultSpec],
    origin: &str,
    run_end_s: f64,
) -> Result<(), ConfigError> {
    for (i, f) in faults.iter().enumerate() {
        f.check(&Label::Entry(i), origin, run_end_s)?;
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
