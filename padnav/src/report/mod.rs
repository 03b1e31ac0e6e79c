//! The run report, `out/<run>/report.html`: one self-contained page (inline SVG drawn with
//! `plotters`, inline CSS, no scripts, no external references).
//!
//! Contents, each under a stable element id ([`FIGURE_IDS`]): the IMU measurements
//! (paper Figs. 5–6), vertical velocity and vertical accelerometer bias estimates
//! (Figs. 7–8), pitch and roll alignment errors (Figs. 9–10), gyro bias estimates per S axis
//! (Figs. 11–12), the paper's PI loop, the scheduled PI loop and the Kalman filter side by
//! side on Figs. 9–10 with their settling, steady state and claimed handoff 1σ
//! ([`filters`]), the complementary filter's frequency responses (Fig. 3), the flight
//! profile, navigation − truth in flight, orbit elements at separation, the flight-test
//! view of Figs. 13–20 ([`FLIGHT_TEST_IDS`]: the alignment's own states, INS − GPS), latency and jitter
//! histograms, sequence accounting, faults, and every scalar of the run's summary JSON.
//!
//! Every figure is a `<figure id=… data-points=N data-series=S>` (N = points plotted,
//! S = distinct measured series, each its own colour and line style; N = 0: no data, and
//! the figure is one line saying why); every table a `<table id=… data-points=N>` (N = data
//! rows), or, with nothing to show, one line `<p id=… data-points="0">` saying so. Every
//! number in a table is printed to its unit's precision ([`fmt`]) and its cell names the
//! unit (`data-unit`); cells without one hold integers. The summary table keeps each exact
//! JSON value in `data-value`. Time series are min/max-decimated to
//! [`data::MAX_POINTS_PER_SERIES`] points per line; where quantization ripple hides the
//! trend the raw band is drawn faint under a 1 s mean.
//!
//! The summary JSON (built by `padnav run`) is read defensively; the shape this page
//! understands:
//! `{"run": {"scenario", "mode", …}, "alignment": {…}, "navigation": {…},
//!   "orbit": {"nav": {perigee_km, apogee_km, inclination_deg, a_km, e, raan_deg}, "truth": {…}},
//!   "latency": {"<hop>": {count, p50_us, p99_us, p999_us, max_us, histogram: [[upper_edge_us, count], …]}},
//!   "jitter": {"<name>": {same}}, "deadline_misses": n,
//!   "accounting": [{topic, source, received, gaps, dup, ooo, first, last}],
//!   "faults": [{kind, target, injected, detected}]}`.

pub mod data;
mod figures;
pub mod filters;
mod flight_test;
pub mod fmt;
pub mod plot;
mod tables;

use crate::chain::Outcome;
use anyhow::{Context, Result};
pub use flight_test::{FLIGHT_TEST_IDS, FLIGHT_TEST_TRUTH_IDS};
use padnav_config::Scenario;
use serde_json::Value;
use std::fmt::Write as _;

/// Element ids of the figures and tables, one per item of issue 5 (stable: tests and users
/// key on them). The paper's Figs. 11–12 (gyro bias estimates) are one figure per S axis.
pub const FIGURE_IDS: &[&str] = &[
    "fig-imu-gyro",
    "fig-imu-accel",
    "fig-vz",
    "fig-accel-bias",
    "fig-pitch-error",
    "fig-roll-error",
    "fig-yaw-error",
    "fig-gyro-bias-x",
    "fig-gyro-bias-y",
    "fig-gyro-bias-z",
    "fig-filters-pitch",
    "fig-filters-roll",
    "tbl-filters",
    "tbl-filters-axes",
    "fig-cf-response",
    "fig-flight-profile",
    "fig-nav-error",
    "tbl-orbit",
    "fig-latency",
    "fig-compute",
    "fig-jitter",
    "tbl-accounting",
    "tbl-faults",
    "tbl-summary",
];

/// Render the report page for a run: `sc` its scenario, `rec` its recording, `summary` the
/// summary JSON (its `run.scenario` and `run.mode` name the run in the page's header).
pub fn render(sc: &Scenario, outcome: &Outcome, summary: &Value) -> Result<String> {
    render_with(sc, outcome, summary, None)
}

/// [`render`] with the filter comparison flown ahead ([`filters::Ahead`]).
pub fn render_with(
    sc: &Scenario,
    outcome: &Outcome,
    summary: &Value,
    ahead: Option<filters::Ahead>,
) -> Result<String> {
    let x = data::extract(sc, outcome);
    let mut p = Page::default();
    header(&mut p, sc, outcome, summary);
    p.section("Pad alignment");
    figures::imu(&mut p, sc, &x)?;
    figures::alignment(&mut p, sc, &x)?;
    p.section("Three fine-alignment filters");
    let t = std::time::Instant::now();
    filters::compare(&mut p, sc, ahead)?;
    tracing::debug!(
        s = t.elapsed().as_secs_f64(),
        "report: the three filters flown"
    );
    p.section("Complementary filter");
    figures::complementary_filter(&mut p, sc)?;
    p.section("Flight");
    figures::flight(&mut p, &x)?;
    tables::orbit(&mut p, &x, summary);
    p.section("Flight test: the flight software's own view and INS − GPS");
    flight_test::figures(&mut p, sc, &x)?;
    p.section("Timing");
    figures::histograms(&mut p, summary)?;
    p.section("Sequence accounting and events");
    tables::accounting(&mut p, &x, summary);
    tables::events(&mut p, &x);
    p.section("Faults");
    tables::faults(&mut p, summary);
    p.section("Summary");
    tables::summary(&mut p, summary);
    Ok(p.finish())
}

/// The element id of a summary value: `sum-` + its dotted path, with whitespace, `%` and
/// the HTML-special characters percent-encoded (`sensor period error` → `sensor%20period%20error`).
pub fn summary_id(path: &str) -> String {
    let mut id = String::from("sum-");
    for c in path.chars() {
        if c.is_whitespace() || matches!(c, '%' | '"' | '\'' | '&' | '<' | '>') {
            let mut b = [0u8; 4];
            for byte in c.encode_utf8(&mut b).bytes() {
                let _ = write!(id, "%{byte:02X}");
            }
        } else {
            id.push(c);
        }
    }
    id
}

/// Every scalar leaf of the summary (arrays skipped) as `(dotted path, value)`, in order.
pub fn summary_leaves(v: &Value) -> Vec<(String, &Value)> {
    fn walk<'a>(v: &'a Value, path: &str, out: &mut Vec<(String, &'a Value)>) {
        match v {
            Value::Object(m) => {
                for (k, c) in m {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    walk(c, &p, out);
                }
            }
            Value::Array(_) => {}
            _ if !path.is_empty() => out.push((path.to_string(), v)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(v, "", &mut out);
    out
}

/// A scalar as text that parses back to the same JSON value: integers as integers,
/// floats in Rust's shortest round-trip form (`{:?}`: `0.1`, `1.0`, `1e-7`), strings raw.
pub fn scalar_text(v: &Value) -> Option<String> {
    Some(match v {
        Value::Null => "null".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
            (Some(u), _, _) => u.to_string(),
            (_, Some(i), _) => i.to_string(),
            (_, _, Some(f)) => format!("{f:?}"),
            _ => n.to_string(),
        },
        Value::String(s) => s.clone(),
        Value::Array(_) | Value::Object(_) => return None,
    })
}

/// The value at a path of object keys.
pub(crate) fn at<'a>(v: &'a Value, path: &[&str]) -> Option<&'a Value> {
    path.iter().try_fold(v, |v, k| v.get(*k))
}

/// HTML-escape text (also safe inside double-quoted attributes).
pub(crate) fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

/// The page under construction.
#[derive(Default)]
pub(crate) struct Page {
    body: String,
}

/// Page style: inline, so the file stands alone.
const STYLE: &str = "body{font-family:sans-serif;max-width:1000px;margin:1em auto;padding:0 1em;color:#222}\
h1{margin-bottom:.2em}h2{border-bottom:1px solid #ccc;margin-top:1.6em}\
.meta{color:#444}.banner{padding:.6em 1em;margin:1em 0;border-radius:4px;font-weight:bold}\
.fault{background:#fde2e1;border:1px solid #d62728;color:#8b0000}\
.warn{background:#fff4d6;border:1px solid #e0a800}\
.ok{background:#e3f4e3;border:1px solid #2ca02c;color:#145214}\
figure{margin:1.2em 0;border:1px solid #e4e4e4;padding:.4em}figure svg{max-width:100%;height:auto}\
figure.empty{border:none;padding:0;margin:.6em 0}\
figcaption{font-size:.92em;color:#333;margin-top:.3em}\
table{border-collapse:collapse;margin:.6em 0;font-size:.92em}\
td,th{border:1px solid #ddd;padding:.2em .6em;text-align:right;white-space:nowrap}th{background:#f4f4f4}\
td:first-child{text-align:left}td.key,td.txt{text-align:left;font-family:monospace}td.val{font-family:monospace}\
caption{text-align:left;font-weight:bold;padding:.3em 0;white-space:nowrap}\
.nodata{color:#666;font-style:italic}p.nodata{margin:.6em 0}";

/// A table cell: its HTML (already escaped) and, for a number, its unit (the cell then
/// carries `data-unit`, and the number is in the unit's precision).
pub(crate) struct Td {
    pub html: String,
    pub unit: Option<&'static str>,
}

impl Td {
    /// Text (escaped here).
    pub(crate) fn text(s: &str) -> Td {
        Td {
            html: esc(s),
            unit: None,
        }
    }
    /// An integer (a count, a sample number).
    pub(crate) fn int(n: impl std::fmt::Display) -> Td {
        Td {
            html: n.to_string(),
            unit: None,
        }
    }
    /// A number in `unit`, to the unit's precision (`—` if absent or not finite).
    pub(crate) fn num(v: Option<f64>, unit: &'static str) -> Td {
        Td {
            html: v.map(|v| fmt::unit(v, unit)).unwrap_or_else(|| "—".into()),
            unit: Some(unit),
        }
    }
}

impl Page {
    pub(crate) fn raw(&mut self, s: &str) {
        self.body.push_str(s);
        self.body.push('\n');
    }

    pub(crate) fn section(&mut self, title: &str) {
        let _ = writeln!(self.body, "<h2>{}</h2>", esc(title));
    }

    /// A figure with a chart, or one line saying why there is none (`Err(why)`, or
    /// `Ok(None)`: no data): `title: why`.
    pub(crate) fn figure(
        &mut self,
        id: &str,
        title: &str,
        chart: Result<Option<plot::Chart>, String>,
        caption_html: &str,
    ) -> Result<()> {
        let why = match chart {
            Ok(Some(c)) => {
                let s = plot::render(&c).with_context(|| format!("figure {id}"))?;
                let _ = writeln!(
                    self.body,
                    "<figure id=\"{id}\" data-points=\"{}\" data-series=\"{}\">\n{}\n<figcaption>{caption_html}</figcaption>\n</figure>",
                    s.points, s.series, s.svg
                );
                return Ok(());
            }
            Ok(None) => "no data".to_string(),
            Err(why) => why,
        };
        self.empty_figure(id, title, &why);
        Ok(())
    }

    /// A figure with nothing to show, as one line: `title: why`.
    pub(crate) fn empty_figure(&mut self, id: &str, title: &str, why: &str) {
        let _ = writeln!(
            self.body,
            "<figure id=\"{id}\" data-points=\"0\" data-series=\"0\" class=\"empty\">\
             <figcaption class=\"nodata\">{}: {}</figcaption></figure>",
            esc(title),
            esc(why)
        );
    }

    /// A table: `head` headings, `rows` cells. Without rows: one line, `empty`.
    pub(crate) fn table(
        &mut self,
        id: &str,
        caption: &str,
        head: &[&str],
        rows: &[Vec<Td>],
        empty: &str,
    ) {
        if rows.is_empty() {
            let _ = writeln!(
                self.body,
                "<p id=\"{id}\" data-points=\"0\" class=\"nodata\">{}</p>",
                esc(empty)
            );
            return;
        }
        self.body
            .push_str(&table_html(Some(id), caption, head, rows));
    }

    fn finish(self) -> String {
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <title>padnav run report</title>\n<style>{STYLE}</style>\n</head>\n<body>\n{}</body>\n</html>\n",
            self.body
        )
    }
}

/// A table's markup (`id`: with `data-points` = rows); number cells carry `data-unit`.
pub(crate) fn table_html(
    id: Option<&str>,
    caption: &str,
    head: &[&str],
    rows: &[Vec<Td>],
) -> String {
    let mut b = match id {
        Some(id) => format!("<table id=\"{id}\" data-points=\"{}\">\n", rows.len()),
        None => "<table>\n".to_string(),
    };
    let _ = writeln!(b, "<caption>{}</caption>", esc(caption));
    b.push_str("<tr>");
    for h in head {
        let _ = write!(b, "<th>{}</th>", esc(h));
    }
    b.push_str("</tr>\n");
    for r in rows {
        b.push_str("<tr>");
        for c in r {
            match c.unit {
                Some(u) => {
                    let _ = write!(b, "<td data-unit=\"{}\">{}</td>", esc(u), c.html);
                }
                None => {
                    let _ = write!(b, "<td>{}</td>", c.html);
                }
            }
        }
        b.push_str("</tr>\n");
    }
    b.push_str("</table>\n");
    b
}

fn header(p: &mut Page, sc: &Scenario, o: &Outcome, summary: &Value) {
    let text = |path: &[&str]| at(summary, path).and_then(scalar_text);
    let name = text(&["run", "scenario"]).unwrap_or_else(|| "(unnamed scenario)".into());
    let mode = text(&["run", "mode"]).unwrap_or_else(|| "(mode not given)".into());
    p.raw("<header>\n<h1>padnav run report</h1>");
    let filter = match sc.alignment.filter {
        padnav_config::FilterKind::Pi => "PI loop",
        padnav_config::FilterKind::PiScheduled => "scheduled PI loop",
        padnav_config::FilterKind::Kf => "Kalman filter",
    };
    p.raw(&format!(
        "<p class=\"meta\">scenario <b id=\"run-scenario\">{}</b> · mode <b id=\"run-mode\">{}</b> · \
         seed <b id=\"run-seed\">{}</b> · pad {} s (coarse {} s) · flight {} s · {} alignment · \
         IMU {} Hz · {} records</p>",
        esc(&name),
        esc(&mode),
        sc.run.seed,
        sc.run.pad_duration_s,
        sc.run.coarse_duration_s,
        sc.run.flight_duration_s,
        filter,
        sc.imu.rate_hz,
        o.records
    ));
    if let Some(v) = summary.get("verdict").and_then(Value::as_str) {
        let failed: Vec<String> = match summary.get("reasons") {
            Some(Value::Array(r)) => r
                .iter()
                .filter(|x| x.get("ok") == Some(&Value::Bool(false)))
                .map(|x| {
                    format!(
                        "{}: {}",
                        x.get("check").and_then(Value::as_str).unwrap_or("?"),
                        x.get("detail").and_then(Value::as_str).unwrap_or("")
                    )
                })
                .collect(),
            _ => Vec::new(),
        };
        let class = match v {
            "NOMINAL" => "ok",
            "DEGRADED" => "warn",
            _ => "fault",
        };
        p.raw(&format!(
            "<div class=\"banner {class}\" id=\"verdict-banner\">verdict: {}{}</div>",
            esc(v),
            if failed.is_empty() {
                String::new()
            } else {
                format!(" — {}", esc(&failed.join("; ")))
            }
        ));
    }
    if let Some(Value::Array(f)) = summary.get("faults") {
        if !f.is_empty() {
            let kinds: Vec<String> = f
                .iter()
                .filter_map(|x| x.get("kind").and_then(scalar_text))
                .collect();
            p.raw(&format!(
                "<div class=\"banner fault\" id=\"faults-banner\">FAULT INJECTION ON — {} fault{} ({}) — see <a href=\"#tbl-faults\">Faults</a></div>",
                f.len(),
                if f.len() == 1 { "" } else { "s" },
                esc(&kinds.join(", "))
            ));
        }
    }
    if let Some(t) = &o.truncation {
        p.raw(&format!(
            "<div class=\"banner warn\" id=\"truncation-banner\">recording incomplete: {} ({} bytes unreadable)</div>",
            esc(t),
            o.trailing_bytes + o.damaged_bytes
        ));
    }
    p.raw("</header>");
}
