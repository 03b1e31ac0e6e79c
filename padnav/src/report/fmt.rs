//! Numbers as the pages print them: by their unit's precision (arcsec 2 decimals, m 2,
//! m/s 4, µs 1, …), never `-0`, and axis ticks without spurious decimals.
//!
//! One table of units ([`UNITS`]) serves the run report, the Monte Carlo page and the
//! fault matrix; a summary key names its unit by its suffix (`_arcsec`, `_mps`, `_us`, …,
//! STYLE.md's units-in-names rule), see [`unit_of_key`].

/// Units and the decimals a table shows of them. The precision is what the quantity is
/// known to (or matters to) on these pages: a hundredth of an arcsecond is below any
/// alignment error the paper discusses; a centimetre and 0.1 mm/s are below the
/// navigation errors of a 540 s flight; 0.1 µs is the latency histograms' resolution at
/// their low end (HDR histograms, 3 significant digits, 1 ns floor: 0.1 µs is the finest
/// digit a reader compares).
pub const UNITS: &[(&str, usize)] = &[
    ("arcsec", 2),
    ("m", 2),
    ("m/s", 4),
    ("µs", 1),
    ("km", 3),
    ("deg", 5),
    ("deg/h", 4),
    ("µg", 2),
    ("s", 3),
    ("mm/s", 2),
    ("m/s²", 4),
    ("%", 1),
    ("dB", 1),
    ("Hz", 3),
    // a ratio (real-time factor, fraction): 4 decimals
    ("ratio", 4),
    // an eccentricity: 7 decimals (1e-7 × a ≈ 0.7 m at a = 7000 km)
    ("ecc", 7),
];

/// Decimals shown for `unit` (see [`UNITS`]); `None` for a unit the pages do not know.
pub fn digits_for(unit: &str) -> Option<usize> {
    UNITS.iter().find(|(u, _)| *u == unit).map(|(_, d)| *d)
}

/// The unit of a summary value from its dotted path (the last key's suffix), or `None`
/// for a count or a key without a unit suffix.
pub fn unit_of_key(path: &str) -> Option<&'static str> {
    let key = path.rsplit('.').next().unwrap_or(path);
    if key == "e" || key.ends_with("_ecc") {
        return Some("ecc");
    }
    if key.contains("percent") || key.ends_with("_pct") {
        return Some("%");
    }
    if key.ends_with("factor") || key.ends_with("_ratio") || key.ends_with("_frac") {
        return Some("ratio");
    }
    // longest suffixes first (`_mps2` before `_mps`, `_degph` before `_deg`)
    const SUFFIXES: [(&str, &str); 13] = [
        ("_mps2", "m/s²"),
        ("_mmps", "mm/s"),
        ("_mps", "m/s"),
        ("_arcsec", "arcsec"),
        ("_degph", "deg/h"),
        ("_deg", "deg"),
        ("_km", "km"),
        ("_us", "µs"),
        ("_ug", "µg"),
        ("_hz", "Hz"),
        ("_db", "dB"),
        ("_m", "m"),
        ("_s", "s"),
    ];
    SUFFIXES
        .iter()
        .find(|(s, _)| key.ends_with(s))
        .map(|(_, u)| *u)
}

/// `v` with `digits` decimals; a value that rounds to zero prints without a sign
/// (`-0.00` → `0.00`); non-finite values print as `—`.
pub fn fixed(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    let s = format!("{v:.digits$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => s,
    }
}

/// Magnitudes from which [`unit`] prints an exponent (`1.50e300`): no quantity of these
/// pages is that large in its unit, so such a value is an outlier to show, not to spell
/// out in hundreds of digits.
pub const EXPONENT_FROM: f64 = 1e9;

/// `v` in `unit`'s precision ([`digits_for`]; an unknown unit gets 4 decimals); from
/// [`EXPONENT_FROM`] on, 3 significant digits and an exponent.
pub fn unit(v: f64, unit: &str) -> String {
    if v.is_finite() && v.abs() >= EXPONENT_FROM {
        return format!("{v:.2e}");
    }
    fixed(v, digits_for(unit).unwrap_or(4))
}

/// An axis tick label: as many decimals as the axis' span needs to tell neighbouring
/// ticks apart (`span` = the axis range), trailing zeros and a lone `.` removed, no `-0`;
/// very large or very small magnitudes in exponent form (`1e-5`, `2.5e6`).
pub fn tick(v: f64, span: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let a = v.abs();
    // a tick at zero computed as k·step − …: rounding residue, not a value
    if span > 0.0 && a < 1e-9 * span {
        return "0".into();
    }
    if a != 0.0 && !(1e-3..1e7).contains(&a) {
        return exponent(v);
    }
    // ticks are ~1/10 of the span apart: one decimal more than the span's magnitude needs
    let d = if span > 0.0 && span.is_finite() {
        (2.0 - span.log10().floor()).clamp(0.0, 9.0) as usize
    } else {
        3
    };
    trim(&fixed(v, d))
}

/// A log axis' tick label: the value with up to 3 significant digits, trimmed.
pub fn log_tick(v: f64) -> String {
    if !v.is_finite() || v <= 0.0 {
        return String::new();
    }
    if !(1e-3..1e7).contains(&v) {
        return exponent(v);
    }
    let d = (2.0 - v.log10().floor()).clamp(0.0, 9.0) as usize;
    trim(&fixed(v, d))
}

/// A number in its shortest plain form up to 6 decimals (`1`, `0.5`, `2.25`): for values
/// set in prose (a window length, a quantum).
pub fn trim_num(v: f64) -> String {
    trim(&fixed(v, 6))
}

fn exponent(v: f64) -> String {
    let s = format!("{v:.2e}");
    // 1.00e-5 → 1e-5, 2.50e6 → 2.5e6
    match s.split_once('e') {
        Some((m, e)) => format!("{}e{e}", trim(m)),
        None => s,
    }
}

fn trim(s: &str) -> String {
    if !s.contains('.') {
        return s.to_string();
    }
    let t = s.trim_end_matches('0').trim_end_matches('.');
    match t {
        "" | "-" | "-0" => "0".into(),
        _ => t.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_never_prints_negative_zero() {
        assert_eq!(fixed(-0.0004, 3), "0.000");
        assert_eq!(fixed(-0.0, 2), "0.00");
        assert_eq!(fixed(-0.004, 2), "0.00");
        assert_eq!(fixed(-0.006, 2), "-0.01");
        assert_eq!(fixed(0.34458154461524176, 2), "0.34");
        assert_eq!(fixed(f64::NAN, 2), "—");
    }

    #[test]
    fn ticks_have_no_spurious_decimals() {
        assert_eq!(tick(2_500_000.0, 2_500_000.0), "2500000");
        assert_eq!(tick(-0.0, 10.0), "0");
        assert_eq!(tick(-1e-17, 1.0), "0");
        assert_eq!(tick(-2.220446049250313e-16, 2.0), "0");
        assert_eq!(tick(20.0, 60.0), "20");
        assert_eq!(tick(0.30000000000000004, 1.2), "0.3");
        assert_eq!(tick(0.25, 0.45), "0.25");
        assert_eq!(tick(1e-5, 1e-5), "1e-5");
        assert_eq!(log_tick(100000.0), "100000");
        assert_eq!(log_tick(0.001), "0.001");
        assert_eq!(log_tick(1.0), "1");
    }

    #[test]
    fn summary_keys_name_their_units() {
        assert_eq!(unit_of_key("alignment.roll_error_arcsec"), Some("arcsec"));
        assert_eq!(unit_of_key("navigation.velocity_error_mps"), Some("m/s"));
        assert_eq!(unit_of_key("navigation.position_error_n_m"), Some("m"));
        assert_eq!(unit_of_key("latency.sensor→alignment.p99_us"), Some("µs"));
        assert_eq!(unit_of_key("orbit.nav.e"), Some("ecc"));
        assert_eq!(unit_of_key("orbit.nav.inclination_deg"), Some("deg"));
        assert_eq!(unit_of_key("run.mission_wall_s"), Some("s"));
        assert_eq!(unit_of_key("telemetry.cpu_percent_of_one_core"), Some("%"));
        assert_eq!(unit_of_key("latency.navigation compute.count"), None);
        for (_, d) in UNITS {
            assert!(*d <= 7);
        }
    }
}
