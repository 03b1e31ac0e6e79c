//! The iceoryx2 transport between threads of one process, each thread its own node (ports
//! of `ipc::Service` are not `Send`): handshake, attachment, run isolation, clean stop.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Barrier};
use std::thread;
use std::time::Duration;

use common::*;
use padnav_bus::ipc::IpcBus;
use padnav_bus::{limits, Bus, BusError, PubConfig, Publish, Receive, RunId, SubConfig, Topic};
use padnav_messages::ImuSample;

/// (e) The handshake: a publisher told to expect one subscriber does not start before that
/// subscriber exists and has attached. The subscriber thread starts late on purpose; the
/// publisher then sends three buffers' worth, each publish must reach it (lossless, in
/// order) — which an unattached subscriber could not take (see the next test).
#[test]
fn publisher_waits_for_a_late_subscriber() {
    let run = RunId::unique("ipc-hs");
    let n = 3 * limits::DEFAULT_SUBSCRIBER_BUFFER as u64;
    let created = Arc::new(AtomicBool::new(false));
    let sub_thread = {
        let (run, created) = (run.clone(), created.clone());
        thread::spawn(move || {
            thread::sleep(Duration::from_millis(200)); // late on purpose
            let bus = IpcBus::new(run, "late-sub").map_err(|e| e.to_string())?;
            created.store(true, Ordering::SeqCst);
            subscribe_and_receive_all(&bus, n)
        })
    };
    let bus = IpcBus::new(run, "pub").unwrap();
    let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    assert_eq!(
        p.wait_for_subscribers(1, Duration::from_secs(20)).unwrap(),
        1
    );
    assert!(
        created.load(Ordering::SeqCst),
        "handshake returned before the subscriber existed"
    );
    publish_all(&mut p, n, 1);
    sub_thread.join().unwrap().unwrap();
}

/// Why the handshake exists (a measured iceoryx2 behaviour): a subscriber that exists but
/// never attached (created before the publisher, never received) takes samples into its
/// buffer and then silently loses the rest — `send` only reports a smaller count. The bus
/// turns that count into `Undelivered`; the subscriber, attaching late, finds exactly the
/// first buffer's worth.
#[test]
fn unattached_subscriber_loses_samples_and_publish_names_it() {
    let bus = IpcBus::new(RunId::unique("ipc-unatt"), "x").unwrap();
    let mut sc = SubConfig::new(0); // no publisher yet: attaches to nothing, announces nothing
    sc.buffer_size = limits::MAX_NOTIFY_EVERY;
    let mut sub = bus.subscriber::<ImuSample>(&sc).unwrap();
    let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
    let b = sc.buffer_size as u64;
    for i in 0..b {
        assert_eq!(p.publish(&mut imu_sample(i, 0)).unwrap(), 1, "seq {i}");
    }
    assert_eq!(
        p.publish(&mut imu_sample(b, 0)).unwrap_err(),
        BusError::Undelivered {
            topic: Topic::ImuSamples,
            seq: b,
            reached: 0,
            expected: 1
        }
    );
    for i in 0..b {
        check_sample(&sub.receive().unwrap().unwrap(), i, 0).unwrap();
    }
    assert!(
        sub.receive().unwrap().is_none(),
        "seq {b} was lost, as reported"
    );
}

/// (d) Run isolation: two runs publish the same topic at the same time, each stream marked;
/// each run's subscriber gets exactly its own stream (seq 0..N in order, own marker), and a
/// subscriber of a third run sees no publisher at all.
#[test]
fn parallel_runs_never_see_each_other() {
    const N: u64 = 5_000;
    let start = Arc::new(Barrier::new(2));
    let worker = |marker: i64, start: Arc<Barrier>| {
        thread::spawn(move || -> Result<String, String> {
            let run = RunId::unique(&format!("ipc-iso{marker}"));
            let bus = IpcBus::new(run, "both").map_err(|e| e.to_string())?;
            let (mut p, mut s) = publisher_and_subscriber(&bus)?;
            start.wait();
            let mut next = 0;
            for i in 0..N {
                p.publish(&mut imu_sample(i, marker))
                    .map_err(|e| e.to_string())?;
                if i % 200 == 199 || i + 1 == N {
                    while let Some(r) = s.receive().map_err(|e| e.to_string())? {
                        check_sample(&r, next, marker)?;
                        next += 1;
                    }
                }
            }
            if next != N {
                return Err(format!("run {marker}: {next} of {N}"));
            }
            Ok(p.service_name().to_string())
        })
    };
    let a = worker(1, start.clone());
    let b = worker(2, start);
    let name_a = a.join().unwrap().unwrap();
    let name_b = b.join().unwrap().unwrap();
    assert_ne!(name_a, name_b);

    let lonely = IpcBus::new(RunId::unique("ipc-iso3"), "sub").unwrap();
    let mut sc = SubConfig::new(1);
    sc.attach_timeout = Duration::from_millis(50);
    assert!(matches!(
        lonely.subscriber::<ImuSample>(&sc).unwrap_err(),
        BusError::PublisherTimeout { found: 0, .. }
    ));
}

/// A clean stop leaves nothing: once every port and the node of a run are dropped, no
/// service of the run exists any more.
#[test]
fn clean_stop_leaves_no_service_of_the_run() {
    let run = RunId::unique("ipc-clean");
    {
        let bus = IpcBus::new(run.clone(), "a").unwrap();
        let mut p = bus.publisher::<ImuSample>(&PubConfig::fast(1)).unwrap();
        let mut s = bus.subscriber::<ImuSample>(&SubConfig::new(1)).unwrap();
        p.publish(&mut imu_sample(0, 0)).unwrap();
        assert!(s.receive().unwrap().is_some());
        let live = bus.run_services().unwrap();
        // pub-sub + wake event + ready event of imu/samples
        assert_eq!(live.len(), 3, "{live:?}");
        let r = bus.remove_run_resources().unwrap();
        assert!(
            r.removed.is_empty(),
            "live services must not be removed: {r:?}"
        );
        assert_eq!(r.in_use.len(), 3, "{r:?}");
    }
    let bus = IpcBus::new(run, "check").unwrap();
    assert_eq!(bus.run_services().unwrap(), Vec::<String>::new());
}
