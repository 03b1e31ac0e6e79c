//! The process shell every service shares: arguments, logging, signals, exit codes.
//!
//! ```text
//! padnav service <service> --run-id ID --scenario FILE [--mode fast|realtime] [--out DIR] [--resume]
//! ```
//! Exit codes are distinct so flightctl can tell outcomes apart (STYLE.md):
//! 0 done, 1 failed (the reason is on stderr), 2 bad arguments or scenario, 3 stopped
//! (SIGTERM/SIGINT or a Stop command) before the run finished.
//!
//! The shell knows no scenario: the caller (the `padnav service` command) reads the
//! scenario file with its [`Loader`] and hands each service only what it may know — the
//! run's [`RunPlan`] always, and the service's own configuration `C` (the simulator and the
//! recorder the whole scenario; the alignment and the navigation their flight configuration).

use crate::Mode;
use padnav_plan::RunPlan;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Exit code: finished.
pub const EXIT_OK: i32 = 0;
/// Exit code: failed.
pub const EXIT_FAILED: i32 = 1;
/// Exit code: bad arguments or scenario.
pub const EXIT_USAGE: i32 = 2;
/// Exit code: stopped before the end.
pub const EXIT_STOPPED: i32 = 3;

static TERMINATE: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Whether SIGTERM or SIGINT arrived.
pub fn terminate_requested() -> bool {
    TERMINATE.get().is_some_and(|f| f.load(Ordering::Relaxed))
}

/// Reads the scenario file into a service's configuration and the run's plan; the error is
/// one line naming the file and the key.
pub type Loader<C> = fn(&Path) -> Result<(C, RunPlan), String>;

/// Parsed arguments of a service process: `config` is what its [`Loader`] made of the
/// scenario file for it.
#[derive(Debug, Clone)]
pub struct Args<C> {
    pub run_id: String,
    pub config: C,
    /// The run's plan (faults, restarts, wait strategy, real-time settings).
    pub plan: RunPlan,
    pub scenario_path: PathBuf,
    pub mode: Mode,
    pub out: Option<PathBuf>,
    /// `--resume`: a restart by flightctl; resume from the checkpoint in `out`.
    pub resume: bool,
}

impl<C> Args<C> {
    /// The process's iceoryx2 node for its run, with the run's bus limits (every process of
    /// a run derives them from the same scenario: [`crate::plan::qos`]).
    pub fn bus(&self, role: &str) -> Result<padnav_bus::ipc::IpcBus, padnav_bus::BusError> {
        padnav_bus::ipc::IpcBus::with_qos(
            padnav_bus::RunId::new(&self.run_id)?,
            role,
            crate::plan::qos(&self.plan, self.mode),
        )
    }

    /// Where `service` checkpoints and whether it resumes ([`crate::restart::Checkpoints`]).
    pub fn checkpoints(
        &self,
        service: padnav_messages::status::ServiceId,
    ) -> crate::restart::Checkpoints {
        crate::restart::Checkpoints::for_service(
            &self.plan,
            service,
            self.out.as_deref(),
            self.resume,
        )
    }
}

fn parse<C>(service: &str, argv: &[String], load: Loader<C>) -> Result<Args<C>, String> {
    let mut run_id = None;
    let mut scenario = None;
    let mut mode = Mode::Fast;
    let mut out = None;
    let mut resume = false;
    let mut it = argv.iter().cloned();
    while let Some(a) = it.next() {
        let mut val = |name: &str| it.next().ok_or_else(|| format!("{name} needs a value"));
        match a.as_str() {
            "--run-id" => run_id = Some(val("--run-id")?),
            "--scenario" => scenario = Some(PathBuf::from(val("--scenario")?)),
            "--mode" => {
                let v = val("--mode")?;
                mode = Mode::parse(&v)
                    .ok_or_else(|| format!("--mode `{v}`: expected fast or realtime"))?;
            }
            "--out" => out = Some(PathBuf::from(val("--out")?)),
            "--resume" => resume = true,
            "--help" | "-h" => {
                return Err(format!("usage: padnav service {service} --run-id ID --scenario FILE [--mode fast|realtime] [--out DIR] [--resume]"));
            }
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    let run_id = run_id.ok_or("--run-id is required")?;
    let path = scenario.ok_or("--scenario is required")?;
    let (config, plan) = load(&path)?;
    Ok(Args {
        run_id,
        config,
        plan,
        scenario_path: path,
        mode,
        out,
        resume,
    })
}

/// Real time: apply the service's `[run.realtime]` settings before it creates any port, log
/// what the kernel granted (a warning for each refusal: the service goes on with what it
/// has) and write the record into the run folder. Fast mode applies nothing: a fast run is
/// CPU-bound, and at a real-time priority it would hold its cores for the whole run.
fn apply_realtime<C>(role: &str, args: &Args<C>) -> anyhow::Result<()> {
    if args.mode != Mode::Realtime {
        return Ok(());
    }
    use padnav_messages::status::ServiceId;
    let Some(service) = ServiceId::named(role).map(ServiceId::name) else {
        anyhow::bail!("no [run.realtime] settings for a service named {role}");
    };
    let req = crate::realtime::Request::for_service(&args.plan.realtime, service);
    let granted = crate::realtime::apply(service, &req);
    granted.log();
    if let Some(dir) = &args.out {
        granted.write(dir).map_err(|e| {
            anyhow::anyhow!(
                "writing {}: {e}",
                dir.join(crate::realtime::file_name(service)).display()
            )
        })?;
    }
    Ok(())
}

/// Name the process `padnav-<service>` (`ps -o comm`, `top`; 15 bytes at most).
fn name_process(service: &str) {
    let mut name = format!("padnav-{service}").into_bytes();
    name.truncate(15);
    name.push(0);
    // SAFETY: PR_SET_NAME reads a NUL-terminated string of at most 16 bytes from the pointer.
    unsafe { libc::prctl(libc::PR_SET_NAME, name.as_ptr() as libc::c_ulong, 0, 0, 0) };
}

/// Run a service with its arguments (`argv`, without the program and service names): set
/// up logging and signals, read the scenario with `load`, call `body`, return the exit code
/// (0 done, 1 failed, 2 bad arguments or scenario, 3 stopped). Errors are printed once, on
/// stderr.
pub fn run<C>(
    service: &str,
    argv: &[String],
    load: Loader<C>,
    body: fn(&Args<C>) -> anyhow::Result<()>,
) -> i32 {
    use std::io::IsTerminal;
    name_process(service);
    let filter = std::env::var("PADNAV_LOG").unwrap_or_else(|_| "warn".into());
    let _ = tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_new(&filter)
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr)
        .try_init();
    let flag = TERMINATE.get_or_init(|| Arc::new(AtomicBool::new(false)));
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        if let Err(e) = signal_hook::flag::register(sig, Arc::clone(flag)) {
            tracing::warn!("padnav-{service}: cannot handle signal {sig}: {e}");
        }
    }
    let args = match parse(service, argv, load) {
        Ok(a) => a,
        Err(e) => {
            stderr_line(format_args!("padnav-{service}: {e}"));
            return EXIT_USAGE;
        }
    };
    padnav_bus::set_wait_mode(match args.plan.wait {
        padnav_plan::WaitStrategy::Event => padnav_bus::WaitMode::Event,
        padnav_plan::WaitStrategy::Poll => padnav_bus::WaitMode::Poll,
    });
    if let Err(e) = apply_realtime(service, &args) {
        stderr_line(format_args!("padnav-{service}: {e:#}"));
        return EXIT_FAILED;
    }
    match body(&args) {
        Ok(()) => EXIT_OK,
        Err(e) => {
            if matches!(
                e.downcast_ref::<crate::NodeError>(),
                Some(crate::NodeError::Stopped)
            ) || terminate_requested()
            {
                // a SIGINT/SIGTERM during a wait or a port's creation comes back from
                // iceoryx2 as that step's error (`Interrupt`, `InterruptSignal`): a stop
                tracing::debug!("padnav-{service}: stopped: {e:#}");
                stderr_line(format_args!(
                    "padnav-{service}: stopped before the end of the run"
                ));
                return EXIT_STOPPED;
            }
            stderr_line(format_args!("padnav-{service}: {e:#}"));
            EXIT_FAILED
        }
    }
}

/// One line on stderr in one write: the five processes of a run share it, and `eprintln!`
/// writes a formatted line in pieces, which another process's line can split (seen:
/// `padnav-padnav-sensor: …` / `alignment: …`). A pipe keeps a write of at most 4096 bytes
/// (PIPE_BUF) whole.
pub fn stderr_line(args: std::fmt::Arguments) {
    use std::io::Write;
    let line = format!("{args}\n");
    let _ = std::io::stderr().lock().write_all(line.as_bytes());
}
