//! Field-by-field description of every payload, generated from the topic declarations
//! ([`crate::topics`]): the single source the CCSDS downlink (big-endian user data), the
//! XTCE packet definition, the CSV decoder and the report read.
//!
//! For every payload type the scalar fields are listed in declaration order, flattened:
//! the common header as `header.seq`, `header.sample_seq`, …, arrays as `name[0]`, `name[1]`,
//! …, row-major matrices as `name[r][c]`. Each field has its type, unit (ASCII, `""` when
//! dimensionless or an id/flag), byte offset inside the `#[repr(C)]` struct (computed with
//! `core::mem::offset_of!`, so the compiler checks the names), its description (the
//! declaration's doc comment) and its kind: a plain number, an enumeration
//! ([`Enumeration`]: named values) or a bit field ([`BitSet`]: named bits). Because the
//! payloads have no padding, the fields tile each struct exactly (tested below).

use crate::{Message, Topic, TOPICS};
/// Scalar type of one field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FieldType {
    U32,
    U64,
    I64,
    F64,
}

impl FieldType {
    /// Size in bytes.
    pub const fn size(self) -> usize {
        match self {
            FieldType::U32 => 4,
            FieldType::U64 | FieldType::I64 | FieldType::F64 => 8,
        }
    }

    /// Rust name of the type (`u32`, `u64`, `i64`, `f64`).
    pub const fn name(self) -> &'static str {
        match self {
            FieldType::U32 => "u32",
            FieldType::U64 => "u64",
            FieldType::I64 => "i64",
            FieldType::F64 => "f64",
        }
    }

    /// Read a value of this type from the start of `bytes` in native byte order
    /// (the in-memory payload); `None` if `bytes` is too short.
    pub fn read_ne(self, bytes: &[u8]) -> Option<Value> {
        Some(match self {
            FieldType::U32 => Value::U32(u32::from_ne_bytes(bytes.get(..4)?.try_into().ok()?)),
            FieldType::U64 => Value::U64(u64::from_ne_bytes(bytes.get(..8)?.try_into().ok()?)),
            FieldType::I64 => Value::I64(i64::from_ne_bytes(bytes.get(..8)?.try_into().ok()?)),
            FieldType::F64 => Value::F64(f64::from_ne_bytes(bytes.get(..8)?.try_into().ok()?)),
        })
    }

    /// Read a value of this type from the start of `bytes` in big-endian byte order
    /// (the downlink's user data); `None` if `bytes` is too short.
    pub fn read_be(self, bytes: &[u8]) -> Option<Value> {
        Some(match self {
            FieldType::U32 => Value::U32(u32::from_be_bytes(bytes.get(..4)?.try_into().ok()?)),
            FieldType::U64 => Value::U64(u64::from_be_bytes(bytes.get(..8)?.try_into().ok()?)),
            FieldType::I64 => Value::I64(i64::from_be_bytes(bytes.get(..8)?.try_into().ok()?)),
            FieldType::F64 => Value::F64(f64::from_be_bytes(bytes.get(..8)?.try_into().ok()?)),
        })
    }
}

/// One decoded field value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    U32(u32),
    U64(u64),
    I64(i64),
    F64(f64),
}

impl core::fmt::Display for Value {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Value::U32(v) => write!(f, "{v}"),
            Value::U64(v) => write!(f, "{v}"),
            Value::I64(v) => write!(f, "{v}"),
            // `{:?}` prints the shortest representation that reads back to the same f64.
            Value::F64(v) => write!(f, "{v:?}"),
        }
    }
}

/// The description of a declaration: its doc comment, trimmed (a `const fn`, so the
/// tables are constants).
pub const fn doc(s: &'static str) -> &'static str {
    s.trim_ascii()
}

/// Named values of an enumerated field (`Heartbeat::state`, `SequenceEvent::kind`, …).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Enumeration {
    /// The Rust type's name (`ServiceId`).
    pub name: &'static str,
    pub description: &'static str,
    pub values: &'static [EnumValue],
}

/// One named value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EnumValue {
    pub value: u32,
    /// The name users read (`sensor`, `gap`).
    pub name: &'static str,
    pub description: &'static str,
}

impl Enumeration {
    /// The name of value `v` (None when it names nothing).
    pub fn name_of(&self, v: u32) -> Option<&'static str> {
        self.values.iter().find(|x| x.value == v).map(|x| x.name)
    }
}

/// Named bits of a bit-field (`Header::status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BitSet {
    pub name: &'static str,
    pub description: &'static str,
    pub bits: &'static [Bit],
}

/// One named bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bit {
    /// Bit number (0 = least significant).
    pub bit: u32,
    pub name: &'static str,
    pub description: &'static str,
}

impl BitSet {
    /// The names of the bits set in `v`, joined with `|` (unknown bits as `bitN`).
    pub fn names_of(&self, v: u32) -> String {
        let mut out = String::new();
        for b in 0..32u32 {
            if v & (1 << b) == 0 {
                continue;
            }
            if !out.is_empty() {
                out.push('|');
            }
            match self.bits.iter().find(|x| x.bit == b) {
                Some(x) => out.push_str(x.name),
                None => out.push_str(&format!("bit{b}")),
            }
        }
        out
    }
}

/// What a field's number means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldKind {
    /// A quantity or a count.
    Plain,
    /// One of named values.
    Enum(&'static Enumeration),
    /// Named bits.
    Bits(&'static BitSet),
}

/// One scalar field of a payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    /// Flattened name: `header.seq`, `gyro_counts[0]`, `c_b_n[1][2]`, …
    pub name: &'static str,
    pub ty: FieldType,
    /// Unit (ASCII: `rad`, `m/s`, `m/s^2`, `ns`, `count`, …); `""` for ids, flags, ratios.
    pub unit: &'static str,
    /// Byte offset inside the `#[repr(C)]` payload (also in the big-endian downlink layout).
    pub offset: usize,
    /// One line or a few: the declaration's doc comment.
    pub description: &'static str,
    pub kind: FieldKind,
}

/// The fields of the common header, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeaderField {
    Seq,
    SampleSeq,
    TSampleNs,
    TPubNs,
    TInNs,
    Crc,
    Status,
}

impl Field {
    /// Size in bytes.
    pub const fn size(&self) -> usize {
        self.ty.size()
    }

    /// A field of the common header at `offset` of its payload.
    pub const fn header(f: HeaderField, offset: usize) -> Field {
        let (name, ty, unit, description, kind) = match f {
            HeaderField::Seq => (
                "header.seq",
                FieldType::U64,
                "",
                "per-topic sequence number, +1 per published message from 0",
                FieldKind::Plain,
            ),
            HeaderField::SampleSeq => (
                "header.sample_seq",
                FieldType::U64,
                "",
                "IMU sample sequence number this message derives from",
                FieldKind::Plain,
            ),
            HeaderField::TSampleNs => (
                "header.t_sample_ns",
                FieldType::I64,
                "ns",
                "mission time of that IMU sample since sensor power-on",
                FieldKind::Plain,
            ),
            HeaderField::TPubNs => (
                "header.t_pub_ns",
                FieldType::U64,
                "ns",
                "CLOCK_MONOTONIC at publish, 0 when not stamped",
                FieldKind::Plain,
            ),
            HeaderField::TInNs => (
                "header.t_in_ns",
                FieldType::U64,
                "ns",
                "CLOCK_MONOTONIC when the publisher had the input (IMU receive or release), 0 when not stamped",
                FieldKind::Plain,
            ),
            HeaderField::Crc => (
                "header.crc",
                FieldType::U32,
                "",
                "CRC-32 (IEEE 802.3) of the payload with this field zeroed",
                FieldKind::Plain,
            ),
            HeaderField::Status => (
                "header.status",
                FieldType::U32,
                "",
                "status and validity bits",
                FieldKind::Bits(&crate::status::STATUS_BITS),
            ),
        };
        Field {
            name,
            ty,
            unit,
            offset,
            description,
            kind,
        }
    }
}

/// A payload whose fields are listed.
pub trait Schema: Message {
    /// Every scalar field, flattened, in declaration (= offset) order.
    const FIELDS: &'static [Field];
}

/// The fields of a topic's payload.
pub const fn schema(topic: Topic) -> &'static [Field] {
    topic.spec().fields
}

/// Size in bytes of a topic's payload.
pub const fn payload_size(topic: Topic) -> usize {
    topic.spec().size
}

/// Rust type name of a topic's payload (`ImuSample`, …).
pub const fn payload_type_name(topic: Topic) -> &'static str {
    topic.spec().payload
}

/// The largest payload size over all topics.
pub const MAX_PAYLOAD_SIZE: usize = {
    let mut max = 0;
    let mut i = 0;
    while i < TOPICS.len() {
        if TOPICS[i].size > max {
            max = TOPICS[i].size;
        }
        i += 1;
    }
    max
};

/// Every enumeration the payloads' fields use (each once), in topic order.
pub fn enumerations() -> Vec<&'static Enumeration> {
    let mut v: Vec<&'static Enumeration> = Vec::new();
    for t in TOPICS.iter() {
        for f in t.fields {
            if let FieldKind::Enum(e) = f.kind {
                if !v.iter().any(|x| x.name == e.name) {
                    v.push(e);
                }
            }
        }
    }
    v
}

/// Every bit set the payloads' fields use (each once).
pub fn bit_sets() -> Vec<&'static BitSet> {
    let mut v: Vec<&'static BitSet> = Vec::new();
    for t in TOPICS.iter() {
        for f in t.fields {
            if let FieldKind::Bits(b) = f.kind {
                if !v.iter().any(|x| x.name == b.name) {
                    v.push(b);
                }
            }
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        AlignHandoff, AlignState, ControlCommand, GpsFix, Heartbeat, ImuSample, NavState,
        OpticalAzimuth, RunIdentity, SequenceEvent, TelecommandAck, TimeCorrelation, Truth,
    };
    use core::mem::size_of;

    fn check_tiles<M: Schema>() {
        let fields = M::FIELDS;
        let name = payload_type_name(M::TOPIC);
        assert_eq!(fields, schema(M::TOPIC), "{name}: schema() table");
        assert_eq!(payload_size(M::TOPIC), size_of::<M>(), "{name}");
        let mut end = 0usize;
        for f in fields {
            assert_eq!(f.offset, end, "{name}.{}: gap or overlap before it", f.name);
            assert_eq!(f.offset % f.size(), 0, "{name}.{}: misaligned", f.name);
            assert!(!f.description.is_empty(), "{name}.{}", f.name);
            end = f.offset + f.size();
        }
        let sum: usize = fields.iter().map(Field::size).sum();
        assert_eq!(sum, size_of::<M>(), "{name}: sum of field sizes");
        assert_eq!(end, size_of::<M>(), "{name}: last field ends the struct");
        let mut names: Vec<&str> = fields.iter().map(|f| f.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), fields.len(), "{name}: duplicate field names");
    }

    #[test]
    fn fields_tile_every_payload_exactly() {
        check_tiles::<ImuSample>();
        check_tiles::<OpticalAzimuth>();
        check_tiles::<Truth>();
        check_tiles::<AlignState>();
        check_tiles::<AlignHandoff>();
        check_tiles::<NavState>();
        check_tiles::<Heartbeat>();
        check_tiles::<SequenceEvent>();
        check_tiles::<ControlCommand>();
        check_tiles::<TelecommandAck>();
        check_tiles::<RunIdentity>();
        check_tiles::<TimeCorrelation>();
        check_tiles::<GpsFix>();
        assert_eq!(
            MAX_PAYLOAD_SIZE,
            Topic::ALL
                .iter()
                .map(|t| payload_size(*t))
                .max()
                .unwrap_or(0)
        );
    }

    #[test]
    fn field_offsets_point_at_the_named_values() {
        // Distinct values in every slot of a matrix and arrays: reading through the schema
        // must find each at its flattened name.
        let mut n = NavState::default();
        n.header.seq = 7;
        n.header.status = 0xA5;
        for r in 0..3 {
            for c in 0..3 {
                n.c_b_e[r][c] = (10 * r + c) as f64;
            }
        }
        n.v_ned_mps = [1.5, -2.5, 3.5];
        n.samples_missing = 99;
        let bytes = bytemuck::bytes_of(&n);
        let get = |name: &str| {
            let f = NavState::FIELDS.iter().find(|f| f.name == name).unwrap();
            f.ty.read_ne(&bytes[f.offset..]).unwrap()
        };
        assert_eq!(get("header.seq"), Value::U64(7));
        assert_eq!(get("header.status"), Value::U32(0xA5));
        assert_eq!(get("c_b_e[1][2]"), Value::F64(12.0));
        assert_eq!(get("c_b_e[2][0]"), Value::F64(20.0));
        assert_eq!(get("v_ned_mps[1]"), Value::F64(-2.5));
        assert_eq!(get("samples_missing"), Value::U64(99));
    }
}
