//! The iceoryx2 transport: one process per service, zero-copy shared memory.
//!
//! Per topic a run has three iceoryx2 services:
//!
//! | service | pattern | who |
//! |---|---|---|
//! | `padnav/<run>/<topic>` | publish-subscribe of `[M]`, safe overflow **off** | publishers send, subscribers receive |
//! | `padnav/<run>/<topic>` | event | publishers notify (wake-ups), each listening subscriber has a listener (`SubConfig::listen`) |
//! | `padnav/<run>/<topic>/ready` | event | each subscriber notifies once attached, each publisher listens (handshake) |
//!
//! **Chunks.** A chunk carries a slice of samples: one in real time, up to
//! [`ServiceQos::samples_per_chunk`] on the topics a fast run batches
//! (declared `batched` in `padnav_messages::topics`). A batching publisher stages samples in a buffer it
//! allocated at creation and sends them as one chunk when it is full or on
//! [`Publish::flush`]; the subscriber hands them out one at a time, each stamped with its
//! own receive time. Subscriber buffers are sized in chunks: [`SubConfig::buffer_size`]
//! samples of full chunks.
//!
//! **Lossless.** Publishers use `RetryUntilDelivered` with a back-pressure handler that gives
//! up after [`Delivery::Lossless`]'s deadline (`DiscardDataAndFail`): a dead or stuck
//! subscriber becomes [`BusError::Backpressure`], never a hang.
//!
//! **Attachment.** An iceoryx2 subscriber is connected to a publisher only after it ran
//! `update_connections` (or `receive`) with that publisher present; until then a publisher's
//! `send` fills its buffer and then silently skips it (a smaller count). So subscriber
//! creation waits for `expected_publishers`, attaches, and announces it on the `ready`
//! service; [`Publish::wait_for_subscribers`] counts the announcements. A publisher's ready
//! listener exists before its port, so no announcement can be missed.
//!
//! **Dead processes.** A SIGKILLed process leaves its node, ports and segments behind. Node
//! creation cleans dead nodes (`cleanup-dead-nodes-on-creation` in `config/iceoryx2.toml`);
//! [`IpcBus::cleanup_dead_nodes`] does it on demand. When every port and node of a run is
//! dropped, iceoryx2 removes the run's services itself; [`IpcBus::remove_run_resources`]
//! force-removes what a crashed run left that no live node holds.
//!
//! After a clean stop nothing of a run remains; after SIGKILL its node directory, service
//! files and shared-memory segments remain until any node cleans dead nodes. Only iceoryx2's
//! machine-wide node counter `/dev/shm/iox2_<hash>_node.<version>.global_mgmt` persists,
//! shared by all runs, by design.
//!
//! **Limitation.** A subscriber announces itself once, at creation; a publisher created after
//! that (e.g. a restarted producer) does not count it in `wait_for_subscribers` — such a
//! publisher must skip the handshake (`expected_subscribers` still checks every publish).
//!
//! Ports of `ipc::Service` are not `Send`: create the bus and its ports on the thread that
//! uses them (one bus per thread is fine: each is its own node).

use core::time::Duration;
use std::time::Instant;

use iceoryx2::node::NodeState;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::port::{BackpressureAction, BackpressureInfo, SendError};
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::builder::event::{
    EventOpenError as EvOpenError, EventOpenOrCreateError as EvOpenOrCreateError,
};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeOpenError as PsOpenError,
    PublishSubscribeOpenOrCreateError as PsOpenOrCreateError,
};
use iceoryx2::service::port_factory::{event as ev_factory, publish_subscribe as ps_factory};
use iceoryx2::service::static_config::messaging_pattern::MessagingPattern as StaticPattern;

use crate::run::READY_SUFFIX;
use crate::{
    backpressure, capped, check_reached, limits, stamp, wait_for_attached, wait_for_publishers,
    Bus, BusError, Delivery, Message, PubConfig, Publish, Receive, Received, RunId, ServiceQos,
    SubConfig, WakeHandle, WakeSource,
};

/// The iceoryx2 service flavour used: single-threaded ports, inter-process.
type Svc = ipc::Service;

/// Event id of a data wake-up (publisher → subscribers).
const WAKE_EVENT: usize = 1;
/// Event id of a ready announcement (subscriber → publishers).
const READY_EVENT: usize = 2;
/// Largest event id the padnav event services carry.
const EVENT_ID_MAX: usize = 7;
/// Retries of a service open that found the service being torn down by its last user
/// (`IsMarkedForDestruction`, `SystemInFlux`); each waits one `HANDSHAKE_POLL` (0.2 s in all,
/// far above a teardown's duration).
const OPEN_RETRIES: u32 = 200;
/// A blocked publisher retries without sleeping for this long: a consumer in its drain loop
/// frees a slot within a few microseconds (one receive, ~1 µs hot).
const BACKPRESSURE_SPIN: Duration = Duration::from_micros(20);
/// Then it sleeps this long between retries: a fraction of a fast-mode batch's processing
/// (100 samples, ~100 µs and more), so the producer resumes soon after room appears.
const BACKPRESSURE_NAP: Duration = Duration::from_micros(20);

/// Dead nodes removed by a cleanup.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CleanupReport {
    /// Dead nodes whose resources were removed.
    pub cleaned: u64,
    /// Dead nodes that could not be removed (permissions, another process cleaning).
    pub failed: u64,
}

/// What [`IpcBus::remove_run_resources`] did.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RunCleanup {
    /// Dead nodes cleaned first.
    pub dead_nodes: CleanupReport,
    /// Services of the run force-removed (no live node held them).
    pub removed: Vec<String>,
    /// Services of the run still held by a live node (left alone).
    pub in_use: Vec<String>,
}

/// The iceoryx2 bus of one process (one iceoryx2 node) in one run.
#[derive(Debug)]
pub struct IpcBus {
    run: RunId,
    node: Node<Svc>,
    qos: ServiceQos,
}

impl IpcBus {
    /// A bus for `run` with padnav's limits; `role` names the node (`padnav-<run>-<role>`).
    /// Creating the node cleans up dead nodes of any run.
    pub fn new(run: RunId, role: &str) -> Result<Self, BusError> {
        Self::with_qos(run, role, ServiceQos::PADNAV)
    }

    /// As [`IpcBus::new`] with other service limits (every process of the run must agree).
    pub fn with_qos(run: RunId, role: &str, qos: ServiceQos) -> Result<Self, BusError> {
        qos.validate()?;
        let config = crate::config::iceoryx2_config()?;
        let mut name = format!("padnav-{}-{}", run.as_str(), role);
        name.truncate(120);
        let node_name = NodeName::new(&name).map_err(|e| BusError::iox(&name, "node name", e))?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(config)
            // padnav processes handle SIGINT/SIGTERM themselves (flightctl stops children)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Svc>()
            .map_err(|e| BusError::iox(&name, "node creation", e))?;
        Ok(IpcBus { run, node, qos })
    }

    /// The service limits this bus opens services with.
    pub fn qos(&self) -> &ServiceQos {
        &self.qos
    }

    /// Remove the stale resources of every dead node (any run) now. A dead node another
    /// thread or process is cleaning at the same moment is waited for (up to
    /// [`limits::CLEANUP_WAIT`]), so on return every dead node seen is gone.
    pub fn cleanup_dead_nodes(&self) -> CleanupReport {
        let s = self.node.blocking_cleanup_dead_nodes(limits::CLEANUP_WAIT);
        CleanupReport {
            cleaned: s.cleanups,
            failed: s.failed_cleanups,
        }
    }

    /// Names of the iceoryx2 services of this run that exist now (each pattern once).
    pub fn run_services(&self) -> Result<Vec<String>, BusError> {
        let prefix = self.run.prefix();
        let mut out = Vec::new();
        <Svc as iceoryx2::service::Service>::list(self.node.config(), |d| {
            let name = d.static_details.name().as_str();
            if name.starts_with(&prefix) {
                out.push(format!("{name} ({})", d.static_details.messaging_pattern()));
            }
            CallbackProgression::Continue
        })
        .map_err(|e| BusError::iox(&prefix, "service list", e))?;
        out.sort();
        Ok(out)
    }

    /// Clean dead nodes, then force-remove every service of this run that no live node holds
    /// (what a SIGKILLed run leaves). Services a live node holds — including this bus's own
    /// ports — are listed in `in_use` and left alone.
    pub fn remove_run_resources(&self) -> Result<RunCleanup, BusError> {
        let dead_nodes = self.cleanup_dead_nodes();
        let prefix = self.run.prefix();
        let mut orphans = Vec::new();
        let mut in_use = Vec::new();
        <Svc as iceoryx2::service::Service>::list(self.node.config(), |d| {
            let name = *d.static_details.name();
            if name.as_str().starts_with(&prefix) {
                let alive = d
                    .dynamic_details
                    .as_ref()
                    .is_some_and(|dd| dd.nodes.iter().any(|n| matches!(n, NodeState::Alive(_))));
                let stored = d.static_details.messaging_pattern();
                let pattern = match stored {
                    StaticPattern::PublishSubscribe(_) => Some(MessagingPattern::PublishSubscribe),
                    StaticPattern::Event(_) => Some(MessagingPattern::Event),
                    StaticPattern::RequestResponse(_) => Some(MessagingPattern::RequestResponse),
                    StaticPattern::Blackboard(_) => Some(MessagingPattern::Blackboard),
                    _ => None,
                };
                match (alive, pattern) {
                    (false, Some(p)) => orphans.push((name, p)),
                    _ => in_use.push(format!("{} ({stored})", name.as_str())),
                }
            }
            CallbackProgression::Continue
        })
        .map_err(|e| BusError::iox(&prefix, "service list", e))?;
        let mut removed = Vec::new();
        for (name, pattern) in orphans {
            // SAFETY: no live node is registered at this service (checked just above), so no
            // process uses it; a run that is being stopped opens no new ports.
            let r = unsafe { self.node.force_remove_service(&name, pattern) };
            match r {
                Ok(true) => removed.push(format!("{} ({pattern:?})", name.as_str())),
                Ok(false) => {}
                Err(e) => return Err(BusError::iox(name.as_str(), "force remove", e)),
            }
        }
        in_use.sort();
        removed.sort();
        Ok(RunCleanup {
            dead_nodes,
            removed,
            in_use,
        })
    }

    fn service_name(&self, name: &str) -> Result<ServiceName, BusError> {
        ServiceName::new(name).map_err(|e| BusError::iox(name, "service name", e))
    }

    /// The services of topic `M::TOPIC` a port of either side opens: the data, the wake-up
    /// (publishers notify subscribers) and the ready handshake (subscribers notify
    /// publishers).
    fn open_topic<M: Message>(&self) -> Result<TopicServices<M>, BusError> {
        let name = self.run.service_name(M::TOPIC);
        let q = self.qos;
        let service = self.open_pubsub::<M>(&name)?;
        let wake = self.open_event(&name, q.max_publishers, q.max_subscribers)?;
        let ready_name = format!("{name}{READY_SUFFIX}");
        let ready = self.open_event(&ready_name, q.max_subscribers, q.max_publishers)?;
        Ok(TopicServices {
            name,
            service,
            wake,
            ready_name,
            ready,
        })
    }

    fn open_pubsub<M: Message>(
        &self,
        name: &str,
    ) -> Result<ps_factory::PortFactory<Svc, [M], ()>, BusError> {
        let sn = self.service_name(name)?;
        let q = self.qos;
        retry_open(name, "open publish-subscribe", pubsub_transient, || {
            self.node
                .service_builder(&sn)
                .publish_subscribe::<[M]>()
                .enable_safe_overflow(false)
                .subscriber_max_buffer_size(q.chunks_for(M::TOPIC, q.subscriber_max_buffer_size))
                .history_size(q.history_for(M::TOPIC))
                .max_publishers(q.max_publishers)
                .max_subscribers(q.max_subscribers)
                .max_nodes(q.max_nodes)
                .subscriber_max_borrowed_samples(2)
                .open_or_create()
        })
    }

    fn open_event(
        &self,
        name: &str,
        notifiers: usize,
        listeners: usize,
    ) -> Result<ev_factory::PortFactory<Svc>, BusError> {
        let sn = self.service_name(name)?;
        let q = self.qos;
        retry_open(name, "open event", event_transient, || {
            self.node
                .service_builder(&sn)
                .event()
                .max_notifiers(notifiers)
                .max_listeners(listeners)
                .max_nodes(q.max_nodes)
                .event_id_max_value(EVENT_ID_MAX)
                .open_or_create()
        })
    }
}

/// The services of one topic, named (see [`IpcBus::open_topic`]).
struct TopicServices<M: Message> {
    name: String,
    service: ps_factory::PortFactory<Svc, [M], ()>,
    wake: ev_factory::PortFactory<Svc>,
    ready_name: String,
    ready: ev_factory::PortFactory<Svc>,
}

/// Open-or-create, retrying while the service is being torn down by its last user or
/// re-created by another process (`transient`).
fn retry_open<T, E: core::fmt::Debug>(
    name: &str,
    what: &'static str,
    transient: fn(&E) -> bool,
    mut f: impl FnMut() -> Result<T, E>,
) -> Result<T, BusError> {
    let mut tries = 0;
    loop {
        match f() {
            Ok(v) => return Ok(v),
            Err(e) if transient(&e) && tries < OPEN_RETRIES => {
                tries += 1;
                std::thread::sleep(limits::HANDSHAKE_POLL);
            }
            Err(e) => return Err(BusError::iox(name, what, e)),
        }
    }
}

fn pubsub_transient(e: &PsOpenOrCreateError) -> bool {
    matches!(
        e,
        PsOpenOrCreateError::PublishSubscribeOpenError(PsOpenError::IsMarkedForDestruction)
            | PsOpenOrCreateError::SystemInFlux
    )
}

fn event_transient(e: &EvOpenOrCreateError) -> bool {
    matches!(
        e,
        EvOpenOrCreateError::EventOpenError(EvOpenError::IsMarkedForDestruction)
            | EvOpenOrCreateError::SystemInFlux
    )
}

/// Clean the stale resources of every dead node (any run) with a short-lived node of its
/// own; for a supervisor's start-up, before any bus exists.
pub fn cleanup_dead_nodes() -> Result<CleanupReport, BusError> {
    let config = crate::config::iceoryx2_config()?;
    let node = NodeBuilder::new()
        .config(config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(|e| BusError::iox("padnav", "node creation", e))?;
    let s = node.blocking_cleanup_dead_nodes(limits::CLEANUP_WAIT);
    Ok(CleanupReport {
        cleaned: s.cleanups,
        failed: s.failed_cleanups,
    })
}

impl Bus for IpcBus {
    type Pub<M: Message> = IpcPub<M>;
    type Sub<M: Message> = IpcSub<M>;

    fn cleanup_dead_nodes(&self) -> usize {
        IpcBus::cleanup_dead_nodes(self).cleaned as usize
    }

    fn run_id(&self) -> &RunId {
        &self.run
    }

    fn publisher<M: Message>(&self, cfg: &PubConfig) -> Result<IpcPub<M>, BusError> {
        cfg.validate(&self.qos)?;
        let q = self.qos;
        let t = self.open_topic::<M>()?;
        // the ready listener exists before the publisher port: a subscriber that sees the
        // port can always reach the listener
        let ready_listener = new_listener(&t.ready, &t.ready_name)?;
        let notifier = new_notifier(&t.wake, &t.name, WAKE_EVENT)?;
        let chunk_len = q.chunk_len(M::TOPIC);
        let builder = t
            .service
            .publisher_builder()
            .initial_max_slice_len(chunk_len)
            .max_loaned_samples(2);
        let builder = match cfg.delivery {
            Delivery::Lossless { deadline } => builder
                .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
                .set_backpressure_handler(move |info: &BackpressureInfo| {
                    if info.elapsed_time >= deadline {
                        BackpressureAction::DiscardDataAndFail
                    } else {
                        // yield at first (a consumer that is draining makes room within
                        // microseconds), then sleep: on two cores a spinning producer takes
                        // the CPU its consumers need to make the room
                        if info.elapsed_time >= BACKPRESSURE_SPIN {
                            std::thread::sleep(BACKPRESSURE_NAP);
                        }
                        BackpressureAction::Retry
                    }
                }),
            Delivery::DropWhenFull => {
                builder.backpressure_strategy(BackpressureStrategy::DiscardData)
            }
        };
        let publisher = builder
            .create()
            .map_err(|e| BusError::iox(&t.name, "publisher creation", e))?;
        Ok(IpcPub {
            name: t.name,
            cfg: *cfg,
            seq: cfg.first_seq,
            chunk_len,
            // allocated once here: staging never grows past one chunk
            staged: Vec::with_capacity(chunk_len),
            last_reached: 0,
            unnotified: 0,
            short_deliveries: 0,
            ready_count: 0,
            last_notified: 0,
            publisher,
            notifier,
            ready_listener,
            service: t.service,
            _wake: t.wake,
            _ready: t.ready,
        })
    }

    fn subscriber<M: Message>(&self, cfg: &SubConfig) -> Result<IpcSub<M>, BusError> {
        cfg.validate(&self.qos, M::TOPIC)?;
        let q = self.qos;
        let t = self.open_topic::<M>()?;
        // the wake listener exists before the subscriber port: no notification is missed
        let listener = if cfg.listen {
            Some(new_listener(&t.wake, &t.name)?)
        } else {
            None
        };
        let subscriber = t
            .service
            .subscriber_builder()
            .buffer_size(q.chunks_for(M::TOPIC, cfg.buffer_size))
            .history_request(cfg.history)
            .create()
            .map_err(|e| BusError::iox(&t.name, "subscriber creation", e))?;
        let attach = |s: &Subscriber<Svc, [M], ()>| {
            s.update_connections()
                .map_err(|e| BusError::iox(&t.name, "update_connections", e))
        };
        attach(&subscriber)?;
        let mut ready_notifier = None;
        if cfg.expected_publishers > 0 {
            wait_for_publishers::<M>(cfg.expected_publishers, cfg.attach_timeout, || {
                t.service.dynamic_config().number_of_publishers()
            })?;
            attach(&subscriber)?;
            let n = new_notifier(&t.ready, &t.ready_name, READY_EVENT)?;
            n.notify()
                .map_err(|e| BusError::iox(&t.ready_name, "ready notify", e))?;
            ready_notifier = Some(n);
        }
        Ok(IpcSub {
            name: t.name,
            subscriber,
            current: None,
            next: 0,
            listener,
            service: t.service,
            _ready_notifier: ready_notifier,
            wake: t.wake,
            _ready: t.ready,
        })
    }
}

/// A notifier of event `id` on the event service `name`.
fn new_notifier(
    event: &ev_factory::PortFactory<Svc>,
    name: &str,
    id: usize,
) -> Result<Notifier<Svc>, BusError> {
    event
        .notifier_builder()
        .default_event_id(EventId::new(id))
        .create()
        .map_err(|e| BusError::iox(name, "notifier creation", e))
}

/// A listener on the event service `name` (a topic's wake-up, a publisher's ready handshake).
fn new_listener(
    event: &ev_factory::PortFactory<Svc>,
    name: &str,
) -> Result<Listener<Svc>, BusError> {
    event
        .listener_builder()
        .create()
        .map_err(|e| BusError::iox(name, "listener creation", e))
}

/// An iceoryx2 publisher with its wake-up notifier and handshake listener.
pub struct IpcPub<M: Message> {
    name: String,
    cfg: PubConfig,
    seq: u64,
    /// Samples per chunk on this topic (1 = each publish sends).
    chunk_len: usize,
    /// Samples published but not yet sent (a batched topic), at most `chunk_len`.
    staged: Vec<M>,
    /// Subscribers the last chunk sent reached.
    last_reached: usize,
    /// Samples sent since the last notification.
    unnotified: usize,
    /// Publishes that reached fewer than expected but every required subscriber.
    short_deliveries: u64,
    ready_count: usize,
    /// Listeners the last notification signalled.
    last_notified: usize,
    publisher: Publisher<Svc, [M], ()>,
    notifier: Notifier<Svc>,
    ready_listener: Listener<Svc>,
    service: ps_factory::PortFactory<Svc, [M], ()>,
    _wake: ev_factory::PortFactory<Svc>,
    _ready: ev_factory::PortFactory<Svc>,
}

port_debug!(IpcPub, "seq": |p| p.seq);

impl<M: Message> IpcPub<M> {
    fn notify_now(&mut self) -> Result<(), BusError> {
        self.unnotified = 0;
        // iceoryx2 0.10 `Notifier::notify` first refreshes its connections from the event
        // service's listener list, then signals every connected listener in the order of
        // their slots in that list (one `sendto(2)` each): a dropped listener is no longer
        // signalled from this notification on
        self.last_notified = self
            .notifier
            .notify()
            .map_err(|e| BusError::iox(&self.name, "notify", e))?;
        Ok(())
    }

    /// Listeners (subscribers that listen) the last notification signalled; 0 before the
    /// first.
    pub fn last_notified(&self) -> usize {
        self.last_notified
    }

    /// Samples published and not yet sent (staged for the next chunk of a batched topic).
    pub fn staged(&self) -> usize {
        self.staged.len()
    }

    /// Send the staged samples as one chunk (nothing when none are staged).
    fn send_staged(&mut self) -> Result<usize, BusError> {
        if self.staged.is_empty() {
            return Ok(self.last_reached);
        }
        // moved out and back so the chunk can borrow it beside `self`; no allocation
        let staged = core::mem::take(&mut self.staged);
        let r = self.send_chunk(&staged);
        self.staged = staged;
        self.staged.clear();
        r
    }

    /// Send `items` (1..=chunk_len samples) as one chunk, notify when a batch is complete,
    /// and check the delivery; errors name the chunk's last sample.
    fn send_chunk(&mut self, items: &[M]) -> Result<usize, BusError> {
        let Some(last) = items.last() else {
            return Ok(self.last_reached);
        };
        let seq = last.header().seq;
        let sample = self
            .publisher
            .loan_slice_uninit(items.len())
            .map_err(|e| BusError::iox(&self.name, "loan", e))?;
        let sent = sample.write_from_slice(items).send();
        self.unnotified += items.len();
        // a full chunk of a batched topic is a whole batch: wake its consumers
        let every = if self.chunk_len > 1 {
            self.cfg.notify_every.min(self.chunk_len)
        } else {
            self.cfg.notify_every
        };
        if every > 0 && self.unnotified >= every {
            self.notify_now()?;
        }
        let reached = match sent {
            Ok(n) => n,
            Err(SendError::UnableToDeliver) => return Err(backpressure::<M>(&self.cfg, seq)),
            Err(e) => return Err(BusError::iox(&self.name, "send", e)),
        };
        self.last_reached = reached;
        check_reached::<M>(&self.cfg, seq, reached, &mut self.short_deliveries)
    }
}

impl<M: Message> Publish<M> for IpcPub<M> {
    fn service_name(&self) -> &str {
        &self.name
    }

    fn publish(&mut self, msg: &mut M) -> Result<usize, BusError> {
        stamp(msg, self.seq);
        self.seq += 1;
        self.publish_raw(msg)
    }

    fn publish_raw(&mut self, msg: &M) -> Result<usize, BusError> {
        if self.chunk_len == 1 {
            return self.send_chunk(core::slice::from_ref(msg));
        }
        // a batched topic: staged until the chunk is full or the next flush
        self.staged.push(*msg);
        if self.staged.len() >= self.chunk_len {
            self.send_staged()
        } else {
            Ok(self.last_reached)
        }
    }

    fn flush(&mut self) -> Result<(), BusError> {
        let sent = self.send_staged();
        if self.unnotified > 0 {
            self.notify_now()?;
        }
        sent.map(|_| ())
    }

    fn wait_for_subscribers(&mut self, n: usize, timeout: Duration) -> Result<usize, BusError> {
        let attached = |p: &mut Self| {
            p.publisher
                .update_connections()
                .map_err(|e| BusError::iox(&p.name, "update_connections", e))?;
            Ok(p.ready_count)
        };
        let wait = |p: &mut Self, left| {
            let count = &mut p.ready_count;
            p.ready_listener
                .timed_wait(
                    |e| {
                        if e.id == EventId::new(READY_EVENT) {
                            *count += e.count as usize;
                        }
                    },
                    left,
                )
                .map(|_| ())
                .map_err(|e| BusError::iox(&p.name, "ready wait", e))
        };
        wait_for_attached::<M, _>(self, n, timeout, attached, wait)
    }

    fn subscriber_count(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }

    fn next_seq(&self) -> u64 {
        self.seq
    }
}

impl<M: Message> Drop for IpcPub<M> {
    fn drop(&mut self) {
        // consumers must see the last partial batch
        if let Err(e) = self.send_staged() {
            tracing::error!(target: "padnav_bus", "{}: last chunk at drop: {e}", self.name);
        }
        if self.unnotified > 0 {
            let _ = self.notifier.notify();
        }
    }
}

/// An iceoryx2 subscriber with its wake-up listener (none when it does not listen).
pub struct IpcSub<M: Message> {
    name: String,
    subscriber: Subscriber<Svc, [M], ()>,
    /// The chunk being handed out, and the index of its next sample.
    current: Option<Sample<Svc, [M], ()>>,
    next: usize,
    listener: Option<Listener<Svc>>,
    service: ps_factory::PortFactory<Svc, [M], ()>,
    _ready_notifier: Option<Notifier<Svc>>,
    wake: ev_factory::PortFactory<Svc>,
    _ready: ev_factory::PortFactory<Svc>,
}

port_debug!(IpcSub, "listening": |s| s.listener.is_some());

impl<M: Message> WakeSource for IpcSub<M> {
    fn wake_handle(&self) -> WakeHandle<'_> {
        let Some(listener) = self.listener.as_ref() else {
            return WakeHandle::Never;
        };
        // SAFETY: the descriptor belongs to `listener`, which lives as long as the returned
        // borrow of `self` (it is dropped only through `&mut self`).
        let fd = unsafe { listener.file_descriptor().native_handle() };
        // SAFETY: as above; the fd stays open while `self` is borrowed.
        WakeHandle::Fd(unsafe { std::os::fd::BorrowedFd::borrow_raw(fd) })
    }

    fn has_data(&self) -> Result<bool, BusError> {
        if self
            .current
            .as_ref()
            .is_some_and(|c| self.next < c.payload().len())
        {
            return Ok(true);
        }
        self.subscriber
            .has_samples()
            .map_err(|e| BusError::iox(&self.name, "has_samples", e))
    }

    fn clear_wake(&self) -> Result<(), BusError> {
        match self.listener.as_ref() {
            Some(l) => l
                .try_wait(|_| {})
                .map(|_| ())
                .map_err(|e| BusError::iox(&self.name, "listener try_wait", e)),
            None => Ok(()),
        }
    }
}

impl<M: Message> Receive<M> for IpcSub<M> {
    fn service_name(&self) -> &str {
        &self.name
    }

    fn receive(&mut self) -> Result<Option<Received<M>>, BusError> {
        loop {
            if let Some(chunk) = self.current.as_ref() {
                if let Some(msg) = chunk.payload().get(self.next) {
                    self.next += 1;
                    return Ok(Some(Received {
                        msg: *msg,
                        t_recv_ns: crate::clock::monotonic_ns(),
                    }));
                }
            }
            // the chunk is handed out: release it before taking the next one
            self.current = None;
            match self.subscriber.receive() {
                Ok(Some(sample)) => {
                    self.current = Some(sample);
                    self.next = 0;
                }
                Ok(None) => return Ok(None),
                Err(e) => return Err(BusError::iox(&self.name, "receive", e)),
            }
        }
    }

    fn wait(&mut self, timeout: Duration) -> Result<bool, BusError> {
        // stale notifications first (see `wait_any`), then data, then sleep
        self.clear_wake()?;
        let timeout = capped(timeout);
        let start = Instant::now();
        loop {
            if self.has_data()? {
                return Ok(true);
            }
            let left = timeout.saturating_sub(start.elapsed());
            if left.is_zero() {
                return Ok(false);
            }
            let Some(listener) = self.listener.as_ref() else {
                // not listening: nothing can wake it (see `SubConfig::listen`)
                std::thread::sleep(left);
                return Ok(false);
            };
            // 0 notifications is not a timeout: the listener also wakes on a wake-up datagram
            // whose event bit an earlier `clear_wake` already consumed (measured), so sleep on
            // for the rest of the timeout
            let n = match listener.timed_wait(|_| {}, left) {
                Ok(n) => n,
                // a signal (SIGTERM/SIGINT: a stop) interrupted the wait: return to the
                // caller's loop, which checks whether it was told to stop
                Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => {
                    return self.has_data()
                }
                Err(e) => return Err(BusError::iox(&self.name, "listener wait", e)),
            };
            if n > 0 {
                return Ok(true);
            }
        }
    }

    fn publisher_count(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }

    fn stop_listening(&mut self) {
        // dropping the listener deregisters it from the event service; each notifier drops
        // its connection when it next refreshes (at its next notify)
        self.listener = None;
    }

    fn start_listening(&mut self) -> Result<(), BusError> {
        if self.listener.is_none() {
            self.listener = Some(new_listener(&self.wake, &self.name)?);
        }
        Ok(())
    }

    fn is_listening(&self) -> bool {
        self.listener.is_some()
    }
}
