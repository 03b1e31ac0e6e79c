//! The parameter reader of one entry (every key used once, each value in its range) and
//! the problems it finds, named by the entry's keys when they become errors.

use super::{FaultTarget, ImuAxis, SERVICE_NAMES};
use crate::{topic_list, ConfigError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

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
    /// The value as a number, an integer included.
    fn number(&self) -> Option<f64> {
        match self {
            FaultParam::Float(x) => Some(*x),
            FaultParam::Int(i) => Some(*i as f64),
            _ => None,
        }
    }

    /// The value as a whole number, a float with no fraction included (below 9e15, exact).
    fn whole(&self) -> Option<i64> {
        match self {
            FaultParam::Int(i) => Some(*i),
            FaultParam::Float(x) if x.fract() == 0.0 && x.abs() < 9e15 => Some(*x as i64),
            _ => None,
        }
    }

    /// Read CLI text: `true`/`false`, an integer, a number, else text.
    pub(super) fn from_cli(text: &str) -> FaultParam {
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

/// What is wrong with one entry, before it is named.
pub(super) enum Problem {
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

/// Value `v` of `key` outside what is `allowed`.
fn out_of_range(key: &str, v: impl core::fmt::Display, allowed: String) -> Problem {
    Problem::Range {
        key: key.to_string(),
        value: v.to_string(),
        allowed,
    }
}

pub(super) fn invalid(key: &str, message: impl Into<String>) -> Problem {
    Problem::Invalid {
        key: key.to_string(),
        message: message.into(),
    }
}

/// How an entry is named in errors.
pub(super) enum Label<'a> {
    /// `[[faults]]` entry `index` of a scenario: keys are `faults[i].params.k`.
    Entry(usize),
    /// A `--fault` option: keys are the CLI keys.
    Cli(&'a str),
}

impl Problem {
    pub(super) fn into_error(self, origin: &str, label: &Label, entry: &str) -> ConfigError {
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
pub(super) struct Params<'a> {
    kind: &'a str,
    map: &'a BTreeMap<String, FaultParam>,
    used: Vec<&'static str>,
}

impl<'a> Params<'a> {
    pub(super) fn new(kind: &'a str, map: &'a BTreeMap<String, FaultParam>) -> Self {
        Params {
            kind,
            map,
            used: Vec::new(),
        }
    }

    pub(super) fn get(&mut self, key: &'static str) -> Option<&'a FaultParam> {
        self.used.push(key);
        self.map.get(key)
    }

    /// The value of `key` as `read` takes it; a value `read` does not take is an error
    /// saying what it `must_be`.
    fn typed<T>(
        &mut self,
        key: &'static str,
        must_be: core::fmt::Arguments<'_>,
        read: impl Fn(&'a FaultParam) -> Option<T>,
    ) -> Result<Option<T>, Problem> {
        match self.get(key) {
            None => Ok(None),
            Some(v) => match read(v) {
                Some(t) => Ok(Some(t)),
                None => Err(invalid(key, format!("must be {must_be}, got `{v}`"))),
            },
        }
    }

    /// A number in `[lo, hi]` (`(lo, hi]` when `lo_open`).
    pub(super) fn num(
        &mut self,
        key: &'static str,
        lo: f64,
        hi: f64,
        lo_open: bool,
        unit: &str,
    ) -> Result<Option<f64>, Problem> {
        let got = self.typed(key, format_args!("a number ({unit})"), FaultParam::number)?;
        let inside = |v: f64| v.is_finite() && v <= hi && if lo_open { v > lo } else { v >= lo };
        match got {
            Some(v) if !inside(v) => {
                let open = if lo_open { "(" } else { "[" };
                Err(out_of_range(
                    key,
                    v,
                    format!("must be in {open}{lo}, {hi}] {unit}"),
                ))
            }
            ok => Ok(ok),
        }
    }

    /// A whole number in `[lo, hi]`.
    pub(super) fn int(
        &mut self,
        key: &'static str,
        lo: i64,
        hi: i64,
        unit: &str,
    ) -> Result<Option<i64>, Problem> {
        let got = self.typed(
            key,
            format_args!("a whole number ({unit})"),
            FaultParam::whole,
        )?;
        match got {
            Some(v) if !(lo..=hi).contains(&v) => Err(out_of_range(
                key,
                v,
                format!("must be in [{lo}, {hi}] {unit}"),
            )),
            ok => Ok(ok),
        }
    }

    pub(super) fn boolean(&mut self, key: &'static str) -> Result<Option<bool>, Problem> {
        self.typed(key, format_args!("true or false"), |v| match v {
            FaultParam::Bool(b) => Some(*b),
            _ => None,
        })
    }

    pub(super) fn text(&mut self, key: &'static str) -> Result<Option<&'a str>, Problem> {
        self.typed(key, format_args!("a name"), |v| match v {
            FaultParam::Text(s) if !s.is_empty() => Some(s.as_str()),
            _ => None,
        })
    }

    /// `p`, default 1.
    pub(super) fn p(&mut self) -> Result<f64, Problem> {
        Ok(self
            .num("p", 0.0, 1.0, false, "(probability per message)")?
            .unwrap_or(1.0))
    }

    pub(super) fn axis(&mut self) -> Result<ImuAxis, Problem> {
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
    pub(super) fn one_of(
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
    pub(super) fn finish(self) -> Result<(), Problem> {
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

pub(super) fn parse_target(target: &str) -> Result<FaultTarget, Problem> {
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
