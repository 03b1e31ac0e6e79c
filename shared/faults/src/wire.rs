//! The bus shells' wrappers: a [`BusInjector`] on the wire side of a port.
//!
//! - [`FaultyPublisher`] wraps a publisher: it stamps `seq` and `t_pub_ns` and seals the CRC
//!   exactly as the bus's own `publish` does, runs the injector on the sealed message, and
//!   sends each emitted message unchanged with [`Publish::publish_raw`]. So a dropped message
//!   leaves a seq gap, a duplicate carries the same seq, a reordered one arrives late, a
//!   corrupted one fails its CRC, a NaN'd or spiked one passes it.
//! - [`FaultyReceiver`] wraps one subscriber: the faults only that subscriber sees
//!   (`topic>subscriber` targets), applied to what it receives.
//!
//! Both pass straight through when their injector is empty.

use core::time::Duration;
use std::collections::VecDeque;

use padnav_bus::{clock, BusError, Message, Publish, Receive, Received, WakeHandle, WakeSource};

use crate::bus::{mission_time_s, BusInjector};

/// Largest pending buffer a [`FaultyReceiver`] reserves at construction; an injector that
/// can emit more per input (long delays behind duplicates) grows it when that happens.
const MAX_PENDING_RESERVE: usize = 4096;

/// A publisher with bus faults at its wire side.
pub struct FaultyPublisher<P: Publish<M>, M: Message> {
    inner: P,
    injector: BusInjector<M>,
    /// The seq the next publish stamps (the inner port's counter is not used once wrapped).
    seq: u64,
    /// Set by [`FaultyPublisher::skip_seq`]: from then on this port stamps the seqs itself
    /// even without faults (the inner port's counter no longer matches).
    stamps_itself: bool,
}

impl<P: Publish<M> + core::fmt::Debug, M: Message> core::fmt::Debug for FaultyPublisher<P, M> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("FaultyPublisher")
            .field("inner", &self.inner)
            .field("injector", &self.injector)
            .field("seq", &self.seq)
            .finish()
    }
}

impl<P: Publish<M>, M: Message> FaultyPublisher<P, M> {
    /// Wrap `inner`; seqs continue from its `next_seq`.
    pub fn new(inner: P, injector: BusInjector<M>) -> Self {
        let seq = inner.next_seq();
        FaultyPublisher {
            inner,
            injector,
            seq,
            stamps_itself: false,
        }
    }

    /// The injector (counters, reports).
    pub fn injector(&self) -> &BusInjector<M> {
        &self.injector
    }

    /// The injector, mutable (enable/disable/add faults on a command).
    pub fn injector_mut(&mut self) -> &mut BusInjector<M> {
        &mut self.injector
    }

    /// The wrapped port and the injector.
    pub fn into_parts(self) -> (P, BusInjector<M>) {
        (self.inner, self.injector)
    }

    /// Stamp and seal `msg` as the bus would (the caller's copy is updated, clean), run the
    /// faults at mission time `t_s`, and send what they emit. Returns the subscribers the
    /// last sent message reached, 0 when the faults sent nothing (a drop, a held message).
    /// Every emitted message is attempted; the first error is returned.
    pub fn publish_at(&mut self, msg: &mut M, t_s: f64) -> Result<usize, BusError> {
        if self.injector.is_empty() {
            return self.publish_plain(msg);
        }
        self.stamp(msg);
        let inner = &mut self.inner;
        let mut sent = Sent::default();
        self.injector
            .apply(msg, t_s, &mut |m| sent.note(inner.publish_raw(m)));
        sent.result()
    }

    /// Stamp and seal `msg` as [`Publish::publish`] would and send it past the faults, the
    /// seq stream continuous: for a message no receiver is obliged to read (a service's
    /// closing heartbeats, sent while its receivers stop one by one), where a fault would be
    /// counted as injected and could be seen by no one.
    pub fn publish_clean(&mut self, msg: &mut M) -> Result<usize, BusError> {
        if self.injector.is_empty() {
            return self.publish_plain(msg);
        }
        self.stamp(msg);
        self.inner.publish_raw(msg)
    }

    /// Leave `n` seqs out, as `n` dropped messages would: the source itself lost those
    /// samples (a recording's gap), and the receivers see the hole and count them missing.
    pub fn skip_seq(&mut self, n: u64) {
        self.seq += n;
        self.stamps_itself = true;
    }

    /// No faults at all: the wrapped port stamps and sends, and its seq is followed (after
    /// a [`skip_seq`](Self::skip_seq) this port stamps the seqs itself).
    fn publish_plain(&mut self, msg: &mut M) -> Result<usize, BusError> {
        if self.stamps_itself {
            self.stamp(msg);
            return self.inner.publish_raw(msg);
        }
        let r = self.inner.publish(msg);
        self.seq = self.inner.next_seq();
        r
    }

    /// Stamp `msg` with this port's next seq and the publish time, and seal it, as the bus
    /// would.
    fn stamp(&mut self, msg: &mut M) {
        let h = msg.header_mut();
        h.seq = self.seq;
        h.t_pub_ns = clock::monotonic_ns();
        msg.seal();
        self.seq += 1;
    }

    /// Send what a `delay` in ms has due by mission time `t_s` (for a quiet topic).
    pub fn poll(&mut self, t_s: f64) -> Result<usize, BusError> {
        let inner = &mut self.inner;
        let mut sent = Sent::default();
        self.injector
            .poll(t_s, &mut |m| sent.note(inner.publish_raw(m)));
        sent.result()
    }

    /// Send every held message (delay, reorder), in order: call at the end of the stream,
    /// before the last [`Publish::flush`]. Returns how many were sent.
    pub fn release_held(&mut self) -> Result<usize, BusError> {
        let inner = &mut self.inner;
        let mut sent = Sent::default();
        self.injector
            .flush(&mut |m| sent.note(inner.publish_raw(m)));
        sent.first_error.map_or(Ok(sent.count), Err)
    }
}

/// What a batch of raw sends did.
#[derive(Default)]
struct Sent {
    count: usize,
    last_reached: usize,
    first_error: Option<BusError>,
}

impl Sent {
    fn note(&mut self, r: Result<usize, BusError>) {
        self.count += 1;
        match r {
            Ok(n) => self.last_reached = n,
            Err(e) => {
                if self.first_error.is_none() {
                    self.first_error = Some(e);
                }
            }
        }
    }

    fn result(self) -> Result<usize, BusError> {
        self.first_error.map_or(Ok(self.last_reached), Err)
    }
}

impl<P: Publish<M>, M: Message> Publish<M> for FaultyPublisher<P, M> {
    fn service_name(&self) -> &str {
        self.inner.service_name()
    }

    /// [`FaultyPublisher::publish_at`] at the message's own mission time
    /// (`header.t_sample_ns`).
    fn publish(&mut self, msg: &mut M) -> Result<usize, BusError> {
        let t_s = mission_time_s(msg);
        self.publish_at(msg, t_s)
    }

    /// Bypasses the faults.
    fn publish_raw(&mut self, msg: &M) -> Result<usize, BusError> {
        self.inner.publish_raw(msg)
    }

    fn flush(&mut self) -> Result<(), BusError> {
        self.inner.flush()
    }

    fn wait_for_subscribers(&mut self, n: usize, timeout: Duration) -> Result<usize, BusError> {
        self.inner.wait_for_subscribers(n, timeout)
    }

    fn subscriber_count(&self) -> usize {
        self.inner.subscriber_count()
    }

    fn next_seq(&self) -> u64 {
        self.seq
    }
}

/// A subscriber with the bus faults only it sees.
pub struct FaultyReceiver<R: Receive<M>, M: Message> {
    inner: R,
    injector: BusInjector<M>,
    /// What the faults emitted and the caller has not taken yet.
    pending: VecDeque<Received<M>>,
}

impl<R: Receive<M> + core::fmt::Debug, M: Message> core::fmt::Debug for FaultyReceiver<R, M> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("FaultyReceiver")
            .field("inner", &self.inner)
            .field("injector", &self.injector)
            .field("pending", &self.pending.len())
            .finish()
    }
}

impl<R: Receive<M>, M: Message> FaultyReceiver<R, M> {
    /// Wrap `inner` (its buffer of emitted messages is sized once, here).
    pub fn new(inner: R, injector: BusInjector<M>) -> Self {
        let cap = if injector.is_empty() {
            0
        } else {
            injector.max_out_per_input().min(MAX_PENDING_RESERVE)
        };
        FaultyReceiver {
            inner,
            injector,
            pending: VecDeque::with_capacity(cap),
        }
    }

    /// The injector (counters, reports).
    pub fn injector(&self) -> &BusInjector<M> {
        &self.injector
    }

    /// The injector, mutable.
    pub fn injector_mut(&mut self) -> &mut BusInjector<M> {
        &mut self.injector
    }

    /// The wrapped port and the injector.
    pub fn into_parts(self) -> (R, BusInjector<M>) {
        (self.inner, self.injector)
    }

    /// Make every held message (delay, reorder) receivable, in order, stamped with the
    /// receive time now: at the end of the stream.
    pub fn release_held(&mut self) {
        let t_recv_ns = clock::monotonic_ns();
        let pending = &mut self.pending;
        self.injector
            .flush(&mut |m| pending.push_back(Received { msg: *m, t_recv_ns }));
    }
}

impl<R: Receive<M>, M: Message> WakeSource for FaultyReceiver<R, M> {
    fn wake_handle(&self) -> WakeHandle<'_> {
        self.inner.wake_handle()
    }

    fn has_data(&self) -> Result<bool, BusError> {
        Ok(!self.pending.is_empty() || self.inner.has_data()?)
    }

    fn clear_wake(&self) -> Result<(), BusError> {
        self.inner.clear_wake()
    }
}

impl<R: Receive<M>, M: Message> Receive<M> for FaultyReceiver<R, M> {
    fn service_name(&self) -> &str {
        self.inner.service_name()
    }

    /// The next message the faults let through; messages they emit while releasing held
    /// ones carry the receive time of the message that released them.
    fn receive(&mut self) -> Result<Option<Received<M>>, BusError> {
        loop {
            if let Some(r) = self.pending.pop_front() {
                return Ok(Some(r));
            }
            let Some(r) = self.inner.receive()? else {
                return Ok(None);
            };
            if self.injector.is_empty() {
                return Ok(Some(r));
            }
            let t_recv_ns = r.t_recv_ns;
            let pending = &mut self.pending;
            self.injector
                .apply(&r.msg, mission_time_s(&r.msg), &mut |m| {
                    pending.push_back(Received { msg: *m, t_recv_ns })
                });
        }
    }

    fn wait(&mut self, timeout: Duration) -> Result<bool, BusError> {
        if !self.pending.is_empty() {
            return Ok(true);
        }
        self.inner.wait(timeout)
    }

    fn publisher_count(&self) -> usize {
        self.inner.publisher_count()
    }

    fn stop_listening(&mut self) {
        self.inner.stop_listening()
    }

    fn start_listening(&mut self) -> Result<(), BusError> {
        self.inner.start_listening()
    }

    fn is_listening(&self) -> bool {
        self.inner.is_listening()
    }
}
