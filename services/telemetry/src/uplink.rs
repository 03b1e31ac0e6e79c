//! Telecommands from the ground: CCSDS space packets over UDP, each declared once in
//! [`TELECOMMANDS`] (function code, arguments with type, unit and range), the source the
//! checks ([`decode`]), the encoder of `padnav tlm send` ([`encode`]) and the XTCE
//! `CommandMetaData` ([`crate::xtce`]) all read.
//!
//! ```text
//! packet      := primary header (6 octets) | function code u16 | arguments | crc16 (2 octets)
//! primary hdr := version 0 (3 bits) | type 1 = telecommand (1) | secondary header flag 0 (1) |
//!                APID 0x180 (11) | sequence flags 0b11 = unsegmented (2) | sequence count (14) |
//!                data length u16 = (2 + arguments + 2) − 1
//! arguments   := the command's arguments in order, big-endian: u32, or f64 (IEEE 754)
//! crc16       := CRC-16/CCITT-FALSE over everything before it, big-endian (as the downlink's)
//! ```
//! (CCSDS 133.0-B-2 for the primary header; the CRC is ECSS-E-ST-70-41C's Packet Error
//! Control.) The checks, in order, each with its counted reason
//! ([`TelecommandResult`]): a datagram shorter than a header and its CRC, or not the length
//! its header says — `bad_length`; the CRC — `bad_crc`; version, type, secondary header flag
//! or sequence flags — `bad_header`; the APID — `unknown_apid`; the function code —
//! `unknown_command`; the command's own length — `bad_length`; every argument in its range
//! (and finite) — `out_of_range`. Whether the run's phase allows it is flightctl's check
//! (`not_allowed_now`, [`crate::ground`]).

use crate::ccsds::{crc16_ccitt, CRC_LEN, PRIMARY_HEADER_LEN};
use padnav_messages::status::{TelecommandCode, TelecommandResult};

/// The telecommand APID (padnav's allocation, outside the telemetry's 0x100 + topic id).
pub const TC_APID: u16 = 0x180;
/// Octets of the function code.
pub const CODE_LEN: usize = 2;
/// Longest telecommand of [`TELECOMMANDS`] (header, code, two f64, CRC).
pub const MAX_TC_LEN: usize = PRIMARY_HEADER_LEN + CODE_LEN + 16 + CRC_LEN;
/// Packet type telecommand and no secondary header in the packet id word (CCSDS 133.0-B-2
/// §4.1.3.3): type bit 12 set, secondary header flag bit 11 clear.
const TC_TYPE_BITS: u16 = 0x1000;
/// Sequence flags "unsegmented" (CCSDS 133.0-B-2 §4.1.3.4.2.2).
const SEQ_FLAGS_UNSEGMENTED: u16 = 0b11;

/// Type of one argument on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArgType {
    /// Unsigned 32-bit integer, big-endian.
    U32,
    /// IEEE 754 double, big-endian.
    F64,
}

impl ArgType {
    pub const fn size(self) -> usize {
        match self {
            ArgType::U32 => 4,
            ArgType::F64 => 8,
        }
    }
}

/// One argument of a telecommand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArgSpec {
    /// Name (XTCE argument name, `padnav tlm send` option).
    pub name: &'static str,
    pub ty: ArgType,
    pub unit: &'static str,
    /// Smallest and largest accepted value (inclusive).
    pub min: f64,
    pub max: f64,
    pub description: &'static str,
}

/// One telecommand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TcSpec {
    pub code: TelecommandCode,
    pub description: &'static str,
    pub args: &'static [ArgSpec],
    /// When flightctl accepts it.
    pub allowed: &'static str,
}

impl TcSpec {
    /// The command's name (`noop`, `fault_off`, …).
    pub fn name(&self) -> &'static str {
        self.code.name()
    }
    /// Octets of its arguments.
    pub fn args_len(&self) -> usize {
        self.args.iter().map(|a| a.ty.size()).sum()
    }
    /// Octets of the whole packet.
    pub fn packet_len(&self) -> usize {
        PRIMARY_HEADER_LEN + CODE_LEN + self.args_len() + CRC_LEN
    }
}

/// Largest fault index a telecommand can name (a run refuses an index beyond its own
/// `[[faults]]` list as `out_of_range` too).
pub const MAX_FAULT_INDEX: f64 = 65_535.0;
/// Smallest azimuth σ accepted: 0.01″, below any theodolite's resolution.
pub const MIN_AZIMUTH_SIGMA_RAD: f64 = 0.01 * arcsec_rad();
/// Largest azimuth σ accepted: 1°; beyond it the coarse gyrocompass (±0.3°) knows better.
pub const MAX_AZIMUTH_SIGMA_RAD: f64 = 3600.0 * arcsec_rad();

/// One arcsecond in rad (π / 648 000).
const fn arcsec_rad() -> f64 {
    core::f64::consts::PI / 648_000.0
}

const FAULT_INDEX: ArgSpec = ArgSpec {
    name: "fault_index",
    ty: ArgType::U32,
    unit: "",
    min: 0.0,
    max: MAX_FAULT_INDEX,
    description: "index of the fault in the run's [[faults]] list (0 = the first); one beyond the run's list is out of range",
};

/// Every telecommand, in function-code order.
pub const TELECOMMANDS: [TcSpec; 6] = [
    TcSpec {
        code: TelecommandCode::Noop,
        description: "do nothing; acknowledged like every telecommand, routed to every service as a no-op",
        args: &[],
        allowed: "any time the uplink listens",
    },
    TcSpec {
        code: TelecommandCode::FaultOn,
        description: "switch a fault of the run's [[faults]] on (fault injection)",
        args: &[FAULT_INDEX],
        allowed: "after the start",
    },
    TcSpec {
        code: TelecommandCode::FaultOff,
        description: "switch a fault of the run's [[faults]] off",
        args: &[FAULT_INDEX],
        allowed: "after the start",
    },
    TcSpec {
        code: TelecommandCode::OpticalAzimuth,
        description: "an optical azimuth of the vehicle on the pad (yaw of the body in local NED and its 1 sigma), used by the alignment like the theodolite's",
        args: &[
            ArgSpec {
                name: "azimuth_rad",
                ty: ArgType::F64,
                unit: "rad",
                min: -core::f64::consts::PI,
                max: core::f64::consts::PI,
                description: "yaw of the body in local NED",
            },
            ArgSpec {
                name: "sigma_rad",
                ty: ArgType::F64,
                unit: "rad",
                min: MIN_AZIMUTH_SIGMA_RAD,
                max: MAX_AZIMUTH_SIGMA_RAD,
                description: "1 sigma of the azimuth (0.01 to 3600 arcsec)",
            },
        ],
        allowed: "after the start, on the pad, at least 1 s before liftoff",
    },
    TcSpec {
        code: TelecommandCode::CountdownHold,
        description: "hold the countdown: liftoff is disarmed, the pad phase goes on",
        args: &[],
        allowed: "real time, after the start, at least 2 s before liftoff, not held",
    },
    TcSpec {
        code: TelecommandCode::CountdownResume,
        description: "resume the countdown: liftoff is armed again with the time that was left at the hold",
        args: &[],
        allowed: "while held",
    },
];

/// The declaration of a function code.
pub fn spec(code: TelecommandCode) -> Option<&'static TcSpec> {
    TELECOMMANDS.iter().find(|s| s.code == code)
}

/// The declaration of a command name (`noop`, `fault_off`, …).
pub fn spec_named(name: &str) -> Option<&'static TcSpec> {
    TELECOMMANDS.iter().find(|s| s.name() == name)
}

/// A telecommand read from a datagram: what is known of it at each stage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Received {
    /// APID (0 before the header was read).
    pub apid: u16,
    /// 14-bit sequence count.
    pub seq_count: u16,
    /// The function code (`Unreadable` before it was read or if it is no command's).
    pub code: Option<TelecommandCode>,
    /// The raw function code as sent.
    pub raw_code: u16,
    /// The arguments in declaration order (u32 as f64, exactly).
    pub args: [f64; 2],
    pub length: usize,
}

/// A rejected telecommand: its reason and what was read before.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {detail}", result.name())]
pub struct Rejected {
    pub result: TelecommandResult,
    pub detail: String,
    pub got: Received,
}

fn reject(result: TelecommandResult, got: Received, detail: String) -> Rejected {
    Rejected {
        result,
        detail,
        got,
    }
}

/// Check one datagram (module doc): the telecommand, or why not.
pub fn decode(datagram: &[u8]) -> Result<Received, Rejected> {
    use TelecommandResult as R;
    let mut got = Received {
        length: datagram.len(),
        ..Received::default()
    };
    let min = PRIMARY_HEADER_LEN + CODE_LEN + CRC_LEN;
    if datagram.len() < min {
        return Err(reject(
            R::BadLength,
            got,
            format!(
                "{} octets, a telecommand has at least {min}",
                datagram.len()
            ),
        ));
    }
    let w = |i: usize| u16::from_be_bytes([datagram[i], datagram[i + 1]]);
    let (id, psc, data_len) = (w(0), w(2), w(4));
    got.apid = id & 0x07FF;
    got.seq_count = psc & 0x3FFF;
    // data length field: octets after the primary header − 1 (CCSDS 133.0-B-2 §4.1.3.5)
    let total = PRIMARY_HEADER_LEN + usize::from(data_len) + 1;
    if total != datagram.len() {
        return Err(reject(
            R::BadLength,
            got,
            format!(
                "header says {total} octets, datagram has {}",
                datagram.len()
            ),
        ));
    }
    let n = datagram.len();
    let stored = w(n - CRC_LEN);
    let computed = crc16_ccitt(&datagram[..n - CRC_LEN]);
    if stored != computed {
        return Err(reject(
            R::BadCrc,
            got,
            format!("CRC {stored:#06x}, computed {computed:#06x}"),
        ));
    }
    let version = datagram[0] >> 5;
    if version != 0 || id & 0x1800 != TC_TYPE_BITS || psc >> 14 != SEQ_FLAGS_UNSEGMENTED {
        return Err(reject(
            R::BadHeader,
            got,
            format!("packet id {id:#06x}, sequence control {psc:#06x}: not a version-0 unsegmented telecommand without secondary header"),
        ));
    }
    if got.apid != TC_APID {
        return Err(reject(
            R::UnknownApid,
            got,
            format!("APID {:#05x}, telecommands use {TC_APID:#05x}", got.apid),
        ));
    }
    got.raw_code = w(PRIMARY_HEADER_LEN);
    let Some(s) = TelecommandCode::from_u32(u32::from(got.raw_code)).and_then(spec) else {
        return Err(reject(
            R::UnknownCommand,
            got,
            format!("function code {}", got.raw_code),
        ));
    };
    got.code = Some(s.code);
    if n != s.packet_len() {
        return Err(reject(
            R::BadLength,
            got,
            format!("{} is {} octets, this one {n}", s.name(), s.packet_len()),
        ));
    }
    let mut at = PRIMARY_HEADER_LEN + CODE_LEN;
    for (i, a) in s.args.iter().enumerate() {
        let b = &datagram[at..at + a.ty.size()];
        let v = match a.ty {
            ArgType::U32 => f64::from(u32::from_be_bytes([b[0], b[1], b[2], b[3]])),
            ArgType::F64 => f64::from_be_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]),
        };
        if let Some(slot) = got.args.get_mut(i) {
            *slot = v;
        }
        // written so that NaN fails
        if !(v >= a.min && v <= a.max) {
            return Err(reject(
                R::OutOfRange,
                got,
                format!(
                    "{}.{} = {v} outside [{}, {}] {}",
                    s.name(),
                    a.name,
                    a.min,
                    a.max,
                    a.unit
                ),
            ));
        }
        at += a.ty.size();
    }
    Ok(got)
}

/// Errors of [`encode`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EncodeError {
    #[error("{command} takes {expected} argument(s) ({names}), {found} given")]
    ArgCount {
        command: &'static str,
        expected: usize,
        found: usize,
        names: String,
    },
    #[error("{command}.{arg} = {value} is outside [{min}, {max}] {unit}")]
    Range {
        command: &'static str,
        arg: &'static str,
        value: f64,
        min: f64,
        max: f64,
        unit: &'static str,
    },
    #[error("buffer of {have} octets, the telecommand needs {need}")]
    Buffer { need: usize, have: usize },
}

/// Build telecommand `s` with `args` (in declaration order; u32 arguments as whole numbers)
/// and sequence count `seq_count` (mod 2^14) into `buf`; returns its length. Arguments out
/// of range are refused here (a ground tool checks before it sends).
pub fn encode(
    s: &TcSpec,
    args: &[f64],
    seq_count: u16,
    buf: &mut [u8],
) -> Result<usize, EncodeError> {
    if args.len() != s.args.len() {
        return Err(EncodeError::ArgCount {
            command: s.name(),
            expected: s.args.len(),
            found: args.len(),
            names: s.args.iter().map(|a| a.name).collect::<Vec<_>>().join(", "),
        });
    }
    let n = s.packet_len();
    if buf.len() < n {
        return Err(EncodeError::Buffer {
            need: n,
            have: buf.len(),
        });
    }
    let head = [
        TC_TYPE_BITS | TC_APID,
        (SEQ_FLAGS_UNSEGMENTED << 14) | (seq_count & 0x3FFF),
        (n - PRIMARY_HEADER_LEN - 1) as u16,
        s.code as u16,
    ];
    for (i, w) in head.iter().enumerate() {
        buf[2 * i..2 * i + 2].copy_from_slice(&w.to_be_bytes());
    }
    let mut at = PRIMARY_HEADER_LEN + CODE_LEN;
    for (a, &v) in s.args.iter().zip(args) {
        let whole = a.ty != ArgType::U32 || v.fract() == 0.0;
        if !(v >= a.min && v <= a.max && whole) {
            return Err(EncodeError::Range {
                command: s.name(),
                arg: a.name,
                value: v,
                min: a.min,
                max: a.max,
                unit: a.unit,
            });
        }
        match a.ty {
            ArgType::U32 => buf[at..at + 4].copy_from_slice(&(v as u32).to_be_bytes()),
            ArgType::F64 => buf[at..at + 8].copy_from_slice(&v.to_be_bytes()),
        }
        at += a.ty.size();
    }
    let crc = crc16_ccitt(&buf[..n - CRC_LEN]);
    buf[n - CRC_LEN..n].copy_from_slice(&crc.to_be_bytes());
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use TelecommandResult as R;

    /// A telecommand built by hand, byte by byte, with a bitwise CRC of its own (not
    /// padnav's encoder nor its table-driven CRC).
    fn by_hand(apid: u16, code: u16, args: &[u8], fix_len: Option<u16>) -> Vec<u8> {
        let mut v = Vec::new();
        v.extend_from_slice(&(0x1000 | apid).to_be_bytes());
        v.extend_from_slice(&(0xC000u16 | 7).to_be_bytes());
        let len = fix_len.unwrap_or((2 + args.len() + 2 - 1) as u16);
        v.extend_from_slice(&len.to_be_bytes());
        v.extend_from_slice(&code.to_be_bytes());
        v.extend_from_slice(args);
        let mut crc: u16 = 0xFFFF;
        for &b in &v {
            crc ^= u16::from(b) << 8;
            for _ in 0..8 {
                crc = if crc & 0x8000 != 0 {
                    (crc << 1) ^ 0x1021
                } else {
                    crc << 1
                };
            }
        }
        v.extend_from_slice(&crc.to_be_bytes());
        v
    }

    #[test]
    fn hand_built_commands_decode_and_match_the_encoder() {
        let off = by_hand(0x180, 3, &2u32.to_be_bytes(), None);
        let got = decode(&off).unwrap();
        assert_eq!(got.code, Some(TelecommandCode::FaultOff));
        assert_eq!(got.args[0], 2.0);
        assert_eq!(got.seq_count, 7);
        let mut buf = [0u8; MAX_TC_LEN];
        let n = encode(
            spec(TelecommandCode::FaultOff).unwrap(),
            &[2.0],
            7,
            &mut buf,
        )
        .unwrap();
        assert_eq!(
            &buf[..n],
            &off[..],
            "padnav's encoder = the hand-built bytes"
        );
        let mut az = Vec::new();
        az.extend_from_slice(&0.5f64.to_be_bytes());
        az.extend_from_slice(&1e-5f64.to_be_bytes());
        let got = decode(&by_hand(0x180, 4, &az, None)).unwrap();
        assert_eq!(got.args, [0.5, 1e-5]);
        assert!(decode(&by_hand(0x180, 1, &[], None)).is_ok());
    }

    #[test]
    fn every_bad_telecommand_has_its_reason() {
        let good = by_hand(0x180, 3, &2u32.to_be_bytes(), None);
        let reason = |d: &[u8]| decode(d).unwrap_err().result;
        let mut bad_crc = good.clone();
        bad_crc[9] ^= 1;
        assert_eq!(reason(&bad_crc), R::BadCrc);
        assert_eq!(
            reason(&by_hand(0x181, 3, &2u32.to_be_bytes(), None)),
            R::UnknownApid
        );
        assert_eq!(reason(&good[..good.len() - 1]), R::BadLength);
        assert_eq!(reason(&good[..5]), R::BadLength);
        assert_eq!(reason(&[]), R::BadLength);
        // consistent header and CRC but one octet short of the command's arguments
        assert_eq!(reason(&by_hand(0x180, 3, &[0, 0, 2], None)), R::BadLength);
        assert_eq!(reason(&by_hand(0x180, 99, &[], None)), R::UnknownCommand);
        let mut far = Vec::new();
        far.extend_from_slice(&4.0f64.to_be_bytes());
        far.extend_from_slice(&1e-5f64.to_be_bytes());
        let r = decode(&by_hand(0x180, 4, &far, None)).unwrap_err();
        assert_eq!(r.result, R::OutOfRange);
        assert!(r.to_string().contains("azimuth_rad"), "{r}");
        let mut nan = Vec::new();
        nan.extend_from_slice(&0.1f64.to_be_bytes());
        nan.extend_from_slice(&f64::NAN.to_be_bytes());
        assert_eq!(reason(&by_hand(0x180, 4, &nan, None)), R::OutOfRange);
        assert_eq!(
            reason(&by_hand(0x180, 3, &70_000u32.to_be_bytes(), None)),
            R::OutOfRange
        );
        // telemetry type, re-sealed: a bad header
        let mut tm = good.clone();
        tm[0] &= !0x10;
        let n = tm.len();
        let crc = crc16_ccitt(&tm[..n - 2]);
        tm[n - 2..].copy_from_slice(&crc.to_be_bytes());
        assert_eq!(reason(&tm), R::BadHeader);
    }

    #[test]
    fn the_encoder_refuses_what_the_checks_would() {
        let mut buf = [0u8; MAX_TC_LEN];
        let s = spec(TelecommandCode::OpticalAzimuth).unwrap();
        assert!(matches!(
            encode(s, &[0.1], 0, &mut buf),
            Err(EncodeError::ArgCount { .. })
        ));
        assert!(matches!(
            encode(s, &[0.1, 1.0], 0, &mut buf),
            Err(EncodeError::Range {
                arg: "sigma_rad",
                ..
            })
        ));
        let f = spec(TelecommandCode::FaultOn).unwrap();
        assert!(encode(f, &[1.5], 0, &mut buf).is_err());
        assert!(encode(f, &[1.0], 0, &mut buf[..5]).is_err());
        for s in &TELECOMMANDS {
            assert!(s.packet_len() <= MAX_TC_LEN);
            assert_eq!(spec_named(s.name()), Some(s));
        }
    }
}
