//! The report's tables: orbit, accounting, events, faults, timing statistics, summary.
//! Numbers are printed to their unit's precision ([`super::fmt`]); a table with nothing
//! to show is one line saying so.

use super::data::Extract;
use super::fmt;
use super::{at, esc, scalar_text, summary_id, summary_leaves, table_html, Page, Td};
use crate::chain::truth_state;
use nalgebra::Vector3;
use padnav_messages::status::{EventKind, ServiceId};
use padnav_nav::orbit::{elements_from_ecef, OrbitalElements};
use serde_json::Value;

/// Orbit element rows: summary key, label, unit.
const ELEMENTS: [(&str, &str, &str); 6] = [
    ("perigee_km", "perigee altitude", "km"),
    ("apogee_km", "apogee altitude", "km"),
    ("inclination_deg", "inclination", "deg"),
    ("a_km", "semi-major axis", "km"),
    ("e", "eccentricity", "ecc"),
    (
        "raan_deg",
        "RAAN (from the epoch's Greenwich meridian)",
        "deg",
    ),
];

fn element_values(o: &OrbitalElements) -> [f64; 6] {
    [
        o.perigee_alt_m / 1e3,
        o.apogee_alt_m / 1e3,
        o.incl_rad.to_degrees(),
        o.a_m / 1e3,
        o.e,
        o.raan_rad.to_degrees(),
    ]
}

/// Orbit elements at separation: from the summary when it has them (so the page shows the
/// summary's numbers), else from the recording's last navigation state and its truth. A
/// state whose two-body conic passes below the Earth's surface (perigee altitude < 0) is
/// not an orbit: the page says so instead of tabulating elements that describe nothing.
pub(super) fn orbit(p: &mut Page, x: &Extract, summary: &Value) {
    let from_summary = |side: &str| -> Option<[Option<f64>; 6]> {
        let o = at(summary, &["orbit", side])?.as_object()?;
        Some(ELEMENTS.map(|(k, ..)| o.get(k).and_then(Value::as_f64)))
    };
    let (nav, truth, source) = match (from_summary("nav"), from_summary("truth")) {
        (Some(n), t) => (
            n,
            t.unwrap_or([None; 6]),
            "from the run summary".to_string(),
        ),
        (None, _) => {
            let last = x
                .outcome
                .nav_last
                .as_ref()
                .zip(x.outcome.truth_at_nav_last.as_ref());
            match last {
                Some((n, t)) => {
                    let ts = truth_state(t);
                    let on = elements_from_ecef(
                        &Vector3::from(n.r_e_m),
                        &Vector3::from(n.v_e_mps),
                        ts.t_s,
                    );
                    let ot = elements_from_ecef(&ts.r_e_m, &ts.v_e_mps, ts.t_s);
                    (
                        element_values(&on).map(Some),
                        element_values(&ot).map(Some),
                        format!(
                            "from the recording's last navigation state (sample {})",
                            n.header.sample_seq
                        ),
                    )
                }
                None => ([None; 6], [None; 6], String::new()),
            }
        }
    };
    if nav.iter().all(Option::is_none) {
        p.table(
            "tbl-orbit",
            "",
            &[],
            &[],
            "Orbit elements at separation: no navigation state with truth.",
        );
        return;
    }
    // the truth's perigee when there is one (the vehicle's), else the navigation's
    if truth[0].or(nav[0]).is_some_and(|k| k < 0.0) {
        let f = &x.outcome.flight;
        let at_state = match (f.last_error, f.altitude_km.last, f.speed_mps.last) {
            (Some(e), Some((_, h)), Some((_, v))) => format!(
                " (T+{} s, altitude {} km, speed {} m/s)",
                fmt::fixed(e.t_since_liftoff_s, 2),
                fmt::unit(h, "km"),
                fmt::trim_num(v.round())
            ),
            _ => String::new(),
        };
        p.raw(&format!(
            "<p id=\"tbl-orbit\" data-points=\"0\" class=\"nodata\">No orbit: the state at the \
             end of the flight{} is sub-orbital — the two-body conic through it passes below \
             the Earth's surface, so it has no orbit elements.</p>",
            esc(&at_state)
        ));
        return;
    }
    let rows: Vec<Vec<Td>> = ELEMENTS
        .iter()
        .enumerate()
        .map(|(i, &(_, label, unit))| {
            let diff = nav[i].zip(truth[i]).map(|(a, b)| a - b);
            vec![
                Td::text(label),
                Td::text(if unit == "ecc" { "" } else { unit }),
                Td::num(nav[i], unit),
                Td::num(truth[i], unit),
                Td::num(diff, unit),
            ]
        })
        .collect();
    p.table(
        "tbl-orbit",
        &format!("Orbit elements at separation (two-body, WGS-84 GM), {source}"),
        &["element", "unit", "navigation", "truth", "nav − truth"],
        &rows,
        "",
    );
}

/// A JSON value as a cell: integers as integers, other numbers in the unit `key` names
/// (a key without a unit suffix: 4 decimals, marked as a ratio), text escaped.
fn cell(key: &str, v: Option<&Value>) -> Td {
    match v {
        None | Some(Value::Null) => Td::text("—"),
        Some(Value::Number(n)) if n.is_u64() || n.is_i64() => Td::int(n),
        Some(Value::Number(n)) => Td::num(n.as_f64(), fmt::unit_of_key(key).unwrap_or("ratio")),
        Some(v) => Td::text(&scalar_text(v).unwrap_or_else(|| v.to_string())),
    }
}

/// A table of an array of objects: `preferred` columns first, then any other key seen.
fn object_table(
    p: &mut Page,
    id: &str,
    caption: &str,
    rows: &[Value],
    preferred: &[&str],
    empty: &str,
) {
    let mut cols: Vec<String> = preferred
        .iter()
        .filter(|c| rows.iter().any(|r| r.get(**c).is_some()))
        .map(|c| c.to_string())
        .collect();
    for r in rows {
        if let Some(m) = r.as_object() {
            for k in m.keys() {
                if !cols.contains(k) {
                    cols.push(k.clone());
                }
            }
        }
    }
    let body: Vec<Vec<Td>> = rows
        .iter()
        .map(|r| cols.iter().map(|c| cell(c, r.get(c.as_str()))).collect())
        .collect();
    let head: Vec<&str> = cols.iter().map(String::as_str).collect();
    p.table(id, caption, &head, &body, empty);
}

fn service_name(id: u32) -> &'static str {
    use ServiceId::*;
    let s = [All, Sensor, Alignment, Navigation, Telemetry, Flightctl]
        .into_iter()
        .find(|s| *s as u32 == id);
    s.map(|s| s.name()).unwrap_or("?")
}

/// Sequence accounting: the summary's table when present, else the recording's own.
pub(super) fn accounting(p: &mut Page, x: &Extract, summary: &Value) {
    const COLS: [&str; 8] = [
        "topic", "source", "received", "gaps", "dup", "ooo", "first", "last",
    ];
    const EMPTY: &str = "Sequence accounting: no topic received.";
    let rows = summary.get("accounting").and_then(Value::as_array);
    if let Some(rows) = rows.filter(|r| !r.is_empty()) {
        object_table(
            p,
            "tbl-accounting",
            "Sequence accounting per topic and publisher (from the run summary)",
            rows,
            &COLS,
            EMPTY,
        );
        return;
    }
    let opt = |v: Option<u64>| v.map(Td::int).unwrap_or_else(|| Td::text("—"));
    let rows: Vec<Vec<Td>> = x
        .outcome
        .accounting
        .topics
        .iter()
        .filter(|(_, _, a)| a.received > 0)
        .map(|(t, src, a)| {
            vec![
                Td::text(t.name()),
                Td::text(if *src == 0 { "" } else { service_name(*src) }),
                Td::int(a.received),
                Td::int(a.missing),
                Td::int(a.duplicates),
                Td::int(a.out_of_order),
                opt(a.first),
                opt(a.last),
            ]
        })
        .collect();
    p.table(
        "tbl-accounting",
        "Sequence accounting per topic and publisher (from the recording)",
        &COLS,
        &rows,
        EMPTY,
    );
}

fn event_name(kind: u32) -> String {
    EventKind::from_u32(kind)
        .map(|k| format!("{k:?}"))
        .unwrap_or_else(|| format!("kind {kind}"))
}

/// The sequence events of the recording, sorted by the sample they refer to (then by
/// when they were emitted, then by source).
pub(super) fn events(p: &mut Page, x: &Extract) {
    let dt = x.outcome.dt_s;
    let mut ev: Vec<_> = x.outcome.events.iter().collect();
    ev.sort_by_key(|e| (e.header.sample_seq, e.header.t_sample_ns, e.source, e.kind));
    let rows: Vec<Vec<Td>> = ev
        .iter()
        .map(|e| {
            let value = if e.value.fract() == 0.0 && e.value.abs() < 1e15 {
                Td::int(e.value as i64)
            } else {
                Td::num(Some(e.value), "ratio")
            };
            // times of 100 Hz samples: hundredths of a second
            let t = |s: f64| Td {
                html: fmt::fixed(s, 2),
                unit: Some("s"),
            };
            vec![
                Td::int(e.header.sample_seq),
                t(e.header.sample_seq as f64 * dt),
                Td::text(&event_name(e.kind)),
                Td::text(service_name(e.source)),
                t(e.header.t_sample_ns as f64 * 1e-9),
                value,
            ]
        })
        .collect();
    let more = x.outcome.events_total.saturating_sub(rows.len() as u64);
    let caption = if more > 0 {
        format!(
            "Sequence events in the recording, by sample (the first {}; {more} more)",
            rows.len()
        )
    } else {
        "Sequence events in the recording, by sample".to_string()
    };
    p.table(
        "tbl-events",
        &caption,
        &[
            "sample",
            "t of the sample (s)",
            "event",
            "source",
            "emitted at (s)",
            "value",
        ],
        &rows,
        "Sequence events: none in the recording.",
    );
}

/// Faults injected and detected (from the summary).
pub(super) fn faults(p: &mut Page, summary: &Value) {
    let rows = summary
        .get("faults")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    object_table(
        p,
        "tbl-faults",
        "Faults injected and detected",
        &rows,
        &[
            "spec",
            "kind",
            "target",
            "injected",
            "detected",
            "detected_by",
        ],
        "Faults: none injected.",
    );
}

/// Statistics of each histogram entry of `latency` / `jitter` (µs; not an id'd figure
/// table); nothing when the summary has none.
pub(super) fn hop_stats(v: Option<&Value>, key: &str) -> String {
    let Some(m) = v.and_then(Value::as_object).filter(|m| !m.is_empty()) else {
        return String::new();
    };
    const COLS: [(&str, &str); 7] = [
        ("count", "count"),
        ("min_us", "min"),
        ("p50_us", "p50"),
        ("p99_us", "p99"),
        ("p999_us", "p99.9"),
        ("max_us", "max"),
        ("mean_us", "mean"),
    ];
    let mut head = vec![""];
    head.extend(COLS.iter().map(|c| c.1));
    let rows: Vec<Vec<Td>> = m
        .iter()
        .map(|(name, h)| {
            let mut r = vec![Td {
                html: esc(name),
                unit: None,
            }];
            r.extend(COLS.iter().map(|(k, _)| cell(k, h.get(*k))));
            r
        })
        .collect();
    table_html(None, &format!("{key} statistics (µs)"), &head, &rows)
}

/// Every scalar of the summary: `<td class="key">path</td><td class="val" id="sum-…"
/// data-value="exact JSON value" data-unit="…">value in its unit's precision</td>`.
pub(super) fn summary(p: &mut Page, summary: &Value) {
    let leaves: Vec<(String, &Value, String)> = summary_leaves(summary)
        .into_iter()
        .filter_map(|(path, v)| Some((path, v, scalar_text(v)?)))
        .collect();
    let mut s = format!(
        "<table id=\"tbl-summary\" data-points=\"{}\">\n<caption>Summary (every scalar of \
         summary.json; the exact value in each cell's <code>data-value</code>)</caption>\n\
         <tr><th>key</th><th>value</th><th>unit</th></tr>\n",
        leaves.len()
    );
    for (path, v, exact) in &leaves {
        let td = cell(path, Some(v));
        let unit = td
            .unit
            .map(|u| format!(" data-unit=\"{}\"", esc(u)))
            .unwrap_or_default();
        let shown = match v {
            Value::String(_) | Value::Null | Value::Bool(_) => esc(exact),
            _ => td.html,
        };
        let unit_text = match td.unit {
            Some("ratio") | Some("ecc") | None => "",
            Some(u) => u,
        };
        s += &format!(
            "<tr><td class=\"key\">{}</td><td class=\"val\" id=\"{}\" data-value=\"{}\"{unit}>{shown}</td><td class=\"txt\">{}</td></tr>\n",
            esc(path),
            esc(&summary_id(path)),
            esc(exact),
            esc(unit_text)
        );
    }
    s += "</table>";
    if leaves.is_empty() {
        p.raw("<p id=\"tbl-summary\" data-points=\"0\" class=\"nodata\">Summary: the summary has no scalar values.</p>");
        return;
    }
    p.raw(&s);
}
