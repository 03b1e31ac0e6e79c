//! The running services, however they run: child processes of one executable
//! (`padnav service <name> …`, the real chain) or threads of this process (the in-process
//! run of the determinism contract). The sequencer sees both through [`Children`].

use anyhow::{bail, Context, Result};
use padnav_messages::status::ServiceId;
use padnav_runtime::Mode;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The running services, however they run.
pub trait Children {
    /// A service that ended since the last call: `(service, how, ended well)`; `None` while
    /// all that were running still run.
    fn poll_exit(&mut self) -> Option<(ServiceId, String, bool)>;
    /// Stop every service hard (after a failure or a signal).
    fn kill_all(&mut self);
    /// SIGKILL one service and reap it (a process fault).
    fn kill(&mut self, service: ServiceId) -> Result<()>;
    /// Start a killed service again, resuming from its checkpoint (or cold without one).
    fn restart(&mut self, service: ServiceId) -> Result<()>;
    /// When the services were launched (the run's start-up counts from it); `None`: when
    /// the sequence began.
    fn launched_at(&self) -> Option<std::time::Instant> {
        None
    }
}

/// Where a service process's executable is: this `padnav` (the default: a run's five
/// processes are always one build) or another one a user pointed at.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceExe {
    /// The executable each service runs as `<exe> service <name> …`.
    pub default: PathBuf,
    /// Per-service overrides (`--service-exe navigation=/opt/padnav/bin/padnav`).
    pub per_service: Vec<(ServiceId, PathBuf)>,
}

impl ServiceExe {
    /// This executable for every service.
    pub fn this() -> Result<ServiceExe> {
        Ok(ServiceExe {
            default: std::env::current_exe().context("locating the padnav executable")?,
            per_service: Vec::new(),
        })
    }

    /// The `padnav` executable of this build: this one when it is `padnav`, else the
    /// `padnav` beside it or one folder up (a test binary in `target/<profile>/deps`).
    pub fn find() -> Result<ServiceExe> {
        let me = std::env::current_exe().context("locating this executable")?;
        if me.file_stem().and_then(|n| n.to_str()) == Some("padnav") {
            return Ok(ServiceExe::at(&me));
        }
        let dir = me.parent().context("this executable has no folder")?;
        [dir.join("padnav"), dir.join("../padnav")]
            .into_iter()
            .find(|p| p.is_file())
            .map(|p| ServiceExe::at(&p))
            .with_context(|| {
                format!(
                    "no padnav executable beside {} to run the services with (build it: cargo build -p padnav)",
                    me.display()
                )
            })
    }

    /// One executable for every service.
    pub fn at(path: &Path) -> ServiceExe {
        ServiceExe {
            default: path.to_path_buf(),
            per_service: Vec::new(),
        }
    }

    /// Apply `--service-exe` options: `PATH` (every service) or `NAME=PATH` (one).
    pub fn with_overrides(mut self, specs: &[String]) -> Result<ServiceExe> {
        for s in specs {
            match s.split_once('=') {
                Some((name, path)) => {
                    let svc = ServiceId::named(name)
                        .filter(|s| !matches!(s, ServiceId::Flightctl | ServiceId::Operator))
                        .with_context(|| {
                            format!("--service-exe {s}: `{name}` is not a service (sensor, alignment, navigation, telemetry)")
                        })?;
                    self.per_service.push((svc, PathBuf::from(path)));
                }
                None => self.default = PathBuf::from(s),
            }
        }
        for p in std::iter::once(&self.default).chain(self.per_service.iter().map(|(_, p)| p)) {
            if !p.is_file() {
                bail!("--service-exe: {} is not a file", p.display());
            }
        }
        Ok(self)
    }

    fn for_service(&self, s: ServiceId) -> &Path {
        self.per_service
            .iter()
            .rev()
            .find(|(x, _)| *x == s)
            .map_or(self.default.as_path(), |(_, p)| p.as_path())
    }
}

/// How the services of a run are started (a restart starts one again the same way).
#[derive(Debug, Clone)]
pub struct Launch {
    pub run_id: String,
    pub scenario: PathBuf,
    pub mode: Mode,
    pub out: PathBuf,
    pub exe: ServiceExe,
}

impl Launch {
    /// Start one service: `<exe> service <name> --run-id … --mode … --scenario … --out …
    /// [--resume]`, dying with flightctl.
    fn start(&self, service: ServiceId, resume: bool) -> Result<std::process::Child> {
        use std::os::unix::process::CommandExt;
        let exe = self.exe.for_service(service);
        let mut c = std::process::Command::new(exe);
        c.args(["service", service.name()])
            .args(["--run-id", &self.run_id, "--mode", self.mode.name()])
            .arg("--scenario")
            .arg(&self.scenario)
            .arg("--out")
            .arg(&self.out);
        if resume {
            c.arg("--resume");
        }
        c.stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null());
        // SAFETY: prctl in the forked child before exec; async-signal-safe.
        unsafe {
            c.pre_exec(|| {
                // die with flightctl: a SIGKILLed sequencer leaves no orphan services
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
        let child = c.spawn().with_context(|| {
            format!(
                "starting {} as `{} service {}`",
                service.name(),
                exe.display(),
                service.name()
            )
        })?;
        tracing::info!(
            service = service.name(),
            pid = child.id(),
            resume,
            "started"
        );
        Ok(child)
    }
}

/// How a child process ended, in words, and whether that was well.
pub fn describe(status: std::process::ExitStatus) -> (String, bool) {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(0), _) => ("exited normally".into(), true),
        (Some(c), _) => (
            format!(
                "exited with status {c}{}",
                match c {
                    1 => " (failed; its reason is above)",
                    2 => " (bad arguments or scenario)",
                    3 => " (stopped before the end)",
                    _ => "",
                }
            ),
            false,
        ),
        (None, Some(s)) => (
            format!(
                "was killed by signal {s}{}",
                if s == libc::SIGKILL {
                    " (SIGKILL)"
                } else if s == libc::SIGSEGV {
                    " (SIGSEGV)"
                } else {
                    ""
                }
            ),
            false,
        ),
        _ => ("ended".into(), false),
    }
}

/// One service process: its id, the child while it runs, how it ended.
struct Proc {
    service: ServiceId,
    child: std::process::Child,
    status: Option<std::process::ExitStatus>,
    /// Its end was already reported by `poll_exit` (or it was killed on purpose).
    reported: bool,
}

/// The services as child processes.
pub struct Processes {
    procs: Vec<Proc>,
    launch: Launch,
    launched: std::time::Instant,
}

impl Processes {
    /// Start every service of the plan, in start order.
    pub fn spawn(launch: Launch) -> Result<Processes> {
        let launched = std::time::Instant::now();
        let mut procs: Vec<Proc> = Vec::new();
        for svc in padnav_runtime::plan::SERVICES {
            match launch.start(svc, false) {
                Ok(child) => procs.push(Proc {
                    service: svc,
                    child,
                    status: None,
                    reported: false,
                }),
                Err(e) => {
                    let mut p = Processes {
                        procs,
                        launch,
                        launched,
                    };
                    p.kill_all();
                    return Err(e);
                }
            }
        }
        Ok(Processes {
            procs,
            launch,
            launched,
        })
    }

    /// The process ids of the running services.
    pub fn pids(&self) -> Vec<(ServiceId, u32)> {
        self.procs
            .iter()
            .filter(|p| p.status.is_none())
            .map(|p| (p.service, p.child.id()))
            .collect()
    }
}

fn clean_dead_nodes(name: &str) {
    // a killed process leaves its ports behind: remove them now, so no publisher waits on
    // the dead node's full buffers
    match padnav_bus::ipc::cleanup_dead_nodes() {
        Ok(r) => tracing::info!(?r, "cleaned the dead node of {name}"),
        Err(e) => tracing::warn!("cleaning the dead node of {name}: {e}"),
    }
}

impl Children for Processes {
    fn kill(&mut self, service: ServiceId) -> Result<()> {
        for p in self.procs.iter_mut() {
            if p.service == service && p.status.is_none() {
                let name = service.name();
                p.child
                    .kill()
                    .with_context(|| format!("sending SIGKILL to {name}"))?;
                p.status = Some(p.child.wait().with_context(|| format!("reaping {name}"))?);
                p.reported = true;
                tracing::warn!(service = name, "killed (process fault)");
                clean_dead_nodes(name);
            }
        }
        Ok(())
    }

    fn launched_at(&self) -> Option<std::time::Instant> {
        Some(self.launched)
    }

    fn restart(&mut self, service: ServiceId) -> Result<()> {
        let launch = self.launch.clone();
        for p in self.procs.iter_mut() {
            if p.service == service {
                if p.status.is_none() {
                    bail!(
                        "{} is still running; it cannot be restarted",
                        service.name()
                    );
                }
                p.child = launch.start(service, true)?;
                p.status = None;
                p.reported = false;
            }
        }
        Ok(())
    }

    fn poll_exit(&mut self) -> Option<(ServiceId, String, bool)> {
        for p in self.procs.iter_mut() {
            if p.status.is_none() {
                if let Ok(Some(s)) = p.child.try_wait() {
                    p.status = Some(s);
                }
            }
            if let (Some(s), false) = (p.status, p.reported) {
                p.reported = true;
                let (how, ok) = describe(s);
                if !ok {
                    clean_dead_nodes(p.service.name());
                }
                return Some((p.service, how, ok));
            }
        }
        None
    }

    fn kill_all(&mut self) {
        for p in self.procs.iter_mut() {
            if p.status.is_none() {
                // SIGTERM first: the service stops its loop and releases its ports
                // SAFETY: kill(2) on our own child's pid.
                unsafe { libc::kill(p.child.id() as i32, libc::SIGTERM) };
            }
        }
        let t = Instant::now();
        for p in self.procs.iter_mut() {
            while p.status.is_none() && t.elapsed() < Duration::from_secs(2) {
                if let Ok(Some(s)) = p.child.try_wait() {
                    p.status = Some(s);
                } else {
                    std::thread::sleep(Duration::from_millis(5));
                }
            }
            if p.status.is_none() {
                let _ = p.child.kill();
                p.status = p.child.wait().ok();
            }
        }
    }
}

impl Drop for Processes {
    fn drop(&mut self) {
        // never leave a child behind, whatever path ended the run
        if self.procs.iter().any(|p| p.status.is_none()) {
            self.kill_all();
        }
    }
}

/// A service thread: id, its handle until joined, and whether it ended well.
pub struct ServiceThread {
    pub service: ServiceId,
    pub handle: Option<std::thread::JoinHandle<Result<(), String>>>,
    pub done: Option<bool>,
}

/// The services as threads of this process (crossbeam transport).
pub struct Threads {
    pub threads: Vec<ServiceThread>,
    /// When the first thread was started.
    pub launched: std::time::Instant,
}

impl Children for Threads {
    fn poll_exit(&mut self) -> Option<(ServiceId, String, bool)> {
        for t in self.threads.iter_mut() {
            if t.done.is_none() && t.handle.as_ref().is_some_and(|h| h.is_finished()) {
                let r = t.handle.take().map(|h| h.join());
                let (how, ok) = match r {
                    Some(Ok(Ok(()))) => ("ended normally".to_string(), true),
                    Some(Ok(Err(e))) => (format!("failed: {e}"), false),
                    _ => ("panicked".to_string(), false),
                };
                t.done = Some(ok);
                return Some((t.service, how, ok));
            }
        }
        None
    }
    fn kill_all(&mut self) {
        // threads cannot be killed: they see the Stop command or the closed bus and end
    }
    fn kill(&mut self, service: ServiceId) -> Result<()> {
        bail!(
            "process faults need the services as processes (`padnav run`); {} runs as a thread",
            service.name()
        )
    }
    fn restart(&mut self, service: ServiceId) -> Result<()> {
        self.kill(service)
    }
    fn launched_at(&self) -> Option<std::time::Instant> {
        Some(self.launched)
    }
}
