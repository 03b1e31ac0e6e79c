//! Background load for `padnav latency --load N`: N busy processes at normal priority
//! (`SCHED_OTHER`, whatever `padnav` itself runs at), each a `padnav busy-load` spinning on
//! arithmetic, alive for the measurement and always ended: dropping [`BusyLoad`] kills and
//! reaps them (the error paths and Ctrl-C included: `padnav latency` returns through its
//! drop), and each dies with its parent (`PR_SET_PDEATHSIG`) if `padnav` is killed.

use anyhow::{bail, Context, Result};
use std::process::{Child, Command, Stdio};
use std::time::Instant;

/// A load process ends itself after this many times the planned run, plus
/// [`SELF_END_MARGIN_S`]: a fail-safe only, if neither the parent's kill nor its death
/// signal reached it.
const SELF_END_FACTOR: f64 = 2.0;
/// Margin of the fail-safe (s): longer than any start-up and shutdown of a run.
const SELF_END_MARGIN_S: f64 = 300.0;
/// Most load processes `padnav latency --load` starts: 32 per core of a 2-core host is far
/// past "busy".
pub const MAX_LOAD: usize = 64;

/// Running load processes; killed and reaped on drop.
pub struct BusyLoad {
    children: Vec<Child>,
    started: Instant,
}

/// What the load did over the run, from the kernel's accounting.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LoadReport {
    pub processes: usize,
    /// CPU time the load processes used (s, user + system, `/proc/<pid>/stat`).
    pub cpu_s: f64,
    /// From their start to the end of the run (s).
    pub wall_s: f64,
}

impl LoadReport {
    /// `load: 8 busy processes at normal priority used 95.1 s of CPU in 61.0 s (1.56 of 2 CPUs)`.
    pub fn line(&self) -> String {
        let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
        format!(
            "load: {} busy processes at normal priority used {:.1} s of CPU in {:.1} s ({:.2} of {cpus} CPUs)",
            self.processes,
            self.cpu_s,
            self.wall_s,
            self.cpu_s / self.wall_s.max(1e-9)
        )
    }
}

/// User + system CPU time of a live process (s).
fn cpu_s(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // utime and stime are the 14th and 15th fields; the command name before them is
    // parenthesised and may hold spaces
    let mut f = stat.rsplit_once(')')?.1.split_whitespace().skip(11);
    let ticks: u64 = f.next()?.parse::<u64>().ok()? + f.next()?.parse::<u64>().ok()?;
    // SAFETY: sysconf reads a system constant.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    (hz > 0).then(|| ticks as f64 / hz as f64)
}

impl BusyLoad {
    /// Start `n` load processes meant to run for about `seconds`.
    pub fn start(n: usize, seconds: f64) -> Result<BusyLoad> {
        use std::os::unix::process::CommandExt;
        let exe = std::env::current_exe().context("locating the padnav executable")?;
        let give_up_s = seconds * SELF_END_FACTOR + SELF_END_MARGIN_S;
        let mut load = BusyLoad {
            children: Vec::with_capacity(n),
            started: Instant::now(),
        };
        for _ in 0..n {
            let mut c = Command::new(&exe);
            c.args(["busy-load", "--give-up-s", &format!("{give_up_s:.0}")])
                .stdin(Stdio::null())
                .stdout(Stdio::null());
            // SAFETY: prctl and sched_setscheduler in the forked child before exec, both
            // async-signal-safe system calls on the child itself.
            unsafe {
                c.pre_exec(|| {
                    // die with padnav latency: a killed measurement leaves no load behind
                    libc::prctl(
                        libc::PR_SET_PDEATHSIG,
                        libc::SIGKILL as libc::c_ulong,
                        0,
                        0,
                        0,
                    );
                    // normal priority whatever padnav was started at
                    let p = libc::sched_param { sched_priority: 0 };
                    if libc::sched_setscheduler(0, libc::SCHED_OTHER, &p) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    Ok(())
                });
            }
            // on an error the load started so far is ended by the drop
            load.children
                .push(c.spawn().context("starting a busy-load process")?);
        }
        Ok(load)
    }

    /// Check that every load process ran to now, and what it used; an error if one ended
    /// early (then the measurement was not under the load it names).
    pub fn report(&mut self) -> Result<LoadReport> {
        let mut cpu = 0.0;
        for c in &mut self.children {
            if let Some(s) = c.try_wait().context("checking a busy-load process")? {
                bail!(
                    "busy-load process {} ended during the run ({s}): the measurement is not under the load asked for",
                    c.id()
                );
            }
            cpu += cpu_s(c.id())
                .with_context(|| format!("reading the CPU time of busy-load process {}", c.id()))?;
        }
        Ok(LoadReport {
            processes: self.children.len(),
            cpu_s: cpu,
            wall_s: self.started.elapsed().as_secs_f64(),
        })
    }
}

impl Drop for BusyLoad {
    fn drop(&mut self) {
        for c in &mut self.children {
            let _ = c.kill();
        }
        for c in &mut self.children {
            let _ = c.wait();
        }
    }
}

/// `padnav busy-load`: spin on arithmetic until `give_up_s` has passed (a fail-safe: the
/// parent kills it long before).
pub fn busy_loop(give_up_s: f64) -> Result<()> {
    let end = Instant::now() + std::time::Duration::from_secs_f64(give_up_s.clamp(0.01, 1e7));
    let mut x = 1u64;
    while Instant::now() < end {
        // ~10⁵ multiply-adds (Knuth's MMIX LCG) between clock reads: the clock is not the load
        for _ in 0..100_000 {
            x = std::hint::black_box(x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn cpu_time_of_this_process_reads() {
        assert!(super::cpu_s(std::process::id()).is_some());
    }
}
