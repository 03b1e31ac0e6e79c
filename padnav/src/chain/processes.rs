//! The chain as separate processes on iceoryx2 (`padnav run`): flightctl sequences the
//! services, each a child process; the recording lands in `<out>/<run-id>/`.

use super::outcome::ChainRun;
use crate::flightctl::{sequence, Children, Launch, Processes, ServiceExe};
use anyhow::{Context, Result};
use padnav_bus::{ipc::IpcBus, RunId};
use padnav_config::Scenario;
use padnav_runtime::Mode;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Run the chain as processes of this build; the recording lands in
/// `<out_root>/<run-id>/`.
pub fn run_processes(
    sc: &Scenario,
    mode: Mode,
    out_root: &Path,
    show_progress: bool,
) -> Result<ChainRun> {
    run_processes_with(sc, mode, out_root, show_progress, ServiceExe::find()?)
}

/// [`run_processes`] with the services' executable(s) given.
pub fn run_processes_with(
    sc: &Scenario,
    mode: Mode,
    out_root: &Path,
    show_progress: bool,
    exe: ServiceExe,
) -> Result<ChainRun> {
    let plan = padnav_faults::process::ProcessFaults::new(&sc.faults)
        .context("the scenario's process faults")?;
    crate::flightctl::sequencer::check_plan(&plan, mode).map_err(crate::Refused)?;
    // mission time 0 is now in UTC unless `[time] utc_start` says otherwise; every process
    // of the run reads it from the resolved scenario below
    // the products read the recording with the scenario as given (the caller's)
    let given = sc.clone();
    let mut sc = sc.clone();
    sc.time
        .resolve_utc_start(padnav_telemetry::timecode::wall_clock_unix_ns());
    let sc = &sc;
    let run_id = RunId::unique("run");
    let dir = out_root.join(run_id.as_str());
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let scen = dir.join(crate::summary::SCENARIO_FILE);
    std::fs::write(
        &scen,
        toml::to_string(sc).context("serializing the scenario")?,
    )
    .with_context(|| format!("writing {}", scen.display()))?;
    let term = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(sig, Arc::clone(&term))
            .context("installing the signal handler")?;
    }
    let bus = IpcBus::with_qos(
        run_id.clone(),
        "flightctl",
        padnav_runtime::plan::qos(&sc.run_plan(), mode),
    )
    .context("creating the flightctl iceoryx2 node")?;
    if show_progress && !sc.faults.is_empty() {
        eprintln!(
            "run folder {} — switch a fault while it runs: padnav faults switch --run {} --fault N --off",
            dir.display(),
            dir.display()
        );
    }
    // fast mode: the products' reading of the recording goes on while it is written
    let ended = Arc::new(AtomicBool::new(false));
    let follower = match mode {
        Mode::Fast => Some(
            crate::chain::Outcome::follow(dir.clone(), given.clone(), Arc::clone(&ended))
                .context("starting the recording's reader")?,
        ),
        Mode::Realtime => None,
    };
    // whatever way this returns, the reader stops waiting
    let _end = SetOnDrop(Arc::clone(&ended));
    let t0 = std::time::Instant::now();
    let mut children = Processes::spawn(Launch {
        run_id: run_id.as_str().to_string(),
        scenario: scen.clone(),
        mode,
        out: dir.clone(),
        exe,
    })?;
    let total = sc.pad_samples() + sc.flight_samples();
    // fast: a bar (phase, mission time, samples/s); real time: a one-line live status
    let bar = show_progress.then(|| {
        let b = indicatif::ProgressBar::new(total);
        let template = match mode {
            Mode::Fast => "{msg:<32} [{bar:30}] {pos}/{len} samples",
            Mode::Realtime => "{msg}",
        };
        b.set_style(
            indicatif::ProgressStyle::with_template(template)
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let mut progress = |phase: &str, k: u64, live: &crate::flightctl::LiveStatus| {
        let Some(b) = &bar else { return };
        let t = k as f64 * sc.dt_s() - sc.run.pad_duration_s;
        let tt = if t < 0.0 {
            format!("T−{:.0} s", -t)
        } else {
            format!("T+{t:.0} s")
        };
        let rate = k as f64 / t0.elapsed().as_secs_f64().max(1e-9);
        b.set_position(k);
        b.set_message(match mode {
            Mode::Fast => format!("{phase:<6} {tt:>9} {rate:>9.0} samples/s"),
            Mode::Realtime => format!(
                "{phase:<6} {tt:>9}  {}  sample {k}/{total}",
                live_text(live)
            ),
        });
    };
    tracing::debug!(s = t0.elapsed().as_secs_f64(), "chain: services spawned");
    let res = sequence(
        &bus,
        sc,
        mode,
        crate::build_identity(),
        &mut children,
        &|| term.load(Ordering::Relaxed),
        &mut progress,
    );
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    children.kill_all();
    // every service has exited: nothing more will be written
    ended.store(true, Ordering::Release);
    let followed = follower.map(|h| {
        h.join()
            .unwrap_or_else(|_| Err(anyhow::anyhow!("the recording's reader panicked")))
    });
    let _ = bus.remove_run_resources();
    tracing::debug!(s = t0.elapsed().as_secs_f64(), "chain: sequence ended");
    let report = res?;
    Ok(ChainRun {
        dir,
        mode,
        wall_s: t0.elapsed().as_secs_f64(),
        report,
        followed,
    })
}

/// The live part of the real-time status line: the alignment's residuals on the pad, the
/// navigation's height and speed in flight (from the heartbeats, 10 Hz).
fn live_text(live: &crate::flightctl::LiveStatus) -> String {
    match (live.nav, live.align) {
        (Some([h_m, v_mps]), _) if h_m.abs() < 10e3 => format!("h {h_m:.0} m  v {v_mps:.1} m/s"),
        (Some([h_m, v_mps]), _) => format!("h {:.2} km  v {v_mps:.1} m/s", h_m / 1e3),
        (None, Some([e_rad, vz_mps])) => format!(
            "|e_f| {:.2}″  V̂z {:+.2} mm/s",
            e_rad / padnav_frames::units::ARCSEC,
            vz_mps * 1e3
        ),
        (None, None) => String::new(),
    }
}

/// Sets its flag when dropped.
struct SetOnDrop(Arc<AtomicBool>);

impl Drop for SetOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}
