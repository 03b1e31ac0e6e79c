//! UDP downlink: one CCSDS space packet ([`crate::ccsds`]) per datagram, to a ground
//! system (Yamcs, OpenC3 COSMOS) at a configurable address, decimated per topic.
//!
//! Every packet carries the CUC time code of its message's sample instant
//! ([`crate::timecode::MissionClock`]) in its secondary header.
//!
//! The socket is non-blocking: a missing or slow ground station never stalls the 100 Hz
//! loop — a datagram the kernel will not take now is dropped, counted and logged (the
//! first error and then every power-of-two count, so a dead link does not flood the log).
//! The per-APID sequence count advances for every packet built, sent or not, so the ground
//! sees each drop as a gap. No allocation per send: packets are built in a reused buffer.

use crate::ccsds::{self, SeqCounters, MAX_PACKET_LEN};
use crate::timecode::MissionClock;
use padnav_messages::{Message, Topic};
use std::io;
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};

/// Default ground-station port: the one Yamcs' simulation example's `UdpTmDataLink` listens on.
pub const DEFAULT_PORT: u16 = 10015;
/// Default destination: this machine.
pub const DEFAULT_ADDR: SocketAddr =
    SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, DEFAULT_PORT));
/// Number of topics (index = topic id − 1).
pub const TOPICS: usize = Topic::ALL.len();

/// Counters of the downlink, per topic (index = topic id − 1).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DownlinkCounters {
    /// Messages handed to [`Downlink::send`].
    pub offered: [u64; TOPICS],
    /// Datagrams the kernel accepted.
    pub sent: [u64; TOPICS],
    /// Datagrams dropped on a send error (would block, unreachable, …) or encode error.
    pub send_errors: [u64; TOPICS],
}

impl DownlinkCounters {
    /// Total datagrams sent.
    pub fn sent_total(&self) -> u64 {
        self.sent.iter().sum()
    }
    /// Total send errors.
    pub fn send_errors_total(&self) -> u64 {
        self.send_errors.iter().sum()
    }
}

/// The UDP downlink.
#[derive(Debug)]
pub struct Downlink {
    socket: UdpSocket,
    dest: SocketAddr,
    /// Send every Nth message of a topic (the 1st, N+1th, …); 0 disables the topic.
    decimation: [u32; TOPICS],
    seq: SeqCounters,
    clock: MissionClock,
    counters: DownlinkCounters,
    buf: [u8; MAX_PACKET_LEN],
}

impl Downlink {
    /// A downlink to `dest` with `decimation[topic id − 1]` per topic (N: send every Nth
    /// message, starting with the first; 0: never), time-tagged by `clock`. Binds an
    /// ephemeral UDP port on the unspecified address of `dest`'s family and makes it
    /// non-blocking.
    pub fn new(
        dest: SocketAddr,
        decimation: [u32; TOPICS],
        clock: MissionClock,
    ) -> io::Result<Downlink> {
        let bind: SocketAddr = match dest {
            SocketAddr::V4(_) => (Ipv4Addr::UNSPECIFIED, 0).into(),
            SocketAddr::V6(_) => (std::net::Ipv6Addr::UNSPECIFIED, 0).into(),
        };
        let socket = UdpSocket::bind(bind)?;
        socket.set_nonblocking(true)?;
        Ok(Downlink {
            socket,
            dest,
            decimation,
            seq: SeqCounters::default(),
            clock,
            counters: DownlinkCounters::default(),
            buf: [0; MAX_PACKET_LEN],
        })
    }

    /// Destination address.
    pub fn dest(&self) -> SocketAddr {
        self.dest
    }

    /// Local address of the sending socket.
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Counters so far.
    pub fn counters(&self) -> &DownlinkCounters {
        &self.counters
    }

    /// Sequence count the next packet of `topic` will carry.
    pub fn next_seq_count(&self, topic: Topic) -> u16 {
        self.seq.peek(topic)
    }

    /// Offer one message: sent as one datagram if its topic's decimation selects it.
    /// Returns whether a datagram went out. Never blocks, never panics.
    pub fn send<M: Message>(&mut self, m: &M) -> bool {
        self.send_payload(M::TOPIC, bytemuck::bytes_of(m))
    }

    /// As [`Downlink::send`], for a payload given as its native `#[repr(C)]` bytes (e.g. a
    /// recording's record).
    pub fn send_payload(&mut self, topic: Topic, payload: &[u8]) -> bool {
        let i = ccsds::topic_index(topic);
        let n_th = self.counters.offered[i];
        self.counters.offered[i] += 1;
        let every = self.decimation[i];
        if every == 0 || !n_th.is_multiple_of(u64::from(every)) {
            return false;
        }
        let seq = self.seq.next(topic);
        let time = self.clock.cuc_of(topic, payload);
        let len = match ccsds::encode_payload(topic, payload, seq, time, &mut self.buf) {
            Ok(len) => len,
            Err(e) => {
                self.count_error(i, topic, &e);
                return false;
            }
        };
        match self.socket.send_to(&self.buf[..len], self.dest) {
            Ok(n) if n == len => {
                self.counters.sent[i] += 1;
                true
            }
            Ok(n) => {
                let e = io::Error::other(format!("short send: {n} of {len} bytes"));
                self.count_error(i, topic, &e);
                false
            }
            Err(e) => {
                self.count_error(i, topic, &e);
                false
            }
        }
    }

    fn count_error(&mut self, i: usize, topic: Topic, e: &dyn std::fmt::Display) {
        self.counters.send_errors[i] += 1;
        let total = self.counters.send_errors_total();
        if total.is_power_of_two() {
            tracing::warn!(
                "downlink to {}: {} packet dropped ({e}); {total} dropped so far",
                self.dest,
                topic.name()
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ccsds::tests::random_message;
    use padnav_messages::{ImuSample, NavState};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use std::time::Duration;

    #[test]
    fn loopback_two_topics_decimated_values_and_counts_continuous() {
        let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
        rx.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let mut decimation = [0u32; TOPICS];
        decimation[ccsds::topic_index(Topic::ImuSamples)] = 1;
        decimation[ccsds::topic_index(Topic::NavState)] = 3;
        let clock = MissionClock::new(1_797_638_400_000_000_000, 37, 10_000_000);
        let mut dl = Downlink::new(rx.local_addr().unwrap(), decimation, clock).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut imu_sent = Vec::new();
        let mut nav_sent = Vec::new();
        let mut heartbeat = padnav_messages::Heartbeat::default();
        heartbeat.seal();
        let mut buf = [0u8; 2048];
        let mut received = Vec::new();
        // 20 000 IMU messages: the 14-bit count wraps once on the wire
        let n = 20_000usize;
        rx.set_nonblocking(true).unwrap();
        for _ in 0..n {
            let s: ImuSample = random_message(&mut rng);
            assert!(dl.send(&s));
            imu_sent.push(s);
            let v: NavState = random_message(&mut rng);
            if dl.send(&v) {
                nav_sent.push(v);
            }
            // disabled topic: never sent
            assert!(!dl.send(&heartbeat));
            // drain as we go so the receive buffer never overflows
            while let Ok(len) = rx.recv(&mut buf) {
                received.push(buf[..len].to_vec());
            }
        }
        rx.set_nonblocking(false).unwrap();
        let expect = n + n.div_ceil(3);
        while received.len() < expect {
            let len = rx.recv(&mut buf).expect("downlink datagram within 5 s");
            received.push(buf[..len].to_vec());
        }
        let c = dl.counters();
        assert_eq!(c.send_errors_total(), 0);
        assert_eq!(c.sent[ccsds::topic_index(Topic::ImuSamples)], n as u64);
        assert_eq!(
            c.sent[ccsds::topic_index(Topic::NavState)],
            n.div_ceil(3) as u64
        );
        assert_eq!(c.sent[ccsds::topic_index(Topic::HealthHeartbeat)], 0);
        assert_eq!(
            c.offered[ccsds::topic_index(Topic::HealthHeartbeat)],
            n as u64
        );
        assert_eq!(nav_sent.len(), n.div_ceil(3));

        let (mut imu_rx, mut nav_rx) = (Vec::new(), Vec::new());
        let (mut imu_cnt, mut nav_cnt) = (Vec::new(), Vec::new());
        for d in &received {
            let p = ccsds::decode(d).unwrap();
            let native = match p.topic {
                Topic::ImuSamples => {
                    bytemuck::bytes_of(&p.message::<ImuSample>().unwrap()).to_vec()
                }
                _ => bytemuck::bytes_of(&p.message::<NavState>().unwrap()).to_vec(),
            };
            // the time code is the message's own instant
            assert_eq!(p.time, clock.cuc_of(p.topic, &native));
            match p.topic {
                Topic::ImuSamples => {
                    imu_rx.push(p.message::<ImuSample>().unwrap());
                    imu_cnt.push(p.seq_count);
                }
                Topic::NavState => {
                    nav_rx.push(p.message::<NavState>().unwrap());
                    nav_cnt.push(p.seq_count);
                }
                t => panic!("unexpected topic {t:?}"),
            }
        }
        // loopback UDP keeps order; values bit-identical (random bytes may be NaN)
        assert_eq!(imu_rx.len(), n);
        for (a, b) in imu_rx.iter().zip(&imu_sent) {
            assert_eq!(bytemuck::bytes_of(a), bytemuck::bytes_of(b));
            assert!(a.crc_ok());
        }
        for (a, b) in nav_rx.iter().zip(&nav_sent) {
            assert_eq!(bytemuck::bytes_of(a), bytemuck::bytes_of(b));
        }
        // sequence counts continuous per APID, modulo 2^14, from 0
        for cnt in [&imu_cnt, &nav_cnt] {
            assert_eq!(cnt[0], 0);
            for w in cnt.windows(2) {
                assert_eq!(w[1], (w[0] + 1) % ccsds::SEQ_COUNT_MODULUS);
            }
        }
        assert!(
            imu_cnt.contains(&16_383) && imu_cnt[16_384] == 0,
            "wrapped once"
        );
        assert_eq!(dl.next_seq_count(Topic::ImuSamples), (n % 16_384) as u16);
    }

    #[test]
    fn no_ground_station_never_blocks_or_panics() {
        // a port nobody listens on (bound then released): sends go out or are counted
        let port = UdpSocket::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap();
        let clock = MissionClock::new(0, 37, 10_000_000);
        let mut dl = Downlink::new(port, [1; TOPICS], clock).unwrap();
        let s = ImuSample::default();
        for _ in 0..1000 {
            dl.send(&s);
        }
        let c = dl.counters();
        assert_eq!(c.offered[0], 1000);
        assert_eq!(c.sent[0] + c.send_errors[0], 1000);
        // a payload of the wrong size is a counted error, not a panic
        assert!(!dl.send_payload(Topic::NavState, &[0u8; 3]));
        assert_eq!(
            dl.counters().send_errors[ccsds::topic_index(Topic::NavState)],
            1
        );
    }
}
