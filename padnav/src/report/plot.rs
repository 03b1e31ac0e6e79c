//! Line charts as inline SVG through `plotters` (its SVG backend writes text as `<text>`
//! elements, so no font feature is needed; the browser lays the labels out).

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// Plot width and height of one panel (px).
const WIDTH_PX: u32 = 960;
const PANEL_HEIGHT_PX: u32 = 250;

/// Series colours: eight that stay apart on white and from each other (the matplotlib
/// "tab10" cycle without its grey and olive, which read as axis lines and as green). A
/// figure never draws more series than this: each series of a figure has its own colour
/// and line style ([`render`] refuses two alike in one panel).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];
/// Reference lines (truth, expected values): dashed black.
pub const REFERENCE: RGBColor = RGBColor(0, 0, 0);

/// A line's dash pattern (dash and gap lengths in px), drawn the same in the legend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dash {
    Solid,
    /// 7 px dashes, 4 px gaps.
    Dashed,
    /// 2 px dots, 3 px gaps.
    Dotted,
    /// 14 px dashes, 4 px gaps.
    LongDash,
}

impl Dash {
    fn pattern(self) -> Option<(i32, i32)> {
        match self {
            Dash::Solid => None,
            Dash::Dashed => Some((7, 4)),
            Dash::Dotted => Some((2, 3)),
            Dash::LongDash => Some((14, 4)),
        }
    }
}

/// One plotted line.
pub struct Series {
    /// Legend text; empty: not in the legend (a faint raw band under its mean, a second
    /// reference line).
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub dash: Dash,
    /// Stroke width (px).
    pub width: u32,
    /// Drawn light (the raw samples under a smoothed trace).
    pub faint: bool,
    /// A reference line (truth, an expected value), not a measured series.
    pub reference: bool,
}

impl Series {
    /// A solid line in palette colour `i`.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>, i: usize) -> Series {
        Series {
            label: label.into(),
            points,
            color: PALETTE[i % PALETTE.len()],
            dash: Dash::Solid,
            width: 1,
            faint: false,
            reference: false,
        }
    }
    /// A line in palette colour `i` with dash pattern `dash` (2 px wide so the pattern shows).
    pub fn styled(
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        i: usize,
        dash: Dash,
    ) -> Series {
        Series {
            dash,
            width: if dash == Dash::Solid { 1 } else { 2 },
            ..Series::line(label, points, i)
        }
    }
    /// The raw samples under a smoothed trace: palette colour `i`, light, not in the legend.
    pub fn faint(points: Vec<(f64, f64)>, i: usize) -> Series {
        Series {
            faint: true,
            ..Series::line("", points, i)
        }
    }
    /// A smoothed trace over its faint raw band: palette colour `i`, 2 px.
    pub fn smooth(label: impl Into<String>, points: Vec<(f64, f64)>, i: usize) -> Series {
        Series {
            width: 2,
            ..Series::line(label, points, i)
        }
    }
    /// A dashed black reference line at constant `y` over `[x0, x1]`.
    pub fn reference(label: impl Into<String>, x0: f64, x1: f64, y: f64) -> Series {
        Series::reference_line(label, vec![(x0, y), (x1, y)])
    }
    /// A dashed black reference line through `points`.
    pub fn reference_line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            points,
            color: REFERENCE,
            dash: Dash::Dashed,
            width: 1,
            faint: false,
            reference: true,
        }
    }
    /// What tells this series apart from the others of its panel.
    fn style_key(&self) -> ([u8; 3], Dash, bool, bool) {
        let c = self.color;
        ([c.0, c.1, c.2], self.dash, self.faint, self.reference)
    }
}

/// One panel: a y axis and its lines; panels of a chart share the x axis.
pub struct Panel {
    pub y_desc: String,
    pub series: Vec<Series>,
}

/// A chart of one or more stacked panels.
pub struct Chart {
    pub x_desc: String,
    pub log_x: bool,
    pub log_y: bool,
    pub panels: Vec<Panel>,
}

/// A rendered chart.
pub struct Svg {
    pub svg: String,
    /// Points plotted over every series (after filtering what the axes cannot show).
    pub points: usize,
    /// Distinct measured series (colour and line style; reference lines and faint raw
    /// bands not counted) with at least one point.
    pub series: usize,
}

fn usable(c: &Chart, p: (f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite() && (!c.log_x || p.0 > 0.0) && (!c.log_y || p.1 > 0.0)
}

/// `[lo, hi]` of the values with a margin; a flat or empty set still gets a range.
fn range(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return if log { (0.1, 10.0) } else { (-1.0, 1.0) };
    }
    if log {
        return (lo / 2.0, hi * 2.0);
    }
    let span = hi - lo;
    if span <= f64::EPSILON * hi.abs().max(lo.abs()) {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.05 };
        return (lo - d, hi + d);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Draw `series` on a chart with the given coordinate ranges (linear or log per axis);
/// tick labels from [`super::fmt`] (no spurious decimals, no `-0`).
macro_rules! draw_panel {
    ($area:expr, $xr:expr, $yr:expr, $fmt:expr, $x_desc:expr, $panel:expr, $ok:expr, $legend:expr) => {{
        let (xf, yf) = $fmt;
        let mut chart = ChartBuilder::on($area)
            .margin(8)
            .margin_right(20)
            .x_label_area_size(38)
            .y_label_area_size(78)
            .build_cartesian_2d($xr, $yr)?;
        chart
            .configure_mesh()
            .x_desc($x_desc)
            .y_desc($panel.y_desc.as_str())
            .x_label_formatter(xf)
            .y_label_formatter(yf)
            .light_line_style(RGBColor(238, 238, 238))
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .draw()?;
        let mut labelled = false;
        for s in &$panel.series {
            let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(|&p| $ok(p)).collect();
            let color = if s.faint {
                s.color.mix(0.3)
            } else {
                s.color.to_rgba()
            };
            let style = ShapeStyle::from(&color).stroke_width(s.width);
            let anno = match s.dash.pattern() {
                Some((on, off)) => chart.draw_series(DashedLineSeries::new(pts, on, off, style))?,
                None => chart.draw_series(LineSeries::new(pts, style))?,
            };
            if !s.label.is_empty() {
                labelled = true;
                let dash = s.dash;
                // the legend's sample shows the line's own pattern and width
                let lstyle = ShapeStyle::from(&color).stroke_width(s.width.max(2));
                anno.label(s.label.as_str()).legend(move |(x, y)| {
                    let path = vec![(x - 2, y), (x + 26, y)];
                    match dash.pattern() {
                        Some((on, off)) => DashedPathElement::new(path, on, off, lstyle).into_dyn(),
                        None => PathElement::new(path, lstyle).into_dyn(),
                    }
                });
            }
        }
        if labelled {
            chart
                .configure_series_labels()
                .position($legend)
                .legend_area_size(34)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(180, 180, 180))
                .label_font(("sans-serif", 13))
                .draw()?;
        }
    }};
}

/// The corner of the panel where a legend box of `(w, h)` (fractions of the plotting
/// area) covers the least of the lines (each segment sampled at 9 points, so a line
/// crossing the box between its vertices counts), and how much; upper right on a tie.
fn legend_corner(
    c: &Chart,
    p: &Panel,
    x: (f64, f64),
    y: (f64, f64),
    (w, h): (f64, f64),
) -> (SeriesLabelPosition, usize) {
    let frac = |v: f64, (lo, hi): (f64, f64), log: bool| {
        if log {
            (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
        } else {
            (v - lo) / (hi - lo)
        }
    };
    let corners = [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    let inside = |right: bool, upper: bool, (fx, fy): (f64, f64)| {
        (if right { fx > 1.0 - w } else { fx < w }) && (if upper { fy > 1.0 - h } else { fy < h })
    };
    let count = |right: bool, upper: bool| {
        let mut n = 0;
        for s in &p.series {
            let f: Vec<(f64, f64)> = s
                .points
                .iter()
                .filter(|&&q| usable(c, q))
                .map(|&(a, b)| (frac(a, x, c.log_x), frac(b, y, c.log_y)))
                .collect();
            if f.len() == 1 && inside(right, upper, f[0]) {
                n += 1;
            }
            for seg in f.windows(2) {
                let (p0, p1) = (seg[0], seg[1]);
                n += (0..=8)
                    .map(|k| k as f64 / 8.0)
                    .filter(|t| {
                        inside(
                            right,
                            upper,
                            (p0.0 + t * (p1.0 - p0.0), p0.1 + t * (p1.1 - p0.1)),
                        )
                    })
                    .count();
            }
        }
        n
    };
    let mut best = (SeriesLabelPosition::UpperRight, usize::MAX);
    for (pos, right, upper) in corners {
        let n = count(right, upper);
        if n < best.1 {
            best = (pos, n);
        }
    }
    best
}

/// The legend box of a panel as fractions of its plotting area (width, height): rows of
/// ~18 px, labels of ~7 px a character beside a 28 px sample, ~28 px of margins and border;
/// the plotting area is ~850 × ~196 px of a 960 × 250 px panel.
fn legend_box(p: &Panel) -> (f64, f64) {
    let labels = p.series.iter().filter(|s| !s.label.is_empty());
    let entries = labels.clone().count();
    let chars = labels.map(|s| s.label.chars().count()).max().unwrap_or(0);
    let plot_w = WIDTH_PX as f64 - 78.0 - 28.0;
    let plot_h = PANEL_HEIGHT_PX as f64 - 38.0 - 16.0;
    (
        ((7.0 * chars as f64 + 70.0) / plot_w).min(0.9),
        ((18.0 * entries as f64 + 28.0) / plot_h).min(0.6),
    )
}

/// The y range `(y0, y1)` raised at the top by the fraction `f` of the new range, so a
/// legend of that height over the upper corner covers no data.
fn headroom((y0, y1): (f64, f64), f: f64, log: bool) -> (f64, f64) {
    let k = f / (1.0 - f);
    if log {
        (y0, y1 * (y1 / y0).powf(k))
    } else {
        (y0, y1 + (y1 - y0) * k)
    }
}

fn draw(root: &DrawingArea<SVGBackend<'_>, Shift>, c: &Chart) -> Result<()> {
    root.fill(&WHITE)?;
    let all = || {
        c.panels
            .iter()
            .flat_map(|p| p.series.iter())
            .flat_map(|s| s.points.iter().copied())
            .filter(|&p| usable(c, p))
    };
    // the x axis spans exactly the data, unless that is a single value
    let lo = all().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let hi = all().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    let (x0, x1) = if lo.is_finite() && hi > lo {
        (lo, hi)
    } else {
        range(all().map(|p| p.0), c.log_x)
    };
    let areas = root.split_evenly((c.panels.len().max(1), 1));
    let ok = |p: (f64, f64)| usable(c, p);
    let ticks = |log: bool, span: f64| {
        move |v: &f64| {
            if log {
                super::fmt::log_tick(*v)
            } else {
                super::fmt::tick(*v, span)
            }
        }
    };
    let xf = ticks(c.log_x, x1 - x0);
    for (area, panel) in areas.iter().zip(&c.panels) {
        let (y0, y1) = range(
            panel
                .series
                .iter()
                .flat_map(|s| s.points.iter().copied())
                .filter(|&p| usable(c, p))
                .map(|p| p.1),
            c.log_y,
        );
        // where every corner has data under the legend, make room above the data for it
        let lbox = legend_box(panel);
        let (mut lg, covered) = legend_corner(c, panel, (x0, x1), (y0, y1), lbox);
        let (y0, y1) = if covered == 0 {
            (y0, y1)
        } else {
            lg = SeriesLabelPosition::UpperRight;
            headroom((y0, y1), lbox.1, c.log_y)
        };
        let yf = ticks(c.log_y, y1 - y0);
        let f = (
            &xf as &dyn Fn(&f64) -> String,
            &yf as &dyn Fn(&f64) -> String,
        );
        let xd = c.x_desc.as_str();
        match (c.log_x, c.log_y) {
            (false, false) => draw_panel!(area, x0..x1, y0..y1, f, xd, panel, ok, lg),
            (true, false) => {
                draw_panel!(area, (x0..x1).log_scale(), y0..y1, f, xd, panel, ok, lg)
            }
            (false, true) => {
                draw_panel!(area, x0..x1, (y0..y1).log_scale(), f, xd, panel, ok, lg)
            }
            (true, true) => draw_panel!(
                area,
                (x0..x1).log_scale(),
                (y0..y1).log_scale(),
                f,
                xd,
                panel,
                ok,
                lg
            ),
        }
    }
    root.present()?;
    Ok(())
}

/// Render a chart to an SVG string. Two series of one panel drawn alike (same colour,
/// line style and weight) are refused: the reader could not tell them apart.
pub fn render(c: &Chart) -> Result<Svg> {
    let mut styles = std::collections::HashSet::new();
    for p in &c.panels {
        let mut seen = std::collections::HashSet::new();
        for s in p.series.iter().filter(|s| !s.points.is_empty()) {
            // unlabelled reference lines repeat their labelled twin (a ±bound)
            if s.reference && s.label.is_empty() {
                continue;
            }
            if !seen.insert(s.style_key()) {
                return Err(anyhow!(
                    "chart ({}): two series drawn alike in the panel \"{}\" ({})",
                    c.x_desc,
                    p.y_desc,
                    s.label
                ));
            }
            if !s.reference && !s.faint && s.points.iter().any(|&q| usable(c, q)) {
                styles.insert((s.style_key().0, s.dash));
            }
        }
    }
    let points = c
        .panels
        .iter()
        .flat_map(|p| p.series.iter())
        .map(|s| s.points.iter().filter(|&&p| usable(c, p)).count())
        .sum();
    let mut svg = String::new();
    {
        let h = PANEL_HEIGHT_PX * c.panels.len().max(1) as u32;
        let root = SVGBackend::with_string(&mut svg, (WIDTH_PX, h)).into_drawing_area();
        draw(&root, c).map_err(|e| anyhow!("drawing the chart ({}): {e}", c.x_desc))?;
    }
    Ok(Svg {
        svg,
        points,
        series: styles.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart(series: Vec<Series>) -> Chart {
        Chart {
            x_desc: "x".into(),
            log_x: false,
            log_y: false,
            panels: vec![Panel {
                y_desc: "y".into(),
                series,
            }],
        }
    }

    fn ramp(k: f64) -> Vec<(f64, f64)> {
        (0..50).map(|i| (i as f64, k * i as f64)).collect()
    }

    #[test]
    fn two_series_drawn_alike_in_one_panel_are_refused() {
        let c = chart(vec![
            Series::line("a", ramp(1.0), 0),
            Series::line("b", ramp(2.0), 0),
        ]);
        assert!(render(&c).is_err());
        // the same colour with another dash, or the palette's next colour, is apart
        let c = chart(vec![
            Series::line("a", ramp(1.0), 0),
            Series::styled("a publish", ramp(2.0), 0, Dash::Dashed),
            Series::line("b", ramp(3.0), 1),
        ]);
        assert_eq!(render(&c).expect("renders").series, 3);
        // a faint raw band under its mean counts once
        let c = chart(vec![
            Series::faint(ramp(1.0), 0),
            Series::smooth("m", ramp(1.0), 0),
        ]);
        assert_eq!(render(&c).expect("renders").series, 1);
    }

    /// The legend's sample of a dashed line is dashed: black strokes 2 px wide (the legend's
    /// weight; the reference line itself is 1 px) come as several short segments.
    #[test]
    fn a_dashed_line_shows_its_dashes_in_the_legend() {
        let c = chart(vec![
            Series::line("data", ramp(1.0), 0),
            Series::reference("reference", 0.0, 49.0, 10.0),
        ]);
        let svg = render(&c).expect("renders").svg;
        let legend_dashes = svg
            .match_indices("<polyline")
            .filter(|(i, _)| {
                let tag = &svg[*i..*i + svg[*i..].find("/>").unwrap_or(0)];
                tag.contains("stroke=\"#000000\"") && tag.contains("stroke-width=\"2\"")
            })
            .count();
        assert!(legend_dashes >= 2, "{legend_dashes} legend segments");
    }
}
