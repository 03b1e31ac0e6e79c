//! The packets' time: a CCSDS Unsegmented Time Code (CUC, CCSDS 301.0-B-4 §3.2) of the
//! instant a message stands for, in every packet's secondary header.
//!
//! ```text
//! P-field (implicit, not sent) = 0x1E: extension 0 | time code id 001 (level 1: epoch
//!                                1958-01-01T00:00:00 TAI) | coarse octets − 1 = 3 | fine octets = 2
//! T-field (6 octets)           = coarse: TAI seconds since the epoch, u32 big-endian |
//!                                fine: binary fraction of a second, 2^-16 s, u16 big-endian
//! ```
//! The mission's clock is tied to UTC by `[time]`: mission time 0 (sample 0, power-on) is
//! `utc_start`, and TAI = UTC + `tai_minus_utc_s` over the whole run. So the T-field of a
//! message at mission time `t` is `utc_start + t + (TAI − UTC)` counted from 1958, truncated
//! to 2^-16 s (15.3 µs).
//!
//! Which instant: a message's own sample's (`header.t_sample_ns`), not when it was sent —
//! the 100 Hz instant for the IMU and everything derived from it. Messages that name their
//! sample only by number (`header.sample_seq`, with `t_sample_ns` 0: heartbeats, flightctl's
//! own events) stand for that sample's instant, `sample_seq × T`.

use padnav_messages::Topic;

/// The implicit P-field (CCSDS 301.0-B-4 §3.2.2): level-1 time code, 4 coarse + 2 fine octets.
pub const P_FIELD: u8 = 0x1E;
/// Octets of the T-field: 4 coarse + 2 fine.
pub const CUC_LEN: usize = 6;
/// Seconds from 1958-01-01 to 1970-01-01 (4383 days): the CUC level-1 epoch to the POSIX one,
/// both counted as calendar seconds.
pub const EPOCH_1958_TO_1970_S: i64 = 4_383 * 86_400;
/// One second in units of the fine time (2^-16 s, CCSDS 301.0-B-4 §3.2.4 with 2 fine octets).
pub const FINE_PER_S: u32 = 1 << 16;
const NS_PER_S: i128 = 1_000_000_000;

/// A T-field: TAI seconds since 1958-01-01 and 2^-16 s.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct Cuc {
    pub coarse_s: u32,
    pub fine: u16,
}

impl Cuc {
    /// The six octets, big-endian.
    pub fn to_bytes(self) -> [u8; CUC_LEN] {
        let c = self.coarse_s.to_be_bytes();
        let f = self.fine.to_be_bytes();
        [c[0], c[1], c[2], c[3], f[0], f[1]]
    }

    /// From six octets (`None` if fewer).
    pub fn from_bytes(b: &[u8]) -> Option<Cuc> {
        let b = b.get(..CUC_LEN)?;
        Some(Cuc {
            coarse_s: u32::from_be_bytes([b[0], b[1], b[2], b[3]]),
            fine: u16::from_be_bytes([b[4], b[5]]),
        })
    }

    /// TAI seconds since 1958-01-01 (f64: 2^-16 s is exact in it).
    pub fn seconds(self) -> f64 {
        f64::from(self.coarse_s) + f64::from(self.fine) / f64::from(FINE_PER_S)
    }

    /// TAI ns since 1958-01-01 (the fraction truncated to the ns below).
    pub fn tai_ns(self) -> i128 {
        i128::from(self.coarse_s) * NS_PER_S
            + i128::from(self.fine) * NS_PER_S / i128::from(FINE_PER_S)
    }
}

/// Errors of a time correlation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimeError {
    #[error("time.utc_start: {0}")]
    UtcStart(String),
    #[error("time.utc_start: not set (padnav run sets it to the wall clock at the start)")]
    Unset,
}

/// The mission's clock tied to TAI: mission time → CUC.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MissionClock {
    /// TAI ns since 1958-01-01 at mission time 0.
    epoch_tai_ns: i128,
    /// UTC of mission time 0, ns since 1970 (POSIX).
    utc_start_unix_ns: i128,
    tai_minus_utc_s: i64,
    /// IMU sample period (ns): the instant of a message known only by its sample number.
    period_ns: u64,
}

impl MissionClock {
    /// The clock of `utc_start_unix_ns` (UTC of mission time 0, ns since 1970) with TAI − UTC.
    pub fn new(utc_start_unix_ns: i128, tai_minus_utc_s: i64, period_ns: u64) -> MissionClock {
        let epoch_tai_ns =
            utc_start_unix_ns + i128::from(tai_minus_utc_s + EPOCH_1958_TO_1970_S) * NS_PER_S;
        MissionClock {
            epoch_tai_ns,
            utc_start_unix_ns,
            tai_minus_utc_s,
            period_ns,
        }
    }

    /// From a scenario's `[time]` (its `utc_start` must be set: `padnav run` resolves it).
    pub fn from_config(t: &padnav_config::Time, period_ns: u64) -> Result<MissionClock, TimeError> {
        let ns = t
            .utc_start_unix_ns()
            .ok_or(TimeError::Unset)?
            .map_err(TimeError::UtcStart)?;
        Ok(MissionClock::new(ns, t.tai_minus_utc_s, period_ns))
    }

    /// UTC of mission time 0 (ns since 1970, POSIX).
    pub fn utc_start_unix_ns(&self) -> i128 {
        self.utc_start_unix_ns
    }

    pub fn tai_minus_utc_s(&self) -> i64 {
        self.tai_minus_utc_s
    }

    /// The CUC of mission time `t_ns` (truncated to 2^-16 s; clamped to the code's range).
    pub fn cuc(&self, t_ns: i64) -> Cuc {
        let tai = (self.epoch_tai_ns + i128::from(t_ns)).max(0);
        let coarse = tai / NS_PER_S;
        if coarse > i128::from(u32::MAX) {
            return Cuc {
                coarse_s: u32::MAX,
                fine: u16::MAX,
            };
        }
        let frac_ns = tai % NS_PER_S;
        Cuc {
            coarse_s: coarse as u32,
            fine: (frac_ns * i128::from(FINE_PER_S) / NS_PER_S) as u16,
        }
    }

    /// UTC (ns since 1970, POSIX) of a CUC under this correlation.
    pub fn utc_unix_ns(&self, c: Cuc) -> i128 {
        c.tai_ns() - i128::from(self.tai_minus_utc_s + EPOCH_1958_TO_1970_S) * NS_PER_S
    }

    /// The mission time (ns) a message stands for, from its native payload: `t_sample_ns`,
    /// or `sample_seq × T` when it names its sample only by number (module doc).
    pub fn instant_ns(&self, payload: &[u8]) -> i64 {
        let word = |at: usize| -> u64 {
            payload
                .get(at..at + 8)
                .and_then(|b| b.try_into().ok())
                .map(u64::from_ne_bytes)
                .unwrap_or(0)
        };
        let sample_seq = word(core::mem::offset_of!(padnav_messages::Header, sample_seq));
        let t = word(core::mem::offset_of!(padnav_messages::Header, t_sample_ns)) as i64;
        if t != 0 || sample_seq == 0 {
            t
        } else {
            sample_seq
                .saturating_mul(self.period_ns)
                .min(i64::MAX as u64) as i64
        }
    }

    /// The CUC of a message (its payload in native layout) of any topic.
    pub fn cuc_of(&self, _topic: Topic, payload: &[u8]) -> Cuc {
        self.cuc(self.instant_ns(payload))
    }
}

/// `YYYY-MM-DDTHH:MM:SS.fffffffffZ` of ns since 1970 (POSIX).
pub fn format_utc(unix_ns: i128) -> String {
    padnav_config::ground::format_utc(unix_ns)
}

/// The wall clock now, ns since 1970 (`CLOCK_REALTIME`).
pub fn wall_clock_unix_ns() -> i128 {
    match std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH) {
        Ok(d) => d.as_nanos() as i128,
        Err(e) => -(e.duration().as_nanos() as i128),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p_field_bits_follow_ccsds_301() {
        // extension 0, time code id 001 (1958 TAI epoch), 3 = 4 coarse octets − 1, 2 fine
        assert_eq!(P_FIELD, (0b001 << 4) | (0b11 << 2) | 0b10);
    }

    #[test]
    fn known_instants() {
        // 1970-01-01T00:00:00Z with TAI − UTC = 37: 4383 days + 37 s after the 1958 epoch
        let c = MissionClock::new(0, 37, 10_000_000);
        assert_eq!(
            c.cuc(0),
            Cuc {
                coarse_s: 378_691_237,
                fine: 0
            }
        );
        // half a second later: fine = 2^15
        assert_eq!(c.cuc(500_000_000).fine, 1 << 15);
        // 2026-12-19T00:00:00Z (1_797_638_400 s POSIX): independent sum
        let c = MissionClock::new(1_797_638_400 * NS_PER_S, 37, 10_000_000);
        assert_eq!(c.cuc(0).coarse_s, 1_797_638_400 + 378_691_200 + 37);
        // truncation to 2^-16 s: below one fine step the fine count stays
        assert_eq!(c.cuc(15_258).fine, 0);
        assert_eq!(c.cuc(15_259).fine, 1);
    }

    #[test]
    fn round_trip_within_a_fine_step_and_bytes() {
        let c = MissionClock::new(1_797_638_400_123_456_789, 37, 10_000_000);
        for t in [0i64, 1, 10_000_000, 970_000_000_000, 123_456_789_012] {
            let cuc = c.cuc(t);
            let back = c.utc_unix_ns(cuc) - c.utc_start_unix_ns();
            let err = i128::from(t) - back;
            assert!((0..15_259).contains(&err), "t {t}: {err} ns");
            assert_eq!(Cuc::from_bytes(&cuc.to_bytes()), Some(cuc));
        }
        assert_eq!(Cuc::from_bytes(&[0; 5]), None);
    }

    #[test]
    fn a_heartbeat_stands_for_its_sample() {
        use padnav_messages::{Heartbeat, ImuSample};
        let c = MissionClock::new(0, 37, 10_000_000);
        let mut h = Heartbeat::default();
        h.header.sample_seq = 250;
        assert_eq!(c.instant_ns(bytemuck::bytes_of(&h)), 2_500_000_000);
        let mut s = ImuSample::default();
        s.header.sample_seq = 250;
        s.header.t_sample_ns = 2_500_000_001;
        assert_eq!(c.instant_ns(bytemuck::bytes_of(&s)), 2_500_000_001);
        assert_eq!(c.instant_ns(&[1, 2, 3]), 0);
    }
}
