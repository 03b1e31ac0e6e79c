//! The bus injector: the seeded, pure part of the bus faults of one topic on one side.
//!
//! A [`BusInjector`] holds one *stage* per fault, in a fixed order (see [`STAGE_ORDER`]); a
//! message passes the stages in turn and each stage emits zero, one or more messages into
//! the next. Stages that hold messages (`delay`, `reorder`) keep them in rings sized at
//! construction; nothing allocates per message.

use std::collections::VecDeque;

use crate::payload::{add_to_field, flip_bits, pick, value_fields, write_f64};

use padnav_messages::schema::{schema, FieldType};
use padnav_messages::{Message, Topic};
use padnav_plan::faults::{DelayBy, SpikeSize};
use padnav_plan::{ConfigError, Fault, FaultKind, FaultSpec, FaultTarget};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Most messages a `delay` in ms holds at once: [`padnav_plan::faults::MAX_DELAY_MS`] (1 s) at the
/// highest IMU rate (1 kHz, `imu.rate_hz` limit) is 1000; a full ring sends its oldest early.
pub const MAX_HELD: usize = 1024;
/// Seed-stream separation of the fault draws from the sensor's (first 64 bits of the
/// fractional part of √2, the SHA-512 IV word 0).
const STREAM_FAULTS: u64 = 0x6a09_e667_f3bc_c908;

/// Order in which the stages of one injector run, whatever the order of the entries:
/// content faults first (`freeze` sees the clean stream, so "last good" is a real message;
/// `nan`/`spike` re-seal the CRC, so they must run before `corrupt`), then the loss and
/// timing faults, and `corrupt` last, so every corrupted message leaves with a CRC that
/// fails and no later stage re-seals it. Faults of the same kind run in entry order.
pub const STAGE_ORDER: [&str; 8] = [
    "freeze",
    "nan",
    "spike",
    "drop",
    "duplicate",
    "reorder",
    "delay",
    "corrupt",
];

/// What one fault did so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultCounters {
    /// Events started: drop bursts, freezes, duplicates, held (reordered, delayed),
    /// corrupted, NaN'd or spiked messages.
    pub events: u64,
    /// Messages the fault touched: lost (drop), sent twice (duplicate: the extra copies),
    /// held back (delay, reorder), corrupted, sent with a stale body (freeze), changed
    /// (nan, spike). A receiver that detects every fault counts exactly this many.
    pub injected: u64,
}

/// Messages a fault removed that an earlier fault had already changed in a way a receiver
/// detects: the receivers behind it were never sent them, so the earlier fault's count is
/// more than they could detect (a corrupted sample dropped on its way to one subscriber).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Withheld {
    /// Messages whose CRC already failed (`corrupt` upstream).
    pub corrupt: u64,
    /// Messages with a good CRC and a non-finite value (`nan` upstream).
    pub nan: u64,
}

impl Withheld {
    /// The count for the upstream fault kind `kind` (0 for kinds not told apart by content).
    pub fn of_kind(&self, kind: &str) -> u64 {
        match kind {
            "corrupt" => self.corrupt,
            "nan" => self.nan,
            _ => 0,
        }
    }

    /// Count `msg`, removed by a fault, by what an earlier fault made of it.
    fn note<M: Message>(&mut self, msg: &M) {
        if !msg.crc_ok() {
            self.corrupt += 1;
        } else if has_nonfinite(msg) {
            self.nan += 1;
        }
    }
}

/// Whether a payload `f64` field (header excluded) of `msg` is NaN or infinite.
fn has_nonfinite<M: Message>(msg: &M) -> bool {
    let bytes = bytemuck::bytes_of(msg);
    schema(M::TOPIC)
        .iter()
        .filter(|f| f.ty == FieldType::F64 && !f.name.starts_with("header."))
        .any(|f| {
            bytes.get(f.offset..f.offset + 8).is_some_and(|b| {
                let mut raw = [0u8; 8];
                raw.copy_from_slice(b);
                !f64::from_ne_bytes(raw).is_finite()
            })
        })
}

/// One fault's counters, named.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultReport {
    /// Position of the fault in the scenario's fault list.
    pub index: usize,
    /// Kind name (`drop`, …).
    pub kind: &'static str,
    /// Target as written.
    pub target: String,
    /// Whether it is enabled now.
    pub enabled: bool,
    pub counters: FaultCounters,
    /// What it removed of earlier faults' work (see [`Withheld`]).
    pub withheld: Withheld,
}

/// What every stage ([`BusInjector`]'s, [`crate::ImuFaults`]') keeps of its fault: which it
/// is, its window, whether it is switched on, what it did.
#[derive(Debug, Clone)]
pub(crate) struct Tally {
    /// Position of the fault in the scenario's fault list.
    pub index: usize,
    /// Kind name (`drop`, …).
    pub kind: &'static str,
    /// Mission-time window `[start_s, end_s)`.
    pub start_s: f64,
    pub end_s: f64,
    pub enabled: bool,
    pub counters: FaultCounters,
}

impl Tally {
    /// Fault `index`, checked, switched on, nothing done yet.
    pub fn new(index: usize, fault: &Fault) -> Self {
        Tally {
            index,
            kind: fault.kind.name(),
            start_s: fault.start_s,
            end_s: fault.end_s,
            enabled: true,
            counters: FaultCounters::default(),
        }
    }

    /// Whether the fault acts at mission time `t_s`: switched on and inside its window.
    pub fn active_at(&self, t_s: f64) -> bool {
        self.enabled && t_s >= self.start_s && t_s < self.end_s
    }

    /// Its report, with the target as written and what it withheld.
    pub fn report(&self, target: String, withheld: Withheld) -> FaultReport {
        FaultReport {
            index: self.index,
            kind: self.kind,
            target,
            enabled: self.enabled,
            counters: self.counters,
            withheld,
        }
    }
}

/// One fault's stage as its injector switches, counts and reports it.
pub(crate) trait FaultStage {
    fn tally(&self) -> &Tally;
    /// Switch it on or off.
    fn set_enabled(&mut self, on: bool);
    /// Its counters, named.
    fn report(&self) -> FaultReport;
}

/// Switch fault `index` on or off in every stage of it; `false` if none is.
pub(crate) fn set_enabled_in<S: FaultStage>(stages: &mut [S], index: usize, on: bool) -> bool {
    let mut found = false;
    for s in stages.iter_mut().filter(|s| s.tally().index == index) {
        s.set_enabled(on);
        found = true;
    }
    found
}

/// Counters of fault `index`, if one of `stages` is it.
pub(crate) fn counters_in<S: FaultStage>(stages: &[S], index: usize) -> Option<FaultCounters> {
    stages
        .iter()
        .map(S::tally)
        .find(|t| t.index == index)
        .map(|t| t.counters)
}

/// Every stage's fault index and kind, in stage order (an injector's `Debug`).
pub(crate) fn kinds_of<S: FaultStage>(stages: &[S]) -> Vec<(usize, &'static str)> {
    stages
        .iter()
        .map(|s| (s.tally().index, s.tally().kind))
        .collect()
}

/// Every stage's report, in stage order.
pub(crate) fn reports_of<S: FaultStage>(stages: &[S]) -> Vec<FaultReport> {
    stages.iter().map(S::report).collect()
}

/// Which side of a topic an injector serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side<'a> {
    /// The publisher: faults every subscriber sees (target `topic`).
    Publisher,
    /// One subscriber: faults only it sees (target `topic>subscriber`).
    Subscriber(&'a str),
}

/// The RNG of fault `index` of a run seeded `seed`: one ChaCha stream per fault, so adding
/// or removing one fault leaves the draws of the others unchanged.
pub fn fault_rng(seed: u64, index: usize) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed ^ STREAM_FAULTS);
    r.set_stream(index as u64);
    r
}

/// Mission time of a message (s since sensor power-on), from `header.t_sample_ns`.
/// Heartbeats and commands carry 0: window them with an explicit time.
pub fn mission_time_s<M: Message>(msg: &M) -> f64 {
    // a division by the exact 1e9 gives the nearest f64 to k/100 for sample k at 100 Hz,
    // the same value a window bound written as that decimal parses to
    msg.header().t_sample_ns as f64 / 1e9
}

/// Whether `u < p` for a uniform draw in [0, 1): true always for p = 1, never for p = 0.
fn fire(rng: &mut ChaCha8Rng, p: f64) -> bool {
    rng.random::<f64>() < p
}

/// A content fault's turn (`corrupt`, `nan`, `spike`): when it may start and fires with
/// probability `p`, a copy of `msg` changed by `change` (with the same RNG, after the firing
/// draw) leaves instead of it, one event and one message injected; otherwise `msg` leaves.
fn emit_changed<M: Copy>(
    may_start: bool,
    p: f64,
    rng: &mut ChaCha8Rng,
    counters: &mut FaultCounters,
    msg: &M,
    emit: &mut dyn FnMut(&M),
    change: impl FnOnce(&mut M, &mut ChaCha8Rng),
) {
    if may_start && fire(rng, p) {
        let mut m = *msg;
        change(&mut m, rng);
        counters.events += 1;
        counters.injected += 1;
        emit(&m);
    } else {
        emit(msg);
    }
}

enum Op<M> {
    Drop {
        p: f64,
        burst: u32,
        left: u32,
    },
    DelaySamples {
        n: usize,
        held: VecDeque<M>,
    },
    DelayMs {
        delay_s: f64,
        held: VecDeque<(M, f64)>,
    },
    Duplicate {
        p: f64,
    },
    Reorder {
        p: f64,
        depth: u32,
        /// Held messages with the number of passing messages still to let by.
        held: VecDeque<(M, u32)>,
    },
    Corrupt {
        p: f64,
        bits: u32,
    },
    Freeze {
        p: f64,
        duration_s: f64,
        last_good: Option<M>,
        /// End of the freeze in progress (mission time, s).
        until_s: Option<f64>,
    },
    Nan {
        p: f64,
        inf: bool,
        offsets: Vec<usize>,
    },
    Spike {
        p: f64,
        size: SpikeSize,
        fields: Vec<(usize, FieldType)>,
    },
}

struct Stage<M> {
    tally: Tally,
    target: String,
    rank: usize,
    max_events: Option<u64>,
    withheld: Withheld,
    rng: ChaCha8Rng,
    op: Op<M>,
}

impl<M: Message> Stage<M> {
    fn apply(&mut self, msg: &M, t: f64, emit: &mut dyn FnMut(&M)) {
        let active = self.tally.active_at(t);
        let may_start = active
            && self
                .max_events
                .is_none_or(|m| self.tally.counters.events < m);
        let Stage {
            rng,
            op,
            tally,
            withheld,
            ..
        } = self;
        let counters = &mut tally.counters;
        match op {
            Op::Drop { p, burst, left } => {
                if *left > 0 {
                    *left -= 1;
                    counters.injected += 1;
                    withheld.note(msg);
                } else if may_start && fire(rng, *p) {
                    counters.events += 1;
                    counters.injected += 1;
                    withheld.note(msg);
                    *left = *burst - 1;
                } else {
                    emit(msg);
                }
            }
            Op::DelaySamples { n, held } => {
                if active {
                    if held.len() >= *n {
                        if let Some(m) = held.pop_front() {
                            emit(&m);
                        }
                    }
                    held.push_back(*msg);
                    counters.events += 1;
                    counters.injected += 1;
                } else {
                    while let Some(m) = held.pop_front() {
                        emit(&m);
                    }
                    emit(msg);
                }
            }
            Op::DelayMs { delay_s, held } => {
                release_due(held, t, emit);
                if active {
                    if held.len() >= MAX_HELD {
                        if let Some((m, _)) = held.pop_front() {
                            emit(&m);
                        }
                    }
                    held.push_back((*msg, t + *delay_s));
                    counters.events += 1;
                    counters.injected += 1;
                } else {
                    while let Some((m, _)) = held.pop_front() {
                        emit(&m);
                    }
                    emit(msg);
                }
            }
            Op::Duplicate { p } => {
                emit(msg);
                if may_start && fire(rng, *p) {
                    emit(msg);
                    counters.events += 1;
                    counters.injected += 1;
                }
            }
            Op::Reorder { p, depth, held } => {
                if !active {
                    while let Some((m, _)) = held.pop_front() {
                        emit(&m);
                    }
                    emit(msg);
                } else if may_start && held.len() < *depth as usize && fire(rng, *p) {
                    held.push_back((*msg, *depth));
                    counters.events += 1;
                    counters.injected += 1;
                } else {
                    emit(msg);
                    for h in held.iter_mut() {
                        h.1 -= 1;
                    }
                    // held in arrival order with equal depths: the front is due first
                    while held.front().is_some_and(|h| h.1 == 0) {
                        if let Some((m, _)) = held.pop_front() {
                            emit(&m);
                        }
                    }
                }
            }
            Op::Corrupt { p, bits } => {
                emit_changed(may_start, *p, rng, counters, msg, emit, |m, rng| {
                    flip_bits(m, *bits, rng)
                });
            }
            Op::Freeze {
                p,
                duration_s,
                last_good,
                until_s,
            } => {
                let in_event = until_s.is_some_and(|u| t < u);
                if !in_event {
                    *until_s = None;
                }
                let start = !in_event && may_start && last_good.is_some() && fire(rng, *p);
                if start {
                    counters.events += 1;
                    *until_s = Some(t + *duration_s);
                }
                match last_good {
                    Some(stale) if in_event || start => {
                        // a stuck producer: fresh frame (header), stale content
                        let mut m = *stale;
                        *m.header_mut() = *msg.header();
                        m.seal();
                        counters.injected += 1;
                        emit(&m);
                    }
                    _ => {
                        *last_good = Some(*msg);
                        emit(msg);
                    }
                }
            }
            Op::Nan { p, inf, offsets } => {
                emit_changed(may_start, *p, rng, counters, msg, emit, |m, rng| {
                    let off = pick(rng, offsets.len()).and_then(|i| offsets.get(i).copied());
                    if let Some(off) = off {
                        let v = match (*inf, rng.random::<bool>()) {
                            (false, _) => f64::NAN,
                            (true, true) => f64::INFINITY,
                            (true, false) => f64::NEG_INFINITY,
                        };
                        write_f64(m, off, v);
                    }
                    m.seal();
                });
            }
            Op::Spike { p, size, fields } => {
                emit_changed(may_start, *p, rng, counters, msg, emit, |m, rng| {
                    let delta = match *size {
                        SpikeSize::Magnitude(a) => {
                            if rng.random::<bool>() {
                                a
                            } else {
                                -a
                            }
                        }
                        SpikeSize::Sigma(s) => {
                            let n: f64 = StandardNormal.sample(rng);
                            s * n
                        }
                    };
                    let f = pick(rng, fields.len()).and_then(|i| fields.get(i).copied());
                    if let Some((off, ty)) = f {
                        add_to_field(m, off, ty, delta);
                    }
                    m.seal();
                });
            }
        }
    }

    /// Send what is due by `t` (delay in ms only).
    fn release(&mut self, t: f64, emit: &mut dyn FnMut(&M)) {
        if let Op::DelayMs { held, .. } = &mut self.op {
            release_due(held, t, emit);
        }
    }

    /// Send everything held, in order.
    fn drain(&mut self, emit: &mut dyn FnMut(&M)) {
        match &mut self.op {
            Op::DelaySamples { held, .. } => {
                while let Some(m) = held.pop_front() {
                    emit(&m);
                }
            }
            Op::DelayMs { held, .. } => {
                while let Some((m, _)) = held.pop_front() {
                    emit(&m);
                }
            }
            Op::Reorder { held, .. } => {
                while let Some((m, _)) = held.pop_front() {
                    emit(&m);
                }
            }
            _ => {}
        }
    }

    fn held(&self) -> usize {
        match &self.op {
            Op::DelaySamples { held, .. } => held.len(),
            Op::DelayMs { held, .. } => held.len(),
            Op::Reorder { held, .. } => held.len(),
            _ => 0,
        }
    }

    /// Most messages one input can make this stage emit.
    fn max_out(&self) -> usize {
        match &self.op {
            Op::Duplicate { .. } => 2,
            Op::DelaySamples { n, .. } => n + 1,
            Op::DelayMs { .. } => MAX_HELD + 1,
            Op::Reorder { depth, .. } => *depth as usize + 1,
            _ => 1,
        }
    }
}

impl<M: Message> FaultStage for Stage<M> {
    fn tally(&self) -> &Tally {
        &self.tally
    }

    /// Disable: an event in progress ends (a burst, a freeze); held messages stay until the
    /// next message or a flush.
    fn set_enabled(&mut self, on: bool) {
        self.tally.enabled = on;
        if !on {
            match &mut self.op {
                Op::Drop { left, .. } => *left = 0,
                Op::Freeze { until_s, .. } => *until_s = None,
                _ => {}
            }
        }
    }

    fn report(&self) -> FaultReport {
        self.tally.report(self.target.clone(), self.withheld)
    }
}

/// Send the held messages whose release time has come by `t`, oldest first.
fn release_due<M: Copy>(held: &mut VecDeque<(M, f64)>, t: f64, emit: &mut dyn FnMut(&M)) {
    while held.front().is_some_and(|h| h.1 <= t) {
        if let Some((m, _)) = held.pop_front() {
            emit(&m);
        }
    }
}

/// Build the stage of one checked fault on `topic`; errors as strings for the caller to name.
fn stage<M: Message>(
    index: usize,
    spec: &FaultSpec,
    fault: &Fault,
    seed: u64,
) -> Result<Stage<M>, (&'static str, String)> {
    let op = match &fault.kind {
        FaultKind::Drop { p, burst } => Op::Drop {
            p: *p,
            burst: (*burst).max(1),
            left: 0,
        },
        FaultKind::Delay(DelayBy::Samples(n)) => Op::DelaySamples {
            n: (*n).max(1) as usize,
            held: VecDeque::with_capacity(*n as usize + 1),
        },
        FaultKind::Delay(DelayBy::Ms(ms)) => Op::DelayMs {
            delay_s: ms * 1e-3,
            held: VecDeque::with_capacity(MAX_HELD),
        },
        FaultKind::Duplicate { p } => Op::Duplicate { p: *p },
        FaultKind::Reorder { p, depth } => Op::Reorder {
            p: *p,
            depth: (*depth).max(1),
            held: VecDeque::with_capacity(*depth as usize + 1),
        },
        FaultKind::Corrupt { p, bits } => Op::Corrupt { p: *p, bits: *bits },
        FaultKind::Freeze { p, duration_s } => Op::Freeze {
            p: *p,
            duration_s: *duration_s,
            last_good: None,
            until_s: None,
        },
        FaultKind::Nan { p, field, inf } => {
            let f = value_fields(M::TOPIC, field.as_deref(), false).map_err(|e| ("field", e))?;
            Op::Nan {
                p: *p,
                inf: *inf,
                offsets: f.iter().map(|f| f.offset).collect(),
            }
        }
        FaultKind::Spike { p, field, size } => {
            let f = value_fields(M::TOPIC, field.as_deref(), true).map_err(|e| ("field", e))?;
            if let SpikeSize::Magnitude(a) = size {
                if *a < 1.0 {
                    if let Some(c) = f.iter().find(|f| f.ty == FieldType::I64) {
                        return Err((
                            "magnitude",
                            format!(
                                "{a} is below one count, the resolution of `{}`; name an f64 field or give a magnitude ≥ 1",
                                c.name
                            ),
                        ));
                    }
                }
            }
            Op::Spike {
                p: *p,
                size: *size,
                fields: f.iter().map(|f| (f.offset, f.ty)).collect(),
            }
        }
        other => {
            return Err(("kind", format!("{} is not a bus fault", other.name())));
        }
    };
    let kind = fault.kind.name();
    Ok(Stage {
        tally: Tally::new(index, fault),
        target: spec.target.clone(),
        rank: STAGE_ORDER
            .iter()
            .position(|k| *k == kind)
            .unwrap_or(STAGE_ORDER.len()),
        max_events: fault.max_events,
        withheld: Withheld::default(),
        rng: fault_rng(seed, index),
        op,
    })
}

/// Whether a checked fault is a bus fault of `topic` on `side`.
fn serves(fault: &Fault, topic: Topic, side: Side) -> bool {
    match (fault.target, side) {
        (
            FaultTarget::Topic {
                topic: t,
                subscriber: None,
            },
            Side::Publisher,
        ) => t == topic.name(),
        (
            FaultTarget::Topic {
                topic: t,
                subscriber: Some(s),
            },
            Side::Subscriber(me),
        ) => t == topic.name() && s == me,
        _ => false,
    }
}

/// Error naming fault `index` of the scenario, its text and the key.
pub(crate) fn entry_error(
    origin: &str,
    index: usize,
    spec: &FaultSpec,
    key: &str,
    message: String,
) -> ConfigError {
    let key = match key {
        "target" | "kind" => format!("faults[{index}].{key}"),
        k => format!("faults[{index}].params.{k}"),
    };
    ConfigError::Invalid {
        origin: origin.to_string(),
        key,
        message: format!("{message}; in faults[{index}] = `{spec}`"),
    }
}

/// The bus faults of topic `M::TOPIC` on one side, seeded, pure: no I/O, no clock.
pub struct BusInjector<M: Message> {
    stages: Vec<Stage<M>>,
}

impl<M: Message> core::fmt::Debug for BusInjector<M> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("BusInjector")
            .field("topic", &M::TOPIC.name())
            .field("stages", &kinds_of(&self.stages))
            .finish()
    }
}

impl<M: Message> Default for BusInjector<M> {
    fn default() -> Self {
        BusInjector { stages: Vec::new() }
    }
}

fn run<M: Message>(stages: &mut [Stage<M>], msg: &M, t: f64, out: &mut dyn FnMut(&M)) {
    match stages.split_first_mut() {
        None => out(msg),
        Some((s, rest)) => s.apply(msg, t, &mut |m: &M| run(rest, m, t, out)),
    }
}

impl<M: Message> BusInjector<M> {
    /// The faults of `faults` (the scenario's list; a fault's index is its position) that
    /// act on `M::TOPIC` on `side`; `seed` is the scenario's `run.seed`. Errors name the
    /// entry (a field the payload lacks, an entry that does not check).
    pub fn new(faults: &[FaultSpec], seed: u64, side: Side) -> Result<Self, ConfigError> {
        let mut inj = BusInjector::default();
        for (i, spec) in faults.iter().enumerate() {
            inj.add(i, spec, seed, side)?;
        }
        Ok(inj)
    }

    /// [`BusInjector::new`] for the publisher's side (faults every subscriber sees).
    pub fn for_publisher(faults: &[FaultSpec], seed: u64) -> Result<Self, ConfigError> {
        Self::new(faults, seed, Side::Publisher)
    }

    /// [`BusInjector::new`] for subscriber `name`'s side (targets `topic>name`).
    pub fn for_subscriber(
        faults: &[FaultSpec],
        seed: u64,
        name: &str,
    ) -> Result<Self, ConfigError> {
        Self::new(faults, seed, Side::Subscriber(name))
    }

    /// Add fault `index` while running (e.g. on a command); `false` if it is not a bus
    /// fault of this topic and side. Allocates (its rings): not for the per-sample path.
    pub fn add(
        &mut self,
        index: usize,
        spec: &FaultSpec,
        seed: u64,
        side: Side,
    ) -> Result<bool, ConfigError> {
        let fault = spec.resolve("scenario", index)?;
        if !serves(&fault, M::TOPIC, side) {
            return Ok(false);
        }
        let st = stage::<M>(index, spec, &fault, seed)
            .map_err(|(key, msg)| entry_error("scenario", index, spec, key, msg))?;
        self.stages.push(st);
        // stable: same-kind faults keep their entry order
        self.stages.sort_by_key(|s| s.rank);
        Ok(true)
    }

    /// No fault on this topic and side: `apply` passes every message through.
    pub fn is_empty(&self) -> bool {
        self.stages.is_empty()
    }

    /// Run one message (already stamped and sealed) at mission time `t_s` through every
    /// fault; `out` gets what leaves, in order: nothing, the message, it twice, messages
    /// released from a delay or reorder, a corrupted or changed copy.
    pub fn apply(&mut self, msg: &M, t_s: f64, out: &mut impl FnMut(&M)) {
        run(&mut self.stages, msg, t_s, out);
    }

    /// Send what a `delay` in ms has due by `t_s` without a new message (a shell may call
    /// this when its topic is quiet).
    pub fn poll(&mut self, t_s: f64, out: &mut impl FnMut(&M)) {
        let out: &mut dyn FnMut(&M) = out;
        for i in 0..self.stages.len() {
            let (head, rest) = self.stages.split_at_mut(i + 1);
            head[i].release(t_s, &mut |m: &M| run(rest, m, t_s, out));
        }
    }

    /// Send everything held (delay, reorder), in order, through the later stages: at the
    /// end of the stream.
    pub fn flush(&mut self, out: &mut impl FnMut(&M)) {
        let out: &mut dyn FnMut(&M) = out;
        for i in 0..self.stages.len() {
            let (head, rest) = self.stages.split_at_mut(i + 1);
            // held messages leave at +∞: later windows are over, later delays hold them
            // until their own turn in this loop
            head[i].drain(&mut |m: &M| run(rest, m, f64::INFINITY, out));
        }
    }

    /// Messages held now.
    pub fn held(&self) -> usize {
        self.stages.iter().map(Stage::held).sum()
    }

    /// Enable or disable fault `index` (e.g. on a command); `false` if it is not here.
    /// Disabling ends an event in progress (a drop burst, a freeze); held messages leave
    /// with the next message.
    pub fn set_enabled(&mut self, index: usize, on: bool) -> bool {
        set_enabled_in(&mut self.stages, index, on)
    }

    /// Counters of fault `index`, if it is here.
    pub fn counters(&self, index: usize) -> Option<FaultCounters> {
        counters_in(&self.stages, index)
    }

    /// Counters summed over the faults of one kind (`"drop"`, …).
    pub fn counters_of_kind(&self, kind: &str) -> FaultCounters {
        self.stages.iter().filter(|s| s.tally.kind == kind).fold(
            FaultCounters::default(),
            |a, s| FaultCounters {
                events: a.events + s.tally.counters.events,
                injected: a.injected + s.tally.counters.injected,
            },
        )
    }

    /// Every fault's counters, in stage order.
    pub fn report(&self) -> Vec<FaultReport> {
        reports_of(&self.stages)
    }

    /// Most messages one `apply` can emit (a buffer of this size never grows).
    pub fn max_out_per_input(&self) -> usize {
        self.stages
            .iter()
            .fold(1usize, |a, s| a.saturating_mul(s.max_out()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use padnav_messages::{ImuSample, NavState};

    const SEED: u64 = 7;

    fn specs(texts: &[&str]) -> Vec<FaultSpec> {
        texts
            .iter()
            .map(|t| FaultSpec::parse_cli(t).unwrap())
            .collect()
    }

    /// Sample `k` of a 100 Hz stream, stamped and sealed as the bus would.
    fn imu(k: u64) -> ImuSample {
        let mut s = ImuSample {
            gyro_counts: [k as i64, 2 * k as i64, -(k as i64)],
            accel_counts: [1000 * k as i64, 3, -5],
            gyro_quantum_rad: 9.696e-6,
            accel_quantum_mps: 0.0017,
            ..Default::default()
        };
        s.header.seq = k;
        s.header.sample_seq = k;
        s.header.t_sample_ns = k as i64 * 10_000_000;
        s.header.t_pub_ns = 1_000 + k;
        s.seal();
        s
    }

    /// Run `n` samples through an injector, collecting what leaves (flushed at the end).
    fn stream(inj: &mut BusInjector<ImuSample>, n: u64) -> Vec<ImuSample> {
        let mut out = Vec::new();
        for k in 0..n {
            let s = imu(k);
            inj.apply(&s, mission_time_s(&s), &mut |m| out.push(*m));
        }
        inj.flush(&mut |m| out.push(*m));
        out
    }

    fn publisher(texts: &[&str]) -> BusInjector<ImuSample> {
        BusInjector::for_publisher(&specs(texts), SEED).unwrap()
    }

    /// The error of a publisher's injector of `M` built from `texts`.
    fn publisher_error<M: Message>(texts: &[&str]) -> String {
        BusInjector::<M>::for_publisher(&specs(texts), SEED)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn no_fault_passes_every_message_unchanged() {
        let mut inj = publisher(&[]);
        assert!(inj.is_empty());
        let out = stream(&mut inj, 100);
        assert_eq!(out, (0..100).map(imu).collect::<Vec<_>>());
    }

    #[test]
    fn faults_of_other_topics_and_sides_are_not_taken() {
        let s = specs(&[
            "nav/state:drop",
            "imu/samples>navigation:drop",
            "imu:bias_step:axis=x,gyro_degph=1",
            "alignment:kill:at_s=3",
        ]);
        assert!(BusInjector::<ImuSample>::for_publisher(&s, SEED)
            .unwrap()
            .is_empty());
        let nav = BusInjector::<ImuSample>::for_subscriber(&s, SEED, "navigation").unwrap();
        assert_eq!(nav.report().len(), 1);
        assert_eq!(nav.report()[0].index, 1);
        assert!(
            BusInjector::<ImuSample>::for_subscriber(&s, SEED, "alignment")
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn same_seed_same_faults_other_seed_other_draws() {
        let texts = [
            "imu/samples:drop:p=0.05,burst=3",
            "imu/samples:corrupt:p=0.05,bits=2",
            "imu/samples:duplicate:p=0.05",
            "imu/samples:reorder:p=0.05,depth=2",
            "imu/samples:spike:p=0.05,sigma=40",
        ];
        let a = stream(&mut publisher(&texts), 5000);
        let b = stream(&mut publisher(&texts), 5000);
        assert_eq!(a, b);
        let mut other = BusInjector::for_publisher(&specs(&texts), SEED + 1).unwrap();
        assert_ne!(a, stream(&mut other, 5000));
        // adding a fault leaves the draws of another unchanged (one stream per fault)
        let lone = stream(&mut publisher(&["imu/samples:drop:p=0.05,burst=3"]), 5000);
        let mut with_dup = stream(
            &mut publisher(&[
                "imu/samples:drop:p=0.05,burst=3",
                "imu/samples:duplicate:p=0.3",
            ]),
            5000,
        );
        assert!(with_dup.len() > lone.len());
        with_dup.dedup();
        assert_eq!(lone, with_dup);
    }

    #[test]
    fn drop_rate_is_within_a_binomial_4_sigma_bound() {
        let n = 100_000u64;
        let p = 0.01;
        let mut inj = publisher(&["imu/samples:drop:p=0.01"]);
        let out = stream(&mut inj, n);
        let dropped = n - out.len() as u64;
        let mean = n as f64 * p;
        let sigma = (n as f64 * p * (1.0 - p)).sqrt();
        assert!(
            (dropped as f64 - mean).abs() < 4.0 * sigma,
            "{dropped} dropped of {n}, expected {mean} ± 4·{sigma:.1}"
        );
        // the counter is what a receiver counts as missing
        assert_eq!(inj.counters(0).unwrap().injected, dropped);
        assert_eq!(inj.counters(0).unwrap().events, dropped);
        // the survivors are in order, unchanged
        assert!(out.windows(2).all(|w| w[0].header.seq < w[1].header.seq));
        assert!(out.iter().all(|m| *m == imu(m.header.seq)));
    }

    #[test]
    fn drop_bursts_are_exactly_burst_long() {
        let burst = 10u64;
        let mut inj = publisher(&["imu/samples:drop:p=0.01,burst=10"]);
        let n = 100_000;
        let out = stream(&mut inj, n);
        // every gap in the seqs is a whole number of bursts, and they add up to the events
        let mut lost = 0;
        let mut prev: Option<u64> = None;
        for m in &out {
            let s = m.header.seq;
            let gap = match prev {
                None => s,
                Some(p) => s - p - 1,
            };
            assert_eq!(gap % burst, 0, "a gap of {gap} before seq {s}");
            lost += gap;
            prev = Some(s);
        }
        lost += n - 1 - prev.unwrap();
        let c = inj.counters(0).unwrap();
        assert_eq!(c.injected, lost);
        // only a burst cut short by the end of the stream can be shorter
        assert!(c.injected <= c.events * burst && c.events * burst - c.injected < burst);
        assert!(c.events > 100);
        // one burst only (count = 1) in a window: exactly seqs 500..510 are lost
        let mut inj = publisher(&["imu/samples:drop:burst=10,count=1,start_s=5"]);
        let seqs: Vec<u64> = stream(&mut inj, 1000)
            .iter()
            .map(|m| m.header.seq)
            .collect();
        let want: Vec<u64> = (0..1000).filter(|k| !(500..510).contains(k)).collect();
        assert_eq!(seqs, want);
    }

    #[test]
    fn window_bounds_the_fault() {
        // p = 1 in [1 s, 2 s): exactly samples 100..=199 lost at 100 Hz
        let mut inj = publisher(&["imu/samples:drop:start_s=1,end_s=2"]);
        let out = stream(&mut inj, 400);
        assert_eq!(out.len(), 300);
        assert!(out.iter().all(|m| !(100..200).contains(&m.header.seq)));
        // disabled by command: nothing happens until enabled again
        let mut inj = publisher(&["imu/samples:drop"]);
        assert!(inj.set_enabled(0, false));
        assert!(!inj.set_enabled(3, false));
        let mut out = Vec::new();
        for k in 0..10 {
            inj.apply(&imu(k), 0.0, &mut |m| out.push(*m));
        }
        inj.set_enabled(0, true);
        for k in 10..20 {
            inj.apply(&imu(k), 0.0, &mut |m| out.push(*m));
        }
        assert_eq!(out.len(), 10);
        assert_eq!(inj.counters(0).unwrap().injected, 10);
    }

    #[test]
    fn every_corrupt_message_fails_its_crc_and_is_counted() {
        for bits in [1, 3, 17, 64] {
            let mut inj = publisher(&[&format!("imu/samples:corrupt:p=0.05,bits={bits}")]);
            let out = stream(&mut inj, 20_000);
            assert_eq!(out.len(), 20_000, "corrupt loses nothing");
            let bad = out.iter().filter(|m| !m.crc_ok()).count() as u64;
            assert_eq!(bad, inj.counters(0).unwrap().injected, "bits={bits}");
            assert!(bad > 0);
            // the good ones are untouched; the bad ones differ in at least `bits` bits
            for (k, m) in out.iter().enumerate() {
                let clean = imu(k as u64);
                if m.crc_ok() {
                    assert_eq!(*m, clean);
                } else {
                    let diff: u32 = bytemuck::bytes_of(m)
                        .iter()
                        .zip(bytemuck::bytes_of(&clean))
                        .map(|(a, b)| (a ^ b).count_ones())
                        .sum();
                    assert!(diff >= bits, "{diff} bits differ, {bits} flipped");
                }
            }
        }
    }

    #[test]
    fn nan_and_spike_messages_pass_their_crc_and_change_one_value() {
        let mut inj = publisher(&["imu/samples:nan:p=0.1"]);
        let out = stream(&mut inj, 10_000);
        assert!(out.iter().all(|m| m.crc_ok()));
        let nans = out
            .iter()
            .filter(|m| m.gyro_quantum_rad.is_nan() || m.accel_quantum_mps.is_nan())
            .count() as u64;
        assert_eq!(nans, inj.counters(0).unwrap().injected);
        assert!(nans > 0);

        let mut inj = BusInjector::<NavState>::for_publisher(
            &specs(&["nav/state:nan:p=0.1,field=v_ned_mps,inf=true"]),
            SEED,
        )
        .unwrap();
        let mut out = Vec::new();
        for k in 0..10_000u64 {
            let mut m = NavState::default();
            m.header.seq = k;
            m.v_ned_mps = [1.0, 2.0, 3.0];
            m.seal();
            inj.apply(&m, 0.0, &mut |x| out.push(*x));
        }
        let infs = out
            .iter()
            .filter(|m| m.v_ned_mps.iter().any(|v| v.is_infinite()))
            .count() as u64;
        assert!(out.iter().all(|m| m.crc_ok()));
        assert!(out.iter().all(|m| m.v_ned_mps.iter().all(|v| !v.is_nan())));
        assert_eq!(infs, inj.counters(0).unwrap().injected);

        // a count spike of ±500 counts on gyro_counts[2] only
        let mut inj = publisher(&["imu/samples:spike:p=0.1,field=gyro_counts[2],magnitude=500"]);
        let out = stream(&mut inj, 10_000);
        let mut spiked = 0;
        for m in &out {
            assert!(m.crc_ok());
            let clean = imu(m.header.seq);
            let d = m.gyro_counts[2] - clean.gyro_counts[2];
            assert!(d == 0 || d.abs() == 500, "spike of {d}");
            assert_eq!(m.gyro_counts[..2], clean.gyro_counts[..2]);
            assert_eq!(m.accel_counts, clean.accel_counts);
            spiked += u64::from(d != 0);
        }
        assert_eq!(spiked, inj.counters(0).unwrap().injected);
    }

    #[test]
    fn duplicates_keep_their_seq_and_are_counted() {
        let mut inj = publisher(&["imu/samples:duplicate:p=0.02"]);
        let out = stream(&mut inj, 50_000);
        let extra = out.len() as u64 - 50_000;
        assert_eq!(extra, inj.counters(0).unwrap().injected);
        let repeats = out
            .windows(2)
            .filter(|w| w[0].header.seq == w[1].header.seq)
            .count() as u64;
        assert_eq!(repeats, extra);
        assert!(out
            .windows(2)
            .all(|w| w[0] == w[1] || w[1].header.seq == w[0].header.seq + 1));
    }

    #[test]
    fn reorder_emits_every_message_exactly_once_late_by_depth() {
        for depth in [1u64, 3] {
            let mut inj = publisher(&[&format!("imu/samples:reorder:p=0.02,depth={depth}")]);
            let n = 50_000;
            let out = stream(&mut inj, n);
            let mut seqs: Vec<u64> = out.iter().map(|m| m.header.seq).collect();
            // every held message arrives after a newer one: exactly `injected` arrive
            // older than the newest seen so far
            let mut newest = 0;
            let mut late = 0;
            for (i, s) in seqs.iter().enumerate() {
                if i > 0 && *s < newest {
                    late += 1;
                }
                newest = newest.max(*s);
            }
            assert_eq!(late, inj.counters(0).unwrap().injected, "depth {depth}");
            assert!(late > 0);
            seqs.sort_unstable();
            assert_eq!(seqs, (0..n).collect::<Vec<_>>(), "each exactly once");
            assert!(out.iter().all(|m| *m == imu(m.header.seq)));
        }
        // depth 2, p = 1, one event: 0 1 [2 held] 3 4 → 0 1 3 4 2 5
        let mut inj = publisher(&["imu/samples:reorder:depth=2,count=1,start_s=0.02"]);
        let seqs: Vec<u64> = stream(&mut inj, 6).iter().map(|m| m.header.seq).collect();
        assert_eq!(seqs, [0, 1, 3, 4, 2, 5]);
    }

    #[test]
    fn delay_by_samples_and_by_ms() {
        // every message leaves when the 3rd later one arrives; the tail leaves on flush
        let mut inj = publisher(&["imu/samples:delay:samples=3"]);
        let mut when = Vec::new();
        for k in 0..10 {
            inj.apply(&imu(k), mission_time_s(&imu(k)), &mut |m| {
                when.push((m.header.seq, k))
            });
        }
        assert_eq!(inj.held(), 3);
        inj.flush(&mut |m| when.push((m.header.seq, 99)));
        assert_eq!(inj.held(), 0);
        for (seq, at) in &when {
            if *seq < 7 {
                assert_eq!(*at, seq + 3);
            } else {
                assert_eq!(*at, 99);
            }
        }
        assert_eq!(when.len(), 10);
        // 25 ms of mission time at 100 Hz: sample k leaves with sample k + 3 (30 ms later)
        let mut inj = publisher(&["imu/samples:delay:ms=25,end_s=0.5"]);
        let mut when = Vec::new();
        for k in 0..100 {
            inj.apply(&imu(k), mission_time_s(&imu(k)), &mut |m| {
                when.push((m.header.seq, k))
            });
        }
        for (seq, at) in &when {
            if *seq < 47 {
                assert_eq!(*at, seq + 3, "seq {seq}");
            } else if *seq < 50 {
                // held at the window's end: released with the first message after it
                assert_eq!(*at, 50, "seq {seq}");
            } else {
                assert_eq!(at, seq);
            }
        }
        assert_eq!(when.len(), 100);
        assert_eq!(inj.counters(0).unwrap().injected, 50);
        // poll releases what is due without a new message
        let mut inj = publisher(&["imu/samples:delay:ms=25"]);
        let mut got = Vec::new();
        inj.apply(&imu(0), 0.0, &mut |m| got.push(m.header.seq));
        inj.poll(0.02, &mut |m| got.push(m.header.seq));
        assert!(got.is_empty());
        inj.poll(0.025, &mut |m| got.push(m.header.seq));
        assert_eq!(got, [0]);
    }

    #[test]
    fn freeze_repeats_the_last_good_body_under_fresh_headers() {
        // frozen for 0.5 s from 1 s: samples 100..150 carry sample 99's counts
        let mut inj = publisher(&["imu/samples:freeze:duration_s=0.5,count=1,start_s=1"]);
        let out = stream(&mut inj, 300);
        assert_eq!(out.len(), 300);
        for (k, m) in out.iter().enumerate() {
            let k = k as u64;
            assert!(m.crc_ok(), "a frozen sample is re-sealed");
            assert_eq!(m.header, {
                let mut h = imu(k).header;
                h.crc = m.header.crc;
                h
            });
            let body = if (100..150).contains(&k) {
                imu(99)
            } else {
                imu(k)
            };
            assert_eq!(m.gyro_counts, body.gyro_counts, "sample {k}");
            assert_eq!(m.accel_counts, body.accel_counts, "sample {k}");
        }
        let c = inj.counters(0).unwrap();
        assert_eq!((c.events, c.injected), (1, 50));
    }

    #[test]
    fn corrupt_after_content_faults_so_the_crc_tells() {
        // entries in the "wrong" order still run nan before corrupt
        let mut inj = publisher(&["imu/samples:corrupt:p=0.2", "imu/samples:nan:p=0.2"]);
        let out = stream(&mut inj, 20_000);
        let bad = out.iter().filter(|m| !m.crc_ok()).count() as u64;
        assert_eq!(bad, inj.counters(0).unwrap().injected);
        let kinds: Vec<&str> = inj.report().iter().map(|r| r.kind).collect();
        assert_eq!(kinds, ["nan", "corrupt"]);
    }

    #[test]
    fn buffers_are_sized_at_construction() {
        let inj = publisher(&["imu/samples:duplicate", "imu/samples:reorder:depth=4"]);
        assert_eq!(inj.max_out_per_input(), 2 * 5);
        // capacities do not change however long the stream runs (no per-sample allocation)
        let mut inj = publisher(&[
            "imu/samples:reorder:p=0.5,depth=4",
            "imu/samples:delay:samples=8",
        ]);
        let caps = |inj: &BusInjector<ImuSample>| -> Vec<usize> {
            inj.stages
                .iter()
                .map(|s| match &s.op {
                    Op::Reorder { held, .. } => held.capacity(),
                    Op::DelaySamples { held, .. } => held.capacity(),
                    _ => 0,
                })
                .collect()
        };
        let before = caps(&inj);
        stream(&mut inj, 10_000);
        assert_eq!(caps(&inj), before);
    }

    #[test]
    fn bad_field_names_are_errors_naming_the_entry() {
        let e = publisher_error::<ImuSample>(&["imu/samples:nan:field=gyro_counts"]);
        assert!(
            e.contains("faults[0].params.field")
                && e.contains("gyro_counts[0]")
                && e.contains("i64")
                && e.contains("gyro_quantum_rad, accel_quantum_mps"),
            "{e}"
        );
        let e = publisher_error::<NavState>(&[
            "imu/samples:drop",
            "nav/state:spike:field=speed,magnitude=1",
        ]);
        assert!(
            e.contains("faults[1]") && e.contains("`speed` is not a field of `nav/state`"),
            "{e}"
        );
        let e = publisher_error::<padnav_messages::Heartbeat>(&["health/heartbeat:nan"]);
        assert!(e.contains("`health/heartbeat` has no f64 fields"), "{e}");
        let e = publisher_error::<ImuSample>(&["imu/samples:spike:magnitude=0.3"]);
        assert!(
            e.contains("params.magnitude") && e.contains("below one count"),
            "{e}"
        );
    }
}
