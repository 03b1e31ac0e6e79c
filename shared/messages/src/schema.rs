//! Field-by-field description of every payload: the single source the CCSDS downlink
//! (big-endian user data) and the XTCE packet definition are generated from.
//!
//! For every payload type the scalar fields are listed in declaration order, flattened:
//! the common header as `header.seq`, `header.sample_seq`, …, arrays as `name[0]`, `name[1]`,
//! …, row-major matrices as `name[r][c]`. Each field has its type, unit (ASCII, `""` when
//! dimensionless or an id/flag), byte offset inside the `#[repr(C)]` struct (computed with
//! `core::mem::offset_of!`, so the compiler checks the names) and a one-line description.
//! Because the payloads have no padding, the fields tile each struct exactly (tested below).

use crate::{
    AlignHandoff, AlignState, ControlCommand, Heartbeat, ImuSample, Message, NavState,
    OpticalAzimuth, SequenceEvent, Topic, Truth,
};
use core::mem::{offset_of, size_of};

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
    /// One line.
    pub description: &'static str,
}

impl Field {
    const fn new(
        name: &'static str,
        ty: FieldType,
        unit: &'static str,
        offset: usize,
        description: &'static str,
    ) -> Field {
        Field {
            name,
            ty,
            unit,
            offset,
            description,
        }
    }

    /// Size in bytes.
    pub const fn size(&self) -> usize {
        self.ty.size()
    }
}

/// A payload whose fields are listed.
pub trait Schema: Message {
    /// Every scalar field, flattened, in declaration (= offset) order.
    const FIELDS: &'static [Field];
}

/// Builds a `&'static [Field]` for a payload type from a compact list:
/// `header;` (the common header), `name: T, "unit", "desc";` (scalar),
/// `name[2]: T, …;` / `name[3]: T, …;` (arrays), `name[3][3]: T, …;` (row-major 3×3).
macro_rules! fields {
    ($t:ty; $($rest:tt)*) => { fields!(@acc $t; []; $($rest)*) };
    (@acc $t:ty; [$($acc:expr,)*];) => { &[$($acc,)*] };
    (@acc $t:ty; [$($acc:expr,)*]; header; $($rest:tt)*) => {
        fields!(@acc $t; [$($acc,)*
            Field::new("header.seq", FieldType::U64, "", offset_of!($t, header.seq),
                "per-topic sequence number, +1 per published message from 0"),
            Field::new("header.sample_seq", FieldType::U64, "", offset_of!($t, header.sample_seq),
                "IMU sample sequence number this message derives from"),
            Field::new("header.t_sample_ns", FieldType::I64, "ns", offset_of!($t, header.t_sample_ns),
                "mission time of that IMU sample since sensor power-on"),
            Field::new("header.t_pub_ns", FieldType::U64, "ns", offset_of!($t, header.t_pub_ns),
                "CLOCK_MONOTONIC at publish, 0 when not stamped"),
            Field::new("header.t_in_ns", FieldType::U64, "ns", offset_of!($t, header.t_in_ns),
                "CLOCK_MONOTONIC when the publisher had the input (IMU receive or release), 0 when not stamped"),
            Field::new("header.crc", FieldType::U32, "", offset_of!($t, header.crc),
                "CRC-32 (IEEE 802.3) of the payload with this field zeroed"),
            Field::new("header.status", FieldType::U32, "", offset_of!($t, header.status),
                "status/validity bits (VALID, SATURATED, DEGRADED, IN_FLIGHT, RESUMED)"),
        ]; $($rest)*)
    };
    (@acc $t:ty; [$($acc:expr,)*]; $n:ident [3][3]: $k:ident, $u:literal, $d:literal; $($rest:tt)*) => {
        fields!(@acc $t; [$($acc,)*
            fields!(@el $t, $n, "[0][0]", 0, $k, $u, $d),
            fields!(@el $t, $n, "[0][1]", 1, $k, $u, $d),
            fields!(@el $t, $n, "[0][2]", 2, $k, $u, $d),
            fields!(@el $t, $n, "[1][0]", 3, $k, $u, $d),
            fields!(@el $t, $n, "[1][1]", 4, $k, $u, $d),
            fields!(@el $t, $n, "[1][2]", 5, $k, $u, $d),
            fields!(@el $t, $n, "[2][0]", 6, $k, $u, $d),
            fields!(@el $t, $n, "[2][1]", 7, $k, $u, $d),
            fields!(@el $t, $n, "[2][2]", 8, $k, $u, $d),
        ]; $($rest)*)
    };
    (@acc $t:ty; [$($acc:expr,)*]; $n:ident [2]: $k:ident, $u:literal, $d:literal; $($rest:tt)*) => {
        fields!(@acc $t; [$($acc,)*
            fields!(@el $t, $n, "[0]", 0, $k, $u, $d),
            fields!(@el $t, $n, "[1]", 1, $k, $u, $d),
        ]; $($rest)*)
    };
    (@acc $t:ty; [$($acc:expr,)*]; $n:ident [3]: $k:ident, $u:literal, $d:literal; $($rest:tt)*) => {
        fields!(@acc $t; [$($acc,)*
            fields!(@el $t, $n, "[0]", 0, $k, $u, $d),
            fields!(@el $t, $n, "[1]", 1, $k, $u, $d),
            fields!(@el $t, $n, "[2]", 2, $k, $u, $d),
        ]; $($rest)*)
    };
    (@acc $t:ty; [$($acc:expr,)*]; $n:ident: $k:ident, $u:literal, $d:literal; $($rest:tt)*) => {
        fields!(@acc $t; [$($acc,)*
            Field::new(stringify!($n), FieldType::$k, $u, offset_of!($t, $n), $d),
        ]; $($rest)*)
    };
    (@el $t:ty, $n:ident, $suffix:literal, $i:expr, $k:ident, $u:literal, $d:literal) => {
        Field::new(
            concat!(stringify!($n), $suffix),
            FieldType::$k,
            $u,
            offset_of!($t, $n) + $i * FieldType::$k.size(),
            $d,
        )
    };
}

impl Schema for ImuSample {
    const FIELDS: &'static [Field] = fields!(ImuSample;
        header;
        gyro_counts[3]: I64, "count", "cumulative gyro pulses since power-on, per sensor axis";
        accel_counts[3]: I64, "count", "cumulative accelerometer pulses since power-on, per sensor axis";
        gyro_quantum_rad: F64, "rad", "gyro pulse weight (rad per pulse)";
        accel_quantum_mps: F64, "m/s", "accelerometer pulse weight (m/s per pulse)";
    );
}

impl Schema for OpticalAzimuth {
    const FIELDS: &'static [Field] = fields!(OpticalAzimuth;
        header;
        yaw_rad: F64, "rad", "theodolite-measured yaw of the body in local NED";
        sigma_rad: F64, "rad", "1-sigma of the azimuth measurement";
    );
}

impl Schema for Truth {
    const FIELDS: &'static [Field] = fields!(Truth;
        header;
        r_e_m[3]: F64, "m", "true IMU position in ECEF";
        v_e_mps[3]: F64, "m/s", "true Earth-relative velocity in ECEF";
        c_b_e[3][3]: F64, "", "true body-to-ECEF direction cosine matrix, row-major";
        lat_rad: F64, "rad", "true geodetic latitude";
        lon_rad: F64, "rad", "true longitude";
        h_m: F64, "m", "true height above the WGS-84 ellipsoid";
        v_ned_mps[3]: F64, "m/s", "true Earth-relative velocity in local NED";
        rpy_rad[3]: F64, "rad", "true 3-2-1 Euler angles (roll, pitch, yaw) of the body in NED";
        f_b_mps2[3]: F64, "m/s^2", "true specific force in the body frame";
    );
}

impl Schema for AlignState {
    const FIELDS: &'static [Field] = fields!(AlignState;
        header;
        phase: U32, "", "alignment phase: 0 coarse, 1 fine, 2 handed off";
        filter: U32, "", "filter: 0 PI loop, 1 Kalman filter";
        c_b_n[3][3]: F64, "", "estimated body-to-NED direction cosine matrix, row-major";
        rpy_rad[3]: F64, "rad", "3-2-1 Euler angles (roll, pitch, yaw) of the estimate";
        bias_gyro_b_radps[3]: F64, "rad/s", "gyro bias estimate in the body frame";
        bias_accel_b_mps2[3]: F64, "m/s^2", "accelerometer bias estimate in the body frame";
        bias_accel_vertical_mps2: F64, "m/s^2", "vertical accelerometer bias estimate";
        vz_mps: F64, "m/s", "vertical velocity estimate, down positive";
        err_filtered_rad[3]: F64, "rad", "filtered attitude error driving the loop, NED";
        samples_used: U64, "count", "IMU samples consumed since power-on";
        samples_rejected: U64, "count", "IMU samples rejected (corrupt, implausible, stale)";
    );
}

impl Schema for AlignHandoff {
    const FIELDS: &'static [Field] = fields!(AlignHandoff;
        header;
        filter: U32, "", "filter that produced the handoff: 0 PI loop, 1 Kalman filter";
        liftoff_source: U32, "", "liftoff source: 1 commanded, 2 detected from accelerometers";
        c_b_n[3][3]: F64, "", "estimated body-to-NED direction cosine matrix at liftoff, row-major";
        bias_gyro_b_radps[3]: F64, "rad/s", "gyro bias estimate in the body frame";
        bias_accel_b_mps2[3]: F64, "m/s^2", "accelerometer bias estimate in the body frame";
        bias_accel_vertical_mps2: F64, "m/s^2", "vertical accelerometer bias estimate";
        lat_rad: F64, "rad", "pad survey geodetic latitude";
        lon_rad: F64, "rad", "pad survey longitude";
        h_m: F64, "m", "pad survey height above the WGS-84 ellipsoid";
        tilt_sigma_rad: F64, "rad", "1-sigma tilt uncertainty";
        yaw_sigma_rad: F64, "rad", "1-sigma azimuth uncertainty";
        vz_mps: F64, "m/s", "last vertical velocity estimate magnitude";
        residual_rad: F64, "rad", "last filtered attitude error magnitude";
    );
}

impl Schema for NavState {
    const FIELDS: &'static [Field] = fields!(NavState;
        header;
        r_e_m[3]: F64, "m", "navigated position in ECEF";
        v_e_mps[3]: F64, "m/s", "navigated Earth-relative velocity in ECEF";
        c_b_e[3][3]: F64, "", "navigated body-to-ECEF direction cosine matrix, row-major";
        lat_rad: F64, "rad", "navigated geodetic latitude";
        lon_rad: F64, "rad", "navigated longitude";
        h_m: F64, "m", "navigated height above the WGS-84 ellipsoid";
        v_ned_mps[3]: F64, "m/s", "navigated velocity in local NED";
        rpy_rad[3]: F64, "rad", "navigated 3-2-1 Euler angles (roll, pitch, yaw) in NED";
        samples_integrated: U64, "count", "IMU samples integrated since the handoff";
        samples_missing: U64, "count", "IMU samples missing (gaps bridged by cumulative counts)";
    );
}

impl Schema for Heartbeat {
    const FIELDS: &'static [Field] = fields!(Heartbeat;
        header;
        service: U32, "", "service id: 1 sensor, 2 alignment, 3 navigation, 4 telemetry, 5 flightctl";
        state: U32, "", "0 starting, 1 ready, 2 running, 3 stopping";
        last_sample_seq: U64, "", "last IMU sample processed";
        pid: U64, "", "process id";
        status[2]: F64, "", "live status: alignment |e_f| horizontal (rad) and vz (m/s); navigation height (m) and speed (m/s)";
    );
}

impl Schema for SequenceEvent {
    const FIELDS: &'static [Field] = fields!(SequenceEvent;
        header;
        kind: U32, "", "event kind (status::EventKind)";
        source: U32, "", "source service id";
        topic: U32, "", "topic id a detection was seen on, 0 for sequence events";
        severity: U32, "", "severity: 0 info, 1 warning, 2 error, 3 critical";
        value: F64, "", "event-specific value, e.g. the sample number or a gap length";
        count: U64, "", "detections: the source's running count of this kind on this topic";
    );
}

impl Schema for ControlCommand {
    const FIELDS: &'static [Field] = fields!(ControlCommand;
        header;
        kind: U32, "", "command kind: 1 stop, 2 liftoff, 3 start, 4 end of stream, 5/6 fault on/off, 7 hold, 8 resume";
        target: U32, "", "target service id, 0 = all";
        arg: U64, "", "command argument, e.g. the liftoff sample number";
        source: U32, "", "sender: 5 flightctl, 6 an operator's tool";
        _reserved: U32, "", "zero";
    );
}

/// The fields of a topic's payload.
pub const fn schema(topic: Topic) -> &'static [Field] {
    match topic {
        Topic::ImuSamples => ImuSample::FIELDS,
        Topic::OpticalAzimuth => OpticalAzimuth::FIELDS,
        Topic::SimTruth => Truth::FIELDS,
        Topic::AlignState => AlignState::FIELDS,
        Topic::AlignHandoff => AlignHandoff::FIELDS,
        Topic::NavState => NavState::FIELDS,
        Topic::HealthHeartbeat => Heartbeat::FIELDS,
        Topic::SequenceEvents => SequenceEvent::FIELDS,
        Topic::ControlCommand => ControlCommand::FIELDS,
    }
}

/// Size in bytes of a topic's payload.
pub const fn payload_size(topic: Topic) -> usize {
    match topic {
        Topic::ImuSamples => size_of::<ImuSample>(),
        Topic::OpticalAzimuth => size_of::<OpticalAzimuth>(),
        Topic::SimTruth => size_of::<Truth>(),
        Topic::AlignState => size_of::<AlignState>(),
        Topic::AlignHandoff => size_of::<AlignHandoff>(),
        Topic::NavState => size_of::<NavState>(),
        Topic::HealthHeartbeat => size_of::<Heartbeat>(),
        Topic::SequenceEvents => size_of::<SequenceEvent>(),
        Topic::ControlCommand => size_of::<ControlCommand>(),
    }
}

/// Rust type name of a topic's payload (`ImuSample`, …).
pub const fn payload_type_name(topic: Topic) -> &'static str {
    match topic {
        Topic::ImuSamples => "ImuSample",
        Topic::OpticalAzimuth => "OpticalAzimuth",
        Topic::SimTruth => "Truth",
        Topic::AlignState => "AlignState",
        Topic::AlignHandoff => "AlignHandoff",
        Topic::NavState => "NavState",
        Topic::HealthHeartbeat => "Heartbeat",
        Topic::SequenceEvents => "SequenceEvent",
        Topic::ControlCommand => "ControlCommand",
    }
}

/// The largest payload size over all topics.
pub const MAX_PAYLOAD_SIZE: usize = {
    let mut max = 0;
    let mut i = 0;
    while i < Topic::ALL.len() {
        let s = payload_size(Topic::ALL[i]);
        if s > max {
            max = s;
        }
        i += 1;
    }
    max
};

#[cfg(test)]
mod tests {
    use super::*;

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
