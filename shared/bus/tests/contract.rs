//! The transport contract, the same scenario run on both transports (single thread each):
//! iceoryx2 (`IpcBus`, its own node) and crossbeam (`LocalBus`).

mod common;

use std::time::Duration;

use common::*;
use padnav_bus::ipc::{IpcBus, IpcPub};
use padnav_bus::local::{LocalBus, LocalPub};
use padnav_bus::{
    wait_any, Bus, BusError, Delivery, Message, PubConfig, Publish, Receive, RunId, ServiceQos,
    SubConfig, Topic, WakeSource,
};
use padnav_messages::{ImuSample, NavState};

fn ipc(tag: &str) -> IpcBus {
    IpcBus::new(RunId::unique(tag), "contract").unwrap()
}
fn ipc_qos(tag: &str, qos: ServiceQos) -> IpcBus {
    IpcBus::with_qos(RunId::unique(tag), "contract", qos).unwrap()
}
fn local(tag: &str) -> LocalBus {
    LocalBus::new(RunId::unique(tag))
}

/// The tests `$on_ipc` and `$on_local`: the scenario `$scenario` run on each transport, on
/// a run of its own named by `$tag`.
macro_rules! both_transports {
    ($scenario:ident, $tag:literal, $on_ipc:ident, $on_local:ident) => {
        #[test]
        fn $on_ipc() {
            $scenario(ipc($tag));
        }
        #[test]
        fn $on_local() {
            $scenario(local($tag));
        }
    };
}

/// Publish `n` samples from `first`, draining `sub` after every batch of 200 (one thread:
/// the subscriber must read for a lossless publisher to make progress).
fn pump<B: Bus>(
    p: &mut B::Pub<ImuSample>,
    sub: &mut B::Sub<ImuSample>,
    n: u64,
    marker: i64,
) -> Result<(), String> {
    let mut next_rx = 0;
    for i in 0..n {
        let reached = p
            .publish(&mut imu_sample(i, marker))
            .map_err(|e| e.to_string())?;
        if reached != 1 {
            return Err(format!("seq {i} reached {reached}"));
        }
        if i % 200 == 199 || i + 1 == n {
            p.flush().map_err(|e| e.to_string())?;
            while let Some(r) = sub.receive().map_err(|e| e.to_string())? {
                check_sample(&r, next_rx, marker)?;
                next_rx += 1;
            }
        }
    }
    if next_rx != n {
        return Err(format!("received {next_rx} of {n}"));
    }
    Ok(())
}

fn roundtrip_stamps_and_counts<B: Bus>(bus: B) {
    let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    let mut s = bus.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
    assert_eq!(
        p.wait_for_subscribers(1, Duration::from_secs(5)).unwrap(),
        1
    );
    assert_eq!(p.subscriber_count(), 1);
    assert_eq!(s.publisher_count(), 1);
    assert_eq!(
        p.service_name(),
        format!("padnav/{}/imu/samples", bus.run_id().as_str())
    );
    pump::<B>(&mut p, &mut s, 1000, 7).unwrap();
    assert_eq!(p.next_seq(), 1000);
}

/// `first_seq` continues a stream (restart): the first sample carries it.
fn first_seq_continues_a_stream<B: Bus>(bus: B) {
    let cfg = PubConfig {
        first_seq: 41,
        ..PubConfig::fast(1)
    };
    let mut p = bus.publisher::<ImuSample>(&cfg).unwrap();
    let mut s = bus.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
    p.publish(&mut imu_sample(0, 0)).unwrap();
    let r = s.receive().unwrap().unwrap();
    assert_eq!(r.msg.header.seq, 41);
    assert!(r.msg.crc_ok());
}

/// No subscriber where one is expected: the publish is `Undelivered`, by name.
fn missing_subscriber_is_undelivered<B: Bus>(bus: B) {
    let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    let e = p.publish(&mut imu_sample(0, 0)).unwrap_err();
    assert_eq!(
        e,
        BusError::Undelivered {
            topic: Topic::ImuSamples,
            seq: 0,
            reached: 0,
            expected: 1
        }
    );
    // the check is off with expected_subscribers = 0
    let mut q = bus.publisher::<NavState>(&PubConfig::fast(0)).unwrap();
    assert_eq!(q.publish(&mut NavState::default()).unwrap(), 0);
}

/// A subscriber that never reads: the lossless publisher fills its buffer, then waits the
/// deadline and fails with `Backpressure` (alive subscriber: nothing cleans it).
fn stuck_subscriber_is_backpressure<B: Bus>(bus: B) {
    let deadline = Duration::from_millis(50);
    let cfg = PubConfig {
        delivery: Delivery::Lossless { deadline },
        ..PubConfig::fast(1)
    };
    let mut p = bus.publisher::<ImuSample>(&cfg).unwrap();
    let mut sc = SubConfig::new(1);
    sc.buffer_size = padnav_bus::limits::MAX_NOTIFY_EVERY;
    let _s = bus.subscriber::<ImuSample>(&sc).unwrap();
    for i in 0..sc.buffer_size as u64 {
        assert_eq!(p.publish(&mut imu_sample(i, 0)).unwrap(), 1);
    }
    assert_backpressure(&mut p, sc.buffer_size as u64, deadline);
}

/// Publishing sample `seq` fails with `Backpressure` naming it and the deadline.
fn assert_backpressure(p: &mut impl Publish<ImuSample>, seq: u64, deadline: Duration) {
    assert_eq!(
        p.publish(&mut imu_sample(seq, 0)).unwrap_err(),
        BusError::Backpressure {
            topic: Topic::ImuSamples,
            seq,
            deadline
        }
    );
}

/// `DropWhenFull` never blocks: past a full buffer the count drops to 0, nothing fails
/// (expected_subscribers 0), and the subscriber gets exactly its buffer's worth.
fn drop_when_full_never_blocks<B: Bus>(bus: B) {
    let cfg = PubConfig {
        delivery: Delivery::DropWhenFull,
        ..PubConfig::fast(0)
    };
    let mut p = bus.publisher::<ImuSample>(&cfg).unwrap();
    let mut sc = SubConfig::new(1);
    sc.buffer_size = padnav_bus::limits::MAX_NOTIFY_EVERY;
    let mut s = bus.subscriber::<ImuSample>(&sc).unwrap();
    let n = sc.buffer_size as u64;
    for i in 0..n {
        assert_eq!(p.publish(&mut imu_sample(i, 0)).unwrap(), 1);
    }
    assert_eq!(p.publish(&mut imu_sample(n, 0)).unwrap(), 0);
    for i in 0..n {
        check_sample(&s.receive().unwrap().unwrap(), i, 0).unwrap();
    }
    assert!(s.receive().unwrap().is_none());
}

/// Wake-ups: `wait_any` times out with nothing pending, wakes on a flushed sample of either
/// topic, consumes the notification (the next wait times out again after draining).
fn wait_any_wakes_on_either_topic<B: Bus>(bus: B) {
    let mut p_imu = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    let mut p_nav = bus.publisher::<NavState>(&PubConfig::fast(1)).unwrap();
    let mut s_imu = bus.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
    let mut s_nav = bus.subscriber::<NavState>(&SubConfig::new(1)).unwrap();
    let short = Duration::from_millis(10);
    assert!(!wait_any(&[&s_imu, &s_nav], short).unwrap());

    p_nav.publish(&mut NavState::default()).unwrap();
    p_nav.flush().unwrap();
    assert!(wait_any(&[&s_imu, &s_nav], Duration::from_secs(5)).unwrap());
    assert_eq!(s_nav.receive().unwrap().unwrap().msg.header.seq, 0);
    assert!(s_imu.receive().unwrap().is_none());
    assert!(!wait_any(&[&s_imu, &s_nav], short).unwrap());

    // a sample that is there is a wake-up even before its notification (batch not full)
    p_imu.publish(&mut imu_sample(0, 0)).unwrap();
    assert!(s_imu.wait(Duration::from_secs(5)).unwrap());
    check_sample(&s_imu.receive().unwrap().unwrap(), 0, 0).unwrap();
    // its late notification announces nothing new: no spurious wake-up
    p_imu.flush().unwrap();
    assert!(!s_imu.wait(short).unwrap());
}

/// Batched notification: with `notify_every` = 100 a sleeping consumer is woken by the
/// 100th sample, not before (the 99 before only sit in its buffer); a partial batch by
/// `flush`.
fn notify_every_batches_wake_ups<B: Bus>(bus: B) {
    let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    let s = bus.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
    let short = Duration::from_millis(10);
    for i in 0..99 {
        p.publish(&mut imu_sample(i, 0)).unwrap();
    }
    // the doorbell/listener itself, not has_data: nothing notified yet
    s.clear_wake().unwrap();
    assert!(!wait_on_bell(&s, short));
    p.publish(&mut imu_sample(99, 0)).unwrap();
    assert!(wait_on_bell(&s, Duration::from_secs(5)));
    // a partial batch is announced by flush only
    s.clear_wake().unwrap();
    p.publish(&mut imu_sample(100, 0)).unwrap();
    assert!(!wait_on_bell(&s, short));
    p.flush().unwrap();
    assert!(wait_on_bell(&s, Duration::from_secs(5)));
}

/// Sleep on a source's wake primitive only (ignoring data already there).
fn wait_on_bell(s: &dyn padnav_bus::WakeSource, t: Duration) -> bool {
    use std::os::fd::AsRawFd;
    match s.wake_handle() {
        padnav_bus::WakeHandle::Bell(rx) => rx.recv_timeout(t).is_ok(),
        padnav_bus::WakeHandle::Fd(fd) => {
            let mut pfd = libc::pollfd {
                fd: fd.as_raw_fd(),
                events: libc::POLLIN,
                revents: 0,
            };
            // SAFETY: one valid pollfd; the fd is borrowed from a live listener.
            unsafe { libc::poll(&mut pfd, 1, t.as_millis() as i32) > 0 }
        }
        padnav_bus::WakeHandle::Never => false,
    }
}

/// History: a subscriber joining late with a history request gets the last samples, once
/// the publisher updates its connections (iceoryx2: on its next send/update_connections).
fn late_subscriber_gets_history<B: Bus>(bus: B) {
    let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(0)).unwrap();
    for i in 0..10 {
        p.publish(&mut imu_sample(i, 0)).unwrap();
    }
    let mut sc = SubConfig::new(1);
    sc.history = 4;
    let mut s = bus.subscriber::<ImuSample>(&sc).unwrap();
    p.wait_for_subscribers(1, Duration::from_secs(5)).unwrap();
    for i in 6..10 {
        check_sample(&s.receive().unwrap().unwrap(), i, 0).unwrap();
    }
    assert!(s.receive().unwrap().is_none());
}

const QOS_WITH_HISTORY: ServiceQos = ServiceQos {
    history_size: 4,
    ..ServiceQos::PADNAV
};

#[test]
fn late_subscriber_gets_history_ipc() {
    late_subscriber_gets_history(ipc_qos("c-hist", QOS_WITH_HISTORY));
}
#[test]
fn late_subscriber_gets_history_local() {
    late_subscriber_gets_history(LocalBus::with_qos(
        RunId::unique("c-hist"),
        QOS_WITH_HISTORY,
    ));
}

/// A subscriber expecting a publisher that never appears fails by name.
fn absent_publisher_is_a_timeout<B: Bus>(bus: B) {
    let mut sc = SubConfig::new(1);
    sc.attach_timeout = Duration::from_millis(30);
    let e = bus.subscriber::<ImuSample>(&sc).unwrap_err();
    assert!(
        matches!(
            e,
            BusError::PublisherTimeout {
                found: 0,
                expected: 1,
                ..
            }
        ),
        "{e}"
    );
    let mut p = bus.publisher::<NavState>(&PubConfig::fast(1)).unwrap();
    let e = p
        .wait_for_subscribers(1, Duration::from_millis(30))
        .unwrap_err();
    assert!(
        matches!(
            e,
            BusError::HandshakeTimeout {
                attached: 0,
                expected: 1,
                ..
            }
        ),
        "{e}"
    );
}

/// Every message type can travel (all nine topics), header stamped, CRC sealed.
fn every_topic_travels<B: Bus>(bus: B) {
    fn one<B: Bus, M: Message + Default>(bus: &B) {
        let mut p = bus.publisher::<M>(&PubConfig::realtime(1)).unwrap();
        let mut s = bus.subscriber::<M>(&SubConfig::new(1)).unwrap();
        let mut m = M::default();
        assert_eq!(p.publish(&mut m).unwrap(), 1);
        let r = s.receive().unwrap().unwrap();
        assert!(r.msg.crc_ok());
        assert_eq!(r.msg.header(), m.header());
    }
    use padnav_messages::*;
    one::<B, ImuSample>(&bus);
    one::<B, OpticalAzimuth>(&bus);
    one::<B, Truth>(&bus);
    one::<B, AlignState>(&bus);
    one::<B, AlignHandoff>(&bus);
    one::<B, NavState>(&bus);
    one::<B, Heartbeat>(&bus);
    one::<B, SequenceEvent>(&bus);
    one::<B, ControlCommand>(&bus);
    one::<B, GpsFix>(&bus);
}

/// How many listeners a publisher's last notification signalled (both transports say it).
trait LastNotified {
    fn last_notified(&self) -> usize;
}
impl<M: Message> LastNotified for IpcPub<M> {
    fn last_notified(&self) -> usize {
        IpcPub::last_notified(self)
    }
}
impl<M: Message> LastNotified for LocalPub<M> {
    fn last_notified(&self) -> usize {
        LocalPub::last_notified(self)
    }
}

/// `listen: false`: a subscriber without a wake-up primitive. It attaches and announces
/// itself like any other (the handshake counts it), receives every sample losslessly, but
/// publishers do not signal it: of two subscribers only the listening one is notified. Its
/// wake handle is `Never`; `wait_any` and `wait` on it alone time out unless data is there.
fn a_subscriber_can_be_created_without_a_listener<B: Bus>(bus: B)
where
    B::Pub<ImuSample>: LastNotified,
{
    let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(2)).unwrap();
    let mut waker = bus.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
    let quiet_cfg = SubConfig {
        listen: false,
        ..SubConfig::new(1)
    };
    let mut quiet = bus.subscriber::<ImuSample>(&quiet_cfg).unwrap();
    assert_eq!(
        p.wait_for_subscribers(2, Duration::from_secs(5)).unwrap(),
        2
    );
    assert!(waker.is_listening());
    assert!(!quiet.is_listening());
    assert!(matches!(quiet.wake_handle(), padnav_bus::WakeHandle::Never));
    let short = Duration::from_millis(10);
    // nothing published: a plain timeout, alone or beside a listening source
    assert!(!wait_any(&[&quiet], short).unwrap());
    assert!(!quiet.wait(short).unwrap());
    assert!(!wait_any(&[&quiet, &waker], short).unwrap());

    // a full batch: one notification, one listener signalled (two subscribers reached)
    let n = padnav_bus::limits::FAST_NOTIFY_EVERY as u64;
    for i in 0..n {
        assert_eq!(p.publish(&mut imu_sample(i, 3)).unwrap(), 2);
    }
    assert_eq!(p.last_notified(), 1);
    assert!(wait_on_bell(&waker, Duration::from_secs(5)));
    assert!(!wait_on_bell(&quiet, short));
    // data already there is seen before sleeping, listening or not
    assert!(wait_any(&[&quiet], short).unwrap());
    assert!(quiet.wait(short).unwrap());
    for i in 0..n {
        check_sample(&quiet.receive().unwrap().unwrap(), i, 3).unwrap();
        check_sample(&waker.receive().unwrap().unwrap(), i, 3).unwrap();
    }
    assert!(quiet.receive().unwrap().is_none());
    // drained: no wake-up is pending for it, a plain timeout again
    assert!(!wait_any(&[&quiet], short).unwrap());
}

/// `stop_listening` at run time: from the next notification on the publisher signals one
/// listener fewer, the port still receives everything and never wakes; `start_listening`
/// brings its wake-ups back (the next flush rings it), and samples that came while it was
/// not listening are still seen by `wait_any` before it sleeps. Both are idempotent.
fn a_subscriber_can_stop_and_resume_listening<B: Bus>(bus: B)
where
    B::Pub<ImuSample>: LastNotified,
{
    let mut p = bus.publisher::<ImuSample>(&PubConfig::realtime(2)).unwrap();
    let mut a = bus.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
    let mut b = bus.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
    assert_eq!(
        p.wait_for_subscribers(2, Duration::from_secs(5)).unwrap(),
        2
    );
    let short = Duration::from_millis(10);
    // realtime: one notification per sample
    assert_eq!(p.publish(&mut imu_sample(0, 5)).unwrap(), 2);
    assert_eq!(p.last_notified(), 2);
    assert!(wait_on_bell(&a, Duration::from_secs(5)));

    a.stop_listening();
    a.stop_listening();
    assert!(!a.is_listening());
    assert!(matches!(a.wake_handle(), padnav_bus::WakeHandle::Never));
    assert_eq!(p.publish(&mut imu_sample(1, 5)).unwrap(), 2);
    assert_eq!(p.last_notified(), 1);
    assert!(wait_on_bell(&b, Duration::from_secs(5)));
    for i in 0..2 {
        check_sample(&a.receive().unwrap().unwrap(), i, 5).unwrap();
        check_sample(&b.receive().unwrap().unwrap(), i, 5).unwrap();
    }
    // not listening and drained: a plain timeout
    assert!(!wait_any(&[&a], short).unwrap());

    // a sample while not listening, then listen again: wait_any sees it before sleeping
    assert_eq!(p.publish(&mut imu_sample(2, 5)).unwrap(), 2);
    assert_eq!(p.last_notified(), 1);
    a.start_listening().unwrap();
    a.start_listening().unwrap();
    assert!(a.is_listening());
    assert!(wait_any(&[&a], Duration::from_secs(5)).unwrap());
    check_sample(&a.receive().unwrap().unwrap(), 2, 5).unwrap();
    check_sample(&b.receive().unwrap().unwrap(), 2, 5).unwrap();
    // signalled again from the next notification on
    a.clear_wake().unwrap();
    assert_eq!(p.publish(&mut imu_sample(3, 5)).unwrap(), 2);
    assert_eq!(p.last_notified(), 2);
    assert!(wait_on_bell(&a, Duration::from_secs(5)));
    check_sample(&a.receive().unwrap().unwrap(), 3, 5).unwrap();
}

// ---- batched chunks (ServiceQos::PADNAV_FAST, iceoryx2 only: the in-process hub has no
// chunks, every publish is visible at once, which meets the same "at the latest on flush")

const CHUNK: usize = padnav_bus::limits::FAST_NOTIFY_EVERY;

/// Samples of a batched topic are staged until a chunk is full or the publisher flushes,
/// then reach the subscriber one by one, in order, each with its own receive stamp.
#[test]
fn a_batched_topic_delivers_every_sample_in_order_at_the_latest_on_flush_ipc() {
    let bus = ipc_qos("c-batch", ServiceQos::PADNAV_FAST);
    let mut p: IpcPub<ImuSample> = bus.publisher(&PubConfig::fast(1)).unwrap();
    let mut s = bus.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
    p.wait_for_subscribers(1, Duration::from_secs(5)).unwrap();
    let n = 1050u64;
    let mut next_rx = 0;
    let mut last_t = 0;
    // what the publisher holds back: a full chunk leaves by itself, a flush sends the rest
    let mut staged = 0;
    for i in 0..n {
        p.publish(&mut imu_sample(i, 3)).unwrap();
        staged = (staged + 1) % CHUNK;
        assert_eq!(p.staged(), staged, "after {i}");
        if i % 250 == 249 || i + 1 == n {
            // staged samples are not on the bus before the flush
            let on_bus = i + 1 - staged as u64;
            while let Some(r) = s.receive().unwrap() {
                check_sample(&r, next_rx, 3).unwrap();
                next_rx += 1;
            }
            assert_eq!(next_rx, on_bus, "before the flush after {i}");
            p.flush().unwrap();
            staged = 0;
            assert_eq!(p.staged(), 0);
            assert!(s.has_data().unwrap() || next_rx == i + 1);
            while let Some(r) = s.receive().unwrap() {
                check_sample(&r, next_rx, 3).unwrap();
                assert!(r.t_recv_ns >= last_t, "receive stamps go forward");
                last_t = r.t_recv_ns;
                next_rx += 1;
            }
            assert_eq!(next_rx, i + 1, "after the flush after {i}");
        }
    }
    assert_eq!(p.next_seq(), n);
}

/// A batched subscriber's buffer holds `buffer_size` samples in full chunks (512 → 6 chunks of
/// 100 = 600 samples): the chunk after that blocks and fails with `Backpressure` naming its
/// last sample.
#[test]
fn a_batched_buffer_counts_full_chunks_and_then_back_pressures_ipc() {
    let bus = ipc_qos("c-batch-bp", ServiceQos::PADNAV_FAST);
    let deadline = Duration::from_millis(50);
    let cfg = PubConfig {
        delivery: Delivery::Lossless { deadline },
        ..PubConfig::fast(1)
    };
    let mut p: IpcPub<ImuSample> = bus.publisher(&cfg).unwrap();
    let sc = SubConfig::new(1);
    let _s = bus.subscriber::<ImuSample>(&sc).unwrap();
    let fit = sc.buffer_size.div_ceil(CHUNK) * CHUNK;
    assert_eq!(fit, 600);
    for i in 0..fit as u64 {
        assert!(p.publish(&mut imu_sample(i, 0)).is_ok(), "sample {i}");
    }
    for i in fit as u64..(fit + CHUNK - 1) as u64 {
        p.publish(&mut imu_sample(i, 0)).unwrap();
    }
    assert_backpressure(&mut p, (fit + CHUNK - 1) as u64, deadline);
}

/// In the same run, a topic that is not batched (commands) still sends on every publish.
#[test]
fn an_unbatched_topic_of_a_batched_run_sends_on_every_publish_ipc() {
    use padnav_messages::ControlCommand;
    let bus = ipc_qos("c-batch-cmd", ServiceQos::PADNAV_FAST);
    let mut p: IpcPub<ControlCommand> = bus.publisher(&PubConfig::fast(1)).unwrap();
    let mut s = bus
        .subscriber::<ControlCommand>(&SubConfig::new(1))
        .unwrap();
    p.wait_for_subscribers(1, Duration::from_secs(5)).unwrap();
    for i in 0..3u64 {
        assert_eq!(p.publish(&mut ControlCommand::default()).unwrap(), 1);
        assert_eq!(p.staged(), 0);
        let r = s.receive().unwrap().expect("sent at once");
        assert_eq!(r.msg.header.seq, i);
    }
}

// The contract's tests: each scenario above on each transport.
both_transports!(
    roundtrip_stamps_and_counts,
    "c-rt",
    roundtrip_stamps_and_counts_ipc,
    roundtrip_stamps_and_counts_local
);
both_transports!(
    first_seq_continues_a_stream,
    "c-seq",
    first_seq_continues_a_stream_ipc,
    first_seq_continues_a_stream_local
);
both_transports!(
    missing_subscriber_is_undelivered,
    "c-undel",
    missing_subscriber_is_undelivered_ipc,
    missing_subscriber_is_undelivered_local
);
both_transports!(
    stuck_subscriber_is_backpressure,
    "c-bp",
    stuck_subscriber_is_backpressure_ipc,
    stuck_subscriber_is_backpressure_local
);
both_transports!(
    drop_when_full_never_blocks,
    "c-drop",
    drop_when_full_never_blocks_ipc,
    drop_when_full_never_blocks_local
);
both_transports!(
    wait_any_wakes_on_either_topic,
    "c-wait",
    wait_any_wakes_on_either_topic_ipc,
    wait_any_wakes_on_either_topic_local
);
both_transports!(
    notify_every_batches_wake_ups,
    "c-batch",
    notify_every_batches_wake_ups_ipc,
    notify_every_batches_wake_ups_local
);
both_transports!(
    absent_publisher_is_a_timeout,
    "c-absent",
    absent_publisher_is_a_timeout_ipc,
    absent_publisher_is_a_timeout_local
);
both_transports!(
    every_topic_travels,
    "c-all",
    every_topic_travels_ipc,
    every_topic_travels_local
);
both_transports!(
    a_subscriber_can_be_created_without_a_listener,
    "c-nolisten",
    a_subscriber_can_be_created_without_a_listener_ipc,
    a_subscriber_can_be_created_without_a_listener_local
);
both_transports!(
    a_subscriber_can_stop_and_resume_listening,
    "c-stoplisten",
    a_subscriber_can_stop_and_resume_listening_ipc,
    a_subscriber_can_stop_and_resume_listening_local
);
