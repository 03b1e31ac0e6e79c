//! The common face of every padnav service shell.
//!
//! - [`Mode`]: fast (as fast as possible, lossless by back-pressure) or real time (the sensor
//!   paces 100 Hz with absolute deadlines);
//! - [`plan`]: the run's process plan — the services, the optional one, which the scenario
//!   kills or restarts, the bus limits of the run (who publishes and subscribes each topic is
//!   in the topic declarations, `padnav_messages::Topic::publishers`);
//! - [`NodeCtx`]: heartbeats, control commands and the port configurations of a node;
//! - [`pacing`]: absolute-deadline sleeps and timer slack;
//! - [`realtime`]: each service's scheduling policy, priority, memory lock and CPU in real
//!   time, and the record of what the kernel granted.
//!
//! Start-up rule (no circular waits): a node creates **all its publishers first**, then its
//! subscribers (which wait for their publishers to appear), then waits for its own
//! subscribers (the handshake) before publishing data.

pub mod build;
pub mod detect;
pub mod pacing;
pub mod plan;
pub mod realtime;
pub mod restart;
pub mod shell;

use core::time::Duration;
use padnav_bus::{Bus, BusError, Delivery, PubConfig, Publish, Receive, SubConfig};
use padnav_messages::status::{CommandKind, ServiceId};
use padnav_messages::{ControlCommand, Heartbeat, Message, SequenceEvent};

/// Modes of time (ARCHITECTURE.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// As fast as possible, lossless.
    Fast,
    /// The sensor paces the IMU rate with absolute deadlines.
    Realtime,
}

impl Mode {
    pub fn parse(s: &str) -> Option<Mode> {
        match s {
            "fast" => Some(Mode::Fast),
            "realtime" | "real-time" => Some(Mode::Realtime),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Mode::Fast => "fast",
            Mode::Realtime => "realtime",
        }
    }
}

/// Heartbeat states (`Heartbeat::state`, declared in [`padnav_messages::status::HeartbeatState`]).
pub use padnav_messages::status::hb;

/// Named limits of the node runtime, each with its reason.
pub mod limits {
    use core::time::Duration;
    /// Heartbeat period (wall clock): 10 Hz, ARCHITECTURE.md.
    pub const HEARTBEAT_PERIOD: Duration = Duration::from_millis(100);
    /// Fast mode also beats every this many samples (10 s of mission time at 100 Hz): a
    /// fast mission lasts a second or two of wall clock, a few beats at 10 Hz, too few for
    /// a heartbeat fault to meet any; at most one beat per 1000 samples keeps the receivers'
    /// load negligible.
    pub const FAST_HEARTBEAT_SAMPLES: u64 = 1000;
    /// Longest sleep of a node loop: keeps heartbeats at 10 Hz when no data flows.
    pub const LOOP_TIMEOUT: Duration = Duration::from_millis(100);
    /// How long a node waits for its subscribers to attach (the handshake): every process of
    /// a run starts within a second on an idle machine; 30 s covers a loaded CI machine.
    pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(30);
    /// Real time: a service with no deadline on the current samples (telemetry always,
    /// navigation on the pad, alignment in flight) drains them on this period instead of
    /// waking on each, so only the one service the loop waits for wakes at the sample
    /// instant (two cores: a second wake-up at the same instant delayed the first by ~2×,
    /// measured with `padnav latency`). 20 ms = two samples, far inside the 512-sample
    /// subscriber buffers.
    pub const PASSIVE_DRAIN_PERIOD: Duration = Duration::from_millis(20);
}

/// Port configuration for a data topic in a mode: every subscriber of the topology must be
/// reached, except the optional ones (telemetry), whose loss is warned about, not fatal.
pub fn data_pub(mode: Mode, topic: padnav_messages::Topic) -> PubConfig {
    let n = topic.subscribers().len();
    let cfg = match mode {
        Mode::Fast => PubConfig::fast(n),
        Mode::Realtime => PubConfig::realtime(n),
    };
    PubConfig {
        optional_subscribers: plan::optional_subscribers(topic),
        ..cfg
    }
}

/// Port configuration for a low-rate, must-arrive topic (handoff, events, commands): lossless,
/// notified on every sample.
pub fn event_pub(mode: Mode, topic: padnav_messages::Topic) -> PubConfig {
    PubConfig {
        notify_every: 1,
        ..data_pub(mode, topic)
    }
}

/// Heartbeats never block and are never required: dropped when a buffer is full.
pub fn heartbeat_pub() -> PubConfig {
    PubConfig {
        delivery: Delivery::DropWhenFull,
        expected_subscribers: 0,
        optional_subscribers: 0,
        notify_every: 1,
        first_seq: 0,
    }
}

/// Subscriber configuration expecting `n` publishers.
pub fn sub(n: usize) -> SubConfig {
    SubConfig {
        attach_timeout: limits::HANDSHAKE_TIMEOUT,
        ..SubConfig::new(n)
    }
}

/// Errors of a node.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error(transparent)]
    Bus(#[from] BusError),
    #[error("{0}")]
    Logic(String),
    #[error("stopped by command before the run finished")]
    Stopped,
}

/// Heartbeat and command handling shared by every node.
pub struct NodeCtx<B: Bus> {
    pub service: ServiceId,
    pub mode: Mode,
    hb: detect::FaultyPub<B, Heartbeat>,
    cmd: B::Sub<ControlCommand>,
    last_hb: std::time::Instant,
    /// `last_sample_seq` at the last beat (fast mode's mission-time beats).
    last_hb_sample: u64,
    pub state: u32,
    pub last_sample_seq: u64,
    /// Carried by every heartbeat ([`Heartbeat::status`]): the node sets it from its last
    /// output.
    pub status: [f64; 2],
    /// Commands received and not yet taken by the node.
    pending: Vec<ControlCommand>,
    pub stop_requested: bool,
    /// The sensor's last sample, once flightctl announced the end of the stream
    /// (`EndOfStream`): drain what is queued and finish.
    pub end_of_stream: Option<u64>,
    /// Fault switches commanded and not yet applied: (fault index, on).
    toggles: Vec<(usize, bool)>,
    /// Sensor: samples to hold the clock before (`Hold` commands), ascending.
    holds: Vec<u64>,
    /// A `Resume` arrived and was not yet taken.
    resume: bool,
    /// Every intact command whatever its target (a recorder's view), when enabled.
    all: Option<Vec<ControlCommand>>,
    /// A countdown hold or resume not yet taken: the liftoff sample now armed (None: held).
    countdown: Option<Option<u64>>,
}

impl<B: Bus> NodeCtx<B> {
    /// Create the heartbeat publisher. Call before creating subscribers; then
    /// [`NodeCtx::attach`] to subscribe to the commands.
    pub fn publishers(bus: &B) -> Result<detect::FaultyPub<B, Heartbeat>, BusError> {
        Ok(padnav_faults::FaultyPublisher::new(
            bus.publisher::<Heartbeat>(&heartbeat_pub())?,
            padnav_faults::BusInjector::default(),
        ))
    }

    /// [`NodeCtx::publishers`] with the scenario's `health/heartbeat` faults (heartbeats
    /// carry mission time 0: a fault window on them starts at 0).
    pub fn publishers_with_faults(
        bus: &B,
        plan: &padnav_plan::RunPlan,
        service: ServiceId,
    ) -> Result<detect::FaultyPub<B, Heartbeat>, NodeError> {
        // each service's heartbeats draw their own faults: one seed in the four publishers
        // of the topic would hit the same beats of all four (the golden-ratio constant
        // spreads the service ids over the seed's bits)
        let seed = plan.seed ^ (service as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let inj = padnav_faults::BusInjector::<Heartbeat>::for_publisher(&plan.faults, seed)
            .map_err(|e| NodeError::Logic(e.to_string()))?;
        Ok(padnav_faults::FaultyPublisher::new(
            bus.publisher::<Heartbeat>(&heartbeat_pub())?,
            inj,
        ))
    }

    /// What the heartbeat faults did.
    pub fn heartbeat_faults(&self) -> Vec<padnav_faults::FaultReport> {
        self.hb.injector().report()
    }

    /// Subscribe to `control/command` (waits for flightctl's publisher).
    pub fn attach(
        bus: &B,
        service: ServiceId,
        mode: Mode,
        hb: detect::FaultyPub<B, Heartbeat>,
    ) -> Result<Self, BusError> {
        let cmd = bus.subscriber::<ControlCommand>(&sub(padnav_messages::Topic::ControlCommand
            .publishers()
            .len()))?;
        Ok(NodeCtx {
            service,
            mode,
            hb,
            cmd,
            last_hb: std::time::Instant::now() - limits::HEARTBEAT_PERIOD,
            last_hb_sample: 0,
            state: hb::STARTING,
            last_sample_seq: 0,
            status: [0.0; 2],
            pending: Vec::with_capacity(16),
            stop_requested: false,
            end_of_stream: None,
            toggles: Vec::with_capacity(16),
            holds: Vec::with_capacity(16),
            resume: false,
            all: None,
            countdown: None,
        })
    }

    /// The command subscription (to sleep on).
    pub fn commands(&self) -> &B::Sub<ControlCommand> {
        &self.cmd
    }

    /// Publish a heartbeat now.
    pub fn beat(&mut self) -> Result<(), BusError> {
        let mut h = Heartbeat {
            service: self.service as u32,
            state: self.state,
            last_sample_seq: self.last_sample_seq,
            pid: std::process::id() as u64,
            build_version: build::identity().version,
            build_hash: build::identity().hash,
            ..Default::default()
        };
        h.set_live_status(self.service, self.status);
        h.header.sample_seq = self.last_sample_seq;
        if self.state >= hb::DONE {
            // the closing beats (DONE, STOPPING) go out clean: the receivers stop reading
            // one by one during the shutdown (telemetry first), so a fault injected there
            // would count as injected and be seen by no one (measured: a corrupted
            // STOPPING beat, read by neither flightctl nor telemetry)
            self.hb.publish_clean(&mut h)?;
        } else {
            self.hb.publish(&mut h)?;
        }
        self.last_hb = std::time::Instant::now();
        self.last_hb_sample = self.last_sample_seq;
        Ok(())
    }

    /// Set the state and announce it at once.
    pub fn set_state(&mut self, state: u32) -> Result<(), BusError> {
        self.state = state;
        self.beat()
    }

    /// Housekeeping once per loop: heartbeat when due, take commands (Stop is noted).
    pub fn tick(&mut self) -> Result<(), BusError> {
        if shell::terminate_requested() {
            self.stop_requested = true;
        }
        let mission_beat = self.mode == Mode::Fast
            && self.last_sample_seq >= self.last_hb_sample + limits::FAST_HEARTBEAT_SAMPLES;
        if mission_beat || self.last_hb.elapsed() >= limits::HEARTBEAT_PERIOD {
            self.beat()?;
        }
        while let Some(r) = self.cmd.receive()? {
            let c = r.msg;
            if !c.crc_ok() {
                tracing::warn!(service = ?self.service, seq = c.header.seq, topic = padnav_messages::Topic::ControlCommand.name(), "command with a bad CRC rejected");
                continue;
            }
            if let Some(all) = self.all.as_mut() {
                all.push(c);
            }
            if c.target != ServiceId::All as u32 && c.target != self.service as u32 {
                continue;
            }
            if c.kind == CommandKind::Stop as u32 {
                self.stop_requested = true;
            }
            if c.kind == CommandKind::EndOfStream as u32 {
                self.end_of_stream = Some(c.arg);
            }
            if c.kind == CommandKind::Hold as u32 {
                let at = self.holds.partition_point(|&h| h < c.arg);
                if self.holds.get(at) != Some(&c.arg) {
                    self.holds.insert(at, c.arg);
                }
                continue;
            }
            if c.kind == CommandKind::Resume as u32 {
                self.resume = true;
                continue;
            }
            if c.kind == CommandKind::Noop as u32 {
                continue;
            }
            if c.kind == CommandKind::CountdownHold as u32 {
                self.countdown = Some(None);
                continue;
            }
            if c.kind == CommandKind::CountdownResume as u32 {
                self.countdown = Some(Some(c.arg));
                continue;
            }
            if c.kind == CommandKind::FaultOn as u32 || c.kind == CommandKind::FaultOff as u32 {
                let on = c.kind == CommandKind::FaultOn as u32;
                tracing::info!(service = ?self.service, fault = c.arg, on, "fault switched by command");
                self.toggles.push((c.arg as usize, on));
                continue;
            }
            self.pending.push(c);
        }
        Ok(())
    }

    /// Whether a hold was commanded before sample `k` (taken: each hold happens once).
    pub fn hold_due(&mut self, k: u64) -> bool {
        if self.holds.first().is_some_and(|&h| h <= k) {
            self.holds.remove(0);
            true
        } else {
            false
        }
    }

    /// Hold: beat (state unchanged) and take commands until `Resume` (or Stop: an error).
    pub fn hold(&mut self) -> Result<(), NodeError> {
        self.beat()?;
        loop {
            self.tick()?;
            if self.stop_requested {
                return Err(NodeError::Stopped);
            }
            if std::mem::take(&mut self.resume) {
                return Ok(());
            }
            self.cmd.wait(limits::LOOP_TIMEOUT)?;
        }
    }

    /// The countdown's change since the last call, if any: `Some(None)` a hold (liftoff
    /// disarmed), `Some(Some(k))` a resume arming liftoff at sample `k`. A service applies it
    /// only while it is before its armed liftoff (flightctl accepts a hold only well before).
    pub fn take_countdown(&mut self) -> Option<Option<u64>> {
        self.countdown.take()
    }

    /// Take the fault switches commanded since the last call: (fault index, on).
    pub fn take_toggles(&mut self) -> impl Iterator<Item = (usize, bool)> + '_ {
        self.toggles.drain(..)
    }

    /// Keep every intact command, whatever its target, for [`NodeCtx::take_all_commands`]
    /// (the recorder: commands to other services are part of the record).
    pub fn keep_all_commands(&mut self) {
        self.all.get_or_insert_with(|| Vec::with_capacity(16));
    }

    /// Take every intact command received since the last call (after
    /// [`NodeCtx::keep_all_commands`]; empty otherwise).
    pub fn take_all_commands(&mut self) -> impl Iterator<Item = ControlCommand> + '_ {
        self.all.iter_mut().flat_map(|v| v.drain(..))
    }

    /// Take the commands received since the last call.
    pub fn take_commands(&mut self) -> impl Iterator<Item = ControlCommand> + '_ {
        self.pending.drain(..)
    }

    /// Wait until a Start command (or Stop) arrives, beating meanwhile.
    pub fn wait_for_start(&mut self) -> Result<(), NodeError> {
        loop {
            self.tick()?;
            if self.stop_requested {
                return Err(NodeError::Stopped);
            }
            if self
                .pending
                .iter()
                .any(|c| c.kind == CommandKind::Start as u32)
            {
                return Ok(());
            }
            self.cmd.wait(limits::LOOP_TIMEOUT)?;
        }
    }

    /// After the work: announce DONE and wait for Stop, beating meanwhile.
    pub fn wait_for_stop(&mut self) -> Result<(), NodeError> {
        self.set_state(hb::DONE)?;
        while !self.stop_requested {
            self.cmd.wait(limits::LOOP_TIMEOUT)?;
            self.tick()?;
        }
        let _ = self.set_state(hb::STOPPING);
        Ok(())
    }
}

/// A sequence event, ready to publish.
pub fn event(
    kind: padnav_messages::status::EventKind,
    source: ServiceId,
    sample_seq: u64,
    t_sample_ns: i64,
    value: f64,
) -> SequenceEvent {
    let mut e = SequenceEvent {
        kind: kind as u32,
        source: source as u32,
        value,
        ..Default::default()
    };
    e.header.sample_seq = sample_seq;
    e.header.t_sample_ns = t_sample_ns;
    e
}

/// A sequence event of IMU sample `sample_seq` whose value is that sample's number (a
/// liftoff, a hold, the end of the run).
pub fn sample_event(
    kind: padnav_messages::status::EventKind,
    source: ServiceId,
    sample_seq: u64,
    t_sample_ns: i64,
) -> SequenceEvent {
    event(kind, source, sample_seq, t_sample_ns, sample_seq as f64)
}

/// How long to wait in a handshake.
pub fn handshake_timeout() -> Duration {
    limits::HANDSHAKE_TIMEOUT
}
