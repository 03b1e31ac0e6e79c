//! Real-time scheduling through the real processes (`padnav run --realtime`, issue 17):
//! each service runs at the policy and priority of its `[run.realtime]` as the kernel
//! reports them; where the kernel refuses, every service warns, names what was refused and
//! why, and the run goes on at normal priority; and a real-time run leaves normal tasks
//! their CPU.
//!
//! These need a host that grants `SCHED_FIFO` to the test (root, or `CAP_SYS_NICE`; this
//! machine and CI run as root): where it does not, they fail and say so, since they could
//! not check anything. No timing is asserted but the starvation bound, which is two orders
//! of magnitude above a normal wake-up; the latency figures are `padnav latency`'s.

use padnav_config::Scenario;
use padnav_runtime::realtime::sys;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{padnav, quiet_mission, run_summary, scenario_file, Scratch};

/// A 4 s mission (1 s coarse, 1 s fine, 2 s of flight): long enough to read every service's
/// scheduling from the kernel while it runs, in both phases.
fn short_mission() -> Scenario {
    quiet_mission(1.0, 2.0, 2.0)
}

/// `padnav run --realtime` on `sc`, output under the folder `<name>` of `scratch`
/// (returned with it); `pre` runs in the forked child before exec.
fn spawn_run(
    scratch: &Scratch,
    sc: &Scenario,
    name: &str,
    pre: Option<fn() -> std::io::Result<()>>,
) -> (Child, PathBuf) {
    let out = scratch.join(name);
    use std::os::unix::process::CommandExt;
    let mut c = padnav();
    c.args(["run", "--realtime", "--scenario"])
        .arg(scenario_file(scratch, sc, name))
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if let Some(f) = pre {
        // SAFETY: `f` makes only async-signal-safe system calls (prctl, setrlimit).
        unsafe { c.pre_exec(f) };
    }
    (c.spawn().expect("start padnav run"), out)
}

/// Ask `probe` every 10 ms until it gives its value; after 30 s, fail with what it said
/// last.
fn poll<T>(mut probe: impl FnMut() -> Result<T, String>) -> T {
    let t = Instant::now();
    loop {
        match probe() {
            Ok(v) => return v,
            Err(why) => assert!(t.elapsed() < Duration::from_secs(30), "{why}"),
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The run folder `padnav run --out dir` made (waits for it).
fn run_dir(dir: &Path) -> PathBuf {
    poll(|| {
        std::fs::read_dir(dir)
            .ok()
            .and_then(|rd| rd.flatten().map(|e| e.path()).find(|p| p.is_dir()))
            .ok_or_else(|| format!("no run folder in {}", dir.display()))
    })
}

/// Wait until every service wrote its scheduling record; service → pid.
fn wait_for_records(d: &Path) -> BTreeMap<String, u32> {
    poll(|| {
        let recs: BTreeMap<String, u32> = padnav_config::realtime::SERVICES
            .iter()
            .filter_map(|s| {
                let g = padnav_runtime::realtime::Granted::read(d, s).ok()??;
                Some((s.to_string(), g.pid))
            })
            .collect();
        if recs.len() == 4 {
            Ok(recs)
        } else {
            Err(format!("records so far in {}: {recs:?}", d.display()))
        }
    })
}

/// The policy (field 41) and real-time priority (field 40) of `/proc/<pid>/stat`: the
/// kernel's own view, read by another path than the services' `sched_getscheduler`.
fn proc_sched(pid: u32) -> (u32, u32) {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .unwrap_or_else(|e| panic!("/proc/{pid}/stat: {e} (did the service end early?)"));
    // the fields after the parenthesised command name start at field 3
    let f: Vec<&str> = stat
        .rsplit_once(')')
        .unwrap()
        .1
        .split_whitespace()
        .collect();
    (f[41 - 3].parse().unwrap(), f[40 - 3].parse().unwrap())
}

/// A field of `/proc/<pid>/status`.
fn proc_status(pid: u32, field: &str) -> String {
    let text = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix(field)?.strip_prefix(':'))
        .unwrap_or_else(|| panic!("{field} not in /proc/{pid}/status"))
        .trim()
        .to_string()
}

/// The test itself may take a real-time policy (else it cannot check the granted path).
fn assert_host_grants_realtime() {
    let r = std::thread::spawn(|| sys::set_scheduler(libc::SCHED_FIFO, 1))
        .join()
        .unwrap();
    assert!(
        r.is_ok(),
        "this host refuses SCHED_FIFO to the test ({r:?}): these tests need root or CAP_SYS_NICE"
    );
}

/// Each service runs at its configured policy and priority (and CPU, and with its memory
/// locked) as the kernel reports them, read from `/proc` while the run goes on; flightctl
/// stays at normal scheduling; the outcome prints it and the summary holds it.
#[test]
fn each_service_runs_at_its_configured_policy_and_priority() {
    assert_host_grants_realtime();
    let scratch = Scratch::new("rt");
    let mut sc = short_mission();
    // not the defaults, so the values can only come from the scenario; telemetry at 0 is
    // normal scheduling for that one service
    let rt = &mut sc.run.realtime;
    rt.priority.sensor = 43;
    rt.priority.alignment = 33;
    rt.priority.navigation = 32;
    rt.priority.telemetry = 0;
    rt.cpu.sensor = Some(0);
    let (run, out) = spawn_run(&scratch, &sc, "granted", None);
    let d = run_dir(&out);
    let pids = wait_for_records(&d);
    // service: (policy, priority)
    let want: BTreeMap<&str, (u32, u32)> = [
        ("sensor", (libc::SCHED_FIFO as u32, 43)),
        ("alignment", (libc::SCHED_FIFO as u32, 33)),
        ("navigation", (libc::SCHED_FIFO as u32, 32)),
        ("telemetry", (libc::SCHED_OTHER as u32, 0)),
    ]
    .into();
    for (s, pid) in &pids {
        let sched = want[s.as_str()];
        // `padnav service <name> …`, named padnav-<name> (15 bytes at most)
        let cmd = std::fs::read_to_string(format!("/proc/{pid}/cmdline")).unwrap();
        let args: Vec<&str> = cmd.split('\0').collect();
        assert_eq!(
            args.get(1..3),
            Some(&["service", s.as_str()][..]),
            "pid {pid} is {cmd}"
        );
        let comm = std::fs::read_to_string(format!("/proc/{pid}/comm")).unwrap();
        let name: String = format!("padnav-{s}").chars().take(15).collect();
        assert_eq!(comm.trim_end(), name, "pid {pid}'s process name");
        assert_eq!(
            proc_sched(*pid),
            sched,
            "{s} (pid {pid}): (policy, priority)"
        );
        let locked_kib: u64 = proc_status(*pid, "VmLck")
            .trim_end_matches(" kB")
            .parse()
            .unwrap();
        assert!(locked_kib > 0, "{s}: memory not locked");
    }
    assert_eq!(proc_status(pids["sensor"], "Cpus_allowed_list"), "0");
    assert_eq!(
        proc_sched(run.id()).0,
        libc::SCHED_OTHER as u32,
        "flightctl"
    );
    let o = run.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("scheduling (as the kernel reports it): sensor fifo 43, alignment fifo 33, navigation fifo 32, telemetry other; memory locked in 4 of 4; flightctl other"),
        "{stdout}"
    );
    assert!(!stdout.contains("refused"), "{stdout}");
    let r = &run_summary(&d)["realtime"];
    assert_eq!(
        (r["all_granted"].as_bool(), r["realtime_services"].as_u64()),
        (Some(true), Some(3))
    );
    assert_eq!(r["services"]["sensor"]["cpus"], "0");
}

/// `CAP_SYS_NICE` and `CAP_IPC_LOCK`, dropped from the bounding set in the forked
/// `padnav` before exec: after the exec neither it nor any service it starts holds them
/// (root's capabilities on exec are limited by the bounding set, and the set is inherited),
/// and `RLIMIT_RTPRIO` 0 and `RLIMIT_MEMLOCK` 64 KiB are set so the host's limits cannot
/// allow them either.
fn drop_realtime_privileges() -> std::io::Result<()> {
    for cap in [sys::CAP_SYS_NICE, sys::CAP_IPC_LOCK] {
        // SAFETY: prctl with integer arguments only.
        if unsafe { libc::prctl(libc::PR_CAPBSET_DROP, cap as libc::c_ulong, 0, 0, 0) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    for (res, v) in [(libc::RLIMIT_RTPRIO, 0), (libc::RLIMIT_MEMLOCK, 64 * 1024)] {
        let l = libc::rlimit {
            rlim_cur: v,
            rlim_max: v,
        };
        // SAFETY: `l` is a valid rlimit that outlives the call; lowering needs no privilege.
        if unsafe { libc::setrlimit(res, &l) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// The fallback, for real: without `CAP_SYS_NICE` and with `RLIMIT_RTPRIO` 0 the kernel
/// answers each service's `sched_setscheduler(SCHED_FIFO)` with EPERM; without
/// `CAP_IPC_LOCK` under a finite `RLIMIT_MEMLOCK` each service declines `mlockall` itself
/// (with `MCL_FUTURE`, every allocation past the limit would fail). What this checks: every
/// service warns naming what was refused and why, the kernel reports each at normal
/// scheduling, the run still ends well, and the outcome and the summary say so.
#[test]
fn refused_real_time_is_a_warning_and_the_run_goes_on_at_normal_priority() {
    let scratch = Scratch::new("rt");
    let sc = short_mission();
    let (run, out) = spawn_run(&scratch, &sc, "refused", Some(drop_realtime_privileges));
    let d = run_dir(&out);
    let pids = wait_for_records(&d);
    for (s, pid) in &pids {
        assert_eq!(
            proc_sched(*pid),
            (libc::SCHED_OTHER as u32, 0),
            "{s} (pid {pid})"
        );
        assert_eq!(proc_status(*pid, "VmLck"), "0 kB", "{s}");
    }
    let o = run.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "the run goes on: {stderr}");
    assert!(
        stdout.contains("scheduling (as the kernel reports it): sensor other, alignment other, navigation other, telemetry other; memory locked in 0 of 4"),
        "{stdout}"
    );
    for (s, prio) in [
        ("sensor", 50),
        ("alignment", 45),
        ("navigation", 45),
        ("telemetry", 10),
    ] {
        let policy = format!(
            "warning: {s}: fifo {prio} refused — sched_setscheduler: Operation not permitted (os error 1): CAP_SYS_NICE is not held and RLIMIT_RTPRIO is 0 (< {prio})"
        );
        assert!(stdout.contains(&policy), "no `{policy}` in {stdout}");
        let lock = format!(
            "warning: {s}: memory lock refused — not attempted: RLIMIT_MEMLOCK is 64 KiB and CAP_IPC_LOCK is not held"
        );
        assert!(stdout.contains(&lock), "no `{lock}` in {stdout}");
    }
    // each service warned on its own stderr too, as it started
    assert_eq!(stderr.matches("real time: fifo").count(), 4, "{stderr}");
    let j = run_summary(&d);
    let r = &j["realtime"];
    assert_eq!(
        (r["all_granted"].as_bool(), r["realtime_services"].as_u64()),
        (Some(false), Some(0))
    );
    assert!(r["services"]["navigation"]["refused"]
        .as_str()
        .unwrap()
        .contains("CAP_SYS_NICE"));
    // and it is the whole run: the navigation integrated every flight sample
    assert_eq!(
        j["navigation"]["states"].as_u64(),
        Some(sc.flight_samples())
    );
}

/// Per CPU, a thread at normal priority pinned to it, ticking on a 10 ms absolute grid:
/// the largest lateness of a tick (ns) while it ran.
struct Watchdog {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    threads: Vec<(u32, std::thread::JoinHandle<u64>)>,
}

impl Watchdog {
    fn start() -> Watchdog {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let threads = sys::affinity()
            .unwrap()
            .into_iter()
            .map(|cpu| {
                let stop = stop.clone();
                let h = std::thread::spawn(move || {
                    sys::set_affinity(cpu as usize).unwrap();
                    let period = 10_000_000;
                    let mut next = padnav_bus::clock::monotonic_ns() + period;
                    let mut worst = 0;
                    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                        padnav_bus::clock::sleep_until_ns(next).unwrap();
                        worst = worst.max(padnav_bus::clock::monotonic_ns().saturating_sub(next));
                        next += period;
                    }
                    worst
                });
                (cpu, h)
            })
            .collect();
        Watchdog { stop, threads }
    }

    /// Stop; the worst lateness per CPU (ms).
    fn finish(self) -> Vec<(u32, f64)> {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        self.threads
            .into_iter()
            .map(|(c, h)| (c, h.join().unwrap() as f64 * 1e-6))
            .collect()
    }
}

/// Starvation bound (ms): a normal thread that wakes on a 10 ms grid is seldom more than a
/// few ms late even beside a build on both cores; a task spinning at real-time priority
/// keeps it off its core for as long as it spins (up to the kernel's 950 ms in 1 s).
const STARVED_MS: f64 = 200.0;
/// The control's real-time spin (s): well past the bound.
const CONTROL_SPIN_S: f64 = 0.6;

/// A real-time run cannot starve the machine: on every CPU a watchdog at normal priority
/// keeps getting the CPU during a whole `padnav run --realtime` (no tick later than
/// [`STARVED_MS`]). First a control shows that the watchdog does see a real-time spin: a
/// `SCHED_FIFO` 1 process pinned to the first CPU, spinning for [`CONTROL_SPIN_S`], makes
/// that CPU's watchdog late by more than the bound (the kernel's real-time throttling
/// bounds the control itself). The control relies on the kernel leaving a starved normal
/// task starved for a while: real-time throttling (950 ms in 1 s here) and, since Linux 6.12,
/// the deferred fair server do; a kernel that served normal tasks at once would fail the
/// control, and the test with it, since it could then prove nothing.
#[test]
fn a_real_time_run_leaves_normal_tasks_their_cpu() {
    assert_host_grants_realtime();
    let cpus = sys::affinity().unwrap();
    // the control
    let wd = Watchdog::start();
    std::thread::sleep(Duration::from_millis(50));
    let spin = {
        use std::os::unix::process::CommandExt;
        let mut c = padnav();
        c.args(["busy-load", "--give-up-s", &CONTROL_SPIN_S.to_string()]);
        let cpu = cpus[0] as usize;
        // SAFETY: sched_setaffinity and sched_setscheduler in the forked child before exec,
        // system calls on the child itself with valid arguments.
        unsafe {
            c.pre_exec(move || {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_SET(cpu, &mut set);
                let p = libc::sched_param { sched_priority: 1 };
                if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0
                    || libc::sched_setscheduler(0, libc::SCHED_FIFO, &p) != 0
                {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            })
        };
        c.status().expect("the control's real-time spin")
    };
    assert!(spin.success());
    let control = wd.finish();
    assert!(
        control[0].1 > STARVED_MS,
        "the watchdog did not see a {CONTROL_SPIN_S} s real-time spin on CPU {}: {control:?}",
        cpus[0]
    );
    // the real-time run
    let scratch = Scratch::new("rt");
    let sc = short_mission();
    let wd = Watchdog::start();
    let (run, out) = spawn_run(&scratch, &sc, "starve", None);
    let o = run.wait_with_output().unwrap();
    let worst = wd.finish();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = &run_summary(&run_dir(&out))["realtime"];
    assert_eq!(
        r["realtime_services"].as_u64(),
        Some(4),
        "the run was real-time: {r}"
    );
    for (cpu, ms) in &worst {
        assert!(
            *ms < STARVED_MS,
            "CPU {cpu}: a normal-priority watchdog tick was {ms:.1} ms late during the real-time run: {worst:?}"
        );
    }
    eprintln!("worst watchdog lateness per CPU (ms): control {control:?}, real-time run {worst:?}");
}
