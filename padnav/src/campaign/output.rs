//! A campaign's products: `runs.csv` (one row per run), the statistics table, and
//! `montecarlo.html` (histograms as inline SVG).

use super::summary::{Histogram, Histograms};
use super::{AxisStats, Campaign, CampaignStats, RunResult, Stat};
use crate::output::{write_json, Csv};
use crate::report::esc;
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::Path;

/// Per-run CSV columns (`runs.csv`); flight columns are empty for a pad-only campaign.
pub const RUNS_HEADER: &str = "run,run_seed,gyro_bias_x_degph,gyro_bias_y_degph,gyro_bias_z_degph,accel_bias_x_ug,accel_bias_y_ug,accel_bias_z_ug,init_err_roll_arcsec,init_err_pitch_arcsec,init_err_yaw_arcsec,sway_azimuth_deg,sway_phase_deg,optical_error_arcsec,roll_err_arcsec,pitch_err_arcsec,yaw_err_arcsec,roll_theory_arcsec,pitch_theory_arcsec,yaw_theory_arcsec,handoff_err_n_arcsec,handoff_err_e_arcsec,handoff_err_d_arcsec,handoff_sigma_n_arcsec,handoff_sigma_e_arcsec,handoff_sigma_d_arcsec,handoff_nees,attitude_settling_s,sep_t_s,pos_n_m,pos_e_m,pos_d_m,pos_m,vel_n_mps,vel_e_mps,vel_d_mps,vel_mps,att_err_arcsec,incl_err_deg,pos_sigma_n_m,pos_sigma_e_m,pos_sigma_d_m,vel_sigma_n_mps,vel_sigma_e_mps,vel_sigma_d_mps";

/// Write `runs.csv`, `stats.json` and `montecarlo.html` into `dir`.
pub fn write_outputs(dir: &Path, c: &Campaign) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_runs_csv(&dir.join("runs.csv"), &c.runs)?;
    write_products(dir, &c.stats, &c.histograms).map(|_| ())
}

/// Write `stats.json` and `montecarlo.html` into `dir`; returns their paths.
pub fn write_products(
    dir: &Path,
    stats: &CampaignStats,
    hists: &Histograms,
) -> Result<Vec<std::path::PathBuf>> {
    let sp = dir.join("stats.json");
    write_json(&sp, stats)?;
    let html = report_html(stats, hists)?;
    let p = dir.join("montecarlo.html");
    std::fs::write(&p, html).with_context(|| format!("writing {}", p.display()))?;
    Ok(vec![sp, p])
}

/// The per-run CSV, floats at full round-trip precision.
pub fn write_runs_csv(p: &Path, runs: &[RunResult]) -> Result<()> {
    let mut csv = Csv::create(p, RUNS_HEADER)?;
    for r in runs {
        csv.row(format_args!("{}", runs_csv_line(r)))?;
    }
    csv.finish()
}

/// The flight's columns at the end of `runs.csv` (empty for a pad-only run).
const FLIGHT_COLS: usize = 17;

/// One row of `runs.csv` (no newline): Rust's shortest round-trip form of every float, so
/// [`parse_runs_csv_line`] gives back the same bits.
pub fn runs_csv_line(r: &RunResult) -> String {
    let d = &r.draw;
    let mut line = format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        d.run,
        d.run_seed,
        d.gyro_bias_s_degph[0],
        d.gyro_bias_s_degph[1],
        d.gyro_bias_s_degph[2],
        d.accel_bias_s_ug[0],
        d.accel_bias_s_ug[1],
        d.accel_bias_s_ug[2],
        d.initial_error_arcsec[0],
        d.initial_error_arcsec[1],
        d.initial_error_arcsec[2],
        d.sway_azimuth_deg,
        d.sway_phase_deg,
        r.optical_error_arcsec,
        r.liftoff_err_arcsec[0],
        r.liftoff_err_arcsec[1],
        r.liftoff_err_arcsec[2],
        r.theory_err_arcsec[0],
        r.theory_err_arcsec[1],
        r.theory_err_arcsec[2],
    );
    let (e, c) = (&r.handoff_att_err_arcsec, &r.handoff_sigma_arcsec);
    let _ = write!(
        line,
        ",{},{},{},{},{},{},{},",
        e[0], e[1], e[2], c[0], c[1], c[2], r.handoff_nees
    );
    if let Some(t) = r.attitude_settling_s {
        let _ = write!(line, "{t}");
    }
    match &r.flight {
        Some(f) => {
            // the separation time, the values the statistics describe (in their order), then
            // the navigation's claimed 1σ
            let _ = write!(line, ",{}", f.t_since_liftoff_s);
            let claims = f.pos_sigma_ned_m.iter().chain(&f.vel_sigma_ned_mps);
            for v in super::summary::flight_values(f).iter().chain(claims) {
                let _ = write!(line, ",{v}");
            }
        }
        None => line.push_str(&",".repeat(FLIGHT_COLS)),
    }
    line
}

/// A row of `runs.csv` back into a run; the error names the column.
pub fn parse_runs_csv_line(line: &str) -> std::result::Result<RunResult, String> {
    let cols: Vec<&str> = line.split(',').collect();
    let names: Vec<&str> = RUNS_HEADER.split(',').collect();
    if cols.len() != names.len() {
        return Err(format!(
            "{} columns, the header has {}",
            cols.len(),
            names.len()
        ));
    }
    let f = |i: usize| -> std::result::Result<f64, String> {
        cols[i]
            .parse::<f64>()
            .map_err(|_| format!("{} = '{}' is not a number", names[i], cols[i]))
    };
    let u = |i: usize| -> std::result::Result<u64, String> {
        cols[i]
            .parse::<u64>()
            .map_err(|_| format!("{} = '{}' is not a whole number", names[i], cols[i]))
    };
    let f3 =
        |i: usize| -> std::result::Result<[f64; 3], String> { Ok([f(i)?, f(i + 1)?, f(i + 2)?]) };
    let draw = super::RunDraw {
        run: u(0)?,
        run_seed: u(1)?,
        gyro_bias_s_degph: f3(2)?,
        accel_bias_s_ug: f3(5)?,
        initial_error_arcsec: f3(8)?,
        sway_azimuth_deg: f(11)?,
        sway_phase_deg: f(12)?,
    };
    let fl = names.len() - FLIGHT_COLS;
    let flight = if cols[fl..].iter().all(|c| c.is_empty()) {
        None
    } else {
        Some(super::FlightResult {
            t_since_liftoff_s: f(fl)?,
            pos_ned_m: f3(fl + 1)?,
            pos_m: f(fl + 4)?,
            vel_ned_mps: f3(fl + 5)?,
            vel_mps: f(fl + 8)?,
            att_total_arcsec: f(fl + 9)?,
            incl_err_deg: f(fl + 10)?,
            pos_sigma_ned_m: f3(fl + 11)?,
            vel_sigma_ned_mps: f3(fl + 14)?,
        })
    };
    Ok(RunResult {
        draw,
        optical_error_arcsec: f(13)?,
        liftoff_err_arcsec: f3(14)?,
        theory_err_arcsec: f3(17)?,
        handoff_att_err_arcsec: f3(20)?,
        handoff_sigma_arcsec: f3(23)?,
        handoff_nees: f(26)?,
        attitude_settling_s: if cols[27].is_empty() {
            None
        } else {
            Some(f(27)?)
        },
        flight,
    })
}

fn stat_cols(s: &Stat, w: usize, prec: usize) -> String {
    format!(
        "{:>w$.prec$} {:>w$.prec$} {:>w$.prec$} {:>w$.prec$}",
        s.mean, s.sigma, s.three_sigma, s.max_abs
    )
}

/// Print the statistics table.
pub fn print_stats(s: &CampaignStats) {
    crate::say!(
        "padnav montecarlo — {} ({} filter): {} runs, seed {}, {}",
        s.scenario,
        s.filter,
        s.runs,
        s.seed,
        if s.pad_only {
            "pad phase only"
        } else {
            "pad + flight"
        }
    );
    crate::say!("draws (1σ): {}", s.sigmas);
    crate::say!();
    crate::say!("alignment error at liftoff (estimated − true, arcsec)");
    crate::say!(
        "                              {:>9} {:>9} {:>9} {:>9}   theory: {:>7} {:>7} {:>7}  1σ vs theory",
        "mean", "1σ", "3σ", "max|·|", "mean", "1σ", "3σ"
    );
    for (n, a, what) in [
        ("roll ", &s.roll, "unobservable accel bias"),
        ("pitch", &s.pitch, "unobservable accel bias"),
        ("yaw  ", &s.yaw, "optical error"),
    ] {
        crate::say!(
            "  {n} measured              {}           {:>7.2} {:>7.2} {:>7.2}  {:>+6.1} %  ({what})",
            stat_cols(&a.measured, 9, 3),
            a.theory_mean,
            a.theory_sigma,
            3.0 * a.theory_sigma,
            100.0 * a.sigma_rel_err
        );
    }
    crate::say!("  the runs' theoretical offsets (their accel biases / g; their optical error):");
    for (n, a) in [("roll ", &s.roll), ("pitch", &s.pitch), ("yaw  ", &s.yaw)] {
        crate::say!("  {n} theory                {}", stat_cols(&a.theory, 9, 3));
    }
    crate::say!("  what the loop leaves beyond them (measured − theory):");
    for (n, a) in [("roll ", &s.roll), ("pitch", &s.pitch), ("yaw  ", &s.yaw)] {
        crate::say!(
            "  {n} residual              {}",
            stat_cols(&a.residual, 9, 3)
        );
    }
    if let Some(f) = &s.flight {
        crate::say!();
        crate::say!(
            "navigation error at separation (T+{:.1} s; navigation − truth)",
            f.t_since_liftoff_s
        );
        crate::say!(
            "                              {:>9} {:>9} {:>9} {:>9}",
            "mean",
            "1σ",
            "3σ",
            "max|·|"
        );
        for (n, st, u) in flight_rows(f) {
            let p = crate::report::fmt::digits_for(u).unwrap_or(4);
            crate::say!("  {n:<27} {}", stat_cols(st, 9, p));
        }
    }
    print_consistency(&s.consistency);
}

/// Print the claims against the errors.
pub fn print_consistency(c: &super::Consistency) {
    crate::say!();
    crate::say!(
        "consistency of the handoff's covariance: mean NEES (attitude, 3 dof) {:.3}, two-sided 95 % bound {:.3} … {:.3}{}",
        c.handoff_nees_mean,
        c.handoff_nees_bound[0],
        c.handoff_nees_bound[1],
        if c.handoff_without_covariance > 0 {
            format!(" ({} runs without a covariance left out)", c.handoff_without_covariance)
        } else {
            String::new()
        }
    );
    crate::say!(
        "                              claimed 1σ  measured RMS  measured σ   RMS/claimed  σ/claimed"
    );
    for (n, a) in ["N (≈ roll) ", "E (≈ pitch)", "D (≈ yaw)  "]
        .iter()
        .zip(&c.handoff_axes)
    {
        crate::say!(
            "  attitude {n}        {:>9.3}″  {:>11.3}″ {:>10.3}″  {:>11.3} {:>10.3}",
            a.claimed_sigma,
            a.measured_rms,
            a.measured_sigma,
            a.rms_ratio,
            a.sigma_ratio
        );
    }
    crate::say!(
        "attitude settling (within 4″ of final) after fine start: median {:.1} s, 99th percentile {:.1} s, largest {:.1} s; not settled by liftoff: {}",
        c.settling_p50_s, c.settling_p99_s, c.settling_max_s, c.not_settled
    );
    if let (Some(p), Some(v)) = (&c.nav_pos_axes, &c.nav_vel_axes) {
        crate::say!("navigation at separation, claimed 1σ against the dispersion:");
        crate::say!(
            "                              claimed 1σ  measured RMS  measured σ   RMS/claimed  σ/claimed"
        );
        for (n, a) in ["position N (m)  ", "position E (m)  ", "position D (m)  "]
            .iter()
            .zip(p)
            .chain(
                ["velocity N (m/s)", "velocity E (m/s)", "velocity D (m/s)"]
                    .iter()
                    .zip(v),
            )
        {
            crate::say!(
                "  {n}            {:>10.4}  {:>11.4}  {:>10.4}  {:>11.3} {:>10.3}",
                a.claimed_sigma,
                a.measured_rms,
                a.measured_sigma,
                a.rms_ratio,
                a.sigma_ratio
            );
        }
    }
}

/// The flight statistics' rows: label, statistic, unit (its precision from
/// [`crate::report::fmt::UNITS`]).
fn flight_rows(f: &super::FlightStats) -> [(&'static str, &Stat, &'static str); 10] {
    [
        ("position N (m)", &f.pos_n_m, "m"),
        ("position E (m)", &f.pos_e_m, "m"),
        ("position D (m)", &f.pos_d_m, "m"),
        ("|position| (m)", &f.pos_m, "m"),
        ("velocity N (m/s)", &f.vel_n_mps, "m/s"),
        ("velocity E (m/s)", &f.vel_e_mps, "m/s"),
        ("velocity D (m/s)", &f.vel_d_mps, "m/s"),
        ("|velocity| (m/s)", &f.vel_mps, "m/s"),
        ("attitude (arcsec)", &f.att_total_arcsec, "arcsec"),
        ("inclination (deg)", &f.incl_err_deg, "deg"),
    ]
}

/// One histogram as an SVG document: its bars, and its Gaussian theory (mean, σ) scaled to
/// its value count when it has one.
pub fn histogram_svg(h: &Histogram) -> Result<String> {
    use plotters::prelude::*;
    let (lo, hi, w, n) = (h.lo, h.hi, h.w, h.n);
    let curve: Vec<(f64, f64)> = match h.theory.filter(|t| t.1 > 0.0) {
        Some((m, s)) => (0..=200)
            .map(|i| {
                let x = lo + (hi - lo) * i as f64 / 200.0;
                let pdf = (-0.5 * ((x - m) / s).powi(2)).exp()
                    / (s * (2.0 * std::f64::consts::PI).sqrt());
                (x, n as f64 * w * pdf)
            })
            .collect(),
        None => Vec::new(),
    };
    let ymax = h
        .counts
        .iter()
        .map(|&c| c as f64)
        .chain(curve.iter().map(|p| p.1))
        .fold(1.0, f64::max)
        * 1.1;
    let mut svg = String::new();
    {
        let e = |e: &dyn std::fmt::Display| anyhow::anyhow!("drawing a histogram: {e}");
        let root = SVGBackend::with_string(&mut svg, (520, 300)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let mut chart = ChartBuilder::on(&root)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(48)
            .build_cartesian_2d(lo..hi, 0.0..ymax)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc(h.x_desc.as_str())
            .y_desc("runs")
            .x_label_formatter(&|v| crate::report::fmt::tick(*v, hi - lo))
            // run counts: whole ticks only
            .y_label_formatter(&|v| {
                if (v - v.round()).abs() < 1e-9 {
                    crate::report::fmt::tick(v.round(), ymax)
                } else {
                    String::new()
                }
            })
            .light_line_style(WHITE)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|x| e(&x))?;
        let bar = RGBColor(70, 110, 180).mix(0.75).filled();
        chart
            .draw_series(h.counts.iter().enumerate().map(|(i, &c)| {
                let x0 = lo + i as f64 * w;
                Rectangle::new([(x0, 0.0), (x0 + w, c as f64)], bar)
            }))
            .map_err(|x| e(&x))?;
        if !curve.is_empty() {
            chart
                .draw_series(LineSeries::new(curve, RED.stroke_width(2)))
                .map_err(|x| e(&x))?;
        }
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

/// A statistics row: every number in `unit`'s precision, its cell naming the unit.
fn html_stat_row(out: &mut String, name: &str, s: &Stat, unit: &str, extra: &str) {
    let _ = write!(out, "<tr><td>{name}</td>");
    for v in [s.mean, s.sigma, s.three_sigma, s.max_abs] {
        let _ = write!(out, "{}", td(v, unit));
    }
    let _ = writeln!(out, "{extra}</tr>");
}

/// A number cell in `unit`'s precision ([`crate::report::fmt`]).
fn td(v: f64, unit: &str) -> String {
    format!(
        "<td data-unit=\"{unit}\">{}</td>",
        crate::report::fmt::unit(v, unit)
    )
}

/// A histogram figure; `data-points` = the runs it counts.
fn figure(out: &mut String, svg: &str, runs: usize, caption: &str) {
    let _ = writeln!(
        out,
        "<figure data-points=\"{runs}\">{svg}<figcaption>{caption}</figcaption></figure>"
    );
}

/// The report page: tables and histograms (inline SVG).
pub fn report_html(s: &CampaignStats, hists: &Histograms) -> Result<String> {
    let mut h = String::new();
    let _ = writeln!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>padnav Monte Carlo — {}</title>\n<style>body{{font-family:sans-serif;margin:1.5em;max-width:1150px}} table{{border-collapse:collapse;margin:0.6em 0}} td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}} td:first-child,th:first-child{{text-align:left}} figure{{display:inline-block;margin:0.4em}} figcaption{{font-size:0.9em;text-align:center;max-width:520px}}</style></head><body>",
        esc(&s.scenario)
    );
    let _ = writeln!(
        h,
        "<h1>Monte Carlo: {}</h1>\n<p>{} runs, campaign seed {}, {}. Draws (1σ): {}.</p>",
        esc(&s.scenario),
        s.runs,
        s.seed,
        if s.pad_only {
            "pad phase only"
        } else {
            "pad + flight"
        },
        esc(&s.sigmas.to_string())
    );
    h.push_str("<h2>Alignment error at liftoff (estimated − true, arcsec)</h2>\n<table><tr><th></th><th>mean</th><th>1σ</th><th>3σ</th><th>max |·|</th><th>theory mean</th><th>theory 1σ</th><th>theory 3σ</th><th>1σ vs theory</th></tr>\n");
    let axes: [(&str, &AxisStats, usize); 3] = [
        ("roll", &s.roll, 0),
        ("pitch", &s.pitch, 1),
        ("yaw", &s.yaw, 2),
    ];
    for (n, a, _) in &axes {
        let rel = crate::report::fmt::unit(100.0 * a.sigma_rel_err, "%");
        let sign = if rel.starts_with('-') || rel.trim_start_matches(['0', '.']).is_empty() {
            ""
        } else {
            "+"
        };
        let extra = format!(
            "{}{}{}<td data-unit=\"%\">{sign}{rel} %</td>",
            td(a.theory_mean, "arcsec"),
            td(a.theory_sigma, "arcsec"),
            td(3.0 * a.theory_sigma, "arcsec"),
        );
        html_stat_row(
            &mut h,
            &format!("{n} measured"),
            &a.measured,
            "arcsec",
            &extra,
        );
    }
    for (n, a, _) in &axes {
        html_stat_row(
            &mut h,
            &format!("{n} theory per run"),
            &a.theory,
            "arcsec",
            "<td colspan=\"4\"></td>",
        );
    }
    for (n, a, _) in &axes {
        html_stat_row(
            &mut h,
            &format!("{n} residual (measured − theory)"),
            &a.residual,
            "arcsec",
            "<td colspan=\"4\"></td>",
        );
    }
    h.push_str("</table>\n<p>Theory: on the level pad the horizontal accelerometer biases are unobservable and tilt the estimate by roll ≈ −b<sub>a,y</sub><sup>B</sup>/g, pitch ≈ b<sub>a,x</sub><sup>B</sup>/g (b<sup>B</sup> = C<sub>S</sub><sup>B</sup> b<sup>S</sup>); the yaw follows the theodolite, so its error is the optical error. The red curves are the Gaussians of the theoretical mean and 1σ scaled to the run count.</p>\n");
    for hist in &hists.alignment {
        figure(&mut h, &histogram_svg(hist)?, hist.n, &hist.caption);
    }
    if let Some(f) = &s.flight {
        let _ = writeln!(
            h,
            "<h2>Navigation error at separation (T+{:.1} s, navigation − truth)</h2>\n<table><tr><th></th><th>mean</th><th>1σ</th><th>3σ</th><th>max |·|</th></tr>",
            f.t_since_liftoff_s
        );
        for (n, st, u) in flight_rows(f) {
            html_stat_row(&mut h, n, st, u, "");
        }
        h.push_str("</table>\n");
        for hist in &hists.flight {
            figure(&mut h, &histogram_svg(hist)?, hist.n, &hist.caption);
        }
    }
    h.push_str("</body></html>\n");
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::{FlightResult, RunDraw};

    /// Every field of a run, awkward floats included (NaN NEES, an infinite claim, no
    /// settling, 0.1), goes through a `runs.csv` row and back to the same bits.
    #[test]
    fn a_run_round_trips_through_its_csv_row() {
        let mut r = RunResult {
            draw: RunDraw {
                run: 7,
                run_seed: u64::MAX,
                gyro_bias_s_degph: [0.1, -0.2, 1e-300],
                accel_bias_s_ug: [40.0, -50.5, 0.0],
                initial_error_arcsec: [3600.0, -1.0 / 3.0, 2.0],
                sway_azimuth_deg: 90.0,
                sway_phase_deg: 359.9,
            },
            optical_error_arcsec: -2.5,
            liftoff_err_arcsec: [8.2, 10.3, -0.4],
            theory_err_arcsec: [8.26, 10.32, -0.45],
            handoff_att_err_arcsec: [1.0, 2.0, 3.0],
            handoff_sigma_arcsec: [8.3, 10.3, f64::INFINITY],
            handoff_nees: f64::NAN,
            attitude_settling_s: None,
            flight: None,
        };
        let line = runs_csv_line(&r);
        assert_eq!(line.split(',').count(), RUNS_HEADER.split(',').count());
        assert_eq!(runs_csv_line(&parse_runs_csv_line(&line).unwrap()), line);
        r.attitude_settling_s = Some(27.1);
        r.handoff_nees = 3.0;
        r.flight = Some(FlightResult {
            t_since_liftoff_s: 540.0,
            pos_ned_m: [1.0, -2.0, 3.5],
            pos_m: 4.2,
            vel_ned_mps: [0.1, 0.2, 0.3],
            vel_mps: 0.37,
            att_total_arcsec: 12.0,
            incl_err_deg: 1e-4,
            pos_sigma_ned_m: [10.0, 20.0, 30.0],
            vel_sigma_ned_mps: [0.01, 0.02, 0.03],
        });
        let line = runs_csv_line(&r);
        assert_eq!(line.split(',').count(), RUNS_HEADER.split(',').count());
        assert_eq!(parse_runs_csv_line(&line).unwrap(), r);
    }
}
