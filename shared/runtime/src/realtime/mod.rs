//! Real-time scheduling of a service (ARCHITECTURE.md "Real time", `[run.realtime]`):
//! each service process applies its own settings at start, before it creates any port, and
//! reports what the kernel granted.
//!
//! In order ([`apply`]):
//! 1. **memory**: `mlockall(MCL_CURRENT | MCL_FUTURE)` — every page mapped now is made
//!    resident and locked, and every later mapping (the node's buffers, the iceoryx2 shared
//!    memory, heap growth) is populated when it is made, at start, so the 100 Hz path takes no
//!    page fault; then the stack is prefaulted ([`STACK_PREFAULT_BYTES`]), the one mapping
//!    that grows by faults. Refused up front where it cannot be safe: without `CAP_IPC_LOCK`
//!    under a finite `RLIMIT_MEMLOCK` every later allocation past the limit would fail;
//! 2. **timer slack** [`TIMER_SLACK_NS`] (`PR_SET_TIMERSLACK`);
//! 3. **CPU affinity**, when `cpu.<service>` names one;
//! 4. **policy and priority** (`sched_setscheduler`, with `SCHED_RESET_ON_FORK`), last, so the
//!    start-up work above runs at normal priority.
//!
//! Whatever the kernel refuses (no `CAP_SYS_NICE` and `RLIMIT_RTPRIO` 0, no real-time
//! runtime in the cgroup, a CPU the host does not have, the memory lock) is a warning that
//! names it and why, and the service goes on with what it has: never a failure, never
//! silent. The record ([`Granted`], `realtime-<service>.json` in the run folder) holds what
//! the kernel reports *after* the calls, not what was asked; [`RunScheduling`] reads the
//! run's records back for the summary.
//!
//! Nothing waits by spinning at real-time priority: the node loops sleep in `ppoll` or
//! `clock_nanosleep`; a blocked publisher retries without sleeping for at most 20 µs
//! (`padnav_bus::ipc`), then sleeps between retries; `[run] wait = "poll"`, a `sched_yield`
//! spin, is refused with a real-time policy (`padnav_plan::realtime`).

mod granted;
mod summary;
pub mod sys;

pub use granted::{file_name, Granted, Refusal};
pub use summary::{RunScheduling, ServiceScheduling};

use padnav_plan::{Realtime, SchedPolicy};
use serde::{Deserialize, Serialize};

/// Stack prefaulted at start (bytes): a service's stack mapping measured 284–376 KiB in a
/// real-time run (`VmStk`, idle machine, before this module), most of it the iceoryx2 port
/// creation; 512 KiB covers it with room, and stays far inside the 8 MiB default stack limit.
pub const STACK_PREFAULT_BYTES: usize = 512 * 1024;
/// Timer slack of every service thread in real time (ns): 1 ns is none; the default 50 µs
/// dominated the sensor's sleep lateness (padnav_runtime::pacing). The kernel gives threads
/// at a real-time policy no slack anyway: this is for the fallback at normal priority.
pub const TIMER_SLACK_NS: u64 = 1;

/// What a service asks of the kernel, from `[run.realtime]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Request {
    /// `fifo`, `rr` or `other` (a priority of 0 asks for `other`).
    pub policy: SchedPolicy,
    /// 1..=99 for `fifo`/`rr`; 0 for `other`.
    pub priority: u32,
    pub lock_memory: bool,
    /// The one CPU to run on, if any.
    pub cpu: Option<u32>,
}

impl Request {
    /// The request of `service` (`sensor`, `alignment`, `navigation`, `telemetry`).
    pub fn for_service(rt: &Realtime, service: &str) -> Request {
        let priority = rt.priority_of(service).clamp(0, i64::from(u32::MAX)) as u32;
        let policy = if priority == 0 {
            SchedPolicy::Other
        } else {
            rt.policy
        };
        Request {
            policy,
            priority: if policy == SchedPolicy::Other {
                0
            } else {
                priority
            },
            lock_memory: rt.lock_memory,
            cpu: rt
                .cpu_of(service)
                .map(|c| c.clamp(0, i64::from(u32::MAX)) as u32),
        }
    }

    /// Normal scheduling, no memory lock, any CPU (`padnav latency --no-rt`, a fast run).
    pub fn normal() -> Request {
        Request {
            policy: SchedPolicy::Other,
            priority: 0,
            lock_memory: false,
            cpu: None,
        }
    }

    /// `fifo 50, memory locked, CPU 1` — the request in words.
    pub fn describe(&self) -> String {
        let mut s = match self.policy {
            SchedPolicy::Other => "other".to_string(),
            p => format!("{} {}", p.name(), self.priority),
        };
        if self.lock_memory {
            s += ", memory locked";
        }
        if let Some(c) = self.cpu {
            s += &format!(", CPU {c}");
        }
        s
    }
}

fn kernel_policy(p: SchedPolicy) -> libc::c_int {
    match p {
        SchedPolicy::Fifo => libc::SCHED_FIFO,
        SchedPolicy::Rr => libc::SCHED_RR,
        SchedPolicy::Other => libc::SCHED_OTHER,
    }
}

/// Why the memory must not be locked here, if it must not: without `CAP_IPC_LOCK` the
/// kernel enforces `RLIMIT_MEMLOCK`, and with `MCL_FUTURE` every mapping past it (a
/// `malloc`, a shared-memory segment) would fail.
fn memory_lock_blocker() -> Option<String> {
    if sys::has_capability(sys::CAP_IPC_LOCK) == Some(true) {
        return None;
    }
    match sys::soft_limit(libc::RLIMIT_MEMLOCK) {
        Ok(u64::MAX) => None,
        Ok(limit) => Some(format!(
            "not attempted: RLIMIT_MEMLOCK is {} KiB and CAP_IPC_LOCK is not held; with MCL_FUTURE every allocation past the limit would fail (raise it: `ulimit -l unlimited`, or grant CAP_IPC_LOCK)",
            limit / 1024
        )),
        Err(e) => Some(format!("not attempted: getrlimit(RLIMIT_MEMLOCK): {e}")),
    }
}

/// Why a real-time policy was refused, in the host's terms.
fn explain_scheduler_error(e: &std::io::Error, priority: u32) -> String {
    if e.raw_os_error() != Some(libc::EPERM) {
        return format!("sched_setscheduler: {e}");
    }
    let rtprio = sys::soft_limit(libc::RLIMIT_RTPRIO).unwrap_or(0);
    match sys::has_capability(sys::CAP_SYS_NICE) {
        Some(true) => format!(
            "sched_setscheduler: {e}, although CAP_SYS_NICE is held: the cgroup may grant no real-time runtime (cpu.rt_runtime_us)"
        ),
        _ if rtprio >= u64::from(priority) => format!(
            "sched_setscheduler: {e} (RLIMIT_RTPRIO {rtprio} would allow priority {priority}: the cgroup may grant no real-time runtime)"
        ),
        _ => format!(
            "sched_setscheduler: {e}: CAP_SYS_NICE is not held and RLIMIT_RTPRIO is {rtprio} (< {priority}); grant it with `setcap cap_sys_nice+ep`, a limits.conf `rtprio` entry, or run as root"
        ),
    }
}

/// Touch the stack down to [`STACK_PREFAULT_BYTES`] below here (at most half the stack
/// limit), so its pages are mapped (and locked, after `mlockall`) before the 100 Hz path.
/// Returns the bytes touched.
#[inline(never)]
fn prefault_stack() -> usize {
    let limit = sys::soft_limit(libc::RLIMIT_STACK).unwrap_or(0);
    if limit / 2 < STACK_PREFAULT_BYTES as u64 {
        return 0;
    }
    let mut stack = [0u8; STACK_PREFAULT_BYTES];
    // the zeroing cannot be elided: the array escapes
    std::hint::black_box(&mut stack);
    STACK_PREFAULT_BYTES
}

/// Apply `req` to the calling thread (and, for the memory lock, its process) on behalf of
/// `service`, and return what the kernel reports afterwards. Never fails: every refusal is in
/// [`Granted::refused`] with its reason.
pub fn apply(service: &str, req: &Request) -> Granted {
    let mut refused = Vec::new();
    let mut memory_locked = false;
    if req.lock_memory {
        match memory_lock_blocker() {
            Some(why) => refused.push(Refusal::new("memory lock", why)),
            None => match sys::lock_all_memory() {
                Ok(()) => memory_locked = true,
                Err(e) => refused.push(Refusal::new(
                    "memory lock",
                    format!("mlockall(MCL_CURRENT | MCL_FUTURE): {e}"),
                )),
            },
        }
    }
    let stack_prefault_bytes = prefault_stack();
    if let Err(e) = padnav_bus::clock::set_timer_slack_ns(TIMER_SLACK_NS) {
        refused.push(Refusal::new(
            &format!("timer slack {TIMER_SLACK_NS} ns"),
            e.to_string(),
        ));
    }
    if let Some(cpu) = req.cpu {
        if let Err(e) = sys::set_affinity(cpu as usize) {
            let allowed = sys::affinity()
                .map(|c| cpu_list(&c))
                .unwrap_or_else(|_| "?".into());
            refused.push(Refusal::new(
                &format!("CPU {cpu}"),
                format!("sched_setaffinity: {e}; this thread may run on CPUs {allowed}"),
            ));
        }
    }
    let want = kernel_policy(req.policy);
    if let Err(e) = sys::set_scheduler(want, req.priority as i32) {
        refused.push(Refusal::new(
            &format!("{} {}", req.policy.name(), req.priority),
            explain_scheduler_error(&e, req.priority),
        ));
    }
    let sched = sys::scheduler_of(0);
    if let Ok(s) = &sched {
        let asked = format!("{} {}", req.policy.name(), req.priority);
        let got_it = s.policy == want && s.priority == req.priority as i32;
        if !got_it && !refused.iter().any(|r| r.what == asked) {
            refused.push(Refusal::new(
                &asked,
                format!(
                    "the kernel reports {} {} after the call",
                    sys::policy_name(s.policy),
                    s.priority
                ),
            ));
        }
    }
    Granted {
        service: service.to_string(),
        pid: std::process::id(),
        requested: *req,
        policy: sched
            .as_ref()
            .map_or("unknown", |s| sys::policy_name(s.policy))
            .to_string(),
        priority: sched.as_ref().map_or(0, |s| s.priority),
        reset_on_fork: sched.as_ref().is_ok_and(|s| s.reset_on_fork),
        memory_locked,
        locked_kib: sys::locked_kib(),
        stack_prefault_kib: (stack_prefault_bytes / 1024) as u64,
        stack_kib: sys::stack_kib(),
        cpus: sys::affinity().unwrap_or_default(),
        timer_slack_ns: sys::timer_slack_ns().ok(),
        refused,
    }
}

/// `0-1,3`: a CPU list as `/sys/devices/system/cpu/online` writes it.
pub fn cpu_list(cpus: &[u32]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < cpus.len() {
        let mut j = i;
        while j + 1 < cpus.len() && cpus[j + 1] == cpus[j] + 1 {
            j += 1;
        }
        out.push(if j == i {
            cpus[i].to_string()
        } else {
            format!("{}-{}", cpus[i], cpus[j])
        });
        i = j + 1;
    }
    out.join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_follow_the_table() {
        let mut rt = Realtime::default();
        rt.cpu.navigation = Some(1);
        let s = Request::for_service(&rt, "sensor");
        assert_eq!(
            (s.policy, s.priority, s.lock_memory, s.cpu),
            (SchedPolicy::Fifo, 50, true, None)
        );
        assert_eq!(Request::for_service(&rt, "navigation").cpu, Some(1));
        assert_eq!(s.describe(), "fifo 50, memory locked");
        rt.priority.telemetry = 0;
        let t = Request::for_service(&rt, "telemetry");
        assert_eq!((t.policy, t.priority), (SchedPolicy::Other, 0));
        rt.policy = SchedPolicy::Other;
        assert_eq!(Request::for_service(&rt, "sensor").priority, 0);
    }

    #[test]
    fn cpu_lists_are_ranges() {
        assert_eq!(cpu_list(&[0, 1]), "0-1");
        assert_eq!(cpu_list(&[0, 2, 3, 4, 7]), "0,2-4,7");
        assert_eq!(cpu_list(&[]), "");
    }

    /// Normal scheduling on a thread of its own: always granted, and read back as asked.
    #[test]
    fn normal_scheduling_is_granted_and_read_back() {
        let g = std::thread::spawn(|| apply("test", &Request::normal()))
            .join()
            .unwrap();
        assert!(g.refused.is_empty(), "{:?}", g.refused);
        assert_eq!((g.policy.as_str(), g.priority), ("other", 0));
        assert!(g.reset_on_fork && !g.memory_locked);
        assert_eq!(g.timer_slack_ns, Some(TIMER_SLACK_NS));
        assert_eq!(g.stack_prefault_kib as usize, STACK_PREFAULT_BYTES / 1024);
    }
}
