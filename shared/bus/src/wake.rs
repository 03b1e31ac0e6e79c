//! Sleeping on several subscriptions at once.
//!
//! Each subscriber owns its wake-up primitive: an iceoryx2 event `Listener` (a Unix datagram
//! socket plus a shared counting bit set) in [`crate::ipc`], a one-slot crossbeam "doorbell"
//! channel in [`crate::local`]. [`wait_any`] sleeps on all of them: `poll(2)` over the
//! listeners' file descriptors, or a crossbeam `Select` over the doorbells.

use core::time::Duration;
use std::os::fd::{AsRawFd, BorrowedFd};
use std::sync::atomic::{AtomicU8, Ordering};
use std::time::Instant;

use crossbeam::channel::{Receiver, Select};

use crate::{capped, limits, BusError};

/// How [`wait_any`] waits, for the whole process (set once by the service shell).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WaitMode {
    /// Sleep on the wake-up primitives (`poll(2)` on the listeners, or crossbeam `Select`).
    #[default]
    Event,
    /// Check every source in a loop, yielding the CPU between checks (`sched_yield`): no
    /// wake-up latency, one core busy per waiting process.
    Poll,
}

static WAIT_MODE: AtomicU8 = AtomicU8::new(0);

/// Set how [`wait_any`] waits in this process.
pub fn set_wait_mode(m: WaitMode) {
    WAIT_MODE.store(m as u8, Ordering::Relaxed);
}

/// How [`wait_any`] waits in this process.
pub fn wait_mode() -> WaitMode {
    match WAIT_MODE.load(Ordering::Relaxed) {
        1 => WaitMode::Poll,
        _ => WaitMode::Event,
    }
}

/// How a subscription can be slept on.
#[derive(Debug)]
pub enum WakeHandle<'a> {
    /// Readable when a publisher notified (iceoryx2 listener).
    Fd(BorrowedFd<'a>),
    /// Holds a token when a publisher notified (in-process doorbell).
    Bell(&'a Receiver<()>),
    /// Nothing to sleep on: a subscription that does not listen (`SubConfig::listen` false
    /// or after `Receive::stop_listening`). Publishers do not signal it; [`wait_any`] looks
    /// at its data before sleeping but is never woken by it.
    Never,
}

/// A subscription [`wait_any`] can sleep on. Implemented by every `Receive` port.
pub trait WakeSource {
    /// The primitive to sleep on.
    fn wake_handle(&self) -> WakeHandle<'_>;
    /// Whether a sample is ready to receive now.
    fn has_data(&self) -> Result<bool, BusError>;
    /// Consume pending notifications without blocking.
    fn clear_wake(&self) -> Result<(), BusError>;
}

/// Sleep until any source has data or was notified, at most `timeout`; `false` on timeout.
/// Pending notifications of every source are consumed before sleeping (whatever they
/// announced is visible to `has_data` then), so drain every source after a wake-up; the
/// notifications of the wake-up itself are consumed by the next call.
/// All sources must come from the same transport.
///
/// A source that does not listen ([`WakeHandle::Never`]) counts only in the data check
/// before sleeping: a sample it receives during the sleep does not wake the call. On such
/// sources alone `wait_any` is a plain sleep of `timeout` (returning `false`) unless one of
/// them already has data. [`WaitMode::Poll`] watches every source's data, listening or not.
pub fn wait_any(sources: &[&dyn WakeSource], timeout: Duration) -> Result<bool, BusError> {
    if sources.is_empty() || sources.len() > limits::MAX_WAIT_SOURCES {
        return Err(BusError::Config(format!(
            "wait_any on {} sources (1..={})",
            sources.len(),
            limits::MAX_WAIT_SOURCES
        )));
    }
    // consume stale notifications first: whatever they announced is visible to has_data
    // now, and anything published after this point notifies afresh
    for s in sources {
        s.clear_wake()?;
    }
    for s in sources {
        if s.has_data()? {
            return Ok(true);
        }
    }
    let timeout = capped(timeout);
    if wait_mode() == WaitMode::Poll {
        return poll_any(sources, timeout);
    }
    // the transport of the sources that can wake the call; none: nothing can
    let kind = sources.iter().find_map(|s| match s.wake_handle() {
        WakeHandle::Fd(_) => Some(true),
        WakeHandle::Bell(_) => Some(false),
        WakeHandle::Never => None,
    });
    let woken = match kind {
        None => {
            std::thread::sleep(timeout);
            false
        }
        Some(true) => poll_fds(sources, timeout)?,
        Some(false) => {
            let mut sel = Select::new();
            for s in sources {
                match s.wake_handle() {
                    WakeHandle::Bell(rx) => {
                        sel.recv(rx);
                    }
                    WakeHandle::Never => {}
                    WakeHandle::Fd(_) => return Err(mixed()),
                }
            }
            sel.ready_timeout(timeout).is_ok()
        }
    };
    // no clearing here: it would sit between the wake-up and the caller's receive, on the
    // latency path; the next call clears before it sleeps
    Ok(woken)
}

/// `poll(2)` over the listeners' descriptors; a source that does not listen takes a slot of
/// fd −1, which `poll` ignores (POSIX: "If the value of fd is less than 0, events shall be
/// ignored, and revents shall be set to 0").
fn poll_fds(sources: &[&dyn WakeSource], timeout: Duration) -> Result<bool, BusError> {
    let mut fds = [libc::pollfd {
        fd: -1,
        events: 0,
        revents: 0,
    }; limits::MAX_WAIT_SOURCES];
    for (slot, s) in fds.iter_mut().zip(sources) {
        match s.wake_handle() {
            WakeHandle::Fd(fd) => {
                slot.fd = fd.as_raw_fd();
                slot.events = libc::POLLIN;
            }
            WakeHandle::Never => {}
            WakeHandle::Bell(_) => return Err(mixed()),
        }
    }
    // ppoll: a nanosecond timeout (poll's milliseconds would put a phased wake-up up to
    // 1 ms late, onto another process's instant)
    let ts = libc::timespec {
        tv_sec: timeout.as_secs().min(i32::MAX as u64) as libc::time_t,
        tv_nsec: timeout.subsec_nanos() as libc::c_long,
    };
    // SAFETY: `fds` holds `sources.len()` initialised pollfd entries whose descriptors are
    // borrowed from listeners that outlive this call (or are -1); ppoll writes only
    // `revents`; `ts` outlives the call; a null sigmask leaves the signal mask alone.
    let rc = unsafe {
        libc::ppoll(
            fds.as_mut_ptr(),
            sources.len() as libc::nfds_t,
            &ts,
            core::ptr::null(),
        )
    };
    if rc < 0 {
        let err = std::io::Error::last_os_error();
        if err.kind() != std::io::ErrorKind::Interrupted {
            return Err(BusError::iox("wait_any", "poll", err));
        }
        Ok(false)
    } else {
        Ok(rc > 0)
    }
}

/// [`WaitMode::Poll`]: spin over `has_data`, yielding between rounds, until data or timeout.
fn poll_any(sources: &[&dyn WakeSource], timeout: Duration) -> Result<bool, BusError> {
    let start = Instant::now();
    loop {
        for s in sources {
            if s.has_data()? {
                // keep the listeners' queues short: publishers notify in either mode
                for s in sources {
                    s.clear_wake()?;
                }
                return Ok(true);
            }
        }
        if start.elapsed() >= timeout {
            return Ok(false);
        }
        std::thread::yield_now();
    }
}

fn mixed() -> BusError {
    BusError::Config("wait_any over sources of different transports".into())
}
