//! Every topic and payload of padnav, declared once ([`topics`]): the Rust types, the
//! field schema ([`schema`]), who publishes and subscribes ([`Topic::publishers`],
//! [`Topic::subscribers`]), the rate and the delivery class all follow from one entry per
//! topic. Enumerations and bit fields are declared once in [`status`].
//!
//! Each payload is `#[repr(C)]`, fixed size, without pointers or padding (`bytemuck::Pod`
//! proves the latter at compile time), zero-copy sendable through iceoryx2 shared memory,
//! and starts with the common [`Header`].

#[macro_use]
mod declare;
pub mod imu;
pub mod schema;
pub mod seq;
pub mod status;
mod topics;

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
pub use topics::*;

/// The common header every payload starts with.
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[repr(C)]
pub struct Header {
    /// Per-topic sequence number, +1 per published message from 0 (gaps are detectable).
    pub seq: u64,
    /// The IMU sample (its `ImuSample::header.seq`) this message derives from.
    pub sample_seq: u64,
    /// Mission time of that IMU sample (ns since sensor power-on).
    pub t_sample_ns: i64,
    /// Monotonic clock at publish (ns, `CLOCK_MONOTONIC`); 0 in-process when not stamped.
    pub t_pub_ns: u64,
    /// Monotonic clock (ns, `CLOCK_MONOTONIC`) when the publisher had this message's input in
    /// hand: for a derived message (alignment, navigation), when it received the IMU sample
    /// `sample_seq`; for the sensor's samples in real time, the sample's release deadline.
    /// 0 when not stamped (fast-mode sensor, in-process). With `t_pub_ns` and the receive
    /// times this gives every hop's latency and every service's compute time.
    pub t_in_ns: u64,
    /// CRC-32 (IEEE 802.3) over the whole payload with this field set to 0.
    pub crc: u32,
    /// Status/validity bits, see [`status`].
    pub status: u32,
}

impl Header {
    /// A valid message's header (status [`status::VALID`]): sequence number `seq` on its
    /// topic, derived from IMU sample `sample_seq` at mission time `t_sample_ns`; not yet
    /// stamped or sealed.
    pub const fn valid(seq: u64, sample_seq: u64, t_sample_ns: i64) -> Header {
        Header {
            seq,
            sample_seq,
            t_sample_ns,
            t_pub_ns: 0,
            t_in_ns: 0,
            crc: 0,
            status: status::VALID,
        }
    }
}

/// A payload type that travels on a topic.
pub trait Message: Pod + ZeroCopySend + core::fmt::Debug + Send + 'static {
    /// The topic this payload is published on.
    const TOPIC: Topic;
    /// The common header.
    fn header(&self) -> &Header;
    /// The common header, mutable.
    fn header_mut(&mut self) -> &mut Header;

    /// CRC-32 over the payload bytes with `header.crc` zeroed.
    fn compute_crc(&self) -> u32 {
        let mut copy = *self;
        copy.header_mut().crc = 0;
        crc32fast::hash(bytemuck::bytes_of(&copy))
    }
    /// Stamp the CRC (call last, after every other field is set).
    fn seal(&mut self) {
        let c = self.compute_crc();
        self.header_mut().crc = c;
    }
    /// Whether the stored CRC matches the payload.
    fn crc_ok(&self) -> bool {
        self.compute_crc() == self.header().crc
    }
}

/// A message whose CRC was checked: [`Intact::check`] is the only way to make one, so a
/// consumer handed one does not check it again (one CRC per sample on a node's path: the
/// topic watch checks, the logic after it takes the `Intact`).
#[derive(Debug, Clone, Copy)]
pub struct Intact<'a, M>(&'a M);

impl<'a, M: Message> Intact<'a, M> {
    /// `Some` when `m`'s stored CRC matches its payload.
    pub fn check(m: &'a M) -> Option<Self> {
        m.crc_ok().then_some(Intact(m))
    }
}

impl<M> core::ops::Deref for Intact<'_, M> {
    type Target = M;
    fn deref(&self) -> &M {
        self.0
    }
}

/// The CRC check of a payload known only as bytes (a recording, a packet): the header's
/// `crc` field (CRC-32 over the payload with the field zeroed) against the bytes; `false`
/// for a payload shorter than the header.
pub fn raw_crc_ok(payload: &[u8]) -> bool {
    let at = core::mem::offset_of!(Header, crc);
    if payload.len() < core::mem::size_of::<Header>() {
        return false;
    }
    let stored = u32::from_le_bytes([
        payload[at],
        payload[at + 1],
        payload[at + 2],
        payload[at + 3],
    ]);
    let mut h = crc32fast::Hasher::new();
    h.update(&payload[..at]);
    h.update(&[0; 4]);
    h.update(&payload[at + 4..]);
    h.finalize() == stored
}

/// The `header.seq` of a payload known only as bytes (`None` if shorter than the header).
pub fn raw_seq(payload: &[u8]) -> Option<u64> {
    let b: [u8; 8] = payload.get(..8)?.try_into().ok()?;
    Some(u64::from_le_bytes(b))
}

/// How a topic's messages travel (the publishers' and subscribers' port configuration
/// follows from it: `padnav_runtime::data_pub` and friends).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delivery {
    /// A stream, every sample: lossless back-pressure in fast mode, batched wake-ups.
    Data,
    /// Low-rate, must-arrive: lossless, every message wakes its subscribers.
    Event,
    /// Never blocks, never required: dropped when a buffer is full.
    Heartbeat,
    /// The sequencer's commands: lossless, every message wakes; delivery is checked by the
    /// run's handshake, not per message.
    Command,
}

/// Everything about a topic, from its one declaration in [`topics`].
#[derive(Debug, Clone, Copy)]
pub struct TopicSpec {
    pub topic: Topic,
    /// The name users write (`imu/samples`).
    pub name: &'static str,
    pub description: &'static str,
    /// The payload's Rust type (`ImuSample`).
    pub payload: &'static str,
    /// The payload's type name on the bus and in recordings (`padnav::ImuSample`).
    pub type_name: &'static str,
    /// Payload size in bytes.
    pub size: usize,
    /// The payload's flattened fields.
    pub fields: &'static [schema::Field],
    /// Nominal rate, in words.
    pub rate: &'static str,
    pub publishers: &'static [status::ServiceId],
    pub subscribers: &'static [status::ServiceId],
    pub delivery: Delivery,
    /// Fast mode sends its samples many to one shared-memory chunk.
    pub batched: bool,
    /// A restarted consumer catches up from the publisher's history of it.
    pub catchup: bool,
}

impl Topic {
    /// The topic's declaration.
    pub const fn spec(self) -> &'static TopicSpec {
        &TOPICS[self as usize - 1]
    }

    /// The topic's name as users write it (`imu/samples`, …).
    pub const fn name(self) -> &'static str {
        self.spec().name
    }

    /// Parse a topic name.
    pub fn from_name(name: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.name() == name)
    }

    /// The topic with this id.
    pub fn from_id(id: u16) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.id() == id)
    }

    /// Numeric id (also the telemetry record's topic id).
    pub const fn id(self) -> u16 {
        self as u16
    }

    /// The services that publish it.
    pub const fn publishers(self) -> &'static [status::ServiceId] {
        self.spec().publishers
    }

    /// The services that subscribe to it.
    pub const fn subscribers(self) -> &'static [status::ServiceId] {
        self.spec().subscribers
    }
}

impl Heartbeat {
    /// The two live-display numbers of this beat's service, if it carries any: alignment
    /// `[|e_f| (rad), V̂z (m/s)]`, navigation `[h (m), speed (m/s)]`; `None` for the others.
    pub fn live_status(&self) -> Option<[f64; 2]> {
        match status::ServiceId::from_u32(self.service) {
            Some(status::ServiceId::Alignment) => {
                Some([self.align_ef_horizontal_rad, self.align_vz_mps])
            }
            Some(status::ServiceId::Navigation) => Some([self.nav_h_m, self.nav_speed_mps]),
            _ => None,
        }
    }

    /// Set the live-display numbers of `service` (the fields of the other services stay 0).
    pub fn set_live_status(&mut self, service: status::ServiceId, v: [f64; 2]) {
        match service {
            status::ServiceId::Alignment => {
                self.align_ef_horizontal_rad = v[0];
                self.align_vz_mps = v[1];
            }
            status::ServiceId::Navigation => {
                self.nav_h_m = v[0];
                self.nav_speed_mps = v[1];
            }
            _ => {}
        }
    }
}

/// The names of every topic, in id order.
pub fn topic_names() -> impl Iterator<Item = &'static str> {
    Topic::ALL.into_iter().map(Topic::name)
}

/// Row-major array ↔ nalgebra-free helpers are in the services; here only the layout.
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_detects_every_single_bit_flip() {
        let mut s = ImuSample {
            gyro_counts: [1, -2, 3],
            accel_counts: [40_000, 5, -6],
            gyro_quantum_rad: 9.696e-6,
            accel_quantum_mps: 0.0017,
            ..Default::default()
        };
        s.header.seq = 42;
        s.seal();
        assert!(s.crc_ok());
        let bytes = bytemuck::bytes_of(&s).to_vec();
        for bit in 0..bytes.len() * 8 {
            let mut b = bytes.clone();
            b[bit / 8] ^= 1 << (bit % 8);
            let m: ImuSample = bytemuck::pod_read_unaligned(&b);
            assert!(!m.crc_ok(), "flip of bit {bit} went undetected");
        }
    }

    #[test]
    fn raw_checks_agree_with_the_typed_ones() {
        let mut s = ImuSample::default();
        s.header.seq = 77;
        s.gyro_counts = [5, 6, 7];
        s.seal();
        let mut b = bytemuck::bytes_of(&s).to_vec();
        assert!(raw_crc_ok(&b));
        assert_eq!(raw_seq(&b), Some(77));
        b[60] ^= 4;
        assert!(!raw_crc_ok(&b));
        assert!(!raw_crc_ok(&b[..20]));
    }

    #[test]
    fn topic_names_roundtrip_and_ids_are_unique() {
        for t in Topic::ALL {
            assert_eq!(Topic::from_name(t.name()), Some(t));
        }
        let mut ids: Vec<u16> = Topic::ALL.iter().map(|t| t.id()).collect();
        ids.dedup();
        assert_eq!(ids.len(), Topic::ALL.len());
    }

    #[test]
    fn payloads_are_small_fixed_size() {
        assert_eq!(core::mem::size_of::<Header>(), 48);
        assert!(core::mem::size_of::<ImuSample>() <= 128);
        assert!(core::mem::size_of::<NavState>() <= 512);
    }
}
