//! A fault entry as written — a `[[faults]]` table or a `--fault` option — and the CLI
//! form's parser; [`FaultSpec::resolve`] gives the typed [`super::Fault`].

use super::params::{FaultParam, Label};
use super::{FAULT_KINDS, MAX_MISSION_TIME_S};
use crate::ConfigError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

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
}
