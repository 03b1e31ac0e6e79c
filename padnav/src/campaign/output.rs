//! A campaign's products: `runs.csv` (one row per run), the statistics table, and
//! `montecarlo.html` (histograms as inline SVG).

use super::{AxisStats, Campaign, CampaignStats, RunResult, Stat};
use crate::output::{write_json, Csv};
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::Path;

/// One value of a run's flight result.
type FlightValue = fn(&super::FlightResult) -> f64;

/// Per-run CSV columns (`runs.csv`); flight columns are empty for a pad-only campaign.
pub const RUNS_HEADER: &str = "run,run_seed,gyro_bias_x_degph,gyro_bias_y_degph,gyro_bias_z_degph,accel_bias_x_ug,accel_bias_y_ug,accel_bias_z_ug,init_err_roll_arcsec,init_err_pitch_arcsec,init_err_yaw_arcsec,sway_azimuth_deg,sway_phase_deg,optical_error_arcsec,roll_err_arcsec,pitch_err_arcsec,yaw_err_arcsec,roll_theory_arcsec,pitch_theory_arcsec,yaw_theory_arcsec,sep_t_s,pos_n_m,pos_e_m,pos_d_m,pos_m,vel_n_mps,vel_e_mps,vel_d_mps,vel_mps,att_err_arcsec,incl_err_deg";

/// Write `runs.csv`, `stats.json` and `montecarlo.html` into `dir`.
pub fn write_outputs(dir: &Path, c: &Campaign) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_runs_csv(&dir.join("runs.csv"), &c.runs)?;
    write_json(&dir.join("stats.json"), &c.stats)?;
    let html = report_html(c)?;
    let p = dir.join("montecarlo.html");
    std::fs::write(&p, html).with_context(|| format!("writing {}", p.display()))
}

/// The per-run CSV, floats at full round-trip precision.
pub fn write_runs_csv(p: &Path, runs: &[RunResult]) -> Result<()> {
    let mut csv = Csv::create(p, RUNS_HEADER)?;
    for r in runs {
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
        match &r.flight {
            Some(f) => {
                let _ = write!(
                    line,
                    ",{},{},{},{},{},{},{},{},{},{},{}",
                    f.t_since_liftoff_s,
                    f.pos_ned_m[0],
                    f.pos_ned_m[1],
                    f.pos_ned_m[2],
                    f.pos_m,
                    f.vel_ned_mps[0],
                    f.vel_ned_mps[1],
                    f.vel_ned_mps[2],
                    f.vel_mps,
                    f.att_total_arcsec,
                    f.incl_err_deg
                );
            }
            None => line.push_str(",,,,,,,,,,,"),
        }
        csv.row(format_args!("{line}"))?;
    }
    csv.finish()
}

fn stat_cols(s: &Stat, w: usize, prec: usize) -> String {
    format!(
        "{:>w$.prec$} {:>w$.prec$} {:>w$.prec$} {:>w$.prec$}",
        s.mean, s.sigma, s.three_sigma, s.max_abs
    )
}

/// Print the statistics table.
pub fn print_stats(s: &CampaignStats) {
    println!(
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
    let g = &s.sigmas;
    println!(
        "draws (1σ): gyro bias {:?} deg/h, accel bias {:?} µg, initial error {:?}″, optical {}″; sway ({:?}) direction {:?}, phase {:?}",
        g.gyro_bias_sigma_degph,
        g.accel_bias_sigma_ug,
        g.initial_error_sigma_arcsec,
        g.optical_azimuth_sigma_arcsec,
        g.sway_kind,
        g.sway_direction,
        g.sway_phase
    );
    println!();
    println!("alignment error at liftoff (estimated − true, arcsec)");
    println!(
        "                              {:>9} {:>9} {:>9} {:>9}   theory: {:>7} {:>7} {:>7}  1σ vs theory",
        "mean", "1σ", "3σ", "max|·|", "mean", "1σ", "3σ"
    );
    for (n, a, what) in [
        ("roll ", &s.roll, "unobservable accel bias"),
        ("pitch", &s.pitch, "unobservable accel bias"),
        ("yaw  ", &s.yaw, "optical error"),
    ] {
        println!(
            "  {n} measured              {}           {:>7.2} {:>7.2} {:>7.2}  {:>+6.1} %  ({what})",
            stat_cols(&a.measured, 9, 3),
            a.theory_mean,
            a.theory_sigma,
            3.0 * a.theory_sigma,
            100.0 * a.sigma_rel_err
        );
    }
    println!("  the runs' theoretical offsets (their accel biases / g; their optical error):");
    for (n, a) in [("roll ", &s.roll), ("pitch", &s.pitch), ("yaw  ", &s.yaw)] {
        println!("  {n} theory                {}", stat_cols(&a.theory, 9, 3));
    }
    println!("  what the loop leaves beyond them (measured − theory):");
    for (n, a) in [("roll ", &s.roll), ("pitch", &s.pitch), ("yaw  ", &s.yaw)] {
        println!(
            "  {n} residual              {}",
            stat_cols(&a.residual, 9, 3)
        );
    }
    if let Some(f) = &s.flight {
        println!();
        println!(
            "navigation error at separation (T+{:.1} s; navigation − truth)",
            f.t_since_liftoff_s
        );
        println!(
            "                              {:>9} {:>9} {:>9} {:>9}",
            "mean", "1σ", "3σ", "max|·|"
        );
        for (n, st, p) in flight_rows(f) {
            println!("  {n:<27} {}", stat_cols(st, 9, p));
        }
    }
    print_consistency(&s.consistency);
}

/// Print the claims against the errors.
pub fn print_consistency(c: &super::Consistency) {
    println!();
    println!(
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
    println!(
        "                              claimed 1σ  measured RMS  measured σ   RMS/claimed  σ/claimed"
    );
    for (n, a) in ["N (≈ roll) ", "E (≈ pitch)", "D (≈ yaw)  "]
        .iter()
        .zip(&c.handoff_axes)
    {
        println!(
            "  attitude {n}        {:>9.3}″  {:>11.3}″ {:>10.3}″  {:>11.3} {:>10.3}",
            a.claimed_sigma, a.measured_rms, a.measured_sigma, a.rms_ratio, a.sigma_ratio
        );
    }
    println!(
        "attitude settling (within 4″ of final) after fine start: median {:.1} s, 99th percentile {:.1} s, largest {:.1} s; not settled by liftoff: {}",
        c.settling_p50_s, c.settling_p99_s, c.settling_max_s, c.not_settled
    );
    if let (Some(p), Some(v)) = (&c.nav_pos_axes, &c.nav_vel_axes) {
        println!("navigation at separation, claimed 1σ against the dispersion:");
        println!(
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
            println!(
                "  {n}            {:>10.4}  {:>11.4}  {:>10.4}  {:>11.3} {:>10.3}",
                a.claimed_sigma, a.measured_rms, a.measured_sigma, a.rms_ratio, a.sigma_ratio
            );
        }
    }
}

fn flight_rows(f: &super::FlightStats) -> [(&'static str, &Stat, usize); 10] {
    [
        ("position N (m)", &f.pos_n_m, 2),
        ("position E (m)", &f.pos_e_m, 2),
        ("position D (m)", &f.pos_d_m, 2),
        ("|position| (m)", &f.pos_m, 2),
        ("velocity N (m/s)", &f.vel_n_mps, 4),
        ("velocity E (m/s)", &f.vel_e_mps, 4),
        ("velocity D (m/s)", &f.vel_d_mps, 4),
        ("|velocity| (m/s)", &f.vel_mps, 4),
        ("attitude (arcsec)", &f.att_total_arcsec, 2),
        ("inclination (deg)", &f.incl_err_deg, 5),
    ]
}

/// One histogram as an SVG document: bars of `values`, and the Gaussian `theory`
/// (mean, σ) scaled to the run count when given.
pub fn histogram_svg(values: &[f64], x_desc: &str, theory: Option<(f64, f64)>) -> Result<String> {
    use plotters::prelude::*;
    let n = values.len().max(1);
    let (mut lo, mut hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if let Some((m, s)) = theory.filter(|t| t.1 > 0.0) {
        lo = lo.min(m - 3.5 * s);
        hi = hi.max(m + 3.5 * s);
    }
    if !lo.is_finite() || !hi.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    if hi - lo < 1e-12 * (1.0 + lo.abs()) {
        (lo, hi) = (lo - 0.5, hi + 0.5);
    }
    // √N bins (8 to 40)
    let bins = ((n as f64).sqrt().ceil() as usize).clamp(8, 40);
    let w = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for v in values {
        let i = (((v - lo) / w).floor() as isize).clamp(0, bins as isize - 1) as usize;
        counts[i] += 1;
    }
    let curve: Vec<(f64, f64)> = match theory.filter(|t| t.1 > 0.0) {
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
    let ymax = counts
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
            .x_desc(x_desc)
            .y_desc("runs")
            .y_label_formatter(&|v| format!("{v:.0}"))
            .light_line_style(WHITE)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|x| e(&x))?;
        let bar = RGBColor(70, 110, 180).mix(0.75).filled();
        chart
            .draw_series(counts.iter().enumerate().map(|(i, &c)| {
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

fn html_stat_row(out: &mut String, name: &str, s: &Stat, prec: usize, extra: &str) {
    let _ = writeln!(
        out,
        "<tr><td>{name}</td><td>{:.prec$}</td><td>{:.prec$}</td><td>{:.prec$}</td><td>{:.prec$}</td>{extra}</tr>",
        s.mean, s.sigma, s.three_sigma, s.max_abs
    );
}

fn figure(out: &mut String, svg: &str, caption: &str) {
    let _ = writeln!(
        out,
        "<figure>{svg}<figcaption>{caption}</figcaption></figure>"
    );
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The report page: tables and histograms (inline SVG).
pub fn report_html(c: &Campaign) -> Result<String> {
    let s = &c.stats;
    let g = &s.sigmas;
    let mut h = String::new();
    let _ = writeln!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>padnav Monte Carlo — {}</title>\n<style>body{{font-family:sans-serif;margin:1.5em;max-width:1150px}} table{{border-collapse:collapse;margin:0.6em 0}} td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}} td:first-child,th:first-child{{text-align:left}} figure{{display:inline-block;margin:0.4em}} figcaption{{font-size:0.9em;text-align:center;max-width:520px}}</style></head><body>",
        esc(&s.scenario)
    );
    let _ = writeln!(
        h,
        "<h1>Monte Carlo: {}</h1>\n<p>{} runs, campaign seed {}, {}. Draws (1σ): gyro bias {:?} deg/h and accel bias {:?} µg per S axis about the scenario's values, initial attitude error at fine start {:?} arcsec, theodolite azimuth {} arcsec; sway ({:?}) direction {:?}, sway phase {:?}.</p>",
        esc(&s.scenario),
        s.runs,
        s.seed,
        if s.pad_only { "pad phase only" } else { "pad + flight" },
        g.gyro_bias_sigma_degph,
        g.accel_bias_sigma_ug,
        g.initial_error_sigma_arcsec,
        g.optical_azimuth_sigma_arcsec,
        g.sway_kind,
        g.sway_direction,
        g.sway_phase
    );
    h.push_str("<h2>Alignment error at liftoff (estimated − true, arcsec)</h2>\n<table><tr><th></th><th>mean</th><th>1σ</th><th>3σ</th><th>max |·|</th><th>theory mean</th><th>theory 1σ</th><th>theory 3σ</th><th>1σ vs theory</th></tr>\n");
    let axes: [(&str, &AxisStats, usize); 3] = [
        ("roll", &s.roll, 0),
        ("pitch", &s.pitch, 1),
        ("yaw", &s.yaw, 2),
    ];
    for (n, a, _) in &axes {
        let extra = format!(
            "<td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{:+.1} %</td>",
            a.theory_mean,
            a.theory_sigma,
            3.0 * a.theory_sigma,
            100.0 * a.sigma_rel_err
        );
        html_stat_row(&mut h, &format!("{n} measured"), &a.measured, 3, &extra);
    }
    for (n, a, _) in &axes {
        html_stat_row(
            &mut h,
            &format!("{n} theory per run"),
            &a.theory,
            3,
            "<td colspan=\"4\"></td>",
        );
    }
    for (n, a, _) in &axes {
        html_stat_row(
            &mut h,
            &format!("{n} residual (measured − theory)"),
            &a.residual,
            3,
            "<td colspan=\"4\"></td>",
        );
    }
    h.push_str("</table>\n<p>Theory: on the level pad the horizontal accelerometer biases are unobservable and tilt the estimate by roll ≈ −b<sub>a,y</sub><sup>B</sup>/g, pitch ≈ b<sub>a,x</sub><sup>B</sup>/g (b<sup>B</sup> = C<sub>S</sub><sup>B</sup> b<sup>S</sup>); the yaw follows the theodolite, so its error is the optical error. The red curves are the Gaussians of the theoretical mean and 1σ scaled to the run count.</p>\n");
    for (n, _, k) in &axes {
        let v: Vec<f64> = c.runs.iter().map(|r| r.liftoff_err_arcsec[*k]).collect();
        let a = axes[*k].1;
        let svg = histogram_svg(&v, "arcsec", Some((a.theory_mean, a.theory_sigma)))?;
        figure(
            &mut h,
            &svg,
            &format!(
                "{n} error at liftoff (arcsec); red: theory N({:.2}, {:.2}²)",
                a.theory_mean, a.theory_sigma
            ),
        );
    }
    for (n, _, k) in &axes {
        let v: Vec<f64> = c
            .runs
            .iter()
            .map(|r| r.liftoff_err_arcsec[*k] - r.theory_err_arcsec[*k])
            .collect();
        let svg = histogram_svg(&v, "arcsec", None)?;
        figure(
            &mut h,
            &svg,
            &format!("{n} residual beyond the theoretical offset (arcsec)"),
        );
    }
    if let Some(f) = &s.flight {
        let _ = writeln!(
            h,
            "<h2>Navigation error at separation (T+{:.1} s, navigation − truth)</h2>\n<table><tr><th></th><th>mean</th><th>1σ</th><th>3σ</th><th>max |·|</th></tr>",
            f.t_since_liftoff_s
        );
        for (n, st, p) in flight_rows(f) {
            html_stat_row(&mut h, n, st, p, "");
        }
        h.push_str("</table>\n");
        let flights: Vec<&super::FlightResult> =
            c.runs.iter().filter_map(|r| r.flight.as_ref()).collect();
        let plots: [(&str, &str, FlightValue); 9] = [
            ("position error N", "m", |r| r.pos_ned_m[0]),
            ("position error E", "m", |r| r.pos_ned_m[1]),
            ("position error D", "m", |r| r.pos_ned_m[2]),
            ("velocity error N", "m/s", |r| r.vel_ned_mps[0]),
            ("velocity error E", "m/s", |r| r.vel_ned_mps[1]),
            ("velocity error D", "m/s", |r| r.vel_ned_mps[2]),
            ("|position error|", "m", |r| r.pos_m),
            ("|velocity error|", "m/s", |r| r.vel_mps),
            ("inclination error", "deg", |r| r.incl_err_deg),
        ];
        for (n, unit, get) in plots {
            let v: Vec<f64> = flights.iter().map(|r| get(r)).collect();
            let svg = histogram_svg(&v, unit, None)?;
            figure(&mut h, &svg, &format!("{n} at separation ({unit})"));
        }
    }
    h.push_str("</body></html>\n");
    Ok(h)
}
