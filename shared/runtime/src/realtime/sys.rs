//! The Linux calls behind [`super::apply`], one `unsafe` block per libc call. Every call
//! acts on the calling thread (pid 0), so a thread of a bigger process (the bare hop of
//! `padnav latency`) can take settings that its process's other threads do not.

use std::io;

/// `CAP_IPC_LOCK` (linux/capability.h): lock memory beyond `RLIMIT_MEMLOCK`.
pub const CAP_IPC_LOCK: u32 = 14;
/// `CAP_SYS_NICE` (linux/capability.h): real-time policies beyond `RLIMIT_RTPRIO`.
pub const CAP_SYS_NICE: u32 = 23;

/// A scheduling policy as the kernel names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sched {
    /// `SCHED_OTHER`, `SCHED_FIFO`, `SCHED_RR`, … (without `SCHED_RESET_ON_FORK`).
    pub policy: libc::c_int,
    /// Children start at `SCHED_OTHER` (`SCHED_RESET_ON_FORK`).
    pub reset_on_fork: bool,
    /// `sched_param.sched_priority`: 1..=99 for the real-time policies, 0 otherwise.
    pub priority: i32,
}

/// The name of a kernel policy number, as `[run.realtime] policy` writes it.
pub fn policy_name(policy: libc::c_int) -> &'static str {
    match policy {
        libc::SCHED_OTHER => "other",
        libc::SCHED_FIFO => "fifo",
        libc::SCHED_RR => "rr",
        libc::SCHED_BATCH => "batch",
        libc::SCHED_IDLE => "idle",
        6 => "deadline", // SCHED_DEADLINE (linux/sched.h), not in every libc
        _ => "unknown",
    }
}

fn check(rc: libc::c_int) -> io::Result<libc::c_int> {
    if rc < 0 {
        Err(io::Error::last_os_error())
    } else {
        Ok(rc)
    }
}

/// Set the calling thread's policy and priority; children it forks start at normal
/// scheduling (`SCHED_RESET_ON_FORK`), so nothing a service starts inherits its priority.
pub fn set_scheduler(policy: libc::c_int, priority: i32) -> io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid sched_param that outlives the call; pid 0 is this thread.
    check(unsafe { libc::sched_setscheduler(0, policy | libc::SCHED_RESET_ON_FORK, &param) })
        .map(drop)
}

/// The scheduling of thread (or process) `pid`; 0 = the calling thread.
pub fn scheduler_of(pid: libc::pid_t) -> io::Result<Sched> {
    // SAFETY: plain syscall on a pid, no memory passed.
    let p = check(unsafe { libc::sched_getscheduler(pid) })?;
    let mut param = libc::sched_param { sched_priority: 0 };
    // SAFETY: `param` is a valid, writable sched_param for the duration of the call.
    check(unsafe { libc::sched_getparam(pid, &mut param) })?;
    Ok(Sched {
        policy: p & !libc::SCHED_RESET_ON_FORK,
        reset_on_fork: p & libc::SCHED_RESET_ON_FORK != 0,
        priority: param.sched_priority,
    })
}

/// Let the calling thread run on `cpu` only.
pub fn set_affinity(cpu: usize) -> io::Result<()> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(io::Error::from_raw_os_error(libc::EINVAL));
    }
    // SAFETY: cpu_set_t is plain bits; all-zero is the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `cpu` < CPU_SETSIZE, checked above; CPU_SET writes inside `set`.
    unsafe { libc::CPU_SET(cpu, &mut set) };
    // SAFETY: `set` is a valid cpu_set_t of the size passed; pid 0 is this thread.
    check(unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) })
        .map(drop)
}

/// The CPUs the calling thread may run on, ascending.
pub fn affinity() -> io::Result<Vec<u32>> {
    // SAFETY: cpu_set_t is plain bits; all-zero is the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `set` is a valid, writable cpu_set_t of the size passed; pid 0 is this thread.
    check(unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) })?;
    Ok((0..libc::CPU_SETSIZE as usize)
        // SAFETY: every index is < CPU_SETSIZE; CPU_ISSET only reads `set`.
        .filter(|&c| unsafe { libc::CPU_ISSET(c, &set) })
        .map(|c| c as u32)
        .collect())
}

/// Lock every page of the process now and every page mapped later (the whole process, not
/// only this thread).
pub fn lock_all_memory() -> io::Result<()> {
    // SAFETY: no memory passed; the flags are the two documented ones.
    check(unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) }).map(drop)
}

/// The soft limit of a resource (`u64::MAX` = unlimited).
pub fn soft_limit(resource: libc::__rlimit_resource_t) -> io::Result<u64> {
    let mut r = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: `r` is a valid, writable rlimit for the duration of the call.
    check(unsafe { libc::getrlimit(resource, &mut r) })?;
    Ok(if r.rlim_cur == libc::RLIM_INFINITY {
        u64::MAX
    } else {
        r.rlim_cur
    })
}

/// The calling thread's timer slack (ns).
pub fn timer_slack_ns() -> io::Result<u64> {
    // SAFETY: PR_GET_TIMERSLACK takes no pointer and returns the slack.
    check(unsafe { libc::prctl(libc::PR_GET_TIMERSLACK, 0, 0, 0, 0) }).map(|v| v as u64)
}

/// A field of `/proc/thread-self/status` (`CapEff`, `VmLck`, …): its first word.
fn status_field(name: &str) -> Option<String> {
    let text = std::fs::read_to_string("/proc/thread-self/status").ok()?;
    text.lines()
        .find_map(|l| l.strip_prefix(name)?.strip_prefix(':'))
        .and_then(|v| v.split_whitespace().next())
        .map(str::to_string)
}

/// Whether the calling thread holds capability `cap` in its effective set; `None` if the
/// kernel does not say.
pub fn has_capability(cap: u32) -> Option<bool> {
    let hex = status_field("CapEff")?;
    let bits = u64::from_str_radix(&hex, 16).ok()?;
    Some((bits >> cap) & 1 == 1)
}

/// Memory locked by the process (`VmLck`, KiB).
pub fn locked_kib() -> Option<u64> {
    status_field("VmLck")?.parse().ok()
}

/// Size of the main thread's stack mapping (`VmStk`, KiB).
pub fn stack_kib() -> Option<u64> {
    status_field("VmStk")?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_back_what_the_kernel_holds() {
        let s = scheduler_of(0).unwrap();
        assert!(!policy_name(s.policy).is_empty());
        let cpus = affinity().unwrap();
        assert!(!cpus.is_empty());
        assert!(timer_slack_ns().unwrap() > 0);
        assert!(soft_limit(libc::RLIMIT_MEMLOCK).is_ok());
        assert!(has_capability(CAP_SYS_NICE).is_some());
        assert!(stack_kib().unwrap_or(0) > 0);
        // pinning to a CPU this thread may already use reads back as exactly that CPU
        let first = cpus[0];
        let t = std::thread::spawn(move || {
            set_affinity(first as usize).unwrap();
            affinity().unwrap()
        });
        assert_eq!(t.join().unwrap(), vec![first]);
        assert!(set_affinity(libc::CPU_SETSIZE as usize).is_err());
    }
}
