//! The in-process transport: threads of one process, crossbeam channels.
//!
//! Same contract as [`crate::ipc`]: one bounded channel per subscriber (blocking send =
//! back-pressure, with the same deadline), a one-slot doorbell channel per subscriber for
//! wake-ups (notified every `notify_every` samples and on flush, exactly like the iceoryx2
//! event), header stamping on publish, `t_recv_ns` on receive, the same errors. A
//! subscriber is attached the moment it is registered, so the handshake reduces to counting
//! registered subscribers. Each [`LocalBus::new`] is its own universe: clones share it, two
//! buses never see each other even with the same run id.

use core::any::Any;
use core::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use core::time::Duration;
use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex, RwLock};

use crossbeam::channel::{
    bounded, Receiver, RecvTimeoutError, SendTimeoutError, Sender, TrySendError,
};

use crate::{
    backpressure, capped, check_reached, limits, stamp, wait_for_attached, wait_for_publishers,
    Bus, BusError, Delivery, Message, PubConfig, Publish, Receive, Received, RunId, ServiceQos,
    SubConfig, Topic, WakeHandle, WakeSource,
};

/// An in-process bus; clone it into every thread of the run.
#[derive(Clone)]
pub struct LocalBus {
    inner: Arc<Inner>,
}

struct Inner {
    run: RunId,
    qos: ServiceQos,
    hubs: Mutex<HashMap<Topic, Arc<dyn Any + Send + Sync>>>,
}

impl core::fmt::Debug for LocalBus {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("LocalBus")
            .field("run", &self.inner.run)
            .finish()
    }
}

impl LocalBus {
    /// A new in-process bus for `run` with padnav's limits.
    pub fn new(run: RunId) -> Self {
        Self::with_qos(run, ServiceQos::PADNAV)
    }

    /// As [`LocalBus::new`] with other limits.
    pub fn with_qos(run: RunId, qos: ServiceQos) -> Self {
        LocalBus {
            inner: Arc::new(Inner {
                run,
                qos,
                hubs: Mutex::new(HashMap::new()),
            }),
        }
    }

    fn hub<M: Message>(&self) -> Result<Arc<Hub<M>>, BusError> {
        let mut hubs = self
            .inner
            .hubs
            .lock()
            .map_err(|_| BusError::Config("in-process bus registry poisoned".into()))?;
        let any = hubs
            .entry(M::TOPIC)
            .or_insert_with(|| Arc::new(Hub::<M>::new(self.inner.qos.history_for(M::TOPIC))))
            .clone();
        any.downcast::<Hub<M>>()
            .map_err(|_| BusError::TopicTypeClash { topic: M::TOPIC })
    }
}

/// One topic's registry of subscribers.
struct Hub<M> {
    subs: RwLock<Vec<Entry<M>>>,
    /// Bumped on every subscriber change; publishers refresh their cached list on a change.
    generation: AtomicU64,
    publishers: AtomicUsize,
    next_id: AtomicU64,
    history_size: usize,
    history: Mutex<VecDeque<M>>,
}

struct Entry<M> {
    id: u64,
    data: Sender<M>,
    /// The doorbell, if the subscriber listens.
    bell: Option<Sender<()>>,
}

impl<M> Clone for Entry<M> {
    fn clone(&self) -> Self {
        Entry {
            id: self.id,
            data: self.data.clone(),
            bell: self.bell.clone(),
        }
    }
}

impl<M: Message> Hub<M> {
    fn new(history_size: usize) -> Self {
        Hub {
            subs: RwLock::new(Vec::new()),
            generation: AtomicU64::new(0),
            publishers: AtomicUsize::new(0),
            next_id: AtomicU64::new(0),
            history_size,
            // allocated once: a full history then rotates in place
            history: Mutex::new(VecDeque::with_capacity(history_size)),
        }
    }

    fn subscriber_count(&self) -> usize {
        self.subs.read().map(|s| s.len()).unwrap_or(0)
    }

    fn remove(&self, id: u64) {
        if let Ok(mut subs) = self.subs.write() {
            subs.retain(|e| e.id != id);
        }
        self.generation.fetch_add(1, Ordering::Release);
    }

    /// Replace subscriber `id`'s doorbell (publishers pick it up at their next publish or
    /// flush, as they do a new subscriber).
    fn set_bell(&self, id: u64, bell: Option<Sender<()>>) -> Result<(), BusError> {
        let mut subs = self
            .subs
            .write()
            .map_err(|_| BusError::Config("in-process topic registry poisoned".into()))?;
        if let Some(e) = subs.iter_mut().find(|e| e.id == id) {
            e.bell = bell;
        }
        drop(subs);
        self.generation.fetch_add(1, Ordering::Release);
        Ok(())
    }
}

impl Bus for LocalBus {
    type Pub<M: Message> = LocalPub<M>;
    type Sub<M: Message> = LocalSub<M>;

    fn run_id(&self) -> &RunId {
        &self.inner.run
    }

    fn publisher<M: Message>(&self, cfg: &PubConfig) -> Result<LocalPub<M>, BusError> {
        cfg.validate(&self.inner.qos)?;
        let hub = self.hub::<M>()?;
        if hub.publishers.load(Ordering::Acquire) >= self.inner.qos.max_publishers {
            return Err(BusError::Config(format!(
                "{}: more than {} publishers",
                M::TOPIC.name(),
                self.inner.qos.max_publishers
            )));
        }
        hub.publishers.fetch_add(1, Ordering::AcqRel);
        Ok(LocalPub {
            name: self.inner.run.service_name(M::TOPIC),
            cfg: *cfg,
            seq: cfg.first_seq,
            unnotified: 0,
            short_deliveries: 0,
            last_notified: 0,
            cache: Vec::new(),
            cache_generation: u64::MAX,
            hub,
        })
    }

    fn subscriber<M: Message>(&self, cfg: &SubConfig) -> Result<LocalSub<M>, BusError> {
        cfg.validate(&self.inner.qos, M::TOPIC)?;
        let hub = self.hub::<M>()?;
        wait_for_publishers::<M>(cfg.expected_publishers, cfg.attach_timeout, || {
            hub.publishers.load(Ordering::Acquire)
        })?;
        let (data_tx, data_rx) = bounded(cfg.buffer_size);
        let (bell_tx, bell_rx) = if cfg.listen {
            let (tx, rx) = bounded(1);
            (Some(tx), Some(rx))
        } else {
            (None, None)
        };
        let id = hub.next_id.fetch_add(1, Ordering::Relaxed);
        {
            let mut subs = hub
                .subs
                .write()
                .map_err(|_| BusError::Config("in-process topic registry poisoned".into()))?;
            if subs.len() >= self.inner.qos.max_subscribers {
                return Err(BusError::Config(format!(
                    "{}: more than {} subscribers",
                    M::TOPIC.name(),
                    self.inner.qos.max_subscribers
                )));
            }
            if cfg.history > 0 {
                if let Ok(h) = hub.history.lock() {
                    let skip = h.len().saturating_sub(cfg.history);
                    for m in h.iter().skip(skip) {
                        let _ = data_tx.try_send(*m);
                    }
                }
            }
            subs.push(Entry {
                id,
                data: data_tx,
                bell: bell_tx,
            });
        }
        hub.generation.fetch_add(1, Ordering::Release);
        Ok(LocalSub {
            name: self.inner.run.service_name(M::TOPIC),
            id,
            data: data_rx,
            bell: bell_rx,
            hub,
        })
    }
}

/// An in-process publisher.
pub struct LocalPub<M: Message> {
    name: String,
    cfg: PubConfig,
    seq: u64,
    unnotified: usize,
    /// Publishes that reached fewer than expected but every required subscriber.
    short_deliveries: u64,
    /// Doorbells the last notification rang (or found already ringing).
    last_notified: usize,
    cache: Vec<Entry<M>>,
    cache_generation: u64,
    hub: Arc<Hub<M>>,
}

port_debug!(LocalPub, "seq": |p| p.seq);

impl<M: Message> LocalPub<M> {
    fn refresh(&mut self) {
        let g = self.hub.generation.load(Ordering::Acquire);
        if g != self.cache_generation {
            if let Ok(subs) = self.hub.subs.read() {
                self.cache.clone_from(&subs);
            }
            self.cache_generation = g;
        }
    }

    fn notify_now(&mut self) {
        self.unnotified = 0;
        let mut n = 0;
        for bell in self.cache.iter().filter_map(|e| e.bell.as_ref()) {
            // a full doorbell already holds a pending wake-up
            if !matches!(bell.try_send(()), Err(TrySendError::Disconnected(_))) {
                n += 1;
            }
        }
        self.last_notified = n;
    }

    /// Listening subscribers the last notification signalled (as [`crate::ipc::IpcPub`]'s);
    /// 0 before the first.
    pub fn last_notified(&self) -> usize {
        self.last_notified
    }
}

impl<M: Message> Publish<M> for LocalPub<M> {
    fn service_name(&self) -> &str {
        &self.name
    }

    fn publish(&mut self, msg: &mut M) -> Result<usize, BusError> {
        stamp(msg, self.seq);
        self.seq += 1;
        self.publish_raw(msg)
    }

    fn publish_raw(&mut self, msg: &M) -> Result<usize, BusError> {
        let seq = msg.header().seq;
        self.refresh();
        let mut reached = 0;
        let mut stuck = false;
        let mut gone = Vec::new();
        for e in &self.cache {
            let r = match self.cfg.delivery {
                Delivery::Lossless { deadline } => match e.data.try_send(*msg) {
                    Ok(()) => Ok(()),
                    // no extra wake-up before blocking: like iceoryx2, the consumer is woken
                    // only by notify_every/flush, so a missing flush fails here as there
                    Err(TrySendError::Full(m)) => match e.data.send_timeout(m, deadline) {
                        Ok(()) => Ok(()),
                        Err(SendTimeoutError::Timeout(_)) => Err(true),
                        Err(SendTimeoutError::Disconnected(_)) => Err(false),
                    },
                    Err(TrySendError::Disconnected(_)) => Err(false),
                },
                Delivery::DropWhenFull => match e.data.try_send(*msg) {
                    Ok(()) => Ok(()),
                    Err(TrySendError::Full(_)) => continue,
                    Err(TrySendError::Disconnected(_)) => Err(false),
                },
            };
            match r {
                Ok(()) => reached += 1,
                Err(true) => stuck = true,
                Err(false) => gone.push(e.id),
            }
        }
        for id in gone {
            self.hub.remove(id);
        }
        if self.hub.history_size > 0 {
            if let Ok(mut h) = self.hub.history.lock() {
                if h.len() == self.hub.history_size {
                    h.pop_front();
                }
                h.push_back(*msg);
            }
        }
        self.unnotified += 1;
        if self.cfg.notify_every > 0 && self.unnotified >= self.cfg.notify_every {
            self.notify_now();
        }
        if stuck {
            return Err(backpressure::<M>(&self.cfg, seq));
        }
        check_reached::<M>(&self.cfg, seq, reached, &mut self.short_deliveries)
    }

    fn flush(&mut self) -> Result<(), BusError> {
        if self.unnotified > 0 {
            self.refresh();
            self.notify_now();
        }
        Ok(())
    }

    fn wait_for_subscribers(&mut self, n: usize, timeout: Duration) -> Result<usize, BusError> {
        wait_for_attached::<M, _>(
            self,
            n,
            timeout,
            |p| Ok(p.hub.subscriber_count()),
            |_, _| {
                std::thread::sleep(limits::HANDSHAKE_POLL);
                Ok(())
            },
        )
    }

    fn subscriber_count(&self) -> usize {
        self.hub.subscriber_count()
    }

    fn next_seq(&self) -> u64 {
        self.seq
    }
}

impl<M: Message> Drop for LocalPub<M> {
    fn drop(&mut self) {
        let _ = self.flush();
        self.hub.publishers.fetch_sub(1, Ordering::AcqRel);
    }
}

/// An in-process subscriber.
pub struct LocalSub<M: Message> {
    name: String,
    id: u64,
    data: Receiver<M>,
    /// The doorbell, if listening.
    bell: Option<Receiver<()>>,
    hub: Arc<Hub<M>>,
}

port_debug!(LocalSub, "listening": |s| s.bell.is_some());

impl<M: Message> WakeSource for LocalSub<M> {
    fn wake_handle(&self) -> WakeHandle<'_> {
        match self.bell.as_ref() {
            Some(b) => WakeHandle::Bell(b),
            None => WakeHandle::Never,
        }
    }

    fn has_data(&self) -> Result<bool, BusError> {
        Ok(!self.data.is_empty())
    }

    fn clear_wake(&self) -> Result<(), BusError> {
        if let Some(b) = self.bell.as_ref() {
            while b.try_recv().is_ok() {}
        }
        Ok(())
    }
}

impl<M: Message> Receive<M> for LocalSub<M> {
    fn service_name(&self) -> &str {
        &self.name
    }

    fn receive(&mut self) -> Result<Option<Received<M>>, BusError> {
        Ok(self.data.try_recv().ok().map(|msg| Received {
            msg,
            t_recv_ns: crate::clock::monotonic_ns(),
        }))
    }

    fn wait(&mut self, timeout: Duration) -> Result<bool, BusError> {
        // stale notifications first (see `wait_any`), then data, then sleep
        self.clear_wake()?;
        if !self.data.is_empty() {
            return Ok(true);
        }
        let Some(bell) = self.bell.as_ref() else {
            // not listening: nothing can wake it (see `SubConfig::listen`)
            std::thread::sleep(capped(timeout));
            return Ok(false);
        };
        match bell.recv_timeout(capped(timeout)) {
            Ok(()) => Ok(true),
            Err(RecvTimeoutError::Timeout) => Ok(false),
            // the hub holds the sender as long as this subscriber is registered
            Err(RecvTimeoutError::Disconnected) => Ok(false),
        }
    }

    fn publisher_count(&self) -> usize {
        self.hub.publishers.load(Ordering::Acquire)
    }

    fn stop_listening(&mut self) {
        if self.bell.take().is_some() {
            // the dropped receiver already disconnects the doorbell; deregistering it also
            // spares publishers the try_send, as iceoryx2 drops the connection
            let _ = self.hub.set_bell(self.id, None);
        }
    }

    fn start_listening(&mut self) -> Result<(), BusError> {
        if self.bell.is_none() {
            let (tx, rx) = bounded(1);
            self.hub.set_bell(self.id, Some(tx))?;
            self.bell = Some(rx);
        }
        Ok(())
    }

    fn is_listening(&self) -> bool {
        self.bell.is_some()
    }
}

impl<M: Message> Drop for LocalSub<M> {
    fn drop(&mut self) {
        self.hub.remove(self.id);
    }
}
