//! The three fine-alignment filters side by side on the paper's figures (issue 18): the
//! run's pad phase flown again in the plain loop (the same service logic, in-process) once
//! per filter — the paper's PI loop, the scheduled PI loop, the Kalman baseline — on the
//! run's scenario without its faults, so the three differ in the filter only (same sensor
//! draws, same seed).

use super::plot::{Chart, Panel, Series};
use super::{esc, Page};
use crate::chain::plain::{run_mission, HandoffSource, PadRow};
use crate::pad::{attitude_settling_s, filter_name, summarize, AlignSummary};
use anyhow::{Context, Result};
use padnav_config::{FilterKind, Scenario};

/// The filters compared, in the order drawn.
pub const FILTERS: [FilterKind; 3] = [FilterKind::Pi, FilterKind::PiScheduled, FilterKind::Kf];

/// Points per plotted series: the pad's 100 Hz rows, every n-th (1,000 at most: three lines
/// in each of two figures stay well inside the page's budget).
const MAX_POINTS: usize = 1000;

fn label(f: FilterKind) -> &'static str {
    match f {
        FilterKind::Pi => "PI loop (paper)",
        FilterKind::PiScheduled => "scheduled PI loop",
        FilterKind::Kf => "Kalman filter",
    }
}

/// One filter's pad phase.
struct Flown {
    filter: FilterKind,
    rows: Vec<PadRow>,
    summary: AlignSummary,
}

fn fly(sc: &Scenario, filter: FilterKind) -> Result<Flown> {
    let mut s = sc.clone();
    s.alignment.filter = filter;
    s.run.flight_duration_s = 0.0;
    s.faults.clear();
    let out = run_mission(&s, HandoffSource::Alignment, true)
        .with_context(|| format!("the pad phase with the {} filter", filter_name(filter)))?;
    let pad = out.pad.context("no pad phase")?;
    let summary = summarize(&s, filter_name(filter), &pad);
    Ok(Flown {
        filter,
        rows: pad.rows,
        summary,
    })
}

fn decimated(rows: &[PadRow], f: impl Fn(&PadRow) -> f64) -> Vec<(f64, f64)> {
    let step = rows.len().div_ceil(MAX_POINTS).max(1);
    rows.iter()
        .filter(|r| r.fine)
        .step_by(step)
        .map(|r| (r.t_s, f(r)))
        .collect()
}

fn opt(v: Option<f64>) -> String {
    v.map(|s| format!("{s:.1}"))
        .unwrap_or_else(|| "not settled".into())
}

/// Figs. 9–10 with the three filters, and their figures in a table.
pub(super) fn compare(p: &mut Page, sc: &Scenario) -> Result<()> {
    let flown: Result<Vec<Flown>> = FILTERS.iter().map(|f| fly(sc, *f)).collect();
    let note = "The run's pad phase flown again in-process once per filter (the run's scenario \
                and seed, its faults left out), fine alignment only; the filter the run used \
                is one of the three.";
    let flown = match flown {
        Ok(v) => v,
        Err(e) => {
            let why = format!("the comparison could not run: {e:#}");
            for id in ["fig-filters-pitch", "fig-filters-roll"] {
                p.figure(id, Err(why.clone()), &esc(note))?;
            }
            p.table("tbl-filters", &why, &["filter"], &[]);
            return Ok(());
        }
    };
    for (id, fig, axis, i) in [
        ("fig-filters-pitch", 9, "pitch", 1usize),
        ("fig-filters-roll", 10, "roll", 0),
    ] {
        let series: Vec<Series> = flown
            .iter()
            .enumerate()
            .map(|(k, f)| Series::line(label(f.filter), decimated(&f.rows, |r| r.err_arcsec[i]), k))
            .collect();
        let have = series.iter().all(|s| s.points.len() >= 2);
        p.figure(
            id,
            if have {
                Ok(Some(Chart {
                    x_desc: "time since power-on (s)".into(),
                    log_x: false,
                    log_y: false,
                    panels: vec![Panel {
                        y_desc: format!("{axis} error (arcsec)"),
                        series,
                    }],
                }))
            } else {
                Err("no fine-alignment rows".into())
            },
            &format!(
                "<b>Fig. {fig} (paper), three filters</b> — {axis} alignment error, estimated − \
                 true (arcsec), of the paper's PI loop, the scheduled PI loop and the Kalman \
                 baseline. {}",
                esc(note)
            ),
        )?;
    }
    let t_fine = sc.run.coarse_duration_s;
    let rows: Vec<Vec<String>> = flown
        .iter()
        .map(|f| {
            let s = &f.summary;
            let st = &s.settling_after_fine_start_s;
            vec![
                label(f.filter).to_string(),
                opt(attitude_settling_s(&f.rows, t_fine)),
                opt(st.gyro_bias_s),
                format!(
                    "{:.3} / {:.3} / {:.3}",
                    s.steady_mean_err_arcsec[0],
                    s.steady_mean_err_arcsec[1],
                    s.steady_mean_err_arcsec[2]
                ),
                format!(
                    "{:.3} / {:.3} / {:.3}",
                    s.steady_std_err_arcsec[0],
                    s.steady_std_err_arcsec[1],
                    s.steady_std_err_arcsec[2]
                ),
                format!(
                    "{:.2} / {:.2} / {:.2}",
                    s.handoff_err_arcsec[0], s.handoff_err_arcsec[1], s.handoff_err_arcsec[2]
                ),
                format!(
                    "{:.2} / {:.2} / {:.2}",
                    s.handoff_sigma_arcsec[0], s.handoff_sigma_arcsec[1], s.handoff_sigma_arcsec[2]
                ),
            ]
        })
        .collect();
    p.table(
        "tbl-filters",
        "The three filters on this pad: settling after fine start (attitude within 4″ of its \
         final value; every gyro bias within 0.02 deg/h of the truth), steady state 250–400 s \
         after fine start, and the handoff's error against its claimed 1σ (roll / pitch / yaw, \
         arcsec)",
        &[
            "filter",
            "attitude settled (s)",
            "gyro biases settled (s)",
            "steady mean (″)",
            "steady σ (″)",
            "handoff error (″)",
            "claimed 1σ (″)",
        ],
        &rows,
    );
    Ok(())
}
