//! Fault injection as the operator sees it: the `--fault` specs joined to the scenario and
//! checked before anything starts, the telemetry-side detections read back from the
//! recording, and the per-fault table of a run (injected, detected by each receiver).

use crate::flightctl::SeenDetections;
use anyhow::{bail, Context, Result};
use padnav_config::{FaultSpec, FaultTarget, Scenario};
use padnav_messages::seq::{SeqMonitor, SeqVerdict};
use padnav_messages::status::{EventKind, ServiceId};
use padnav_messages::Topic;
use padnav_runtime::detect::{account_file, Detections};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::Path;

/// Append the `--fault` specs to the scenario's `[[faults]]` and check every fault against
/// the scenario, the payloads and the topology — before any process starts. Errors name
/// the entry (`faults[i]`, `--fault '…'`), the key and the range.
pub fn prepare(sc: &mut Scenario, origin: &str, cli: &[String]) -> Result<()> {
    let scenario_faults = sc.faults.len();
    for text in cli {
        let spec =
            FaultSpec::parse_cli(text).map_err(|e| anyhow::anyhow!("--fault '{text}': {e}"))?;
        sc.faults.push(spec);
    }
    let name = |i: usize| -> String {
        if i < scenario_faults {
            format!("{origin} [[faults]] entry {i}")
        } else {
            format!("--fault '{}'", cli[i - scenario_faults])
        }
    };
    if let Err(e) = sc.validate(origin) {
        bail!("{e}");
    }
    let subs =
        |t: Topic| -> Vec<&'static str> { t.subscribers().iter().map(|s| (*s).name()).collect() };
    padnav_faults::check(&sc.faults, origin, &subs).map_err(|e| anyhow::anyhow!("{e}"))?;
    for (i, spec) in sc.faults.iter().enumerate() {
        let f = spec
            .resolve(origin, i)
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        if let FaultTarget::Topic { topic, .. } = f.target {
            if let FaultTarget::Topic {
                subscriber: Some("telemetry"),
                ..
            } = f.target
            {
                bail!(
                    "{}: faults directed at the telemetry's subscriptions are not supported (the \
                     recorder takes what the bus delivers); target the topic itself",
                    name(i)
                );
            }
            if let Some(why) = Topic::from_name(topic).and_then(refused_topic) {
                bail!("{}: faults on `{topic}` are not supported: {why}", name(i));
            }
        }
    }
    Ok(())
}

/// Why faults on `t` are refused, if they are: the topics only flightctl publishes pass
/// no fault-injection edge — its command channel (start, liftoff, stop, without retries)
/// and its ground link (telecommand acknowledgements, the run's identity and time
/// correlation for the ground station).
pub fn refused_topic(t: Topic) -> Option<&'static str> {
    match t {
        Topic::ControlCommand => Some(
            "it is the sequencer's own channel (start, liftoff, stop), without retries; inject on the data topics, heartbeats or events instead",
        ),
        _ if t.publishers() == [ServiceId::Flightctl] => Some(
            "flightctl's ground link publishes it for the ground station, outside the fault-injection edge",
        ),
        _ => None,
    }
}

/// The banner a run with faults prints first and the report shows at its top.
pub fn banner(sc: &Scenario) -> Option<String> {
    if sc.faults.is_empty() {
        return None;
    }
    let list: Vec<String> = sc.faults.iter().map(|f| f.to_string()).collect();
    Some(format!(
        "FAULT INJECTION ON — {} fault{}: {}",
        list.len(),
        if list.len() == 1 { "" } else { "s" },
        list.join("; ")
    ))
}

/// The telemetry's view: detections in a recording (CRC, gaps, duplicates, late messages
/// per topic and publisher), as a ground station decoding it finds them — fed one record
/// at a time, in fixed memory.
pub struct RecordingWatch {
    det: Detections,
    /// Per (topic id, publisher id) — at most a few dozen streams.
    mons: BTreeMap<(u16, u32), SeqMonitor>,
    /// Corrupt messages of multi-publisher topics not yet matched to a hole: their publisher
    /// is unknown, so the next gap of any publisher of the topic takes them.
    unmatched: BTreeMap<u16, u64>,
}

impl Default for RecordingWatch {
    fn default() -> Self {
        RecordingWatch {
            det: Detections::new(ServiceId::Telemetry),
            mons: BTreeMap::new(),
            unmatched: BTreeMap::new(),
        }
    }
}

impl RecordingWatch {
    /// One recorded payload of `topic`.
    pub fn push(&mut self, topic: Topic, payload: &[u8]) {
        self.push_checked(topic, payload, padnav_messages::raw_crc_ok(payload));
    }

    /// [`Self::push`] with the payload's CRC already checked (`ok`).
    pub fn push_checked(&mut self, topic: Topic, payload: &[u8], ok: bool) {
        let src = if ok {
            padnav_telemetry::accounting::source_of(topic, payload)
        } else {
            0
        };
        let seq = padnav_messages::raw_seq(payload).unwrap_or(0);
        let key = (topic.id(), src);
        let m = self.mons.entry(key).or_insert_with(|| {
            if topic == Topic::HealthHeartbeat {
                SeqMonitor::joining()
            } else {
                SeqMonitor::new(0)
            }
        });
        let single = topic.publishers().len() == 1;
        let v = if ok || single {
            m.push_checked(ok, seq)
        } else {
            *self.unmatched.entry(topic.id()).or_default() += 1;
            SeqVerdict::Corrupt
        };
        let v = match v {
            SeqVerdict::New { missing } if missing > 0 && !single => {
                let u = self.unmatched.entry(topic.id()).or_default();
                let by_corrupt = missing.min(*u);
                *u -= by_corrupt;
                SeqVerdict::New {
                    missing: missing - by_corrupt,
                }
            }
            v => v,
        };
        self.det.seq_verdict(topic, v, 0, 0);
    }

    /// The detections so far.
    pub fn detections(&self) -> &Detections {
        &self.det
    }
}

/// [`RecordingWatch`] over a whole in-memory recording (tests and tools).
pub fn recording_detections(rec: &padnav_telemetry::record::Recording) -> Detections {
    let mut w = RecordingWatch::default();
    for r in &rec.records {
        if let Some(topic) = Topic::from_id(r.topic) {
            w.push(topic, &r.payload);
        }
    }
    w.det
}

/// What detects a fault of `kind`: the detection kind a receiver counts for it.
pub fn detection_of(kind: &str) -> Option<EventKind> {
    Some(match kind {
        "drop" => EventKind::Gap,
        "corrupt" => EventKind::Crc,
        "duplicate" => EventKind::Duplicate,
        "reorder" | "delay" => EventKind::OutOfOrder,
        "nan" => EventKind::NonFinite,
        "spike" => EventKind::Implausible,
        "freeze" => EventKind::Frozen,
        "saturation" => EventKind::Saturated,
        "kill" => EventKind::DeadNode,
        "stuck" => EventKind::StuckAxis,
        _ => return None,
    })
}

/// Whether a detection of kind `detection` (its name) is an expected consequence of a fault
/// of kind `fault`, not a false alarm: a killed service's restart, the states it computes
/// again from its checkpoint (duplicates and late ones for the recorder), the samples
/// nobody recorded while the recorder was down (gaps), and a gap longer than the history
/// (degraded).
pub fn follows_from(fault: &str, detection: &str) -> bool {
    fault == "kill"
        && [
            EventKind::Restarted,
            EventKind::Duplicate,
            EventKind::OutOfOrder,
            EventKind::Gap,
            EventKind::Degraded,
            EventKind::HeartbeatLoss,
        ]
        .iter()
        .any(|k| k.name() == detection)
}

/// Per-service detections of a run: the nodes' accounts (`faults-<service>.json`),
/// flightctl's own, and the recording's.
pub struct RunDetections {
    /// (service, kind, topic) → detections.
    pub counts: BTreeMap<(String, String, String), u64>,
    /// (service, kind, topic) → samples the detections stand for (gaps: samples missing).
    pub samples: BTreeMap<(String, String, String), u64>,
    /// Faults injected, per fault index: (kind, target, injecting service, injected).
    pub injected: BTreeMap<usize, (String, String, String, u64)>,
    /// Fault events started, per fault index (a burst, a freeze: one each).
    pub injected_events: BTreeMap<usize, u64>,
    /// Named counts per service (samples used, rejected, …).
    pub service_counts: BTreeMap<String, BTreeMap<String, u64>>,
    /// (target of the removing fault, kind of the earlier fault) → messages the removing
    /// fault took away after that earlier fault had changed them (`Withheld`): a target
    /// `topic` removed them for every receiver, `topic>receiver` for that one.
    pub withheld: BTreeMap<(String, String), u64>,
}

impl RunDetections {
    /// Detections of `kind` on `topic` by `service`.
    pub fn get(&self, service: &str, kind: EventKind, topic: Topic) -> u64 {
        self.counts
            .get(&(service.into(), kind.name().into(), topic.name().into()))
            .copied()
            .unwrap_or(0)
    }

    /// Samples the detections of `kind` on `topic` by `service` stand for (gaps: missing).
    pub fn samples(&self, service: &str, kind: EventKind, topic: Topic) -> u64 {
        self.samples
            .get(&(service.into(), kind.name().into(), topic.name().into()))
            .copied()
            .unwrap_or(0)
    }

    /// Every detection counted, over every service.
    pub fn total(&self) -> u64 {
        self.counts.values().sum()
    }
}

/// Gather a run's detections.
pub fn gather(dir: &Path, seen: Option<&SeenDetections>, tlm: &Detections) -> RunDetections {
    let mut d = RunDetections {
        counts: BTreeMap::new(),
        samples: BTreeMap::new(),
        injected: BTreeMap::new(),
        injected_events: BTreeMap::new(),
        service_counts: BTreeMap::new(),
        withheld: BTreeMap::new(),
    };
    let mut add_rows = |svc: &str, det: &Detections| {
        for (k, t, c, n) in det.rows() {
            let key: (String, String, String) = (
                svc.into(),
                k.name().into(),
                t.map_or("", |t| t.name()).into(),
            );
            *d.counts.entry(key.clone()).or_default() += c;
            *d.samples.entry(key).or_default() += n;
        }
    };
    add_rows("telemetry", tlm);
    if let Some(s) = seen {
        add_rows("flightctl", &s.own);
        // what flightctl injected itself: the kills of process faults
        for (i, (target, n)) in &s.kills {
            d.injected
                .insert(*i, ("kill".into(), target.clone(), "flightctl".into(), *n));
            d.injected_events.insert(*i, *n);
        }
    }
    for svc in [
        ServiceId::Sensor,
        ServiceId::Alignment,
        ServiceId::Navigation,
    ] {
        let p = dir.join(account_file(svc));
        let Ok(text) = std::fs::read_to_string(&p) else {
            continue;
        };
        let v: Value = match serde_json::from_str(&text) {
            Ok(v) => v,
            Err(e) => {
                tracing::warn!("{}: {e}", p.display());
                continue;
            }
        };
        let name = svc.name().to_string();
        for r in v["detections"].as_array().into_iter().flatten() {
            let key = (
                name.clone(),
                r["kind"].as_str().unwrap_or("?").to_string(),
                r["topic"].as_str().unwrap_or("").to_string(),
            );
            *d.counts.entry(key.clone()).or_default() += r["count"].as_u64().unwrap_or(0);
            *d.samples.entry(key).or_default() += r["samples"].as_u64().unwrap_or(0);
        }
        for r in v["injected"].as_array().into_iter().flatten() {
            let Some(i) = r["index"].as_u64() else {
                continue;
            };
            let e = d.injected.entry(i as usize).or_insert((
                r["kind"].as_str().unwrap_or("?").into(),
                r["target"].as_str().unwrap_or("?").into(),
                name.clone(),
                0,
            ));
            e.3 += r["injected"].as_u64().unwrap_or(0);
            *d.injected_events.entry(i as usize).or_default() += r["events"].as_u64().unwrap_or(0);
            for (kind, n) in r["withheld"].as_object().into_iter().flatten() {
                let n = n.as_u64().unwrap_or(0);
                if n > 0 {
                    let target = r["target"].as_str().unwrap_or("?").to_string();
                    *d.withheld.entry((target, kind.clone())).or_default() += n;
                }
            }
        }
        if let Some(m) = v["counts"].as_object() {
            let c = d.service_counts.entry(name).or_default();
            for (k, x) in m {
                c.insert(k.clone(), x.as_u64().unwrap_or(0));
            }
        }
    }
    d
}

/// How a fault's detections compare with what it injected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tally {
    /// Every receiver sees every message: each must detect all (the smallest count).
    EachReceiver,
    /// The consumers' own checks (plausibility): a sample is judged by whichever consumer
    /// uses it — the alignment on the pad, the navigation in flight — so the counts add.
    SumOfConsumers,
    /// Counted per event (a frozen stream: one detection per freeze, by each consumer).
    EventsEachConsumer,
}

/// The tally of a fault kind.
pub fn tally_of(kind: &str) -> Tally {
    match kind {
        "spike" => Tally::SumOfConsumers,
        "freeze" => Tally::EventsEachConsumer,
        _ => Tally::EachReceiver,
    }
}

/// The receivers of a fault's target, by name (a directed target has one).
fn receivers(spec: &FaultSpec) -> Vec<String> {
    let (topic, sub) = match spec.target.split_once('>') {
        Some((t, s)) => (t, Some(s)),
        None => (spec.target.as_str(), None),
    };
    if let Some(s) = sub {
        return vec![s.to_string()];
    }
    if spec.kind == "stuck" {
        // only the pad alignment has a reference (the Earth rate) to find a stuck gyro by
        return vec!["alignment".into()];
    }
    if spec.target == "imu" {
        return vec!["alignment".into(), "navigation".into()];
    }
    match Topic::from_name(topic) {
        Some(t) => t
            .subscribers()
            .iter()
            .map(|s| (*s).name().to_string())
            .collect(),
        None => vec!["flightctl".into()],
    }
}

/// One row per fault for `summary.json`/the report: `{index, spec, kind, target,
/// injected, sent_to: {receiver: n}, detected_by: {receiver: n}, detected}`. Each receiver
/// is tallied against what it was sent: the fault's injected messages less those another
/// fault removed on their way to it (a drop after a corruption, on the publisher's side
/// or on that receiver's own: `RunDetections::withheld`). `detected` is the smallest over
/// the receivers of its detections plus what it was never sent, so it equals `injected`
/// when every receiver detected all it was sent.
pub fn rows(sc: &Scenario, d: &RunDetections) -> Vec<Value> {
    sc.faults
        .iter()
        .enumerate()
        .map(|(i, spec)| {
            let tally = tally_of(&spec.kind);
            let injected = match tally {
                Tally::EventsEachConsumer => d.injected_events.get(&i).copied().unwrap_or(0),
                _ => d.injected.get(&i).map_or(0, |x| x.3),
            };
            let topic = spec.target.split('>').next().unwrap_or("");
            let topic = if spec.target == "imu" {
                Topic::ImuSamples.name()
            } else {
                topic
            };
            let mut by = serde_json::Map::new();
            let mut sent_to = serde_json::Map::new();
            let mut min: Option<u64> = None;
            // a fault of the publisher's side reaches every receiver; what later faults took
            // away of its work (publisher's side, then the receiver's own) never reached it
            let withheld_for = |r: &str| -> u64 {
                if spec.target.contains('>') || tally != Tally::EachReceiver {
                    return 0;
                }
                let w = |t: String| {
                    d.withheld
                        .get(&(t, spec.kind.clone()))
                        .copied()
                        .unwrap_or(0)
                };
                w(topic.to_string()) + w(format!("{topic}>{r}"))
            };
            if let Some(k) = detection_of(&spec.kind) {
                // the recorder checks CRC and sequence, not values
                let consumer_check = matches!(
                    k,
                    EventKind::NonFinite
                        | EventKind::Implausible
                        | EventKind::Frozen
                        | EventKind::Saturated
                );
                let mut sum = 0;
                for r in receivers(spec) {
                    if consumer_check && r == "telemetry" {
                        continue;
                    }
                    let t = if k == EventKind::DeadNode { "" } else { topic };
                    let n = d
                        .samples
                        .get(&(r.clone(), k.name().to_string(), t.to_string()))
                        .copied()
                        .unwrap_or(0);
                    let w = withheld_for(&r).min(injected);
                    min = Some(min.map_or(n + w, |m: u64| m.min(n + w)));
                    sum += n;
                    sent_to.insert(r.clone(), json!(injected - w));
                    by.insert(r, json!(n));
                }
                if tally == Tally::SumOfConsumers {
                    min = Some(sum);
                }
            }
            json!({
                "index": i,
                "tally": format!("{tally:?}"),
                "spec": spec.to_string(),
                "kind": spec.kind,
                "target": spec.target,
                "injected": injected,
                "sent_to": sent_to,
                "detected_by": by,
                "detected": min,
            })
        })
        .collect()
}

/// Every detection of a run for `summary.json`: `[{service, kind, topic, count}]`.
pub fn detection_rows(d: &RunDetections) -> Vec<Value> {
    d.counts
        .iter()
        .map(|(key, c)| {
            let (s, k, t) = key;
            let n = d.samples.get(key).copied().unwrap_or(0);
            json!({"service": s, "kind": k, "topic": t, "count": c, "samples": n})
        })
        .collect()
}

/// Send FaultOn / FaultOff for fault `fault` to every service of the run in `a.run`.
pub fn switch(run_dir: &Path, fault: usize, on: bool) -> Result<String> {
    use padnav_bus::{ipc::IpcBus, Bus, Delivery, PubConfig, Publish, RunId};
    use padnav_messages::status::{CommandKind, ServiceId};
    let scen = run_dir.join("scenario.toml");
    let sc = Scenario::load(&scen).with_context(|| {
        format!(
            "{} is not a run folder of `padnav run` (no readable scenario.toml)",
            run_dir.display()
        )
    })?;
    let Some(spec) = sc.faults.get(fault) else {
        anyhow::bail!(
            "--fault {}: the run has {} fault(s) (0..={})",
            fault,
            sc.faults.len(),
            sc.faults.len().saturating_sub(1)
        );
    };
    let id = run_dir
        .file_name()
        .and_then(|n| n.to_str())
        .context("the run folder has no name")?;
    let bus = IpcBus::new(RunId::new(id)?, "operator")
        .with_context(|| format!("joining run {id} (is it running?)"))?;
    let mut p = bus.publisher::<padnav_messages::ControlCommand>(&PubConfig {
        delivery: Delivery::Lossless {
            deadline: std::time::Duration::from_secs(2),
        },
        expected_subscribers: 0,
        optional_subscribers: 0,
        notify_every: 1,
        first_seq: 0,
    })?;
    let kind = if on {
        CommandKind::FaultOn
    } else {
        CommandKind::FaultOff
    };
    let mut c = padnav_messages::ControlCommand {
        kind: kind as u32,
        target: ServiceId::All as u32,
        arg: fault as u64,
        source: ServiceId::Operator as u32,
        ..Default::default()
    };
    let reached = p.publish(&mut c)?;
    p.flush()?;
    if reached == 0 {
        anyhow::bail!("run {id}: no service received the command (has the run ended?)");
    }
    // the services take commands between samples: keep the sample until they have
    std::thread::sleep(std::time::Duration::from_millis(500));
    Ok(format!(
        "fault {} ({}:{}) switched {} in run {id} ({reached} services reached)",
        fault,
        spec.target,
        spec.kind,
        if on { "on" } else { "off" }
    ))
}
