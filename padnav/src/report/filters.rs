//! The three fine-alignment filters side by side on the paper's figures (issue 18): the
//! run's pad phase flown again in the plain loop (the same service logic, in-process) once
//! per filter — the paper's PI loop, the scheduled PI loop, the Kalman baseline — on the
//! run's scenario without its faults, so the three differ in the filter only (same sensor
//! draws, same seed).

use super::plot::{Chart, Panel, Series};
use super::{esc, Page, Td};
use crate::chain::plain::{run_pads, PadRow};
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

/// The three filters' pad phases on one simulated pad (one sensor simulation feeding the
/// three alignment services): the run's scenario without its faults, cut at
/// [`COMPARE_FINE_S`] after fine start.
fn fly_all(sc: &Scenario) -> Result<Vec<Flown>> {
    let mut s = sc.clone();
    s.run.pad_duration_s = compare_pad_s(sc);
    s.run.flight_duration_s = 0.0;
    s.faults.clear();
    let pads = run_pads(&s, &FILTERS).context("the filters' pad phase")?;
    Ok(FILTERS
        .iter()
        .zip(pads)
        .map(|(&filter, pad)| {
            let mut sf = s.clone();
            sf.alignment.filter = filter;
            Flown {
                filter,
                summary: summarize(&sf, filter_name(filter), &pad),
                rows: pad.rows,
            }
        })
        .collect())
}

/// The comparison flown while the run itself goes on: it needs only the scenario (its
/// faults left out), so the report does not wait for it after the run. It is one thread
/// (one simulated pad, three filters) at nice [`AHEAD_NICE`]: the chain's processes go
/// first (a fast-mode run keeps both cores busy: 0.82 s of CPU in 0.45 s on the default
/// mission, `perf record`, 2 cores).
pub struct Ahead {
    sc: Scenario,
    handle: Option<std::thread::JoinHandle<Result<Vec<Flown>>>>,
}

/// The nice value of the comparison's thread when flown ahead (below normal, so a chain at
/// normal priority is not slowed by it).
const AHEAD_NICE: i32 = 10;

impl Ahead {
    /// Start flying the comparison for `sc` in the background.
    pub fn start(sc: &Scenario) -> Ahead {
        let owned = sc.clone();
        let handle = std::thread::Builder::new()
            .name("filters-ahead".into())
            .spawn(move || {
                // Linux: the nice value is the calling thread's; refused, the comparison
                // runs at normal priority
                // SAFETY: setpriority reads no memory of ours
                let _ = unsafe { libc::setpriority(libc::PRIO_PROCESS, 0, AHEAD_NICE) };
                fly_all(&owned)
            })
            .ok();
        Ahead {
            sc: sc.clone(),
            handle,
        }
    }

    /// The comparison for `sc`: the one flown ahead if it was for the same scenario, else
    /// flown now.
    fn take(self, sc: &Scenario) -> Result<Vec<Flown>> {
        match self.handle {
            Some(h) if comparable(&self.sc, sc) => h
                .join()
                .unwrap_or_else(|_| Err(anyhow::anyhow!("a filter's pad phase panicked"))),
            _ => fly_all(sc),
        }
    }
}

/// Two scenarios fly the same comparison: equal once their faults are left out (what
/// [`fly_all`] does).
fn comparable(a: &Scenario, b: &Scenario) -> bool {
    let strip = |s: &Scenario| {
        let mut s = s.clone();
        s.faults.clear();
        s
    };
    strip(a) == strip(b)
}

/// Figs. 9–10 with the three filters, and their figures in a table (`ahead`: the comparison
/// started while the run went on, [`Ahead`]).
pub(super) fn compare(p: &mut Page, sc: &Scenario, ahead: Option<Ahead>) -> Result<()> {
    let flown = match ahead {
        Some(a) => a.take(sc),
        None => fly_all(sc),
    };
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
