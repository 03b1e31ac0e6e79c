//! CCSDS space packets for the downlink: one packet per message, pure encode/decode.
//!
//! ```text
//! packet      := primary header (6 bytes) | secondary header (6 bytes) |
//!                user data (payload_size(topic)) | crc16 (2 bytes)
//! primary hdr := version 0 (3 bits) | type 0 = telemetry (1) | secondary header flag 1 (1) |
//!                APID (11) | sequence flags 0b11 = unsegmented (2) | sequence count (14) |
//!                data length u16 = (secondary header + user data + 2) − 1
//! secondary   := CCSDS Unsegmented Time Code T-field of the message's own sample instant:
//!                4 octets TAI seconds since 1958-01-01 | 2 octets 2^-16 s, big-endian;
//!                P-field 0x1E implicit ([`crate::timecode`])
//! user data   := every field of the topic's payload in `padnav_messages::schema` order,
//!                each big-endian; a field's byte offset equals its offset in the
//!                `#[repr(C)]` struct (the fields tile it without padding)
//! crc16       := CRC-16-CCITT over everything before it, big-endian
//! ```
//! (CCSDS 133.0-B-2 Space Packet Protocol for the primary header and the secondary header
//! flag; CCSDS 301.0-B-4 §3.2 for the time code; the trailing CRC is the Packet Error Control
//! field of ECSS-E-ST-70-41C / CCSDS 132.0-B, computed over the whole packet before it.)
//!
//! APID table: `APID = 0x100 + topic id` — 0x101 `imu/samples`, 0x102 `optical/azimuth`,
//! 0x103 `sim/truth`, 0x104 `align/state`, 0x105 `align/handoff`, 0x106 `nav/state`,
//! 0x107 `health/heartbeat`, 0x108 `sequence/events`, 0x109 `control/command`, 0x10A
//! `uplink/telecommand`, 0x10B `run/identity`, 0x10C `time/correlation`.
//! Sequence counts are per APID, 14 bits, wrapping from 16383 to 0 ([`SeqCounters`]).

use crate::timecode::{Cuc, CUC_LEN};
use padnav_messages::schema::{payload_size, schema, Field, Value, MAX_PAYLOAD_SIZE};
use padnav_messages::{Message, Topic};
use spacepackets::{CcsdsPacket, PacketId, PacketSequenceControl, SpHeader};

/// First APID of the table; `APID = APID_BASE + topic id` (padnav's own allocation, inside
/// the 11-bit range 0..=0x7FE, 0x7FF being the CCSDS idle packet).
pub const APID_BASE: u16 = 0x100;
/// Length of the CCSDS primary header (CCSDS 133.0-B-2 §4.1.3).
pub const PRIMARY_HEADER_LEN: usize = 6;
/// Length of the secondary header: the CUC T-field (CCSDS 301.0-B-4 §3.2, 4 + 2 octets).
pub const SECONDARY_HEADER_LEN: usize = CUC_LEN;
/// Octets before the user data.
pub const HEADERS_LEN: usize = PRIMARY_HEADER_LEN + SECONDARY_HEADER_LEN;
/// Length of the trailing CRC-16.
pub const CRC_LEN: usize = 2;
/// Modulus of the 14-bit packet sequence count (CCSDS 133.0-B-2 §4.1.3.4.3).
pub const SEQ_COUNT_MODULUS: u16 = 1 << 14;
/// Longest packet of any topic.
pub const MAX_PACKET_LEN: usize = HEADERS_LEN + MAX_PAYLOAD_SIZE + CRC_LEN;
/// Secondary header flag (bit 11 of the packet id word): present (CCSDS 133.0-B-2 §4.1.3.3.3).
const SEC_HDR_FLAG: u16 = 0x0800;

/// Sequence flags "unsegmented" (0b11) and packet type telemetry (0): CCSDS 133.0-B-2.
const SEQ_FLAGS_UNSEGMENTED: u16 = 0b11;

/// CRC-16-CCITT as used by CCSDS/ECSS: polynomial 0x1021, initial value 0xFFFF, no
/// reflection, no final XOR (a.k.a. CRC-16/CCITT-FALSE, catalogued as CRC-16/IBM-3740;
/// ECSS-E-ST-70-41C Annex B.1, CCSDS 232.0-B §4.1.4.2). Check value of "123456789" = 0x29B1.
///
/// Slice-by-8 (Kounavis & Berry, "A Systematic Approach to Building High Performance
/// Software-Based CRC Generators", 2005): eight 256-entry tables built at compile time fold
/// eight bytes per step (~2 instructions a byte instead of ~8 for the one-table byte loop);
/// the tail goes byte by byte. Tested against the check value and, on random data of every
/// length, against the byte-wise `spacepackets::crc::CRC_CCITT_FALSE`.
pub fn crc16_ccitt(bytes: &[u8]) -> u16 {
    let t = &CRC16_TABLES;
    let mut crc = CRC16_INIT;
    let mut chunks = bytes.chunks_exact(8);
    for c in &mut chunks {
        // the register enters as the first two bytes of the block (the CRC is linear)
        let [hi, lo] = crc.to_be_bytes();
        crc = t[7][usize::from(c[0] ^ hi)]
            ^ t[6][usize::from(c[1] ^ lo)]
            ^ t[5][usize::from(c[2])]
            ^ t[4][usize::from(c[3])]
            ^ t[3][usize::from(c[4])]
            ^ t[2][usize::from(c[5])]
            ^ t[1][usize::from(c[6])]
            ^ t[0][usize::from(c[7])];
    }
    for &b in chunks.remainder() {
        crc = (crc << 8) ^ t[0][usize::from((crc >> 8) as u8 ^ b)];
    }
    crc
}

/// CRC-16-CCITT generator polynomial x^16 + x^12 + x^5 + 1 (ECSS-E-ST-70-41C Annex B.1).
const CRC16_POLY: u16 = 0x1021;
/// CRC-16-CCITT initial register value (ECSS-E-ST-70-41C Annex B.1).
const CRC16_INIT: u16 = 0xFFFF;

/// `CRC16_TABLES[j][b]`: the register (from 0) after byte `b` followed by `j` zero bytes.
static CRC16_TABLES: [[u16; 256]; 8] = crc16_tables();

const fn crc16_tables() -> [[u16; 256]; 8] {
    let mut t = [[0u16; 256]; 8];
    let mut i = 0;
    while i < 256 {
        let mut c = (i as u16) << 8;
        let mut k = 0;
        while k < 8 {
            c = if c & 0x8000 != 0 {
                (c << 1) ^ CRC16_POLY
            } else {
                c << 1
            };
            k += 1;
        }
        t[0][i] = c;
        i += 1;
    }
    let mut j = 1;
    while j < 8 {
        let mut i = 0;
        while i < 256 {
            let prev = t[j - 1][i];
            t[j][i] = (prev << 8) ^ t[0][(prev >> 8) as usize];
            i += 1;
        }
        j += 1;
    }
    t
}

/// APID of a topic.
pub const fn apid(topic: Topic) -> u16 {
    APID_BASE + topic.id()
}

/// Topic of an APID, if it is one of the table's.
pub fn topic_of_apid(apid: u16) -> Option<Topic> {
    Topic::ALL.into_iter().find(|t| self::apid(*t) == apid)
}

/// Total packet length for a topic.
pub const fn packet_len(topic: Topic) -> usize {
    HEADERS_LEN + payload_size(topic) + CRC_LEN
}

/// Errors of encoding and decoding.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CcsdsError {
    #[error("buffer of {have} bytes too small for a {need}-byte packet")]
    BufferTooSmall { need: usize, have: usize },
    #[error("payload of {found} bytes, topic {topic:?} needs {expected}")]
    PayloadSize {
        topic: Topic,
        expected: usize,
        found: usize,
    },
    #[error("datagram of {0} bytes shorter than header + CRC")]
    TooShort(usize),
    #[error("header says a {header}-byte packet, datagram has {datagram} bytes")]
    LengthMismatch { header: usize, datagram: usize },
    #[error("packet version {0}, expected 0")]
    Version(u8),
    #[error("not a telemetry packet with its secondary header, or segmented")]
    NotPlainTelemetry,
    #[error("unknown APID {0:#05x}")]
    UnknownApid(u16),
    #[error("CRC mismatch: packet carries {stored:#06x}, computed {computed:#06x}")]
    Crc { stored: u16, computed: u16 },
    #[error("packet is {found:?}, asked for {expected:?}")]
    WrongTopic { expected: Topic, found: Topic },
}

/// Per-APID 14-bit sequence counters (the count of the next packet of each topic).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SeqCounters {
    next: [u16; Topic::ALL.len()],
}

impl SeqCounters {
    /// Counter value for the next packet of `topic`, advancing it (wraps 16383 → 0).
    pub fn next(&mut self, topic: Topic) -> u16 {
        let c = &mut self.next[topic_index(topic)];
        let v = *c;
        *c = (v + 1) % SEQ_COUNT_MODULUS;
        v
    }

    /// Counter value the next packet of `topic` will carry.
    pub fn peek(&self, topic: Topic) -> u16 {
        self.next[topic_index(topic)]
    }
}

/// Index of a topic in `Topic::ALL` (ids are 1, 2, …).
pub(crate) const fn topic_index(topic: Topic) -> usize {
    (topic.id() - 1) as usize
}

/// Encode one message as a packet into `buf`, time-tagged `time`; returns the packet length.
pub fn encode<M: Message>(
    m: &M,
    seq_count: u16,
    time: Cuc,
    buf: &mut [u8],
) -> Result<usize, CcsdsError> {
    encode_payload(M::TOPIC, bytemuck::bytes_of(m), seq_count, time, buf)
}

/// Encode a payload given as its in-memory (native-endian `#[repr(C)]`) bytes, e.g. a
/// recording's record, time-tagged `time`. `seq_count` is taken modulo 2^14. No allocation.
pub fn encode_payload(
    topic: Topic,
    payload: &[u8],
    seq_count: u16,
    time: Cuc,
    buf: &mut [u8],
) -> Result<usize, CcsdsError> {
    let size = payload_size(topic);
    if payload.len() != size {
        return Err(CcsdsError::PayloadSize {
            topic,
            expected: size,
            found: payload.len(),
        });
    }
    let len = packet_len(topic);
    if buf.len() < len {
        return Err(CcsdsError::BufferTooSmall {
            need: len,
            have: buf.len(),
        });
    }
    // data length field: octets of the packet data field minus one (CCSDS 133.0-B-2 §4.1.3.5)
    let data_len = (SECONDARY_HEADER_LEN + size + CRC_LEN - 1) as u16;
    // packet id: version 0 (not in this u16), type 0 (TM), sec header 1, APID
    let packet_id = PacketId::from(SEC_HDR_FLAG | (apid(topic) & 0x07FF));
    let psc = PacketSequenceControl::from(
        (SEQ_FLAGS_UNSEGMENTED << 14) | (seq_count % SEQ_COUNT_MODULUS),
    );
    let header = SpHeader::new(packet_id, psc, data_len);
    header
        .write_to_slice(&mut buf[..PRIMARY_HEADER_LEN])
        .map_err(|_| CcsdsError::BufferTooSmall {
            need: len,
            have: buf.len(),
        })?;
    buf[PRIMARY_HEADER_LEN..HEADERS_LEN].copy_from_slice(&time.to_bytes());
    let user = &mut buf[HEADERS_LEN..HEADERS_LEN + size];
    for f in schema(topic) {
        let dst = &mut user[f.offset..f.offset + f.size()];
        dst.copy_from_slice(&payload[f.offset..f.offset + f.size()]);
        if cfg!(target_endian = "little") {
            dst.reverse();
        }
    }
    let crc = crc16_ccitt(&buf[..HEADERS_LEN + size]);
    buf[HEADERS_LEN + size..len].copy_from_slice(&crc.to_be_bytes());
    Ok(len)
}

/// A verified packet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Packet<'a> {
    pub topic: Topic,
    pub apid: u16,
    /// 14-bit sequence count.
    pub seq_count: u16,
    /// The secondary header's time code: the message's sample instant.
    pub time: Cuc,
    /// The big-endian user data (exactly `payload_size(topic)` bytes).
    pub user_data: &'a [u8],
}

/// Decode and verify one datagram holding exactly one packet: length against the header,
/// version 0, telemetry / secondary header / unsegmented, known APID, payload size of
/// that topic, CRC.
pub fn decode(datagram: &[u8]) -> Result<Packet<'_>, CcsdsError> {
    if datagram.len() < HEADERS_LEN + CRC_LEN {
        return Err(CcsdsError::TooShort(datagram.len()));
    }
    let (header, _) =
        SpHeader::from_be_bytes(datagram).map_err(|_| CcsdsError::TooShort(datagram.len()))?;
    let total = header.packet_len();
    if total != datagram.len() {
        return Err(CcsdsError::LengthMismatch {
            header: total,
            datagram: datagram.len(),
        });
    }
    // version is the top 3 bits of the first byte
    let version = datagram[0] >> 5;
    if version != 0 {
        return Err(CcsdsError::Version(version));
    }
    let id_raw = header.packet_id().raw();
    let psc_raw = header.psc().raw();
    let apid = id_raw & 0x07FF;
    let tm_with_sec_hdr = id_raw & 0x1800 == SEC_HDR_FLAG;
    if !tm_with_sec_hdr || psc_raw >> 14 != SEQ_FLAGS_UNSEGMENTED {
        return Err(CcsdsError::NotPlainTelemetry);
    }
    let topic = topic_of_apid(apid).ok_or(CcsdsError::UnknownApid(apid))?;
    let size = payload_size(topic);
    if total != packet_len(topic) {
        return Err(CcsdsError::PayloadSize {
            topic,
            expected: size,
            found: total - HEADERS_LEN - CRC_LEN,
        });
    }
    let body = &datagram[..HEADERS_LEN + size];
    let stored = u16::from_be_bytes([datagram[total - 2], datagram[total - 1]]);
    let computed = crc16_ccitt(body);
    if stored != computed {
        return Err(CcsdsError::Crc { stored, computed });
    }
    Ok(Packet {
        topic,
        apid,
        seq_count: psc_raw & (SEQ_COUNT_MODULUS - 1),
        time: Cuc::from_bytes(&body[PRIMARY_HEADER_LEN..]).unwrap_or_default(),
        user_data: &body[HEADERS_LEN..],
    })
}

impl Packet<'_> {
    /// The message, reconstructed in native layout (its `header.crc` still checks).
    pub fn message<M: Message>(&self) -> Result<M, CcsdsError> {
        if M::TOPIC != self.topic {
            return Err(CcsdsError::WrongTopic {
                expected: M::TOPIC,
                found: self.topic,
            });
        }
        let mut m: M = bytemuck::Zeroable::zeroed();
        self.payload_ne(bytemuck::bytes_of_mut(&mut m))?;
        Ok(m)
    }

    /// Write the payload in native (`#[repr(C)]`) byte order into `out`
    /// (`payload_size(topic)` bytes).
    pub fn payload_ne(&self, out: &mut [u8]) -> Result<(), CcsdsError> {
        let size = payload_size(self.topic);
        if out.len() != size || self.user_data.len() != size {
            return Err(CcsdsError::PayloadSize {
                topic: self.topic,
                expected: size,
                found: out.len(),
            });
        }
        for f in schema(self.topic) {
            let dst = &mut out[f.offset..f.offset + f.size()];
            dst.copy_from_slice(&self.user_data[f.offset..f.offset + f.size()]);
            if cfg!(target_endian = "little") {
                dst.reverse();
            }
        }
        Ok(())
    }

    /// Every field with its value, in schema order.
    pub fn values(&self) -> impl Iterator<Item = (&'static Field, Value)> + '_ {
        schema(self.topic).iter().filter_map(move |f| {
            f.ty.read_be(self.user_data.get(f.offset..)?)
                .map(|v| (f, v))
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use padnav_messages::{
        AlignHandoff, AlignState, ControlCommand, GpsFix, Heartbeat, ImuSample, NavState,
        OpticalAzimuth, RunIdentity, SequenceEvent, TelecommandAck, TimeCorrelation, Truth,
    };
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A message of type `M` with every byte random (then a valid header CRC): every
    /// field gets a distinct, non-trivial value, so a wrong offset or byte order shows.
    pub(crate) fn random_message<M: Message>(rng: &mut ChaCha8Rng) -> M {
        let mut m: M = bytemuck::Zeroable::zeroed();
        for b in bytemuck::bytes_of_mut(&mut m) {
            *b = rng.random();
        }
        m.seal();
        m
    }

    /// Bit pattern of a value (random payload bytes may be NaNs, which `==` rejects).
    fn bits(v: Value) -> u64 {
        match v {
            Value::U32(x) => u64::from(x),
            Value::U64(x) => x,
            Value::I64(x) => x as u64,
            Value::F64(x) => x.to_bits(),
        }
    }

    /// The first random `M` of the stream seeded `seed` and its packet `seq_count` at time 0
    /// (the buffer and the packet's length).
    fn random_packet<M: Message>(seed: u64, seq_count: u16) -> (M, [u8; MAX_PACKET_LEN], usize) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m: M = random_message(&mut rng);
        let mut buf = [0u8; MAX_PACKET_LEN];
        let n = encode(&m, seq_count, Cuc::default(), &mut buf).unwrap();
        (m, buf, n)
    }

    fn roundtrip<M: Message + PartialEq>(rng: &mut ChaCha8Rng) {
        let m: M = random_message(rng);
        let mut buf = [0u8; MAX_PACKET_LEN];
        let t = Cuc {
            coarse_s: rng.random(),
            fine: rng.random(),
        };
        let n = encode(&m, 12_345, t, &mut buf).unwrap();
        assert_eq!(n, packet_len(M::TOPIC));
        let p = decode(&buf[..n]).unwrap();
        assert_eq!(p.time, t);
        assert_eq!(p.topic, M::TOPIC);
        assert_eq!(p.apid, 0x100 + M::TOPIC.id());
        assert_eq!(p.seq_count, 12_345);
        let back: M = p.message().unwrap();
        // bitwise equality (random bytes may be NaNs, which `==` on f64 would reject)
        assert_eq!(
            bytemuck::bytes_of(&back),
            bytemuck::bytes_of(&m),
            "{:?}",
            M::TOPIC
        );
        assert!(back.crc_ok());
        // the user data is big-endian field by field
        let native = bytemuck::bytes_of(&m);
        for (f, v) in p.values() {
            let expected = f.ty.read_ne(&native[f.offset..]).map(bits);
            assert_eq!(Some(bits(v)), expected, "{}", f.name);
            let be = &buf[HEADERS_LEN + f.offset..HEADERS_LEN + f.offset + f.size()];
            let mut ne = native[f.offset..f.offset + f.size()].to_vec();
            if cfg!(target_endian = "little") {
                ne.reverse();
            }
            assert_eq!(be, &ne[..], "{}", f.name);
        }
        assert_eq!(p.values().count(), schema(M::TOPIC).len());
    }

    #[test]
    fn every_payload_type_round_trips() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..20 {
            roundtrip::<ImuSample>(&mut rng);
            roundtrip::<OpticalAzimuth>(&mut rng);
            roundtrip::<Truth>(&mut rng);
            roundtrip::<AlignState>(&mut rng);
            roundtrip::<AlignHandoff>(&mut rng);
            roundtrip::<NavState>(&mut rng);
            roundtrip::<Heartbeat>(&mut rng);
            roundtrip::<SequenceEvent>(&mut rng);
            roundtrip::<ControlCommand>(&mut rng);
            roundtrip::<TelecommandAck>(&mut rng);
            roundtrip::<RunIdentity>(&mut rng);
            roundtrip::<TimeCorrelation>(&mut rng);
            roundtrip::<GpsFix>(&mut rng);
        }
    }

    #[test]
    fn primary_header_bits_follow_ccsds_133() {
        let mut s = ImuSample::default();
        s.header.seq = 1;
        s.seal();
        let mut buf = [0u8; MAX_PACKET_LEN];
        let t = Cuc {
            coarse_s: 0x1234_5678,
            fine: 0x9ABC,
        };
        let n = encode(&s, 0x2ABC, t, &mut buf).unwrap();
        // version 000, type 0, sec hdr 1, APID 0x101
        assert_eq!(u16::from_be_bytes([buf[0], buf[1]]), 0x0901);
        // the CUC T-field right after the primary header
        assert_eq!(&buf[6..12], &[0x12, 0x34, 0x56, 0x78, 0x9A, 0xBC]);
        // flags 11, count 0x2ABC
        assert_eq!(u16::from_be_bytes([buf[2], buf[3]]), 0xC000 | 0x2ABC);
        // data length = octets after the primary header − 1
        assert_eq!(
            u16::from_be_bytes([buf[4], buf[5]]) as usize,
            n - PRIMARY_HEADER_LEN - 1
        );
    }

    #[test]
    fn crc16_ccitt_check_value() {
        // CRC-16/CCITT-FALSE (IBM-3740) catalogue check value (Williams / reveng catalogue)
        assert_eq!(crc16_ccitt(b"123456789"), 0x29B1);
        // nothing processed: the initial register
        assert_eq!(crc16_ccitt(b""), 0xFFFF);
    }

    #[test]
    fn crc16_ccitt_equals_the_bytewise_reference_at_every_length() {
        // every length 0..=600 (over the largest packet, 8-byte blocks plus every tail) and
        // every alignment of the start, against the independent byte-wise implementation
        let mut rng = ChaCha8Rng::seed_from_u64(16);
        let mut data = vec![0u8; 608];
        rng.fill(&mut data[..]);
        for start in 0..8 {
            for len in 0..=600 {
                let d = &data[start..start + len];
                assert_eq!(
                    crc16_ccitt(d),
                    spacepackets::crc::CRC_CCITT_FALSE.checksum(d),
                    "start {start}, length {len}"
                );
            }
        }
    }

    #[test]
    fn any_single_bit_flip_is_rejected() {
        let (_, buf, n) = random_packet::<NavState>(7, 3);
        let good = buf[..n].to_vec();
        assert!(decode(&good).is_ok());
        for bit in 0..n * 8 {
            let mut b = good.clone();
            b[bit / 8] ^= 1 << (bit % 8);
            let r = decode(&b);
            assert!(r.is_err(), "flip of bit {bit} accepted");
            // a flip in the time, the user data or the CRC itself is a CRC error
            if bit >= PRIMARY_HEADER_LEN * 8 {
                assert!(matches!(r, Err(CcsdsError::Crc { .. })), "bit {bit}: {r:?}");
            }
        }
    }

    #[test]
    fn malformed_datagrams_are_errors_not_panics() {
        let (m, mut buf, n) = random_packet::<Heartbeat>(9, 0);
        for cut in 0..n {
            assert!(decode(&buf[..cut]).is_err(), "cut {cut}");
        }
        let mut long = buf[..n].to_vec();
        long.push(0);
        assert!(matches!(
            decode(&long),
            Err(CcsdsError::LengthMismatch { .. })
        ));
        // unknown APID 0x1FF, CRC recomputed so only the APID is wrong
        let mut b = buf[..n].to_vec();
        b[0] = 0x09;
        b[1] = 0xFF;
        let crc = crc16_ccitt(&b[..n - 2]);
        b[n - 2..].copy_from_slice(&crc.to_be_bytes());
        assert_eq!(decode(&b), Err(CcsdsError::UnknownApid(0x1FF)));
        // too small a buffer to encode into
        assert!(matches!(
            encode(&m, 0, Cuc::default(), &mut buf[..n - 1]),
            Err(CcsdsError::BufferTooSmall { .. })
        ));
        assert!(matches!(
            decode(&buf[..n]).unwrap().message::<NavState>(),
            Err(CcsdsError::WrongTopic { .. })
        ));
    }

    #[test]
    fn sequence_count_wraps_at_16384() {
        let mut c = SeqCounters::default();
        for k in 0..16_384u32 {
            assert_eq!(c.next(Topic::NavState) as u32, k);
        }
        assert_eq!(c.next(Topic::NavState), 0);
        assert_eq!(c.next(Topic::NavState), 1);
        // independent per APID
        assert_eq!(c.next(Topic::ImuSamples), 0);
        assert_eq!(c.peek(Topic::NavState), 2);
        // and on the wire: count 16383, then (16384 mod 2^14) = 0
        let s = ImuSample::default();
        let mut buf = [0u8; MAX_PACKET_LEN];
        let n = encode(&s, 16_383, Cuc::default(), &mut buf).unwrap();
        assert_eq!(decode(&buf[..n]).unwrap().seq_count, 16_383);
        let n = encode(&s, 16_384, Cuc::default(), &mut buf).unwrap();
        assert_eq!(decode(&buf[..n]).unwrap().seq_count, 0);
    }
}
