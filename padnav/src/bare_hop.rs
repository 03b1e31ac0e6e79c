//! The bare iceoryx2 hop `padnav latency` measures beside the chain: a publisher →
//! subscriber hop of the same payload size at 100 Hz with absolute deadlines, another
//! process, the same wait strategy, using iceoryx2 directly (no padnav bus layer, no CRC,
//! no handshake) — the transport's floor. The publisher is a thread of this process, paced
//! like the sensor (`clock_nanosleep` to absolute deadlines, 1 ns timer slack); the
//! subscriber is `padnav bare-hop-sub`, which waits on an iceoryx2 event listener (`event`)
//! or spins on `receive` with `sched_yield` (`poll`) exactly as the services' `wait_any`
//! does, and returns its HDR histogram.
//!
//! It is scheduled like the hop it is compared with: the publisher thread takes the
//! sensor's `[run.realtime]` settings, the subscriber process the navigation's (the memory
//! lock only there: it is process-wide, and the publisher's process also decodes the
//! recording).

use crate::cli::{BareHopSubArgs, WaitArg};
use anyhow::{bail, Context, Result};
use iceoryx2::prelude::*;
use padnav_messages::ImuSample;
use padnav_runtime::pacing;
use padnav_runtime::realtime::{self, Granted, Request};
use padnav_telemetry::latency::{percentiles, Percentiles};
use std::io::BufRead;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// The IMU period of the bare hop: the chain's 100 Hz.
const PERIOD_NS: u64 = 10_000_000;

/// The ascent profile ends at satellite separation, 540 s after liftoff (the Naro-1
/// profile in padnav-sensor): a longer measurement spends the rest on the pad.
pub const MAX_FLIGHT_S: f64 = 540.0;

/// Shortest pad phase of a latency run: 5 s coarse + 5 s fine, enough for a handoff.
pub const MIN_PAD_S: f64 = 10.0;

/// `seq` of the bare hop's last sample: tells the subscriber to report and exit.
const STOP_SEQ: u64 = u64::MAX;

/// What the subscriber prints when it ends: its hop and its scheduling.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct SubReport {
    hop: Percentiles,
    granted: Granted,
}

/// The bare hop's outcome: the hop, and what each side was granted.
pub struct Bare {
    pub hop: Percentiles,
    pub publisher: Granted,
    pub subscriber: Granted,
}

impl Bare {
    /// `bare hop scheduling …: publisher thread fifo 50, CPUs 0-1; subscriber process …`,
    /// then a warning line for each refusal.
    pub fn scheduling_lines(&self) -> Vec<String> {
        let mut v = vec![format!(
            "bare hop scheduling (as the kernel reports it): publisher thread {}; subscriber process {}",
            self.publisher.describe(),
            self.subscriber.describe()
        )];
        for g in [&self.publisher, &self.subscriber] {
            for r in &g.refused {
                v.push(format!(
                    "warning: {}: {} refused — {}",
                    g.service, r.what, r.reason
                ));
            }
        }
        v
    }
}

fn service_name(s: &str) -> Result<ServiceName> {
    ServiceName::new(s).map_err(|e| anyhow::anyhow!("bare hop service name {s}: {e:?}"))
}

fn node() -> Result<Node<ipc::Service>> {
    let config = padnav_bus::config::iceoryx2_config().context("loading the iceoryx2 config")?;
    NodeBuilder::new()
        .config(config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| anyhow::anyhow!("creating the bare hop's iceoryx2 node: {e:?}"))
}

/// `padnav bare-hop-sub`: receive until the stop sample, print the hop's percentiles (JSON).
pub fn bare_hop_sub(a: &BareHopSubArgs) -> Result<()> {
    let req: Request = serde_json::from_str(&a.scheduling)
        .with_context(|| format!("--scheduling `{}`", a.scheduling))?;
    let granted = realtime::apply("bare hop subscriber", &req);
    granted.log();
    let node = node()?;
    let name = service_name(&a.service)?;
    let svc = node
        .service_builder(&name)
        .publish_subscribe::<ImuSample>()
        .open_or_create()
        .map_err(|e| anyhow::anyhow!("opening {}: {e:?}", a.service))?;
    let ev = node
        .service_builder(&name)
        .event()
        .open_or_create()
        .map_err(|e| anyhow::anyhow!("opening the event {}: {e:?}", a.service))?;
    let listener = ev
        .listener_builder()
        .create()
        .map_err(|e| anyhow::anyhow!("listener: {e:?}"))?;
    let sub = svc
        .subscriber_builder()
        .create()
        .map_err(|e| anyhow::anyhow!("subscriber: {e:?}"))?;
    let mut h = hdrhistogram::Histogram::<u64>::new_with_bounds(1, 100_000_000_000, 3)
        .context("histogram")?;
    loop {
        if a.wait == WaitArg::Event {
            listener
                .timed_wait(|_| {}, Duration::from_millis(100))
                .map_err(|e| anyhow::anyhow!("listener wait: {e:?}"))?;
        }
        let mut got = false;
        while let Some(s) = sub
            .receive()
            .map_err(|e| anyhow::anyhow!("receive: {e:?}"))?
        {
            let t_recv = padnav_bus::clock::monotonic_ns();
            got = true;
            let m = *s.payload();
            if m.header.seq == STOP_SEQ {
                let hop = percentiles(&h, 0);
                crate::say!("{}", serde_json::to_string(&SubReport { hop, granted })?);
                return Ok(());
            }
            h.saturating_record(t_recv.saturating_sub(m.header.t_pub_ns).max(1));
        }
        if a.wait == WaitArg::Poll && !got {
            std::thread::yield_now();
        }
    }
}

/// The publisher side: spawn the subscriber (scheduled as `sub_req`), take `pub_req` for this
/// thread, pace 100 Hz until `stop`, return the hop and both sides' scheduling.
pub fn bare_hop(
    wait: WaitArg,
    pub_req: Request,
    sub_req: Request,
    stop: Arc<AtomicBool>,
) -> Result<Bare> {
    let node = node()?;
    let svc_name = format!("padnav-bare/{}", padnav_bus::RunId::unique("hop").as_str());
    let name = service_name(&svc_name)?;
    let svc = node
        .service_builder(&name)
        .publish_subscribe::<ImuSample>()
        .open_or_create()
        .map_err(|e| anyhow::anyhow!("creating {svc_name}: {e:?}"))?;
    let ev = node
        .service_builder(&name)
        .event()
        .open_or_create()
        .map_err(|e| anyhow::anyhow!("creating the event {svc_name}: {e:?}"))?;
    let publisher = svc
        .publisher_builder()
        .create()
        .map_err(|e| anyhow::anyhow!("publisher: {e:?}"))?;
    let notifier = ev
        .notifier_builder()
        .create()
        .map_err(|e| anyhow::anyhow!("notifier: {e:?}"))?;
    let exe = std::env::current_exe().context("locating the padnav executable")?;
    let mut cmd = std::process::Command::new(exe);
    // SAFETY: prctl in the forked child before exec; async-signal-safe.
    unsafe {
        use std::os::unix::process::CommandExt;
        cmd.pre_exec(|| {
            // die with this thread: a killed padnav latency leaves no subscriber behind (it
            // would wait at its real-time priority for samples that never come); this
            // thread outlives the subscriber's normal end
            libc::prctl(
                libc::PR_SET_PDEATHSIG,
                libc::SIGKILL as libc::c_ulong,
                0,
                0,
                0,
            );
            Ok(())
        });
    }
    let mut child = cmd
        .args(["bare-hop-sub", "--service", &svc_name, "--wait"])
        .arg(match wait {
            WaitArg::Event => "event",
            WaitArg::Poll => "poll",
        })
        .arg("--scheduling")
        .arg(serde_json::to_string(&sub_req)?)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .context("starting the bare hop's subscriber process")?;
    // handshake: the subscriber and its listener exist before the first sample
    let t = std::time::Instant::now();
    while svc.dynamic_config().number_of_subscribers() < 1
        || ev.dynamic_config().number_of_listeners() < 1
    {
        if t.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            bail!("the bare hop's subscriber did not attach within 30 s");
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    // as the sensor: its policy, priority and CPU on this thread, 1 ns timer slack, absolute
    // deadlines
    let granted = realtime::apply("bare hop publisher", &pub_req);
    granted.log();
    // half a period off the sensor's instants (pacing's phase plan): the two measurements
    // share the run, not the instant
    let t0 = pacing::next_on_grid_ns(
        pacing::monotonic_ns() + 50_000_000,
        Duration::from_nanos(PERIOD_NS),
        pacing::BARE_HOP_PHASE,
    );
    let mut k = 0u64;
    let send = |seq: u64| -> Result<()> {
        let mut m = ImuSample::default();
        m.header.seq = seq;
        m.header.t_pub_ns = pacing::monotonic_ns();
        let s = publisher
            .loan_uninit()
            .map_err(|e| anyhow::anyhow!("loan: {e:?}"))?;
        s.write_payload(m)
            .send()
            .map_err(|e| anyhow::anyhow!("send: {e:?}"))?;
        notifier
            .notify()
            .map_err(|e| anyhow::anyhow!("notify: {e:?}"))?;
        Ok(())
    };
    while !stop.load(Ordering::Relaxed) {
        pacing::sleep_until_ns(t0 + k * PERIOD_NS)?;
        send(k)?;
        k += 1;
    }
    send(STOP_SEQ)?;
    let out = child.stdout.take().context("bare hop subscriber stdout")?;
    let mut line = String::new();
    std::io::BufReader::new(out)
        .read_line(&mut line)
        .context("reading the bare hop's report")?;
    let status = child
        .wait()
        .context("waiting for the bare hop subscriber")?;
    if !status.success() {
        bail!("the bare hop's subscriber {status}");
    }
    let r: SubReport = serde_json::from_str(line.trim())
        .with_context(|| format!("bare hop report `{}`", line.trim()))?;
    Ok(Bare {
        hop: r.hop,
        publisher: granted,
        subscriber: r.granted,
    })
}

pub fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else {
        f64::NAN
    }
}
