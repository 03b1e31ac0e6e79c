//! The report's tables: orbit, accounting, events, faults, timing statistics, summary.

use super::data::Extract;
use super::{at, esc, scalar_text, summary_id, summary_leaves, Page};
use crate::chain::truth_state;
use nalgebra::Vector3;
use padnav_messages::status::{EventKind, ServiceId};
use padnav_nav::orbit::{elements_from_ecef, OrbitalElements};
use serde_json::Value;

/// Orbit element rows: summary key, label, unit, digits shown.
const ELEMENTS: [(&str, &str, &str, usize); 6] = [
    ("perigee_km", "perigee altitude", "km", 3),
    ("apogee_km", "apogee altitude", "km", 3),
    ("inclination_deg", "inclination", "deg", 5),
    ("a_km", "semi-major axis", "km", 3),
    ("e", "eccentricity", "", 7),
    (
        "raan_deg",
        "RAAN (from the epoch's Greenwich meridian)",
        "deg",
        5,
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

fn num(x: Option<f64>, digits: usize) -> String {
    x.map(|v| format!("{v:.digits$}"))
        .unwrap_or_else(|| "—".into())
}

/// Orbit elements at separation: from the summary when it has them (so the page shows the
/// summary's numbers), else from the recording's last navigation state and its truth.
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
    let rows: Vec<Vec<String>> = if nav.iter().all(Option::is_none) {
        Vec::new()
    } else {
        ELEMENTS
            .iter()
            .enumerate()
            .map(|(i, &(_, label, unit, d))| {
                let diff = nav[i].zip(truth[i]).map(|(a, b)| a - b);
                vec![
                    esc(label),
                    esc(unit),
                    num(nav[i], d),
                    num(truth[i], d),
                    num(diff, d),
                ]
            })
            .collect()
    };
    let caption = if rows.is_empty() {
        "Orbit elements at separation: no navigation state with truth".to_string()
    } else {
        format!("Orbit elements at separation (two-body, WGS-84 GM), {source}")
    };
    p.table(
        "tbl-orbit",
        &caption,
        &["element", "unit", "navigation", "truth", "nav − truth"],
        &rows,
    );
}

fn cell(v: Option<&Value>) -> String {
    match v {
        None => "—".into(),
        Some(v) => esc(&scalar_text(v).unwrap_or_else(|| v.to_string())),
    }
}

/// A table of an array of objects: `preferred` columns first, then any other key seen.
fn object_table(p: &mut Page, id: &str, caption: &str, rows: &[Value], preferred: &[&str]) {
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
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|r| cols.iter().map(|c| cell(r.get(c.as_str()))).collect())
        .collect();
    let head: Vec<&str> = cols.iter().map(String::as_str).collect();
    p.table(id, caption, &head, &body);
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
    let rows = summary.get("accounting").and_then(Value::as_array);
    if let Some(rows) = rows.filter(|r| !r.is_empty()) {
        object_table(
            p,
            "tbl-accounting",
            "Sequence accounting per topic and publisher (from the run summary)",
            rows,
            &COLS,
        );
        return;
    }
    let rows: Vec<Vec<String>> = x
        .outcome
        .accounting
        .topics
        .iter()
        .filter(|(_, _, a)| a.received > 0)
        .map(|(t, src, a)| {
            vec![
                esc(t.name()),
                esc(if *src == 0 { "" } else { service_name(*src) }),
                a.received.to_string(),
                a.missing.to_string(),
                a.duplicates.to_string(),
                a.out_of_order.to_string(),
                num(a.first.map(|v| v as f64), 0),
                num(a.last.map(|v| v as f64), 0),
            ]
        })
        .collect();
    p.table(
        "tbl-accounting",
        "Sequence accounting per topic and publisher (from the recording)",
        &COLS,
        &rows,
    );
}

fn event_name(kind: u32) -> String {
    EventKind::from_u32(kind)
        .map(|k| format!("{k:?}"))
        .unwrap_or_else(|| format!("kind {kind}"))
}

/// The sequence events of the recording.
pub(super) fn events(p: &mut Page, x: &Extract) {
    let rows: Vec<Vec<String>> = x
        .outcome
        .events
        .iter()
        .map(|e| {
            vec![
                format!("{:.2}", e.header.t_sample_ns as f64 * 1e-9),
                esc(&event_name(e.kind)),
                esc(service_name(e.source)),
                e.header.sample_seq.to_string(),
                format!("{}", e.value),
            ]
        })
        .collect();
    p.table(
        "tbl-events",
        "Sequence events in the recording",
        &["t since power-on (s)", "event", "source", "sample", "value"],
        &rows,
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
        if rows.is_empty() {
            "Faults: none injected"
        } else {
            "Faults injected and detected"
        },
        &rows,
        &[
            "spec",
            "kind",
            "target",
            "injected",
            "detected",
            "detected_by",
        ],
    );
}

/// Statistics of each histogram entry of `latency` / `jitter` (not an id'd figure table).
pub(super) fn hop_stats(v: Option<&Value>, key: &str) -> String {
    let Some(m) = v.and_then(Value::as_object) else {
        return String::new();
    };
    const COLS: [&str; 7] = [
        "count", "min_us", "p50_us", "p99_us", "p999_us", "max_us", "mean_us",
    ];
    let mut s = format!(
        "<table class=\"stats\">\n<caption>{} statistics</caption>\n<tr><th></th>",
        esc(key)
    );
    for c in COLS {
        s += &format!("<th>{}</th>", esc(c));
    }
    s += "</tr>\n";
    for (name, h) in m {
        s += &format!("<tr><td class=\"txt\">{}</td>", esc(name));
        for c in COLS {
            s += &format!("<td>{}</td>", cell(h.get(c)));
        }
        s += "</tr>\n";
    }
    s + "</table>"
}

/// Every scalar of the summary, with values that parse back to the JSON's:
/// `<td class="key">path</td><td class="val" id="sum-…">value</td>`.
pub(super) fn summary(p: &mut Page, summary: &Value) {
    let leaves: Vec<(String, String)> = summary_leaves(summary)
        .into_iter()
        .filter_map(|(path, v)| Some((path, scalar_text(v)?)))
        .collect();
    let mut s = format!(
        "<table id=\"tbl-summary\" data-points=\"{}\">\n<caption>Summary (every scalar of \
         summary.json)</caption>\n<tr><th>key</th><th>value</th></tr>\n",
        leaves.len()
    );
    for (path, text) in &leaves {
        s += &format!(
            "<tr><td class=\"key\">{}</td><td class=\"val\" id=\"{}\">{}</td></tr>\n",
            esc(path),
            esc(&summary_id(path)),
            esc(text)
        );
    }
    if leaves.is_empty() {
        s += "<tr><td class=\"nodata\" colspan=\"2\">the summary has no scalar values</td></tr>\n";
    }
    p.raw(&(s + "</table>"));
}
