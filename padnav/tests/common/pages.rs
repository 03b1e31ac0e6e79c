//! Checks on the generated HTML pages (issue 21): table numbers in their unit's precision,
//! tick labels without spurious decimals, by parsing the markup the pages write.

use padnav::report::fmt;

/// HTML-unescape text.
pub fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&amp;", "&")
}

/// The attribute `name` of the first tag in `tag`.
pub fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    Some(&tag[i..i + tag[i..].find('"')?])
}

/// Every `<open …>…</close>` block of `html`.
pub fn blocks<'a>(html: &'a str, open: &str, close: &str) -> Vec<&'a str> {
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find(open) {
        let Some(j) = rest[i..].find(close) else {
            break;
        };
        out.push(&rest[i..i + j + close.len()]);
        rest = &rest[i + j + close.len()..];
    }
    out
}

/// Each `<td …>text</td>` of a table: (the tag, the text).
pub fn cells(table: &str) -> Vec<(&str, String)> {
    blocks(table, "<td", "</td>")
        .into_iter()
        .map(|c| {
            let gt = c.find('>').expect("td tag closed");
            (&c[..gt], unescape(&c[gt + 1..c.len() - 5]))
        })
        .collect()
}

/// A cell's text as a number (a trailing ` %` and a leading `+` allowed), if it is one.
pub fn number(text: &str) -> Option<&str> {
    let t = text.trim().trim_end_matches(" %");
    let t = t.strip_prefix('+').unwrap_or(t);
    t.parse::<f64>().ok().map(|_| t)
}

/// Decimals of a number's text; an exponent form (`1.50e300`) is only for magnitudes from
/// `fmt::EXPONENT_FROM` on, with 3 significant digits (counts as unbounded otherwise).
pub fn decimals(t: &str) -> usize {
    if let Some((m, _)) = t.split_once(['e', 'E']) {
        let v: f64 = t.parse().unwrap_or(0.0);
        let md = m.split_once('.').map_or(0, |(_, d)| d.len());
        return if v.abs() >= fmt::EXPONENT_FROM && md <= 2 {
            0
        } else {
            usize::MAX
        };
    }
    t.split_once('.').map_or(0, |(_, d)| d.len())
}

/// Every table number is in its unit's precision: a cell naming a unit has at most the
/// unit's decimals (arcsec 2, m 2, m/s 4, µs 1 …, `fmt::UNITS`), a cell naming none holds an
/// integer; no number is a negative zero; no table is headings only.
pub fn assert_table_numbers(html: &str, page: &str) {
    let tables = blocks(html, "<table", "</table>");
    assert!(!tables.is_empty(), "{page}: no tables");
    for t in tables {
        let cs = cells(t);
        assert!(
            !cs.is_empty(),
            "{page}: a table with headings only: {}",
            &t[..t.len().min(200)]
        );
        for (tag, text) in cs {
            let Some(n) = number(&text) else { continue };
            let v: f64 = n.parse().unwrap();
            assert!(
                !(v == 0.0 && n.starts_with('-')),
                "{page}: negative zero {text:?} in {tag}"
            );
            match attr(tag, "data-unit") {
                Some(u) => {
                    let d =
                        fmt::digits_for(u).unwrap_or_else(|| panic!("{page}: unknown unit {u}"));
                    assert!(
                        decimals(n) <= d,
                        "{page}: {text:?} has more than the {d} decimals of {u}"
                    );
                }
                None => assert!(
                    decimals(n) == 0,
                    "{page}: {text:?} is not an integer and its cell names no unit ({tag})"
                ),
            }
        }
    }
}

/// Tick and legend numbers in a figure's SVG: no `-0`, no trailing zeros (`2500000.0`).
pub fn assert_tick_labels(svg: &str, id: &str) {
    for t in blocks(svg, "<text", "</text>") {
        let gt = t.find('>').unwrap();
        let label = unescape(&t[gt + 1..t.len() - 7]);
        let label = label.trim();
        let Ok(v) = label.parse::<f64>() else {
            continue;
        };
        assert!(!(v == 0.0 && label != "0"), "{id}: tick {label:?}");
        assert!(
            v == 0.0 || v.abs() > 1e-12,
            "{id}: tick {label:?} is rounding residue of a zero"
        );
        if label.contains('.') && !label.contains('e') {
            assert!(
                !label.ends_with('0') && !label.ends_with('.'),
                "{id}: tick {label:?} has spurious decimals"
            );
        }
    }
}
