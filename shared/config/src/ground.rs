//! `[time]` and `[uplink]`: how the ground segment sees a run — the UTC of the mission's
//! clock (the packets' CCSDS time codes) and the telecommand uplink.

use crate::ConfigError;
use serde::{Deserialize, Serialize};

/// `[time]`: the UTC correlation of the mission's clock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Time {
    /// UTC of mission time 0 (sample 0, power-on), `YYYY-MM-DDTHH:MM:SS[.fff…]Z`. Absent:
    /// `padnav run` takes the wall clock when the run starts and writes it into the run's
    /// resolved `scenario.toml`, so every process of the run (and a restarted one) agrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub utc_start: Option<String>,
    /// TAI − UTC (s) over the whole run: 37 since 2017-01-01 (IERS Bulletin C); the run
    /// ignores a leap second inside it.
    pub tai_minus_utc_s: i64,
}

impl Default for Time {
    fn default() -> Self {
        Time {
            utc_start: None,
            tai_minus_utc_s: 37,
        }
    }
}

/// Earliest `utc_start`: TAI − UTC is a whole number of seconds only from 1972 on (before,
/// UTC had rate offsets).
pub const UTC_START_MIN_UNIX_S: i64 = 63_072_000; // 1972-01-01T00:00:00Z
/// Latest `utc_start`: 4 coarse octets of TAI seconds since 1958 run out in February 2094
/// (CCSDS 301.0-B-4 §3.2); 2090 leaves four years of mission.
pub const UTC_START_MAX_UNIX_S: i64 = 3_786_825_600; // 2090-01-01T00:00:00Z

impl Time {
    /// `utc_start` as ns since 1970-01-01T00:00:00Z (POSIX), if it is set.
    pub fn utc_start_unix_ns(&self) -> Option<Result<i128, String>> {
        self.utc_start.as_deref().map(parse_utc)
    }

    /// Set `utc_start` to `unix_ns` if it is absent (the wall clock at a run's start).
    pub fn resolve_utc_start(&mut self, unix_ns: i128) {
        if self.utc_start.is_none() {
            self.utc_start = Some(format_utc(unix_ns));
        }
    }

    pub(crate) fn validate(&self, o: &str) -> Result<(), ConfigError> {
        if let Some(r) = self.utc_start_unix_ns() {
            let ns = r.map_err(|message| ConfigError::Invalid {
                origin: o.into(),
                key: "time.utc_start".into(),
                message,
            })?;
            let s = ns.div_euclid(1_000_000_000);
            if !(i128::from(UTC_START_MIN_UNIX_S)..=i128::from(UTC_START_MAX_UNIX_S)).contains(&s) {
                return Err(ConfigError::Range {
                    origin: o.into(),
                    key: "time.utc_start".into(),
                    value: format!("\"{}\"", self.utc_start.as_deref().unwrap_or("")),
                    allowed: "must be in [1972-01-01T00:00:00Z, 2090-01-01T00:00:00Z] (TAI − UTC whole seconds; the 4-octet CUC's range)".into(),
                });
            }
        }
        crate::range(
            o,
            "time.tai_minus_utc_s",
            self.tai_minus_utc_s as f64,
            10.0,
            100.0,
            "s (37 since 2017)",
        )
    }
}

/// Default uplink port (INTERFACES.md "Uplink"); if another run holds it, a run whose
/// scenario does not name a port listens on a free one instead and says so.
pub const DEFAULT_UPLINK_PORT: u16 = 10025;

/// `[uplink]`: CCSDS telecommands over UDP, checked by flightctl (real-time runs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Uplink {
    /// Listen for telecommands at all.
    pub enabled: bool,
    /// Address to listen on (IPv4 or IPv6 literal; loopback by default).
    pub addr: String,
    /// UDP port; absent: 10025, or a free port when another run holds it; 0: a free port;
    /// any other: that port or the run is refused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub port: Option<u16>,
}

impl Default for Uplink {
    fn default() -> Self {
        Uplink {
            enabled: true,
            addr: "127.0.0.1".into(),
            port: None,
        }
    }
}

impl Uplink {
    pub(crate) fn validate(&self, o: &str) -> Result<(), ConfigError> {
        if self.addr.parse::<std::net::IpAddr>().is_err() {
            return Err(ConfigError::Invalid {
                origin: o.into(),
                key: "uplink.addr".into(),
                message: format!("`{}` is not an IP address", self.addr),
            });
        }
        Ok(())
    }
}

/// Days from 1970-01-01 to the civil date (proleptic Gregorian; H. Hinnant's algorithm).
const fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = if y >= 0 { y } else { y - 399 } / 400;
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// Civil date of a day count from 1970-01-01 (the inverse of [`days_from_civil`]).
const fn civil_from_days(z: i64) -> (i64, i64, i64) {
    let z = z + 719_468;
    let era = if z >= 0 { z } else { z - 146_096 } / 146_097;
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (yoe + era * 400 + if m <= 2 { 1 } else { 0 }, m, d)
}

/// Parse `YYYY-MM-DDTHH:MM:SS[.f…]Z` (UTC) to ns since 1970-01-01T00:00:00Z, leap seconds
/// not counted (POSIX). The error names what is wrong.
pub fn parse_utc(s: &str) -> Result<i128, String> {
    let bad = || format!("`{s}` is not a UTC time YYYY-MM-DDTHH:MM:SS[.fff]Z");
    let b = s.as_bytes();
    if b.len() < 20 || b[b.len() - 1] != b'Z' {
        return Err(bad());
    }
    let num = |r: std::ops::Range<usize>| -> Result<i64, String> {
        let t = s.get(r).ok_or_else(bad)?;
        if !t.bytes().all(|c| c.is_ascii_digit()) {
            return Err(bad());
        }
        t.parse::<i64>().map_err(|_| bad())
    };
    for (i, c) in [(4, b'-'), (7, b'-'), (10, b'T'), (13, b':'), (16, b':')] {
        if b[i] != c {
            return Err(bad());
        }
    }
    let (y, mo, d) = (num(0..4)?, num(5..7)?, num(8..10)?);
    let (h, mi, sec) = (num(11..13)?, num(14..16)?, num(17..19)?);
    let frac = &s[19..s.len() - 1];
    let mut frac_ns: i128 = 0;
    if !frac.is_empty() {
        let digits = frac.strip_prefix('.').ok_or_else(bad)?;
        if digits.is_empty() || digits.len() > 9 || !digits.bytes().all(|c| c.is_ascii_digit()) {
            return Err(bad());
        }
        frac_ns = digits.parse::<i128>().map_err(|_| bad())? * 10i128.pow(9 - digits.len() as u32);
    }
    let month_days = [31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31];
    let leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    let dim = if mo == 2 && leap {
        29
    } else {
        *month_days
            .get((mo - 1).clamp(0, 11) as usize)
            .unwrap_or(&31)
    };
    if !(1..=12).contains(&mo) || !(1..=dim).contains(&d) || h > 23 || mi > 59 || sec > 59 {
        return Err(format!("`{s}`: month, day, hour, minute or second out of range (a leap second 60 cannot be a run's start)"));
    }
    let days = days_from_civil(y, mo, d);
    let secs = days * 86_400 + h * 3600 + mi * 60 + sec;
    Ok(i128::from(secs) * 1_000_000_000 + frac_ns)
}

/// `YYYY-MM-DDTHH:MM:SS.fffffffffZ` of ns since 1970-01-01T00:00:00Z (POSIX).
pub fn format_utc(unix_ns: i128) -> String {
    let secs = unix_ns.div_euclid(1_000_000_000);
    let ns = unix_ns.rem_euclid(1_000_000_000);
    let days = secs.div_euclid(86_400) as i64;
    let sod = secs.rem_euclid(86_400) as i64;
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}.{ns:09}Z",
        sod / 3600,
        sod % 3600 / 60,
        sod % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_round_trips_and_names_errors() {
        // 2026-12-19T00:00:00Z: 20806 days after 1970-01-01 (date(1) arithmetic)
        assert_eq!(
            parse_utc("2026-12-19T00:00:00Z").unwrap(),
            20_806i128 * 86_400 * 1_000_000_000
        );
        assert_eq!(parse_utc("1970-01-01T00:00:00Z").unwrap(), 0);
        assert_eq!(
            parse_utc("2000-02-29T12:34:56.5Z").unwrap(),
            951_827_696_500_000_000
        );
        for ns in [0i128, 951_827_696_500_000_000, 1_798_848_000_123_456_789] {
            assert_eq!(parse_utc(&format_utc(ns)).unwrap(), ns);
        }
        for bad in [
            "2026-12-19 00:00:00Z",
            "2026-12-19T00:00:00",
            "2026-13-01T00:00:00Z",
            "2026-02-29T00:00:00Z",
            "2026-12-19T00:00:60Z",
            "2026-12-19T00:00:00.Z",
            "2026-12-19T00:00:00.1234567890Z",
            "x026-12-19T00:00:00Z",
        ] {
            assert!(parse_utc(bad).is_err(), "{bad}");
        }
    }

    /// The message of a validation that fails.
    fn rejected(r: Result<(), ConfigError>) -> String {
        r.unwrap_err().to_string()
    }

    #[test]
    fn keys_are_checked_with_their_names() {
        let t = Time {
            utc_start: Some("1960-01-01T00:00:00Z".into()),
            ..Time::default()
        };
        let e = rejected(t.validate("t"));
        assert!(e.contains("time.utc_start") && e.contains("1972"), "{e}");
        let t = Time {
            utc_start: Some("19 Dec 2026".into()),
            ..Time::default()
        };
        assert!(rejected(t.validate("t")).contains("time.utc_start"));
        let t = Time {
            tai_minus_utc_s: 5,
            ..Time::default()
        };
        assert!(rejected(t.validate("t")).contains("time.tai_minus_utc_s"));
        let u = Uplink {
            addr: "localhost".into(),
            ..Uplink::default()
        };
        assert!(rejected(u.validate("t")).contains("uplink.addr"));
        assert!(Time::default().validate("t").is_ok() && Uplink::default().validate("t").is_ok());
        let mut t = Time::default();
        t.resolve_utc_start(1_798_761_600_000_000_000);
        assert_eq!(
            t.utc_start.as_deref(),
            Some("2027-01-01T00:00:00.000000000Z")
        );
        t.resolve_utc_start(0);
        assert_eq!(
            t.utc_start.as_deref(),
            Some("2027-01-01T00:00:00.000000000Z")
        );
    }
}
