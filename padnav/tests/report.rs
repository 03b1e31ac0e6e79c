//! The run report (issues 5 and 21): every figure of the issue is on the page with data, the
//! summary numbers on the page are the summary JSON's, the page stands alone, and it reads
//! without squinting: each series of a figure its own colour and line style, numbers to
//! their unit's precision, ticks without spurious decimals, one line where there is nothing
//! to show.

mod common;
use common::pages::{assert_table_numbers, assert_tick_labels, attr, blocks, unescape};
use common::short_mission;
use padnav::chain::threads::run_threads;
use padnav::chain::Outcome;
use padnav::report::{self, data, fmt, plot, FIGURE_IDS};
use padnav_config::Scenario;
use padnav_runtime::Mode;
use padnav_telemetry::record::Recording;
use serde_json::{json, Value};

/// A summary of the shape `padnav run` writes, with every kind of scalar the flattening
/// must carry exactly (integers, short and long floats, exponents, negatives, escapes).
fn full_summary() -> Value {
    json!({
        "run": {"scenario": "short <mission> & \"quotes\"", "mode": "fast", "seed": 7,
                "wall_s": 1.2345678901234567, "samples": 20001u64, "ok": true, "note": null},
        "alignment": {"roll_err_arcsec": 8.2561, "pitch_err_arcsec": -10.3, "tiny": 1e-7,
                      "huge": 1.5e300, "one": 1.0, "vz_mps": -0.00042,
                      "final_err_arcsec": [1.0, 2.0, 3.0]},
        "navigation": {"pos_err_m": 12.5, "vel_err_mps": 0.1, "states": 10000},
        "orbit": {
            "nav":   {"perigee_km": 301.25, "apogee_km": 1498.5, "inclination_deg": 80.0012,
                      "a_km": 7278.0, "e": 0.0822, "raan_deg": 12.5},
            "truth": {"perigee_km": 300.0, "apogee_km": 1500.0, "inclination_deg": 80.0,
                      "a_km": 7278.1, "e": 0.0823, "raan_deg": 12.49}},
        "latency": {
            "sensor→navigation": {"count": 20001, "p50_us": 12.5, "p99_us": 40.0,
                                  "p999_us": 95.0, "max_us": 180.0,
                                  "histogram": [[10.0, 5000], [20.0, 12000], [50.0, 2900],
                                                [100.0, 90], [200.0, 11]]},
            "navigation→telemetry": {"count": 10000, "p50_us": 8.0, "p99_us": 30.0,
                                     "p999_us": 60.0, "max_us": 75.0,
                                     "histogram": [[10.0, 6000], [20.0, 3900], [50.0, 0],
                                                   [100.0, 100]]},
            "navigation compute": {"count": 10000, "p50_us": 0.471, "p99_us": 0.812,
                                   "p999_us": 4.711, "max_us": 467.199,
                                   "mean_us": 0.507084537037037,
                                   "histogram": [[0.999, 9000], [1.249, 580], [1.561, 250],
                                                 [1.952, 65], [500.0, 105]]}},
        "jitter": {"sensor period error": {"count": 20000, "p50_us": -0.5, "p99_us": 20.0,
                                           "p999_us": 45.0, "max_us": 60.0,
                                           "histogram": [[-20.0, 10], [-10.0, 400], [0.0, 9000],
                                                         [10.0, 10000], [20.0, 550], [60.0, 40]]}},
        "deadline_misses": 0,
        "accounting": [
            {"topic": "imu/samples", "source": "", "received": 20001, "gaps": 0, "dup": 0,
             "ooo": 0, "first": 0, "last": 20000},
            {"topic": "nav/state", "source": "", "received": 10000, "gaps": 0, "dup": 0,
             "ooo": 0, "first": 0, "last": 9999}],
        "faults": [{"kind": "gyro bias step", "target": "sensor", "injected": 1, "detected": 1}]
    })
}

/// Write the page to `$PADNAV_REPORT_DUMP/<name>.html` when that is set (to look at it).
fn dump(html: &str, name: &str) {
    if let Some(d) = std::env::var_os("PADNAV_REPORT_DUMP") {
        let p = std::path::Path::new(&d).join(format!("{name}.html"));
        std::fs::write(&p, html).expect("writing the dump");
        eprintln!("report written to {}", p.display());
    }
}

fn recording(sc: &Scenario) -> Recording {
    let rec = run_threads(sc, Mode::Fast).expect("in-process crossbeam run");
    assert!(rec.truncation.is_none(), "{:?}", rec.truncation);
    rec
}

/// `data-points` of the element with `id`, or None when the element is missing.
fn data_points(html: &str, id: &str) -> Option<usize> {
    let key = format!("id=\"{id}\" data-points=\"");
    let i = html.find(&key)? + key.len();
    let n = &html[i..i + html[i..].find('"')?];
    Some(n.parse().expect("data-points is a number"))
}

/// The markup of `<figure id="id">…</figure>`.
fn figure<'a>(html: &'a str, id: &str) -> &'a str {
    let i = html
        .find(&format!("<figure id=\"{id}\""))
        .unwrap_or_else(|| panic!("no figure {id}"));
    let j = i + html[i..].find("</figure>").expect("figure closed");
    &html[i..j]
}

/// Point counts of every `<polyline points="…">` in `svg`.
fn polylines(svg: &str) -> Vec<usize> {
    svg.match_indices("<polyline")
        .filter_map(|(i, _)| {
            let tag = &svg[i..i + svg[i..].find('>')?];
            let a = tag.find("points=\"")? + 8;
            let pts = &tag[a..a + tag[a..].find('"')?];
            Some(pts.split_whitespace().filter(|p| p.contains(',')).count())
        })
        .collect()
}

/// The page's one paragraph `<p id="{id}" …>…</p>` (what a table says in its place).
fn paragraph<'a>(html: &'a str, id: &str) -> &'a str {
    let p = blocks(html, &format!("<p id=\"{id}\""), "</p>");
    assert_eq!(p.len(), 1, "one {id} paragraph: {p:?}");
    p[0]
}

/// Scalar leaves (dotted path, value), arrays skipped — walked here, not by the module.
fn leaves(v: &Value, path: String, out: &mut Vec<(String, Value)>) {
    match v {
        Value::Object(m) => {
            for (k, c) in m {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                leaves(c, p, out);
            }
        }
        Value::Array(_) => {}
        _ => out.push((path, v.clone())),
    }
}

/// The exact value (`data-value`) and the shown text of `<td … id="id" data-value="…" …>text</td>`.
fn cell_value(html: &str, id: &str) -> (String, String) {
    let key = format!("id=\"{id}\" data-value=\"");
    let i = html
        .find(&key)
        .unwrap_or_else(|| panic!("no summary cell {id}"))
        + key.len();
    let value = &html[i..i + html[i..].find('"').expect("attribute closed")];
    let j = i + html[i..].find('>').expect("tag closed") + 1;
    let text = &html[j..j + html[j..].find("</td>").expect("cell closed")];
    (unescape(value), unescape(text))
}

fn assert_self_contained(html: &str) {
    let lower = html.to_ascii_lowercase();
    for bad in [
        "src=\"http",
        "src='http",
        "href=\"http",
        "<link",
        "<script",
        "@import",
        "url(",
        "<iframe",
        "<img",
    ] {
        assert!(
            !lower.contains(bad),
            "the page has an external reference: {bad}"
        );
    }
}

#[test]
fn report_has_every_figure_with_data_and_the_summary_numbers() {
    let sc = short_mission(7);
    let rec = recording(&sc);
    let summary = full_summary();
    let html =
        report::render(&sc, &Outcome::from_recording(&rec, &sc), &summary).expect("report renders");
    dump(&html, "short");

    for id in FIGURE_IDS {
        let n = data_points(&html, id).unwrap_or_else(|| panic!("{id} missing from the page"));
        assert!(n > 0, "{id} has no data");
        if id.starts_with("fig-") {
            let f = figure(&html, id);
            assert!(
                f.contains("<svg") && f.contains("<figcaption>"),
                "{id}: svg and caption"
            );
            let lines = polylines(f);
            // axis and grid lines have 2 points; a plotted series has more
            assert!(lines.iter().any(|&k| k > 2), "{id}: no plotted series");
            assert!(
                lines.iter().all(|&k| k <= data::MAX_POINTS_PER_SERIES),
                "{id}: a series is not decimated: {lines:?}"
            );
        }
    }
    // 80 s of fine alignment at 100 Hz = 8,000 states: decimated to [1000, 2000] points,
    // their 1 s means (80, or 81 with the liftoff sample's own window), plus the two
    // 2-point ±1 mm/s reference lines
    let vz = data_points(&html, "fig-vz").unwrap_or(0);
    assert!((1084..=2085).contains(&vz), "fig-vz plots {vz} points");
    // two complete frequency-response curves
    assert_eq!(
        data_points(&html, "fig-cf-response"),
        Some(2 * data::FREQ_POINTS)
    );

    // every scalar of the summary, and nothing else, with its exact value (`data-value`)
    // and shown to its unit's precision
    let mut expect = Vec::new();
    leaves(&summary, String::new(), &mut expect);
    assert_eq!(
        data_points(&html, "tbl-summary"),
        Some(expect.len()),
        "one summary row per scalar"
    );
    assert_eq!(
        html.matches("class=\"val\" id=\"sum-").count(),
        expect.len()
    );
    for (path, v) in &expect {
        let (text, shown) = cell_value(&html, &report::summary_id(path));
        if let (Some(f), Some(u)) = (v.as_f64().filter(|_| v.is_f64()), fmt::unit_of_key(path)) {
            assert_eq!(shown, fmt::unit(f, u), "{path} shown in {u}");
        }
        match v {
            Value::Number(n) if n.is_u64() => {
                assert_eq!(text.parse::<u64>().ok(), n.as_u64(), "{path}: {text}")
            }
            Value::Number(n) if n.is_i64() => {
                assert_eq!(text.parse::<i64>().ok(), n.as_i64(), "{path}: {text}")
            }
            Value::Number(n) => {
                let f: f64 = text.parse().unwrap_or_else(|_| panic!("{path}: {text}"));
                assert_eq!(
                    Some(f.to_bits()),
                    n.as_f64().map(f64::to_bits),
                    "{path}: {text}"
                );
            }
            Value::String(s) => assert_eq!(&text, s, "{path}"),
            Value::Bool(b) => assert_eq!(text, b.to_string(), "{path}"),
            Value::Null => assert_eq!(text, "null", "{path}"),
            _ => unreachable!("leaves are scalars"),
        }
    }
    // a path with a space is addressable
    assert!(html.contains("id=\"sum-jitter.sensor%20period%20error.p99_us\""));

    // header: scenario, mode, seed; the fault banner
    assert!(html.contains("id=\"run-scenario\">short &lt;mission&gt; &amp; &quot;quotes&quot;<"));
    assert!(html.contains("id=\"run-mode\">fast<"));
    assert!(html.contains("id=\"run-seed\">7<"));
    assert!(html.contains("id=\"faults-banner\""));
    assert_self_contained(&html);
    assert!(html.len() < 2_000_000, "page is {} bytes", html.len());
}

#[test]
fn missing_summary_keys_leave_the_figures_in_place_saying_no_data() {
    let sc = short_mission(7);
    let rec = recording(&sc);
    let html = report::render(&sc, &Outcome::from_recording(&rec, &sc), &json!({}))
        .expect("report renders");
    for id in FIGURE_IDS {
        assert!(data_points(&html, id).is_some(), "{id} missing");
    }
    for id in ["fig-latency", "fig-compute", "fig-jitter"] {
        assert_eq!(data_points(&html, id), Some(0), "{id}");
        assert!(
            figure(&html, id).contains("no data"),
            "{id} says why it is empty"
        );
    }
    // what the recording alone gives is still there: accounting from the recording, and
    // the orbit from its last navigation state — which, 100 s after liftoff, is sub-orbital
    for id in ["fig-vz", "fig-nav-error", "tbl-accounting"] {
        assert!(data_points(&html, id).unwrap_or(0) > 0, "{id} has data");
    }
    let orbit = paragraph(&html, "tbl-orbit");
    assert!(
        orbit.contains("sub-orbital") && orbit.contains("T+100"),
        "{orbit}"
    );
    assert_eq!(data_points(&html, "tbl-faults"), Some(0));
    assert!(
        !html.contains("id=\"faults-banner\""),
        "no faults, no banner"
    );
    assert_self_contained(&html);
}

#[test]
fn the_pad_imu_counts_follow_earth_rate_gravity_and_biases() {
    // ALGORITHMS.md: the counts are floor(Θ/q) of the integrated increment, so over the
    // pad they differ from (sensed rate × t)/q by less than one pulse. On a still pad
    // (B = N) the gyros sense the earth rate plus their bias and the accelerometers −g^N
    // plus theirs; the north sway's velocity is back at its start after 100 whole cycles.
    // Where the exact increment lands on a whole pulse (z_S: 0.5 deg/h × 100 s = 25
    // pulses), floating-point rounding may floor it to either side: the bound is then
    // one pulse plus rounding, hence `≤ 1 + 1e-6`.
    const BOUND_PULSES: f64 = 1.0 + 1e-6;
    let sc = short_mission(7);
    let rec = recording(&sc);
    let o = Outcome::from_recording(&rec, &sc);
    let n = o.imu.samples;
    assert_eq!(n, sc.pad_samples() + 1, "every pad sample, 0..=liftoff");
    let t = o.imu.t_last_s - o.imu.t_first_s;
    assert!((t - sc.run.pad_duration_s).abs() < 1e-9);
    // independent of the module: the spec's earth rate and the mounting, by hand
    let lat = sc.site.lat_deg.to_radians();
    let w_ie = 7.292115e-5; // rad/s, ALGORITHMS.md
    let w_n = [w_ie * lat.cos(), 0.0, -w_ie * lat.sin()];
    // the accelerometers sense the truth's gravity (`[truth] gravity`, the sensor's own
    // field), which is not the alignment's J2 model: 8e-5 m/s² apart at Naro, 4.7 pulses in 100 s
    let g_n = padnav_sensor::SensorSim::new(&sc).unwrap().pad_gravity_n();
    let m = sc.imu.mounting; // C_S^B; C_B^S = mᵀ
    let deg_h = std::f64::consts::PI / 180.0 / 3600.0;
    let ug = 9.80665e-6;
    let c_b_s = |v: [f64; 3]| [0, 1, 2].map(|i| (0..3).map(|j| m[j][i] * v[j]).sum::<f64>());
    let rate = c_b_s(w_n);
    let force = c_b_s([-g_n.x, -g_n.y, -g_n.z]);
    let (gyro_last, accel_last) = o.imu.last_counts;
    for i in 0..3 {
        let rate = rate[i] + sc.imu.gyro_bias_degph[i] * deg_h;
        let force = force[i] + sc.imu.accel_bias_ug[i] * ug;
        let g = gyro_last[i] as f64 - rate * t / o.imu.gyro_quantum_rad;
        let a = accel_last[i] as f64 - force * t / o.imu.accel_quantum_mps;
        assert!(
            g.abs() <= BOUND_PULSES,
            "gyro axis {i}: {g} pulses off the earth rate + bias"
        );
        assert!(
            a.abs() <= BOUND_PULSES,
            "accel axis {i}: {a} pulses off −g + bias"
        );
    }
    // the fine-alignment rows: one per fine sample of the pad, each matched with truth
    let fine = sc.pad_samples() - sc.coarse_samples();
    assert!(
        o.pad.vz_mmps.n.abs_diff(fine) <= 1,
        "{} fine rows for {fine} fine samples",
        o.pad.vz_mmps.n
    );
    // navigation − truth at every flight state
    assert_eq!(o.flight.compared, sc.flight_samples());
}

/// The full default mission's page stays small (97,000 samples, about a second in fast mode).
#[test]
fn full_mission_page_is_under_2_mb() {
    let sc = Scenario::from_toml(padnav::scenario::DEFAULT_MISSION, "built-in").expect("default");
    let rec = recording(&sc);
    let html = report::render(&sc, &Outcome::from_recording(&rec, &sc), &full_summary())
        .expect("report renders");
    dump(&html, "full");
    for id in FIGURE_IDS {
        assert!(data_points(&html, id).unwrap_or(0) > 0, "{id} has no data");
    }
    assert!(html.len() < 2_000_000, "page is {} bytes", html.len());
}

/// The stroke colours of an SVG other than black and greys (axes, grid, references).
fn series_colours(svg: &str) -> std::collections::BTreeSet<String> {
    svg.match_indices("stroke=\"#")
        .map(|(i, _)| svg[i + 9..i + 15].to_ascii_uppercase())
        .filter(|c| {
            let b = |k: usize| u8::from_str_radix(&c[k..k + 2], 16).unwrap_or(0);
            !(b(0) == b(2) && b(2) == b(4))
        })
        .collect()
}

fn fast_summary() -> Value {
    let mut s = full_summary();
    s["run"]["mode"] = json!("fast");
    s.as_object_mut().unwrap().remove("jitter");
    s["faults"] = json!([]);
    // a short flight's end state: the conic through it dips into the Earth
    s["orbit"] = json!({
        "nav": {"perigee_km": -6370.61850468816, "apogee_km": -6.033798003673554,
                "inclination_deg": 34.25077385567322, "a_km": 3189.810848654083,
                "e": 0.997642965157319, "raan_deg": 37.82192939533466},
        "truth": {"perigee_km": -6370.618224420676, "apogee_km": -6.0338772271052,
                  "inclination_deg": 34.250772017726284, "a_km": 3189.8109491761093,
                  "e": 0.9976428773682445, "raan_deg": 37.81926545140745}});
    s
}

/// Issue 21: the page's structure. Every figure is there with data and keeps its series
/// apart (no more series than the palette has colours, each series a palette colour); the
/// smoothed traces lie over a faint raw band; ticks carry no spurious decimals or `-0`;
/// every table number is in its unit's precision; events are in sample order. A fast
/// run's page says "real time only" in one line for the jitter, and a sub-orbital end
/// state gets a statement, not an orbit table.
#[test]
fn the_page_keeps_series_apart_and_numbers_in_their_units() {
    let sc = short_mission(7);
    let rec = recording(&sc);
    let o = Outcome::from_recording(&rec, &sc);
    let palette: Vec<String> = plot::PALETTE
        .iter()
        .map(|c| format!("{:02X}{:02X}{:02X}", c.0, c.1, c.2))
        .collect();

    let html = report::render(&sc, &o, &full_summary()).expect("report renders");
    dump(&html, "structure");
    for id in FIGURE_IDS.iter().filter(|id| id.starts_with("fig-")) {
        let f = figure(&html, id);
        assert!(data_points(&html, id).unwrap_or(0) > 0, "{id} has no data");
        let tag = &f[..f.find('>').unwrap()];
        let n: usize = attr(tag, "data-series")
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{id}: no data-series"));
        assert!(
            (1..=plot::PALETTE.len()).contains(&n),
            "{id}: {n} series for {} colours",
            plot::PALETTE.len()
        );
        let colours = series_colours(f);
        assert!(
            !colours.is_empty() && colours.len() <= plot::PALETTE.len(),
            "{id}: colours {colours:?}"
        );
        for c in &colours {
            assert!(palette.contains(c), "{id}: {c} is not a palette colour");
        }
        assert_tick_labels(f, id);
    }
    // the latency figure: hops and end to end in two panels, compute on its own axis
    let lat = figure(&html, "fig-latency");
    assert!(lat.contains("sensor→navigation") && !lat.contains("navigation compute"));
    assert!(figure(&html, "fig-compute").contains("navigation compute"));
    // where quantization ripple makes a band: a faint raw line under a 2 px mean
    for id in [
        "fig-vz",
        "fig-pitch-error",
        "fig-roll-error",
        "fig-yaw-error",
        "fig-nav-error",
    ] {
        let f = figure(&html, id);
        assert!(f.contains("opacity=\"0.3\""), "{id}: no faint raw band");
        assert!(f.contains("stroke-width=\"2\""), "{id}: no smoothed trace");
        assert!(
            f.contains("1 s mean"),
            "{id}: the smoothed trace is not in the legend"
        );
    }
    // the yaw figure compares with the run's theodolite error
    assert!(figure(&html, "fig-yaw-error").contains("theodolite azimuth error"));
    assert_table_numbers(&html, "report (real time)");
    // events in sample order
    let ev = blocks(&html, "<table id=\"tbl-events\"", "</table>");
    let samples: Vec<u64> = blocks(ev[0], "<tr><td>", "</td>")
        .iter()
        .map(|r| r[8..r.len() - 5].parse().expect("a sample number"))
        .collect();
    assert!(samples.len() >= 3, "events: {samples:?}");
    assert!(
        samples.windows(2).all(|w| w[0] <= w[1]),
        "events: {samples:?}"
    );

    // a fast run with a short flight
    let html = report::render(&sc, &o, &fast_summary()).expect("report renders");
    dump(&html, "structure-fast");
    let jit = figure(&html, "fig-jitter");
    assert!(
        jit.contains("class=\"empty\"") && jit.contains("real time only") && !jit.contains("<svg"),
        "fast mode: {jit}"
    );
    assert!(
        !html.contains("jitter statistics"),
        "no headings-only jitter table"
    );
    let orbit = paragraph(&html, "tbl-orbit");
    assert!(
        orbit.contains("sub-orbital"),
        "a sub-orbital state is stated: {orbit}"
    );
    assert!(
        !html.contains("Orbit elements at separation (two-body"),
        "no orbit table"
    );
    let flight = &html[html.find("<h2>Flight").unwrap()..html.find("<h2>Timing").unwrap()];
    assert!(
        !flight.contains("-6370.6"),
        "no perigee of a conic that does not fly"
    );
    let faults = paragraph(&html, "tbl-faults");
    assert!(faults.contains("Faults: none injected."), "{faults}");
    assert_table_numbers(&html, "report (fast)");
    assert_self_contained(&html);
}
