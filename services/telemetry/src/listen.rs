//! A ground station's receiving end of the downlink: a UDP socket with a large receive
//! buffer that reports the kernel's own drop count, and per-APID accounting of what arrived
//! (packets, sequence-count gaps, the packets they stand for, repeats). `padnav tlm decode
//! --udp` and the tests read the downlink through it.
//!
//! Two counts of loss, each for what it can see: the kernel counts the datagrams it dropped
//! because this socket's buffer was full (`SO_RXQ_OVFL`, Linux); the sequence counts of each
//! APID show every packet lost anywhere (sender, network, buffer) as a gap, 14-bit counts
//! modulo 16384.

use crate::ccsds::SEQ_COUNT_MODULUS;
use std::collections::BTreeMap;
use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::os::fd::AsRawFd;
use std::time::Duration;

/// Receive buffer asked for: 64 MiB holds ~0.5 s of a fast run's full-rate downlink
/// (~1.2 M datagrams/s of ~150 octets with the kernel's per-datagram overhead).
pub const RCVBUF_BYTES: usize = 64 << 20;

/// A bound downlink receiver.
#[derive(Debug)]
pub struct Listener {
    socket: UdpSocket,
    local: SocketAddr,
    rcvbuf: usize,
    /// The kernel's drop counter is available (`SO_RXQ_OVFL` accepted).
    drops_known: bool,
    drops: u32,
}

fn setsockopt_int(fd: i32, level: i32, name: i32, v: i32) -> bool {
    // SAFETY: a plain int option on a socket we own.
    unsafe {
        libc::setsockopt(
            fd,
            level,
            name,
            (&v as *const i32).cast(),
            core::mem::size_of::<i32>() as libc::socklen_t,
        ) == 0
    }
}

/// The result of a system call that failed: nothing this time (`Ok(None)`) when the
/// error is `benign`, the error otherwise.
fn last_error_or_none<T>(benign: io::ErrorKind) -> io::Result<Option<T>> {
    let e = io::Error::last_os_error();
    if e.kind() == benign {
        Ok(None)
    } else {
        Err(e)
    }
}

fn getsockopt_int(fd: i32, level: i32, name: i32) -> Option<i32> {
    let mut v: i32 = 0;
    let mut len = core::mem::size_of::<i32>() as libc::socklen_t;
    // SAFETY: the kernel writes at most `len` bytes into `v`.
    let r = unsafe { libc::getsockopt(fd, level, name, (&mut v as *mut i32).cast(), &mut len) };
    (r == 0).then_some(v)
}

impl Listener {
    /// Bind `addr` (port 0: any free one), ask for [`RCVBUF_BYTES`] of receive buffer
    /// (`SO_RCVBUFFORCE` when allowed, else `SO_RCVBUF`, capped by `net.core.rmem_max`) and
    /// for the kernel's drop count.
    pub fn bind(addr: SocketAddr) -> io::Result<Listener> {
        let socket = UdpSocket::bind(addr)?;
        let fd = socket.as_raw_fd();
        let want = RCVBUF_BYTES as i32;
        if !setsockopt_int(fd, libc::SOL_SOCKET, libc::SO_RCVBUFFORCE, want) {
            let _ = setsockopt_int(fd, libc::SOL_SOCKET, libc::SO_RCVBUF, want);
        }
        // the kernel reports the doubled value it books (socket(7))
        let rcvbuf = getsockopt_int(fd, libc::SOL_SOCKET, libc::SO_RCVBUF).unwrap_or(0) as usize;
        let drops_known = setsockopt_int(fd, libc::SOL_SOCKET, libc::SO_RXQ_OVFL, 1);
        let local = socket.local_addr()?;
        Ok(Listener {
            socket,
            local,
            rcvbuf,
            drops_known,
            drops: 0,
        })
    }

    /// The address bound (with the port the kernel chose for port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// The receive buffer the kernel granted (bytes).
    pub fn rcvbuf_bytes(&self) -> usize {
        self.rcvbuf
    }

    /// Datagrams the kernel dropped for a full buffer so far (None where it does not say).
    pub fn kernel_drops(&self) -> Option<u32> {
        self.drops_known.then_some(self.drops)
    }

    /// Receive one datagram into `buf`, waiting at most `timeout`; `Ok(None)` on time-out.
    pub fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<Option<usize>> {
        let fd = self.socket.as_raw_fd();
        let mut pfd = libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        };
        let ms = timeout.as_millis().min(i32::MAX as u128) as i32;
        // SAFETY: one pollfd of a socket we own.
        let r = unsafe { libc::poll(&mut pfd, 1, ms) };
        if r < 0 {
            return last_error_or_none(io::ErrorKind::Interrupted);
        }
        if r == 0 {
            return Ok(None);
        }
        let mut iov = libc::iovec {
            iov_base: buf.as_mut_ptr().cast(),
            iov_len: buf.len(),
        };
        // room for one SO_RXQ_OVFL control message (a u32)
        let mut ctrl = [0u64; 8];
        // SAFETY: msghdr is plain data; zeroed then filled with pointers that outlive the call.
        let mut msg: libc::msghdr = unsafe { core::mem::zeroed() };
        msg.msg_iov = &mut iov;
        msg.msg_iovlen = 1;
        msg.msg_control = ctrl.as_mut_ptr().cast();
        msg.msg_controllen = core::mem::size_of_val(&ctrl) as _;
        // SAFETY: recvmsg writes into the iovec's buffer and the control buffer, within the
        // lengths given.
        let n = unsafe { libc::recvmsg(fd, &mut msg, libc::MSG_DONTWAIT) };
        if n < 0 {
            return last_error_or_none(io::ErrorKind::WouldBlock);
        }
        // SAFETY: walking the control messages the kernel wrote into `ctrl`, with libc's macros.
        unsafe {
            let mut c = libc::CMSG_FIRSTHDR(&msg);
            while !c.is_null() {
                if (*c).cmsg_level == libc::SOL_SOCKET && (*c).cmsg_type == libc::SO_RXQ_OVFL {
                    self.drops = core::ptr::read_unaligned(libc::CMSG_DATA(c).cast::<u32>());
                }
                c = libc::CMSG_NXTHDR(&msg, c);
            }
        }
        Ok(Some(n as usize))
    }
}

/// What arrived of one APID.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ApidCounts {
    pub packets: u64,
    /// Sequence-count jumps forward (each one or more packets lost).
    pub gaps: u64,
    /// Packets the gaps stand for.
    pub missing: u64,
    /// A count seen again or going back (a repeat, or a sender that restarted its counts).
    pub repeats: u64,
    last: Option<u16>,
}

impl ApidCounts {
    /// Account for a packet with count `c`: a jump forward of less than half the modulus is a
    /// gap, anything else a repeat.
    pub fn push(&mut self, c: u16) {
        self.packets += 1;
        if let Some(prev) = self.last {
            let step = (c + SEQ_COUNT_MODULUS - prev) % SEQ_COUNT_MODULUS;
            if step == 0 || step > SEQ_COUNT_MODULUS / 2 {
                self.repeats += 1;
            } else if step > 1 {
                self.gaps += 1;
                self.missing += u64::from(step - 1);
            }
        }
        self.last = Some(c);
    }
}

/// Per-APID accounting.
#[derive(Debug, Clone, Default)]
pub struct ApidStats {
    pub by_apid: BTreeMap<u16, ApidCounts>,
    /// Datagrams that were no valid packet.
    pub rejected: u64,
}

impl ApidStats {
    pub fn push(&mut self, apid: u16, count: u16) {
        self.by_apid.entry(apid).or_default().push(count);
    }

    /// The table `padnav tlm decode --udp` prints at the end.
    pub fn table(&self, kernel_drops: Option<u32>) -> String {
        use std::fmt::Write;
        let mut o = String::new();
        let _ = writeln!(
            o,
            "{:<8} {:<20} {:>10} {:>8} {:>10} {:>8}",
            "apid", "topic", "packets", "gaps", "missing", "repeats"
        );
        for (apid, c) in &self.by_apid {
            let topic = crate::ccsds::topic_of_apid(*apid).map_or("?", |t| t.name());
            let _ = writeln!(
                o,
                "{apid:#07x}  {topic:<20} {:>10} {:>8} {:>10} {:>8}",
                c.packets, c.gaps, c.missing, c.repeats
            );
        }
        let total: u64 = self.by_apid.values().map(|c| c.missing).sum();
        let _ = writeln!(
            o,
            "missing in all: {total} (sequence-count gaps); not packets: {}; dropped by this socket's full buffer: {}",
            self.rejected,
            kernel_drops.map_or("unknown (no SO_RXQ_OVFL)".to_string(), |d| d.to_string())
        );
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_repeats_and_the_wrap() {
        let mut c = ApidCounts::default();
        for k in [16_382u16, 16_383, 0, 3, 3, 4, 1] {
            c.push(k);
        }
        assert_eq!(c.packets, 7);
        assert_eq!((c.gaps, c.missing), (1, 2), "0 → 3 misses 1 and 2");
        assert_eq!(c.repeats, 2, "3 again, then 1 after 4");
    }

    #[test]
    fn a_flood_is_counted_by_the_kernel_and_the_buffer_is_large() {
        let mut l = Listener::bind("127.0.0.1:0".parse().unwrap()).unwrap();
        assert_ne!(l.local_addr().port(), 0);
        assert!(l.rcvbuf_bytes() >= 200 * 1024, "{}", l.rcvbuf_bytes());
        let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
        for k in 0..10u8 {
            tx.send_to(&[k; 100], l.local_addr()).unwrap();
        }
        let mut buf = [0u8; 2048];
        let mut got = 0;
        while let Some(n) = l.recv(&mut buf, Duration::from_millis(200)).unwrap() {
            assert_eq!(n, 100);
            got += 1;
        }
        assert_eq!(got, 10);
        assert_eq!(l.kernel_drops(), Some(0));
    }
}
