//! Fault detection and injection as every node shell wires it (ARCHITECTURE.md "Faults
//! between services").
//!
//! - [`Detections`]: a node's running count of each detection kind per topic; every count
//!   comes with the [`SequenceEvent`] the node publishes on `sequence/events` (recorded and
//!   downlinked by telemetry like every other topic). Fixed size, allocation-free.
//! - [`faulty_pub`] / [`faulty_sub`]: the node's ports wrapped in the scenario's bus faults
//!   (`[[faults]]`, `--fault`); a port without faults passes straight through.
//! - [`FaultAccount`]: what a node injected and detected, written at its end as
//!   `faults-<service>.json` beside the recording.

use crate::NodeError;
use padnav_bus::{Bus, PubConfig, SubConfig};
use padnav_faults::{BusInjector, FaultReport, FaultyPublisher, FaultyReceiver};
use padnav_messages::imu::{FreezeMonitor, ImuCounters};
use padnav_messages::seq::{SeqMonitor, SeqVerdict};
use padnav_messages::status::{self, EventKind, ServiceId};
use padnav_messages::{ImuSample, Intact, Message, SequenceEvent, Topic};
use padnav_plan::RunPlan;

const KINDS: usize = EventKind::DETECTIONS.len();
/// Topic ids run 1..=9; slot 0 is "no topic" (a dead node, a restart).
const TOPICS: usize = Topic::ALL.len() + 1;

fn kind_index(k: EventKind) -> usize {
    (k as u32 - EventKind::FIRST_DETECTION) as usize
}

/// A node's detections: count per (kind, topic).
#[derive(Debug, Clone)]
pub struct Detections {
    source: ServiceId,
    counts: [[u64; TOPICS]; KINDS],
    /// Samples each count stands for: a gap's length for gaps, 1 per detection otherwise.
    samples: [[u64; TOPICS]; KINDS],
}

impl Detections {
    pub fn new(source: ServiceId) -> Self {
        Detections {
            source,
            counts: [[0; TOPICS]; KINDS],
            samples: [[0; TOPICS]; KINDS],
        }
    }

    /// Count one detection and return its event (to publish on `sequence/events`).
    /// `kind` must be a detection kind ([`EventKind::is_detection`]).
    pub fn note(
        &mut self,
        kind: EventKind,
        topic: Option<Topic>,
        sample_seq: u64,
        t_sample_ns: i64,
        value: f64,
    ) -> SequenceEvent {
        debug_assert!(kind.is_detection());
        let t = topic.map_or(0, |t| t.id() as usize);
        self.samples[kind_index(kind)][t] += if kind == EventKind::Gap {
            value as u64
        } else {
            1
        };
        let c = &mut self.counts[kind_index(kind)][t];
        *c += 1;
        let mut e = SequenceEvent {
            kind: kind as u32,
            source: self.source as u32,
            topic: t as u32,
            severity: kind.severity() as u32,
            value,
            count: *c,
            ..Default::default()
        };
        e.header.sample_seq = sample_seq;
        e.header.t_sample_ns = t_sample_ns;
        e
    }

    /// The detection a sequence monitor's verdict is, if any: a gap (value = samples
    /// missing), a duplicate, a late sample, a CRC failure.
    pub fn seq_verdict(
        &mut self,
        topic: Topic,
        v: SeqVerdict,
        sample_seq: u64,
        t_sample_ns: i64,
    ) -> Option<SequenceEvent> {
        let (kind, value) = match v {
            SeqVerdict::New { missing: 0 } => return None,
            SeqVerdict::New { missing } => (EventKind::Gap, missing as f64),
            SeqVerdict::Late { filled } => {
                if filled {
                    // it was counted missing when its gap opened: take that sample back
                    let g = &mut self.samples[kind_index(EventKind::Gap)][topic.id() as usize];
                    *g = g.saturating_sub(1);
                }
                (EventKind::OutOfOrder, sample_seq as f64)
            }
            SeqVerdict::Duplicate => (EventKind::Duplicate, sample_seq as f64),
            SeqVerdict::Corrupt => (EventKind::Crc, sample_seq as f64),
        };
        Some(self.note(kind, Some(topic), sample_seq, t_sample_ns, value))
    }

    /// Detections of `kind` on `topic`.
    pub fn count(&self, kind: EventKind, topic: Option<Topic>) -> u64 {
        self.counts[kind_index(kind)][topic.map_or(0, |t| t.id() as usize)]
    }

    /// Samples the detections of `kind` on `topic` stand for (gaps: samples missing).
    pub fn samples(&self, kind: EventKind, topic: Option<Topic>) -> u64 {
        self.samples[kind_index(kind)][topic.map_or(0, |t| t.id() as usize)]
    }

    /// Every detection counted.
    pub fn total(&self) -> u64 {
        self.counts.iter().flatten().sum()
    }

    /// The non-zero counts: (kind, topic, count, samples).
    pub fn rows(&self) -> Vec<(EventKind, Option<Topic>, u64, u64)> {
        let mut v = Vec::new();
        for k in EventKind::DETECTIONS {
            let i = kind_index(k);
            for (t, &c) in self.counts[i].iter().enumerate() {
                if c > 0 {
                    let topic = Topic::ALL.into_iter().find(|x| x.id() as usize == t);
                    v.push((k, topic, c, self.samples[i][t]));
                }
            }
        }
        v
    }
}

/// What a receiver watches on every message of one topic before its logic sees it:
/// sequence numbers and CRC ([`SeqMonitor`]).
#[derive(Debug, Clone, Copy)]
pub struct TopicWatch {
    pub topic: Topic,
    pub seq: SeqMonitor,
}

impl TopicWatch {
    pub fn new(topic: Topic) -> Self {
        TopicWatch {
            topic,
            seq: SeqMonitor::new(0),
        }
    }

    /// A watch that takes the first message it receives as the stream's start (heartbeats:
    /// a subscriber may attach after the first beats).
    pub fn joining(topic: Topic) -> Self {
        TopicWatch {
            topic,
            seq: SeqMonitor::joining(),
        }
    }

    /// Classify `m`; a detection is counted in `det` and its event passed to `emit`.
    pub fn observe<M: Message>(
        &mut self,
        m: &M,
        det: &mut Detections,
        emit: &mut impl FnMut(SequenceEvent),
    ) -> SeqVerdict {
        self.observe_intact(m, det, emit).0
    }

    /// [`TopicWatch::observe`], handing out the message's one CRC check: `Some` when intact.
    pub fn observe_intact<'a, M: Message>(
        &mut self,
        m: &'a M,
        det: &mut Detections,
        emit: &mut impl FnMut(SequenceEvent),
    ) -> (SeqVerdict, Option<Intact<'a, M>>) {
        let intact = Intact::check(m);
        let h = m.header();
        let v = self.seq.push_checked(intact.is_some(), h.seq);
        if let Some(e) = det.seq_verdict(self.topic, v, h.sample_seq, h.t_sample_ns) {
            emit(e);
        }
        (v, intact)
    }

    /// The stream ended at `last_seq`: count the samples that never came at its tail.
    pub fn finish(
        &mut self,
        last_seq: u64,
        det: &mut Detections,
        emit: &mut impl FnMut(SequenceEvent),
    ) {
        let missing = self.seq.finish(last_seq);
        if missing > 0 {
            emit(det.note(
                EventKind::Gap,
                Some(self.topic),
                last_seq,
                0,
                missing as f64,
            ));
        }
    }
}

/// The IMU stream as a consumer watches it: sequence and CRC, a frozen stream, the IMU's
/// own saturation flag.
#[derive(Debug, Clone, Copy)]
pub struct ImuWatch {
    pub topic: TopicWatch,
    pub freeze: FreezeMonitor,
}

impl Default for ImuWatch {
    fn default() -> Self {
        ImuWatch {
            topic: TopicWatch::new(Topic::ImuSamples),
            freeze: FreezeMonitor::new(),
        }
    }
}

impl ImuWatch {
    /// Watch one received sample (before the consumer's logic). Returns it, its CRC checked
    /// (the sample's one check: the consumer's logic takes the [`Intact`]), when the consumer
    /// may use it: new (in order, intact) with finite, positive pulse weights; everything else
    /// is counted here and must be ignored (`None`).
    pub fn observe<'a>(
        &mut self,
        s: &'a ImuSample,
        det: &mut Detections,
        emit: &mut impl FnMut(SequenceEvent),
    ) -> Option<Intact<'a, ImuSample>> {
        let (v, intact) = self.topic.observe_intact(s, det, emit);
        if let (SeqVerdict::New { .. }, Some(intact)) = (v, intact) {
            let (k, t) = (s.header.seq, s.header.t_sample_ns);
            if !padnav_messages::imu::pulse_weights_ok(s) {
                emit(det.note(
                    EventKind::NonFinite,
                    Some(Topic::ImuSamples),
                    k,
                    t,
                    k as f64,
                ));
                return None;
            }
            match self.freeze.push(s) {
                Some(true) => {
                    let still_s = self.freeze.still_s(s);
                    tracing::warn!(
                        sample = k,
                        topic = Topic::ImuSamples.name(),
                        "frozen: every count unchanged for {still_s:.2} s"
                    );
                    emit(det.note(EventKind::Frozen, Some(Topic::ImuSamples), k, t, still_s));
                }
                Some(false) => {
                    tracing::info!(sample = k, topic = Topic::ImuSamples.name(), "moving again")
                }
                None => {}
            }
            if s.header.status & status::SATURATED != 0 {
                emit(det.note(
                    EventKind::Saturated,
                    Some(Topic::ImuSamples),
                    k,
                    t,
                    k as f64,
                ));
            }
            return Some(intact);
        }
        None
    }
}

/// Detections from the growth of an IMU decoder's counters across one sample (what the
/// consumer's own plausibility test rejected).
pub fn decoder_detections(
    before: &ImuCounters,
    after: &ImuCounters,
    s: &ImuSample,
    det: &mut Detections,
    emit: &mut impl FnMut(SequenceEvent),
) {
    let (k, t) = (s.header.seq, s.header.t_sample_ns);
    for _ in before.implausible..after.implausible {
        emit(det.note(
            EventKind::Implausible,
            Some(Topic::ImuSamples),
            k,
            t,
            k as f64,
        ));
    }
}

/// A publisher with the scenario's bus faults of its topic (publisher side).
pub type FaultyPub<B, M> = FaultyPublisher<<B as Bus>::Pub<M>, M>;
/// A subscriber with the scenario's bus faults directed at this subscriber.
pub type FaultySub<B, M> = FaultyReceiver<<B as Bus>::Sub<M>, M>;

/// Create a publisher wrapped in the scenario's faults on its topic.
pub fn faulty_pub<B: Bus, M: Message>(
    bus: &B,
    cfg: &PubConfig,
    plan: &RunPlan,
) -> Result<FaultyPub<B, M>, NodeError> {
    let inj = BusInjector::<M>::for_publisher(&plan.faults, plan.seed)
        .map_err(|e| NodeError::Logic(e.to_string()))?;
    // a subscriber that a kill fault takes away must not fail the publisher
    let cfg = PubConfig {
        optional_subscribers: cfg
            .optional_subscribers
            .max(crate::plan::survivable_subscribers(plan, M::TOPIC))
            .min(cfg.expected_subscribers),
        ..*cfg
    };
    Ok(FaultyPublisher::new(bus.publisher::<M>(&cfg)?, inj))
}

/// Create a subscriber wrapped in the scenario's faults directed at `me` on its topic.
pub fn faulty_sub<B: Bus, M: Message>(
    bus: &B,
    cfg: &SubConfig,
    plan: &RunPlan,
    me: ServiceId,
) -> Result<FaultySub<B, M>, NodeError> {
    let inj = BusInjector::<M>::for_subscriber(&plan.faults, plan.seed, me.name())
        .map_err(|e| NodeError::Logic(e.to_string()))?;
    Ok(FaultyReceiver::new(bus.subscriber::<M>(cfg)?, inj))
}

/// File a node writes its [`FaultAccount`] to, in the run's output folder.
pub fn account_file(service: ServiceId) -> String {
    format!("faults-{}.json", service.name())
}

/// What a node injected and detected over its run.
#[derive(Debug, Clone)]
pub struct FaultAccount {
    pub service: ServiceId,
    /// Faults this node injected (its publishers', its receivers' and the IMU model's).
    pub injected: Vec<FaultReport>,
    /// (kind, topic, detections, samples they stand for).
    pub detections: Vec<(EventKind, Option<Topic>, u64, u64)>,
    /// Further named counts of the node (samples used, rejected, degraded, …).
    pub counts: Vec<(&'static str, u64)>,
}

impl FaultAccount {
    pub fn new(service: ServiceId, detections: &Detections) -> Self {
        FaultAccount {
            service,
            injected: Vec::new(),
            detections: detections.rows(),
            counts: Vec::new(),
        }
    }

    /// As JSON: `{"service", "injected": [{index, kind, target, events, injected}],
    /// "detections": [{kind, topic, severity, count}], "counts": {name: n}}`.
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::json;
        let injected: Vec<_> = self
            .injected
            .iter()
            .map(|r| {
                json!({
                    "index": r.index,
                    "kind": r.kind,
                    "target": r.target,
                    "events": r.counters.events,
                    "injected": r.counters.injected,
                    // what it removed of earlier faults' work: never sent on to the receivers
                    "withheld": {"corrupt": r.withheld.corrupt, "nan": r.withheld.nan},
                })
            })
            .collect();
        let detections: Vec<_> = self
            .detections
            .iter()
            .map(|(k, t, c, n)| {
                json!({
                    "kind": k.name(),
                    "topic": t.map_or("", |t| t.name()),
                    "severity": k.severity() as u32,
                    "count": c,
                    "samples": n,
                })
            })
            .collect();
        let counts: serde_json::Map<String, serde_json::Value> = self
            .counts
            .iter()
            .map(|(k, v)| (k.to_string(), json!(v)))
            .collect();
        json!({
            "service": (self.service).name(),
            "injected": injected,
            "detections": detections,
            "counts": counts,
        })
    }

    /// Write `faults-<service>.json` into `dir`.
    pub fn write(&self, dir: &std::path::Path) -> std::io::Result<()> {
        let path = dir.join(account_file(self.service));
        let text = serde_json::to_string_pretty(&self.to_json())
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
        std::fs::write(&path, text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_per_kind_and_topic_and_events_carry_them() {
        let mut d = Detections::new(ServiceId::Navigation);
        let e1 = d.note(EventKind::Crc, Some(Topic::ImuSamples), 5, 50, 5.0);
        let e2 = d.note(EventKind::Crc, Some(Topic::ImuSamples), 9, 90, 9.0);
        let g = d
            .seq_verdict(Topic::AlignHandoff, SeqVerdict::New { missing: 3 }, 7, 70)
            .unwrap();
        assert!(d
            .seq_verdict(Topic::ImuSamples, SeqVerdict::New { missing: 0 }, 8, 80)
            .is_none());
        assert_eq!((e1.count, e2.count, g.count), (1, 2, 1));
        assert_eq!(g.value, 3.0);
        assert_eq!(e2.topic, Topic::ImuSamples.id() as u32);
        assert_eq!(e2.severity, EventKind::Crc.severity() as u32);
        assert_eq!(e2.source, ServiceId::Navigation as u32);
        assert_eq!(d.count(EventKind::Crc, Some(Topic::ImuSamples)), 2);
        assert_eq!(d.total(), 3);
        assert_eq!(d.rows().len(), 2);
        let j = FaultAccount::new(ServiceId::Navigation, &d).to_json();
        assert_eq!(j["detections"][0]["kind"], "gap");
        assert_eq!(j["detections"][1]["topic"], "imu/samples");
    }
}
