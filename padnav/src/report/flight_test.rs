//! The flight-test figures (the paper's Figs. 13–20): what judges a run without truth —
//! the alignment's own states on the pad (V̂z, the vertical accelerometer bias estimate,
//! the filtered residuals e_f with the paper's 4″ band, the gyro bias estimates) and, in
//! flight, INS − GPS altitude, speed, vertical and horizontal flight-path angle with the
//! GPS's own 1σ. Where the truth exists, INS − truth at the same instants is drawn beside
//! INS − GPS, and a table sets the residual at liftoff against the true alignment error;
//! without truth nothing truth-based is drawn.

use super::data::Extract;
use super::plot::{Chart, Panel, Series};
use super::{Page, Td};
use crate::chain::flight_test::{Quantity, MAX_ANGLE_SIGMA_DEG, QUANTITIES, RESIDUAL_MEAN_S};
use crate::chain::outcome::Line;
use anyhow::Result;
use padnav_config::Scenario;

/// Element ids of the flight-test figures and tables (stable: tests and users key on them).
pub const FLIGHT_TEST_IDS: &[&str] = &[
    "fig-ft-vz",
    "fig-ft-accel-bias",
    "fig-ft-residuals",
    "fig-ft-gyro-bias",
    "fig-ft-altitude",
    "fig-ft-speed",
    "fig-ft-vertical-angle",
    "fig-ft-horizontal-angle",
    "tbl-ft-residual",
    "tbl-ft-metrics",
];
/// Shown only where the truth exists (a one-line note otherwise).
pub const FLIGHT_TEST_TRUTH_IDS: &[&str] = &["tbl-ft-residual-truth"];

/// The paper's band of the filtered residuals on the flight test (Fig. 15): ±4″.
pub const RESIDUAL_BAND_ARCSEC: f64 = 4.0;

const PAD_T: &str = "time since power-on (s)";
const FLIGHT_T: &str = "time since liftoff (s)";
const AXES_S: [&str; 3] = ["x_S", "y_S", "z_S"];
const AXES_NED: [&str; 3] = ["N", "E", "D"];

fn raw_and_mean(label: &str, l: &Line, i: usize, dt_s: f64) -> Vec<Series> {
    let mean = l.mean_points();
    match l.mean_window() {
        Some(w) if mean.len() >= 2 => vec![
            Series::faint(l.points(), i),
            Series::smooth(
                format!("{label}, {} s mean", super::fmt::trim_num(w as f64 * dt_s)),
                mean,
                i,
            ),
        ],
        _ => vec![Series::line(label, l.points(), i)],
    }
}

fn chart(x_desc: &str, panels: Vec<Panel>) -> Chart {
    Chart {
        x_desc: x_desc.into(),
        log_x: false,
        log_y: false,
        panels,
    }
}

/// One of Figs. 17–20: INS − GPS, the GPS's ±1σ band, INS − truth where it exists.
fn difference_chart(q: &Quantity, y_desc: &str) -> Result<Option<Chart>, String> {
    if q.ins_minus_gps.n < 2 {
        return Err("fewer than two GPS fixes compared with the navigation in flight".into());
    }
    let sigma = q.gps_sigma.points();
    let mut series = vec![Series::line("INS − GPS", q.ins_minus_gps.points(), 0)];
    if q.ins_minus_truth.n >= 2 {
        series.push(Series::line("INS − truth", q.ins_minus_truth.points(), 1));
    }
    series.push(Series::reference_line("GPS ±1σ (its own)", sigma.clone()));
    series.push(Series::reference_line(
        "",
        sigma.into_iter().map(|(x, s)| (x, -s)).collect(),
    ));
    Ok(Some(chart(
        FLIGHT_T,
        vec![Panel {
            y_desc: y_desc.into(),
            series,
        }],
    )))
}

/// The flight-test section of the page.
pub(super) fn figures(p: &mut Page, sc: &Scenario, x: &Extract) -> Result<()> {
    let f = &x.outcome.flight_test;
    let dt = x.outcome.dt_s;
    let none = || -> Result<Option<Chart>, String> {
        Err("no fine-alignment states in the recording".into())
    };
    let have = f.vz_mmps.n >= 2;
    let (t0, t1) = f.vz_mmps.x_range().unwrap_or((0.0, 0.0));
    let pad_note = format!(
        "From the alignment's own states (<code>{}</code>), with or without truth; fine \
         alignment from {} s, liftoff at {} s.",
        padnav_messages::Topic::AlignState.name(),
        sc.run.coarse_duration_s,
        sc.run.pad_duration_s
    );
    p.figure(
        "fig-ft-vz",
        "Fig. 13, V̂z on the pad",
        if have {
            let mut s = raw_and_mean("V̂z", &f.vz_mmps, 0, dt);
            s.push(Series::reference("±1 mm/s", t0, t1, 1.0));
            s.push(Series::reference("", t0, t1, -1.0));
            Ok(Some(chart(
                PAD_T,
                vec![Panel {
                    y_desc: "V̂z (mm/s, down positive)".into(),
                    series: s,
                }],
            )))
        } else {
            none()
        },
        &format!(
            "<b>Fig. 13 (paper, flight test)</b> — the vertical channel's velocity estimate on \
             the pad: its reference is 0, so V̂z is the channel's own residual. {pad_note}"
        ),
    )?;
    p.figure(
        "fig-ft-accel-bias",
        "Fig. 14, vertical accelerometer bias estimate",
        if have {
            Ok(Some(chart(
                PAD_T,
                vec![Panel {
                    y_desc: "vertical accel bias estimate (µg)".into(),
                    series: vec![Series::line("estimate", f.vertical_bias_ug.points(), 0)],
                }],
            )))
        } else {
            none()
        },
        &format!(
            "<b>Fig. 14 (paper, flight test)</b> — the vertical accelerometer bias estimate \
             (µg, 1 µg = 9.80665e-6 m/s²); no true value is drawn: on a flight test there is \
             none. {pad_note}"
        ),
    )?;
    let band = RESIDUAL_BAND_ARCSEC;
    p.figure(
        "fig-ft-residuals",
        "Fig. 15, filtered residuals",
        if have {
            Ok(Some(chart(
                PAD_T,
                (0..3)
                    .map(|i| {
                        let mut s = raw_and_mean(
                            &format!("e_f {}", AXES_NED[i]),
                            &f.residual_arcsec[i],
                            i,
                            dt,
                        );
                        s.push(Series::reference("±4″ (paper)", t0, t1, band));
                        s.push(Series::reference("", t0, t1, -band));
                        Panel {
                            y_desc: format!("e_f {} (arcsec)", AXES_NED[i]),
                            series: s,
                        }
                    })
                    .collect(),
            )))
        } else {
            none()
        },
        &format!(
            "<b>Fig. 15 (paper, flight test)</b> — the filtered residuals e_f (the LPF's output \
             the loop is driven by, the rotation from the estimate to the reference attitude, \
             about N, E, D), which the flight test takes as the alignment error, with the \
             paper's ±{band}″ band. Faint: every state (the reference's quantization, one \
             pulse over its 1 s window, makes a band of tens of arcsec before the LPF); bold: \
             the 1 s mean. The residual cannot see the tilt the unobservable horizontal \
             accelerometer biases leave. {pad_note}"
        ),
    )?;
    p.figure(
        "fig-ft-gyro-bias",
        "Fig. 16, gyro bias estimates",
        if have {
            Ok(Some(chart(
                PAD_T,
                (0..3)
                    .map(|i| Panel {
                        y_desc: format!("gyro bias {} (deg/h)", AXES_S[i]),
                        series: vec![Series::line(AXES_S[i], f.bias_gyro_s_degph[i].points(), i)],
                    })
                    .collect(),
            )))
        } else {
            none()
        },
        &format!(
            "<b>Fig. 16 (paper, flight test)</b> — the gyro bias estimates per sensor axis \
             (deg/h), without a true value. {pad_note}"
        ),
    )?;
    let gps_note = format!(
        "At every GPS fix in flight (<code>{}</code>, {} Hz), the navigation state of \
         the fix's sample carried to its fix time; dashed: the GPS's own ±1σ of the quantity \
         from its position and velocity 1σ. Where the truth exists, INS − truth at the same \
         instants beside it (their difference is the GPS's error).",
        padnav_messages::Topic::GpsFix.name(),
        super::fmt::trim_num(sc.gps.rate_hz)
    );
    for (i, (id, fig, y)) in [
        (
            "fig-ft-altitude",
            "Fig. 17, altitude",
            "INS − GPS altitude (m)",
        ),
        (
            "fig-ft-speed",
            "Fig. 18, relative velocity",
            "INS − GPS speed (m/s)",
        ),
        (
            "fig-ft-vertical-angle",
            "Fig. 19, vertical flight-path angle",
            "INS − GPS γ (deg)",
        ),
        (
            "fig-ft-horizontal-angle",
            "Fig. 20, horizontal flight-path angle",
            "INS − GPS ψ (deg)",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let what = match i {
            0 => "height above the WGS-84 ellipsoid".to_string(),
            1 => "speed relative to the Earth".to_string(),
            2 => format!(
                "vertical flight-path angle γ = atan2(−v_D, v_H), where the GPS's 1σ of it is \
                 at most {MAX_ANGLE_SIGMA_DEG}°"
            ),
            _ => format!(
                "horizontal flight-path angle (heading of the velocity) ψ = atan2(v_E, v_N), \
                 where the GPS's 1σ of it is at most {MAX_ANGLE_SIGMA_DEG}° (not in the vertical \
                 rise)"
            ),
        };
        p.figure(
            id,
            fig,
            difference_chart(&f.quantities[i], y),
            &format!(
                "<b>{} (paper, flight test)</b> — INS − GPS {what}. {gps_note}",
                fig.split(',').next().unwrap_or(fig)
            ),
        )?;
    }
    // the residual at liftoff: the alignment's own view
    let h = x.outcome.handoff.as_ref();
    let at = f.residual_at_liftoff_arcsec(h);
    let mean = f.residual_mean_before_liftoff_arcsec();
    let rows: Vec<Vec<Td>> = match (at, mean) {
        (Some(a), Some(m)) => (0..3)
            .map(|i| {
                vec![
                    Td::text(AXES_NED[i]),
                    Td::num(Some(a[i]), "arcsec"),
                    Td::num(Some(m[i]), "arcsec"),
                    Td::text(if m[i].abs() <= band { "yes" } else { "no" }),
                ]
            })
            .collect(),
        _ => Vec::new(),
    };
    p.table(
        "tbl-ft-residual",
        "Filtered residuals e_f at liftoff (the flight software's own view of its error)",
        &[
            "axis",
            "e_f at liftoff",
            &format!("mean over the last {RESIDUAL_MEAN_S} s"),
            "mean within ±4″",
        ],
        &rows,
        "Filtered residuals at liftoff: no fine-alignment state in the recording.",
    );
    let truth = h
        .zip(x.outcome.truth_at_handoff.as_ref())
        .map(|(h, t)| crate::chain::flight_test::true_alignment_error_arcsec(h, t));
    match (truth, at, mean) {
        (Some(t), Some(a), Some(m)) => {
            let rows: Vec<Vec<Td>> = (0..3)
                .map(|i| {
                    vec![
                        Td::text(AXES_NED[i]),
                        Td::num(Some(m[i]), "arcsec"),
                        Td::num(Some(a[i]), "arcsec"),
                        Td::num(Some(t[i]), "arcsec"),
                        Td::num(Some(t[i] - m[i]), "arcsec"),
                    ]
                })
                .collect();
            p.table(
                "tbl-ft-residual-truth",
                "The residual-based view against the true alignment error at liftoff (both \
                 the rotation from the estimate to the reference / the truth, N, E, D); in \
                 tilt they differ by what the unobservable horizontal accelerometer biases \
                 leave (b_a/g), which no residual shows",
                &[
                    "axis",
                    "e_f 10 s mean",
                    "e_f at liftoff",
                    "true error",
                    "true − mean",
                ],
                &rows,
                "",
            );
        }
        _ => p.table(
            "tbl-ft-residual-truth",
            "",
            &[],
            &[],
            "Residual against the true alignment error: no truth at the handoff (a flight \
             test: the residuals are the whole view).",
        ),
    }
    // the INS − truth columns only where the truth exists
    let with_truth = f
        .quantities
        .iter()
        .any(|q| q.ins_minus_truth_stat().is_some());
    let rows: Vec<Vec<Td>> = f
        .quantities
        .iter()
        .zip(QUANTITIES)
        .filter_map(|(q, (name, unit, _))| {
            let u: &'static str = unit;
            let d = q.ins_minus_gps_stat()?;
            let t = q.ins_minus_truth_stat();
            let mut row = vec![
                Td::text(&name.replace('_', " ")),
                Td::int(d.n),
                Td::num(Some(d.rms), u),
                Td::num(Some(d.max_abs), u),
                Td::num(q.gps_sigma_rms(), u),
            ];
            if with_truth {
                row.push(Td::num(t.map(|t| t.rms), u));
                row.push(Td::num(t.map(|t| t.max_abs), u));
            }
            Some(row)
        })
        .collect();
    let mut head = vec![
        "quantity",
        "fixes",
        "INS − GPS RMS",
        "INS − GPS max",
        "GPS 1σ (RMS)",
    ];
    if with_truth {
        head.extend(["INS − truth RMS", "INS − truth max"]);
    }
    let tl = &f.tally;
    p.table(
        "tbl-ft-metrics",
        &format!(
            "INS − GPS over the flight ({} fixes in all: {} compared in flight; not used: {} \
             without a fix, {} inconsistent, {} stale, {} non-finite; {} unmatched)",
            tl.fixes,
            tl.compared,
            tl.no_fix,
            tl.inconsistent,
            tl.stale,
            tl.non_finite,
            tl.unmatched
        ),
        &head,
        &rows,
        "INS − GPS: no GPS fix compared with the navigation in flight.",
    );
    Ok(())
}
