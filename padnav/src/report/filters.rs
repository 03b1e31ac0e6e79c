//! The three fine-alignment filters side by side on the paper's figures (issue 18): the
//! run's pad phase flown again in the plain loop (the same service logic, in-process) once
//! per filter — the paper's PI loop, the scheduled PI loop, the Kalman baseline — on the
//! run's scenario without its faults, so the three differ in the filter only (same sensor
//! draws, same seed).

use super::plot::{Chart, Panel, Series};
use super::{esc, Page, Td};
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

/// How long after fine start the comparison flies (s): the paper's figures span 430 s of
/// pad, the steady-state window ends 400 s after fine start and the slowest filter (the
/// paper's loop) settles its gyro biases by 215 s; a longer pad adds nothing to the
/// comparison but memory (each filter's rows are kept: 96 B a sample).
pub const COMPARE_FINE_S: f64 = 600.0;

/// The pad the comparison flies: the run's, cut at [`COMPARE_FINE_S`] after fine start.
fn compare_pad_s(sc: &Scenario) -> f64 {
    sc.run
        .pad_duration_s
        .min(sc.run.coarse_duration_s + COMPARE_FINE_S)
}

fn fly(sc: &Scenario, filter: FilterKind) -> Result<Flown> {
    let mut s = sc.clone();
    s.alignment.filter = filter;
    s.run.pad_duration_s = compare_pad_s(sc);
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

fn settled(v: Option<f64>) -> Td {
    match v {
        Some(s) => Td::num(Some(s), "s"),
        None => Td::text("not settled"),
    }
}

/// Figs. 9–10 with the three filters, and their figures in a table.
pub(super) fn compare(p: &mut Page, sc: &Scenario) -> Result<()> {
    // the three pad phases at once (each is one thread of step logic; the run is over, so
    // the cores are free): the report costs the slowest filter's pad, not the sum
    let flown: Result<Vec<Flown>> = std::thread::scope(|s| {
        let hs: Vec<_> = FILTERS
            .iter()
            .map(|f| s.spawn(move || fly(sc, *f)))
            .collect();
        hs.into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("a filter's pad phase panicked")))
            })
            .collect()
    });
    let cut = compare_pad_s(sc) < sc.run.pad_duration_s;
    let note = format!(
        "The run's pad phase flown again in-process once per filter (the run's scenario and \
         seed, its faults left out), fine alignment only; the filter the run used is one of \
         the three.{}",
        if cut {
            format!(
                " This pad is longer than the comparison needs: it is flown to {} s after fine \
                 start, and its handoff columns are at that time, not at the run's liftoff.",
                COMPARE_FINE_S
            )
        } else {
            String::new()
        }
    );
    let note = note.as_str();
    let flown = match flown {
        Ok(v) => v,
        Err(e) => {
            let why = format!("the comparison could not run: {e:#}");
            for (id, title) in [
                ("fig-filters-pitch", "Fig. 9, three filters"),
                ("fig-filters-roll", "Fig. 10, three filters"),
            ] {
                p.figure(id, title, Err(why.clone()), &esc(note))?;
            }
            p.table("tbl-filters", "", &[], &[], &why);
            p.table("tbl-filters-axes", "", &[], &[], &why);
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
            &format!("Fig. {fig}, three filters"),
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
    let rows: Vec<Vec<Td>> = flown
        .iter()
        .map(|f| {
            vec![
                Td::text(label(f.filter)),
                settled(attitude_settling_s(&f.rows, t_fine)),
                settled(f.summary.settling_after_fine_start_s.gyro_bias_s),
            ]
        })
        .collect();
    p.table(
        "tbl-filters",
        "The three filters on this pad: settling after fine start (the attitude within 4″ of \
         its final value; every gyro bias within 0.02 deg/h of the truth)",
        &["filter", "attitude settled (s)", "gyro biases settled (s)"],
        &rows,
        "no filter flown",
    );
    let mut rows: Vec<Vec<Td>> = Vec::with_capacity(9);
    for f in &flown {
        let s = &f.summary;
        for (k, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
            rows.push(vec![
                Td::text(label(f.filter)),
                Td::text(axis),
                Td::num(Some(s.steady_mean_err_arcsec[k]), "arcsec"),
                Td::num(Some(s.steady_std_err_arcsec[k]), "arcsec"),
                Td::num(Some(s.handoff_err_arcsec[k]), "arcsec"),
                Td::num(Some(s.handoff_sigma_arcsec[k]), "arcsec"),
            ]);
        }
    }
    p.table(
        "tbl-filters-axes",
        "The three filters per axis: the steady state 250–400 s after fine start, and the \
         handoff's error (estimated − true) against its claimed 1σ (arcsec)",
        &[
            "filter",
            "axis",
            "steady mean (″)",
            "steady σ (″)",
            "handoff error (″)",
            "claimed 1σ (″)",
        ],
        &rows,
        "no filter flown",
    );
    Ok(())
}
