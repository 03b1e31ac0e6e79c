//! The padnav bus: one API for service shells, two transports.
//!
//! A service shell talks only to the traits of this crate — [`Bus`], [`Publish`],
//! [`Receive`] — so the same service logic runs behind iceoryx2 shared memory in separate
//! processes ([`ipc::IpcBus`]) and behind crossbeam channels in one process
//! ([`local::LocalBus`]).
//!
//! | what | how |
//! |---|---|
//! | topics | one per payload type, `M::TOPIC`; service `padnav/<run_id>/<topic>` ([`RunId`]) |
//! | publish | [`Publish::publish`] stamps `seq` (+1 per publisher), `t_pub_ns` (`CLOCK_MONOTONIC`), seals the CRC, returns the subscribers reached |
//! | receive | [`Receive::receive`] copies the payload out (small `Pod`) and stamps `t_recv_ns` |
//! | loss | lossless by back-pressure ([`Delivery::Lossless`]): a full subscriber buffer blocks the publisher up to a deadline, then [`BusError::Backpressure`] |
//! | short delivery | a publish reaching fewer than [`PubConfig::expected_subscribers`] is [`BusError::Undelivered`] |
//! | wake-ups | publishers notify every [`PubConfig::notify_every`] samples and on [`Publish::flush`]; consumers sleep in [`Receive::wait`] or [`wait_any`] |
//! | no wake-ups | a subscription drained on a period is created with [`SubConfig::listen`] `false` (or calls [`Receive::stop_listening`]): publishers do not signal it |
//! | handshake | a subscriber attaches when it is created and announces it; [`Publish::wait_for_subscribers`] waits for the announcements |
//!
//! # The consumer loop
//!
//! ```text
//! loop {
//!     wait_any(&[&imu, &cmd], timeout)?;        // or imu.wait(timeout)
//!     while let Some(s) = imu.receive()? { ... out.publish(&mut state)?; }
//!     while let Some(c) = cmd.receive()? { ... }
//!     out.flush()?;                             // wake downstream once per batch
//! }
//! ```
//!
//! Wake-ups are hints: after one, drain every subscription until `None`. Deadlock freedom
//! rests on one rule the configs enforce: a subscriber's buffer holds at least
//! [`limits::MAX_NOTIFY_EVERY`] samples and no publisher notifies less often than that, so a
//! publisher blocked on a full buffer has always notified its consumer at least once since
//! the consumer last found it empty.

/// `Debug` of a port type of a transport (`IpcPub`, …): its type name, its service name and
/// one more of its fields, `$key: |port| value`.
macro_rules! port_debug {
    ($port:ident, $key:literal: |$p:ident| $value:expr) => {
        impl<M: Message> core::fmt::Debug for $port<M> {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                let $p = self;
                f.debug_struct(stringify!($port))
                    .field("service", &$p.name)
                    .field($key, &$value)
                    .finish()
            }
        }
    };
}

pub mod clock;
pub mod config;
mod error;
pub mod ipc;
pub mod local;
mod run;
mod wake;

use core::time::Duration;

pub use error::BusError;
pub use padnav_messages::{Message, Topic};
pub use run::{RunId, SERVICE_ROOT};
pub use wake::{set_wait_mode, wait_any, wait_mode, WaitMode, WakeHandle, WakeSource};

/// Named limits of the bus, each with its reason.
pub mod limits {
    use core::time::Duration;

    /// Largest allowed [`PubConfig::notify_every`](crate::PubConfig::notify_every) and smallest
    /// allowed subscriber buffer: a buffer must hold a whole notification batch or a sleeping
    /// consumer could leave its publisher blocked (see the crate docs).
    pub const MAX_NOTIFY_EVERY: usize = 256;
    /// Default subscriber buffer: two maximal batches in flight, so a fast-mode producer
    /// rarely waits on its consumer's wake-up latency; ~5 s of 100 Hz data in real time.
    pub const DEFAULT_SUBSCRIBER_BUFFER: usize = 2 * MAX_NOTIFY_EVERY;
    /// `imu/samples` history for a restarted consumer: 5.12 s at 100 Hz, one default
    /// subscriber buffer (a catching-up subscriber takes a buffer of twice that, the most a
    /// service allows, so the history and the live samples behind it both fit).
    pub const IMU_CATCHUP_HISTORY: usize = DEFAULT_SUBSCRIBER_BUFFER;
    /// Samples per wake-up in fast mode: batches of ~100 measured ~5,700x real time through
    /// a five-process chain, against ~1,000x with one wake-up per sample (issue 4).
    pub const FAST_NOTIFY_EVERY: usize = 100;
    /// Fast-mode back-pressure deadline: a live consumer drains a full 512-sample buffer in
    /// well under 1 ms; 2 s covers any scheduling hiccup of a loaded 2-core machine and still
    /// fails a run with a dead consumer quickly.
    pub const FAST_BACKPRESSURE_DEADLINE: Duration = Duration::from_secs(2);
    /// Real-time back-pressure deadline: ten 100 Hz periods; a consumer that far behind has
    /// already broken the 10 ms loop budget (ARCHITECTURE.md, Latency).
    pub const REALTIME_BACKPRESSURE_DEADLINE: Duration = Duration::from_millis(100);
    /// Default time a subscriber waits at creation for its publishers to appear: services
    /// of a run start in parallel; process start-up on a loaded machine takes < 1 s.
    pub const DEFAULT_ATTACH_TIMEOUT: Duration = Duration::from_secs(10);
    /// Poll period of the handshakes (publisher appearance, in-process subscriber count).
    pub const HANDSHAKE_POLL: Duration = Duration::from_millis(1);
    /// Longest wait for another thread or process that is cleaning the same dead node
    /// (iceoryx2 lets one instance clean a node at a time; a cleanup takes milliseconds).
    pub const CLEANUP_WAIT: Duration = Duration::from_secs(1);
    /// Longest single wait: caps `Duration::MAX` so timeouts never overflow a `timespec`.
    pub const MAX_WAIT: Duration = Duration::from_secs(3600);
    /// Most sources one [`wait_any`](crate::wait_any) call sleeps on: telemetry listens to
    /// all nine topics.
    pub const MAX_WAIT_SOURCES: usize = 16;
}

/// A received payload and its receive stamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Received<M> {
    /// The payload, as published (header stamped and sealed by the publisher).
    pub msg: M,
    /// `CLOCK_MONOTONIC` at receive (ns).
    pub t_recv_ns: u64,
}

/// What a publisher does when a subscriber's buffer is full.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delivery {
    /// Block (back-pressure) until the subscriber makes room; a subscriber that makes no room
    /// within `deadline` fails the publish with [`BusError::Backpressure`] (the sample is
    /// discarded for it, delivered to the others).
    Lossless { deadline: Duration },
    /// Never block: the sample is dropped for a subscriber whose buffer is full (the
    /// returned count is smaller).
    DropWhenFull,
}

/// Publisher settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PubConfig {
    /// Back-pressure behaviour.
    pub delivery: Delivery,
    /// A publish reaching fewer subscribers is [`BusError::Undelivered`]; 0 disables the check.
    pub expected_subscribers: usize,
    /// Of the expected subscribers, how many may go away without failing the publisher (a
    /// recorder whose loss must not stop the flight software): a publish reaching at least
    /// `expected_subscribers - optional_subscribers` succeeds, and the first short delivery
    /// is logged as a warning naming the topic and the sample.
    pub optional_subscribers: usize,
    /// Notify subscribers every this many samples (1 = every sample; at most
    /// [`limits::MAX_NOTIFY_EVERY`]; 0 = only on [`Publish::flush`], which the caller must
    /// then call at most every `MAX_NOTIFY_EVERY` samples).
    pub notify_every: usize,
    /// `header.seq` of the first sample (0, or the next seq after a restart).
    pub first_seq: u64,
}

impl PubConfig {
    /// Fast mode: lossless, batched wake-ups, every expected subscriber must be reached.
    pub fn fast(expected_subscribers: usize) -> Self {
        PubConfig {
            delivery: Delivery::Lossless {
                deadline: limits::FAST_BACKPRESSURE_DEADLINE,
            },
            expected_subscribers,
            optional_subscribers: 0,
            notify_every: limits::FAST_NOTIFY_EVERY,
            first_seq: 0,
        }
    }

    /// Real-time mode: lossless, one wake-up per sample, short deadline.
    pub fn realtime(expected_subscribers: usize) -> Self {
        PubConfig {
            delivery: Delivery::Lossless {
                deadline: limits::REALTIME_BACKPRESSURE_DEADLINE,
            },
            expected_subscribers,
            optional_subscribers: 0,
            notify_every: 1,
            first_seq: 0,
        }
    }

    pub(crate) fn validate(&self, qos: &ServiceQos) -> Result<(), BusError> {
        if self.notify_every > limits::MAX_NOTIFY_EVERY {
            return Err(BusError::Config(format!(
                "notify_every {} exceeds MAX_NOTIFY_EVERY {}",
                self.notify_every,
                limits::MAX_NOTIFY_EVERY
            )));
        }
        if self.expected_subscribers > qos.max_subscribers {
            return Err(BusError::Config(format!(
                "expected_subscribers {} exceeds the service limit {}",
                self.expected_subscribers, qos.max_subscribers
            )));
        }
        if self.optional_subscribers > self.expected_subscribers {
            return Err(BusError::Config(format!(
                "optional_subscribers {} exceeds expected_subscribers {}",
                self.optional_subscribers, self.expected_subscribers
            )));
        }
        if let Delivery::Lossless { deadline } = self.delivery {
            if deadline.is_zero() {
                return Err(BusError::Config("zero back-pressure deadline".into()));
            }
        }
        Ok(())
    }
}

/// Subscriber settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SubConfig {
    /// Samples the subscriber can hold unread
    /// (`MAX_NOTIFY_EVERY..=ServiceQos::subscriber_max_buffer_size`).
    pub buffer_size: usize,
    /// Creation waits until this many publishers exist, attaches to them and announces it
    /// (the handshake); 0 = attach to whatever exists, announce nothing.
    pub expected_publishers: usize,
    /// How long creation waits for `expected_publishers`.
    pub attach_timeout: Duration,
    /// Samples of history requested from each publisher (at most `ServiceQos::history_size`).
    pub history: usize,
    /// Create the subscription's wake-up primitive (iceoryx2 `Listener`, in-process doorbell).
    /// `false` for a subscription drained on a period rather than slept on: publishers then
    /// never signal it (iceoryx2: one `sendto(2)` less per notification, off the path of the
    /// consumers that do wait), and its [`WakeSource`] never wakes — its
    /// [`WakeSource::wake_handle`] is [`WakeHandle::Never`], [`wait_any`] on it alone and
    /// [`Receive::wait`] just time out unless a sample is already there when they are
    /// called. Data, loss, back-pressure and the handshake are the same either way. See
    /// [`Receive::stop_listening`] / [`Receive::start_listening`] to change it at run time.
    pub listen: bool,
}

impl SubConfig {
    /// Default buffer, waits for `expected_publishers`, no history.
    pub fn new(expected_publishers: usize) -> Self {
        SubConfig {
            buffer_size: limits::DEFAULT_SUBSCRIBER_BUFFER,
            expected_publishers,
            attach_timeout: limits::DEFAULT_ATTACH_TIMEOUT,
            history: 0,
            listen: true,
        }
    }

    pub(crate) fn validate(&self, qos: &ServiceQos, topic: Topic) -> Result<(), BusError> {
        if self.buffer_size < limits::MAX_NOTIFY_EVERY
            || self.buffer_size > qos.subscriber_max_buffer_size
        {
            return Err(BusError::Config(format!(
                "subscriber buffer {} outside {}..={}",
                self.buffer_size,
                limits::MAX_NOTIFY_EVERY,
                qos.subscriber_max_buffer_size
            )));
        }
        if self.history > qos.history_for(topic) {
            return Err(BusError::Config(format!(
                "history request {} exceeds the history {} of {}",
                self.history,
                qos.history_for(topic),
                topic.name()
            )));
        }
        if self.expected_publishers > qos.max_publishers {
            return Err(BusError::Config(format!(
                "expected_publishers {} exceeds the service limit {}",
                self.expected_publishers, qos.max_publishers
            )));
        }
        Ok(())
    }
}

impl Default for SubConfig {
    fn default() -> Self {
        SubConfig::new(1)
    }
}

/// Service-wide limits. With iceoryx2 the first process to open a service fixes them and
/// later ones require at least as much, so every process of a run must use the same values:
/// use [`ServiceQos::PADNAV`] unless a test needs otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServiceQos {
    /// Largest subscriber buffer.
    pub subscriber_max_buffer_size: usize,
    /// Publishers per topic.
    pub max_publishers: usize,
    /// Subscribers per topic.
    pub max_subscribers: usize,
    /// Processes (nodes) per topic.
    pub max_nodes: usize,
    /// Samples of history a publisher keeps for late subscribers, on every topic.
    pub history_size: usize,
    /// History of the topics a restarted service catches up from (declared `catchup` in
    /// `padnav_messages::topics`); 0 = none.
    pub catchup_history_size: usize,
    /// Samples of a topic declared `batched` (`padnav_messages::topics`) to one iceoryx2
    /// chunk (fast mode): a publisher stages them and sends one chunk when it is full or on
    /// [`Publish::flush`]; a subscriber hands them out one by one. Subscriber buffers and
    /// histories stay counted in samples in [`SubConfig`] and here; the transport converts.
    /// 1 = one sample per chunk everywhere.
    pub samples_per_chunk: usize,
}

impl ServiceQos {
    /// padnav's limits.
    pub const PADNAV: ServiceQos = ServiceQos {
        // two default buffers: room for a consumer that wants more slack
        subscriber_max_buffer_size: 2 * limits::DEFAULT_SUBSCRIBER_BUFFER,
        // sequence/events has three publishers (flightctl, alignment, navigation) + 1 for a restart overlap
        max_publishers: 4,
        // imu/samples has four consumers (alignment, navigation, telemetry, flightctl) + restarts/tests
        max_subscribers: 8,
        // five services + flightctl + restarts and tools
        max_nodes: 16,
        // handoff and commands are awaited by seq after the handshake, never by history
        history_size: 0,
        // no catch-up history unless a run restarts a service (PADNAV_WITH_CATCHUP)
        catchup_history_size: 0,
        // one sample per chunk: a real-time sample leaves at once
        samples_per_chunk: 1,
    };

    /// [`ServiceQos::PADNAV`] for fast-mode runs that restart nothing: the four 100 Hz
    /// topics travel a notification batch ([`limits::FAST_NOTIFY_EVERY`]) per chunk, so a
    /// sample costs a copy instead of an iceoryx2 loan, send, receive and release (those
    /// were a quarter of a fast run's CPU, measured with `perf`). Not for runs that restart
    /// a service: the catch-up history counts samples, and a killed publisher would take
    /// its staged samples with it.
    pub const PADNAV_FAST: ServiceQos = ServiceQos {
        samples_per_chunk: limits::FAST_NOTIFY_EVERY,
        ..ServiceQos::PADNAV
    };

    /// [`ServiceQos::PADNAV`] with the `imu/samples` history a restarted consumer catches up
    /// from (a restarted alignment or navigation re-integrates the IMU samples it missed:
    /// cumulative counts need only the last one; the history keeps every interval's own
    /// increment, so nothing is coarsened) ([`limits::IMU_CATCHUP_HISTORY`]). Only for runs that restart a service: the
    /// history pins 512 more chunks of the topic's segment and is updated on every send.
    /// Measured with `padnav latency --seconds 60` (idle): sensor → navigation 1.05× and
    /// 1.12× the bare hop at p50 without it, 1.25× with it (and the checkpoints).
    pub const PADNAV_WITH_CATCHUP: ServiceQos = ServiceQos {
        catchup_history_size: limits::IMU_CATCHUP_HISTORY,
        ..ServiceQos::PADNAV
    };

    /// Samples per chunk on `topic` (1 unless it is batched).
    pub fn chunk_len(&self, topic: Topic) -> usize {
        if topic.spec().batched {
            self.samples_per_chunk.max(1)
        } else {
            1
        }
    }

    /// Chunks that hold `samples` samples of `topic` when every chunk is full (rounded up).
    pub fn chunks_for(&self, topic: Topic, samples: usize) -> usize {
        samples.div_ceil(self.chunk_len(topic))
    }

    /// Reject combinations the transports cannot honour: a batched topic with a history
    /// (a history counts samples, a batched publisher keeps chunks).
    pub fn validate(&self) -> Result<(), BusError> {
        if self.samples_per_chunk == 0 || self.samples_per_chunk > limits::MAX_NOTIFY_EVERY {
            return Err(BusError::Config(format!(
                "samples_per_chunk {} outside 1..={}",
                self.samples_per_chunk,
                limits::MAX_NOTIFY_EVERY
            )));
        }
        for t in &Topic::ALL {
            if self.chunk_len(*t) > 1 && self.history_for(*t) > 0 {
                return Err(BusError::Config(format!(
                    "{} is batched and keeps a history of {}: a history counts samples",
                    t.name(),
                    self.history_for(*t)
                )));
            }
        }
        Ok(())
    }

    /// History kept by the publishers of `topic`.
    pub fn history_for(&self, topic: Topic) -> usize {
        if topic.spec().catchup {
            self.history_size.max(self.catchup_history_size)
        } else {
            self.history_size
        }
    }
}

impl Default for ServiceQos {
    fn default() -> Self {
        ServiceQos::PADNAV
    }
}

/// The sending end of a topic.
pub trait Publish<M: Message> {
    /// The topic (`M::TOPIC`).
    fn topic(&self) -> Topic {
        M::TOPIC
    }
    /// Full service name, `padnav/<run_id>/<topic>`.
    fn service_name(&self) -> &str;
    /// Stamp `header.seq` and `header.t_pub_ns`, seal the CRC (the caller's `msg` is updated)
    /// and send. Returns the number of subscribers reached; fewer than
    /// `expected_subscribers` is [`BusError::Undelivered`]. The seq advances even on error.
    /// On a batched topic ([`ServiceQos::batched_topics`]) the sample is staged and leaves
    /// with its chunk (when the chunk is full or on [`Publish::flush`]): the count is then
    /// that of the last chunk sent, and a chunk's delivery errors surface on the publish or
    /// flush that sent it, naming the chunk's last sample.
    fn publish(&mut self, msg: &mut M) -> Result<usize, BusError>;
    /// Send `msg` exactly as given: no stamping, no sealing, and [`Publish::next_seq`] does
    /// not advance. The one extension point for fault injection at the edge of the bus
    /// (padnav-faults `FaultyPublisher` stamps and seals as [`Publish::publish`] would, then
    /// sends messages dropped, twice, late, out of order or with a broken CRC). Delivery,
    /// notification and errors as for [`Publish::publish`], naming `msg.header().seq`.
    fn publish_raw(&mut self, msg: &M) -> Result<usize, BusError>;
    /// Notify subscribers if any sample was published since the last notification.
    fn flush(&mut self) -> Result<(), BusError>;
    /// Block until `n` subscribers have attached and announced it (the handshake), or fail
    /// with [`BusError::HandshakeTimeout`]. Returns the number announced so far.
    fn wait_for_subscribers(&mut self, n: usize, timeout: Duration) -> Result<usize, BusError>;
    /// Subscribers registered on the topic now (iceoryx2: may include ones not yet attached).
    fn subscriber_count(&self) -> usize;
    /// The seq the next publish will carry.
    fn next_seq(&self) -> u64;
}

/// The receiving end of a topic.
pub trait Receive<M: Message>: WakeSource {
    /// The topic (`M::TOPIC`).
    fn topic(&self) -> Topic {
        M::TOPIC
    }
    /// Full service name, `padnav/<run_id>/<topic>`.
    fn service_name(&self) -> &str;
    /// The next sample, if any (never blocks).
    fn receive(&mut self) -> Result<Option<Received<M>>, BusError>;
    /// Sleep until a sample is available or a publisher notified, at most `timeout`.
    /// Returns `false` on timeout. A wake-up is a hint: drain with [`Receive::receive`].
    /// A subscription that is not listening ([`SubConfig::listen`]) returns `true` at once if
    /// a sample is there, and otherwise sleeps the whole `timeout` and returns `false`.
    fn wait(&mut self, timeout: Duration) -> Result<bool, BusError>;
    /// Publishers registered on the topic now.
    fn publisher_count(&self) -> usize;
    /// Drop the wake-up primitive at run time (a consumer that stops sleeping on this topic
    /// and drains it on a period from now on): publishers stop signalling it — iceoryx2: the
    /// `Listener` is dropped, which deregisters it from the event service, and every notifier
    /// drops its connection on its next notify (iceoryx2 0.10 `Notifier::notify` refreshes its
    /// listener list first) — and the subscription behaves as one created with
    /// `listen: false`. Samples keep arriving. Idempotent. The default does nothing: a
    /// wrapper port must forward it (with [`Receive::start_listening`] and
    /// [`Receive::is_listening`]).
    fn stop_listening(&mut self) {}
    /// Create the wake-up primitive again (after [`Receive::stop_listening`] or
    /// `listen: false`); publishers signal it from their next notification on. Samples that
    /// arrived while not listening are in the buffer, and [`wait_any`]/[`Receive::wait`] see
    /// them through `has_data` before sleeping, so nothing is missed. Idempotent.
    fn start_listening(&mut self) -> Result<(), BusError> {
        Ok(())
    }
    /// Whether publishers signal this subscription (it has its wake-up primitive).
    fn is_listening(&self) -> bool {
        true
    }
}

/// A transport: creates the ports of one run.
pub trait Bus {
    /// Publisher port.
    type Pub<M: Message>: Publish<M> + core::fmt::Debug;
    /// Subscriber port.
    type Sub<M: Message>: Receive<M> + core::fmt::Debug;
    /// The run this bus scopes.
    fn run_id(&self) -> &RunId;
    /// A publisher of `M::TOPIC`.
    fn publisher<M: Message>(&self, cfg: &PubConfig) -> Result<Self::Pub<M>, BusError>;
    /// A subscriber of `M::TOPIC`, attached (and announced) before it is returned.
    fn subscriber<M: Message>(&self, cfg: &SubConfig) -> Result<Self::Sub<M>, BusError>;
    /// Remove what dead processes left on the bus (their ports), so that publishers stop
    /// waiting on a killed subscriber; returns how many dead nodes were removed. In-process
    /// transports have none.
    fn cleanup_dead_nodes(&self) -> usize {
        0
    }
}

/// Stamp a payload's header for publishing: seq, monotonic publish time, CRC.
pub(crate) fn stamp<M: Message>(msg: &mut M, seq: u64) {
    let h = msg.header_mut();
    h.seq = seq;
    h.t_pub_ns = clock::monotonic_ns();
    msg.seal();
}

/// The delivery check both transports apply after a send: fewer subscribers reached than
/// the required ones is [`BusError::Undelivered`], logged where it arises; fewer than
/// expected but at least the required ones (an optional subscriber went away) is counted in
/// `short` and warned about once.
pub(crate) fn check_reached<M: Message>(
    cfg: &PubConfig,
    seq: u64,
    reached: usize,
    short: &mut u64,
) -> Result<usize, BusError> {
    if reached < cfg.expected_subscribers
        && reached >= cfg.expected_subscribers - cfg.optional_subscribers
    {
        if *short == 0 {
            tracing::warn!(
                target: "padnav_bus",
                "{}: sample {seq} reached {reached} of {} subscribers; an optional subscriber \
                 went away, the others are still served",
                M::TOPIC.name(),
                cfg.expected_subscribers
            );
        }
        *short += 1;
        return Ok(reached);
    }
    if reached < cfg.expected_subscribers {
        let e = BusError::Undelivered {
            topic: M::TOPIC,
            seq,
            reached,
            expected: cfg.expected_subscribers,
        };
        // returned: the caller prints it, once
        tracing::debug!(target: "padnav_bus", "{e}");
        return Err(e);
    }
    Ok(reached)
}

/// The error of a send that could not deliver sample `seq` before the publisher's deadline
/// (zero for a topic that drops when full), logged where it arises.
pub(crate) fn backpressure<M: Message>(cfg: &PubConfig, seq: u64) -> BusError {
    let deadline = match cfg.delivery {
        Delivery::Lossless { deadline } => deadline,
        Delivery::DropWhenFull => Duration::ZERO,
    };
    let e = BusError::Backpressure {
        topic: M::TOPIC,
        seq,
        deadline,
    };
    // returned: the caller prints it, once
    tracing::debug!(target: "padnav_bus", "{e}");
    e
}

/// A new subscriber's wait for the `expected` publishers of `M::TOPIC`: `found()` counts
/// them, polled every [`limits::HANDSHAKE_POLL`] for at most `timeout` (capped).
pub(crate) fn wait_for_publishers<M: Message>(
    expected: usize,
    timeout: Duration,
    found: impl Fn() -> usize,
) -> Result<(), BusError> {
    let timeout = capped(timeout);
    let start = std::time::Instant::now();
    loop {
        let found = found();
        if found >= expected {
            return Ok(());
        }
        if start.elapsed() >= timeout {
            return Err(BusError::PublisherTimeout {
                topic: M::TOPIC,
                found,
                expected,
                timeout,
            });
        }
        std::thread::sleep(limits::HANDSHAKE_POLL);
    }
}

/// A publisher's wait for `n` subscribers of `M::TOPIC` ([`Publish::wait_for_subscribers`])
/// for at most `timeout` (capped): `attached(port)` counts them now, `wait(port, left)`
/// waits for more, at most the `left` time.
pub(crate) fn wait_for_attached<M: Message, P>(
    port: &mut P,
    n: usize,
    timeout: Duration,
    attached: impl Fn(&mut P) -> Result<usize, BusError>,
    wait: impl Fn(&mut P, Duration) -> Result<(), BusError>,
) -> Result<usize, BusError> {
    let timeout = capped(timeout);
    let start = std::time::Instant::now();
    loop {
        let attached = attached(port)?;
        if attached >= n {
            return Ok(attached);
        }
        let left = timeout.saturating_sub(start.elapsed());
        if left.is_zero() {
            return Err(BusError::HandshakeTimeout {
                topic: M::TOPIC,
                attached,
                expected: n,
                timeout,
            });
        }
        wait(port, left)?;
    }
}

/// Cap a user timeout at [`limits::MAX_WAIT`].
pub(crate) fn capped(t: Duration) -> Duration {
    t.min(limits::MAX_WAIT)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_configs_reject_deadlock_prone_sizes() {
        let q = ServiceQos::PADNAV;
        PubConfig::fast(3).validate(&q).unwrap();
        PubConfig::realtime(3).validate(&q).unwrap();
        SubConfig::new(1).validate(&q, Topic::ImuSamples).unwrap();
        assert!(SubConfig::new(1).listen && SubConfig::default().listen);
        let mut p = PubConfig::fast(1);
        p.notify_every = limits::MAX_NOTIFY_EVERY + 1;
        assert!(p.validate(&q).is_err());
        for q in [
            ServiceQos::PADNAV,
            ServiceQos::PADNAV_WITH_CATCHUP,
            ServiceQos::PADNAV_FAST,
        ] {
            q.validate().unwrap();
        }
        let bad = ServiceQos {
            catchup_history_size: 8,
            ..ServiceQos::PADNAV_FAST
        };
        assert!(bad.validate().is_err());
        let f = ServiceQos::PADNAV_FAST;
        assert_eq!(f.chunk_len(Topic::NavState), limits::FAST_NOTIFY_EVERY);
        assert_eq!(f.chunk_len(Topic::ControlCommand), 1);
        // a default buffer of 512 samples is 6 chunks of 100
        assert_eq!(f.chunks_for(Topic::ImuSamples, 512), 6);
        assert_eq!(q.chunks_for(Topic::ImuSamples, 512), 512);
        let mut s = SubConfig::new(1);
        s.buffer_size = limits::MAX_NOTIFY_EVERY - 1;
        assert!(s.validate(&q, Topic::ImuSamples).is_err());
        s.buffer_size = q.subscriber_max_buffer_size + 1;
        assert!(s.validate(&q, Topic::ImuSamples).is_err());
    }
}
