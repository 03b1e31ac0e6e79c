//! The report's charts: one function per group of figures.

use super::data::{cf_frequencies_hz, cf_response, db, Extract};
use super::plot::{Chart, Dash, Panel, Series};
use super::{at, esc, Page};
use crate::chain::outcome::Line;
use anyhow::Result;
use padnav_config::{Scenario, SwayKind};
use padnav_frames::units::ARCSEC;
use serde_json::Value;

const AXES_S: [&str; 3] = ["x_S", "y_S", "z_S"];
const AXES_NED: [&str; 3] = ["N", "E", "D"];
const PAD_T: &str = "time since power-on (s)";
const FLIGHT_T: &str = "time since liftoff (s)";

fn dec(l: &Line) -> Vec<(f64, f64)> {
    l.points()
}

/// A series where quantization ripple hides the trend: the raw samples (min/max per
/// bucket) faint, their window means over them in palette colour `i`; the raw line alone
/// when the line keeps no mean.
fn raw_and_mean(label: &str, l: &Line, i: usize, dt_s: f64) -> Vec<Series> {
    let mean = l.mean_points();
    match l.mean_window() {
        Some(w) if mean.len() >= 2 => vec![
            Series::faint(dec(l), i),
            Series::smooth(
                format!("{label}, {} s mean", super::fmt::trim_num(w as f64 * dt_s)),
                mean,
                i,
            ),
        ],
        _ => vec![Series::line(label, dec(l), i)],
    }
}

/// The caption's note on the smoothed traces.
fn mean_note(l: &Line, dt_s: f64) -> String {
    match l.mean_window() {
        Some(w) if l.mean_points().len() >= 2 => format!(
            " Faint: every sample (min and max per plotted bucket), where the sensor's \
             quantization makes a band; bold: the {} s mean.",
            super::fmt::trim_num(w as f64 * dt_s)
        ),
        _ => String::new(),
    }
}

fn one_panel(x_desc: &str, y_desc: &str, series: Vec<Series>) -> Chart {
    Chart {
        x_desc: x_desc.into(),
        log_x: false,
        log_y: false,
        panels: vec![Panel {
            y_desc: y_desc.into(),
            series,
        }],
    }
}

/// Figs. 5–6: cumulative pulse counts per S axis on the pad, with the still pad's line.
pub(super) fn imu(p: &mut Page, sc: &Scenario, x: &Extract) -> Result<()> {
    let d = &x.outcome.imu;
    let (t0, t1) = (d.t_first_s, d.t_last_s);
    let chart = |counts: &[Line; 3], what: &str, rate: [f64; 3], q: f64| {
        if d.samples < 2 || q <= 0.0 {
            return Err("no IMU samples on the pad in the recording".to_string());
        }
        Ok(Some(Chart {
            x_desc: PAD_T.into(),
            log_x: false,
            log_y: false,
            panels: (0..3)
                .map(|i| Panel {
                    y_desc: format!("{what} {} (pulses)", AXES_S[i]),
                    series: vec![
                        Series::line(AXES_S[i], dec(&counts[i]), i),
                        Series::reference_line(
                            "still pad: sensed rate × t / quantum",
                            vec![(t0, 0.0), (t1, rate[i] * (t1 - t0) / q)],
                        ),
                    ],
                })
                .collect(),
        }))
    };
    let tr = &x.truths;
    let sway = match sc.pad.sway.kind {
        SwayKind::None => "no sway".to_string(),
        k => format!(
            "{} sway of {} m at {} Hz",
            format!("{k:?}").to_lowercase(),
            sc.pad.sway.amplitude_m,
            sc.pad.sway.frequency_hz
        ),
    };
    p.figure(
        "fig-imu-gyro",
        "Fig. 5, gyro measurements",
        chart(
            &d.gyro_counts,
            "gyro",
            tr.still_pad_rate_s_radps,
            d.gyro_quantum_rad,
        ),
        &format!(
            "<b>Fig. 5 (paper)</b> — gyro measurements on the pad: the AF converter's cumulative \
             pulse counts since the first sample on each sensor axis, one pulse = {:.3}″. Dashed: \
             earth rate plus the configured gyro bias on a still pad (B = N), which the counts \
             follow to within one pulse without rocking ({sway}).",
            d.gyro_quantum_rad / ARCSEC
        ),
    )?;
    p.figure(
        "fig-imu-accel",
        "Fig. 6, accelerometer measurements",
        chart(
            &d.accel_counts,
            "accel",
            tr.still_pad_force_s_mps2,
            d.accel_quantum_mps,
        ),
        &format!(
            "<b>Fig. 6 (paper)</b> — accelerometer measurements on the pad: cumulative pulse \
             counts since the first sample on each sensor axis, one pulse = {} mm/s. Dashed: the \
             specific force of a still pad (+g on the up axis) plus the configured bias; a sway \
             adds its velocity change (up to 2·amplitude·2πf) on the horizontal axes ({sway}).",
            d.accel_quantum_mps * 1e3
        ),
    )
}

/// Figs. 7–12: the fine alignment's estimates against the truth (and the yaw, which the
/// paper does not plot).
pub(super) fn alignment(p: &mut Page, sc: &Scenario, x: &Extract) -> Result<()> {
    let d = &x.outcome.pad;
    let dt = x.outcome.dt_s;
    let tr = &x.truths;
    let (t0, t1) = d.vz_mmps.x_range().unwrap_or((0.0, 0.0));
    let none = || -> Result<Option<Chart>, String> {
        Err("no fine-alignment states with truth in the recording".into())
    };
    let have = d.vz_mmps.n >= 2;
    let fine_note = format!(
        "Fine alignment starts at {} s (<code>run.coarse_duration_s</code>); liftoff at {} s.",
        sc.run.coarse_duration_s, sc.run.pad_duration_s
    );

    p.figure(
        "fig-vz",
        "Fig. 7, vertical velocity estimate",
        if have {
            let mut series = raw_and_mean("V̂z", &d.vz_mmps, 0, dt);
            series.push(Series::reference(
                "±1 mm/s (paper: error after settling)",
                t0,
                t1,
                1.0,
            ));
            series.push(Series::reference("", t0, t1, -1.0));
            Ok(Some(one_panel(PAD_T, "V̂z (mm/s, down positive)", series)))
        } else {
            none()
        },
        &format!(
            "<b>Fig. 7 (paper)</b> — vertical velocity estimate of the alignment's vertical \
             channel (reference 0 on the pad).{} {fine_note}",
            mean_note(&d.vz_mmps, dt)
        ),
    )?;
    p.figure(
        "fig-accel-bias",
        "Fig. 8, vertical accelerometer bias estimate",
        if have {
            Ok(Some(one_panel(
                PAD_T,
                "vertical accel bias (µg)",
                vec![
                    Series::line("estimate", dec(&d.vertical_bias_ug), 0),
                    Series::reference("true (scenario)", t0, t1, tr.vertical_accel_bias_ug),
                ],
            )))
        } else {
            none()
        },
        &format!(
            "<b>Fig. 8 (paper)</b> — vertical accelerometer bias estimate (µg, 1 µg = 9.80665e-6 \
             m/s²) against the true down-axis component of <code>imu.accel_bias_ug</code> in B, \
             {} µg. {fine_note}",
            super::fmt::unit(tr.vertical_accel_bias_ug, "µg")
        ),
    )?;
    let unobservable = "the steady offset the unobservable horizontal accelerometer biases \
                        leave (ALGORITHMS.md)";
    for (id, fig, axis, i, offset, why) in [
        (
            "fig-pitch-error",
            "Fig. 9 (paper)",
            "pitch",
            1,
            Some(tr.unobservable_pitch_arcsec),
            unobservable,
        ),
        (
            "fig-roll-error",
            "Fig. 10 (paper)",
            "roll",
            0,
            Some(tr.unobservable_roll_arcsec),
            unobservable,
        ),
        (
            "fig-yaw-error",
            "Yaw",
            "yaw",
            2,
            tr.optical_error_arcsec,
            "this run's theodolite azimuth error (the simulator's draw, σ = \
             <code>optical.azimuth_sigma_arcsec</code>), which the yaw follows",
        ),
    ] {
        let err = &d.err_arcsec[i];
        let offset_note = match offset {
            Some(o) => format!(
                " The dashed line is {why}, {}″.",
                super::fmt::unit(o, "arcsec")
            ),
            None => String::new(),
        };
        p.figure(
            id,
            &format!("{fig}, {axis} alignment error"),
            if have {
                let mut series = raw_and_mean("estimated − true", err, 0, dt);
                if let Some(o) = offset {
                    let label = if axis == "yaw" {
                        "expected offset (theodolite azimuth error)"
                    } else {
                        "expected offset (unobservable accel bias)"
                    };
                    series.push(Series::reference(label, t0, t1, o));
                }
                Ok(Some(one_panel(
                    PAD_T,
                    &format!("{axis} error (arcsec)"),
                    series,
                )))
            } else {
                none()
            },
            &format!(
                "<b>{fig}</b> — {axis} alignment error, estimated − true Euler angle of B in N \
                 (arcsec).{offset_note}{} {fine_note}",
                mean_note(err, dt)
            ),
        )?;
    }
    for i in 0..3 {
        let truth = tr.gyro_bias_s_degph[i];
        p.figure(
            &format!("fig-gyro-bias-{}", ["x", "y", "z"][i]),
            &format!("Figs. 11–12, gyro bias estimate {}", AXES_S[i]),
            if have {
                Ok(Some(one_panel(
                    PAD_T,
                    &format!("gyro bias {} (deg/h)", AXES_S[i]),
                    vec![
                        Series::line("estimate", dec(&d.bias_gyro_s_degph[i]), i),
                        Series::reference("true (scenario)", t0, t1, truth),
                    ],
                )))
            } else {
                none()
            },
            &format!(
                "<b>Figs. 11–12 (paper)</b> — gyro bias estimate on sensor axis {} (deg/h) against \
                 the configured bias {truth} deg/h (<code>imu.gyro_bias_degph</code>; a fault \
                 injected during the run is not in this line). {fine_note}",
                AXES_S[i]
            ),
        )?;
    }
    Ok(())
}

/// Fig. 3: the PI loop (with its error LPF) as a complementary filter.
pub(super) fn complementary_filter(p: &mut Page, sc: &Scenario) -> Result<()> {
    let a = &sc.alignment;
    let (k1, k2, tau) = (a.k1, a.k2, a.lpf_tau_s);
    let f = cf_frequencies_hz(k2);
    type Curve = Vec<(f64, f64)>;
    let (lp, hp): (Curve, Curve) = f
        .iter()
        .map(|&f| {
            let (l, h) = cf_response(k1, k2, tau, f);
            ((f, db(l)), (f, db(h)))
        })
        .unzip();
    let chart = Chart {
        x_desc: "frequency (Hz)".into(),
        log_x: true,
        log_y: false,
        panels: vec![Panel {
            y_desc: "magnitude (dB)".into(),
            series: vec![
                Series::line("low-pass on the reference attitude", lp, 0),
                Series::line("high-pass on the integrated gyro", hp, 1),
            ],
        }],
    };
    let loop_note = match padnav_align::gains::analyze(k1, k2, tau) {
        Ok(r) => format!(
            "ζ = {:.3}, ω_n = {:.5} rad/s (period {:.1} s, 2 % settling {:.0} s), LPF τ limit \
             K1/K2 = {:.1} s: {}",
            r.zeta,
            r.wn_radps,
            r.period_s,
            r.settling_2pct_s,
            r.tau_limit_s,
            if r.stable { "stable" } else { "UNSTABLE" }
        ),
        Err(e) => format!("gain analysis: {}", esc(&e.to_string())),
    };
    let sway = &sc.pad.sway;
    let sway_note = if sway.kind == SwayKind::None {
        String::new()
    } else {
        let (l, _) = cf_response(k1, k2, tau, sway.frequency_hz);
        format!(
            " At the {} Hz pad sway the reference passes at {:.1} dB.",
            sway.frequency_hz,
            db(l)
        )
    };
    p.figure(
        "fig-cf-response",
        "Fig. 3, complementary filter",
        Ok(Some(chart)),
        &format!(
            "<b>Fig. 3 (paper)</b> — frequency responses of the fine-alignment loop as a \
             complementary filter, K1 = {k1} 1/s, K2 = {k2} 1/s², LPF τ = {tau} s: \
             L = (K1 s + K2)/(τs³ + s² + K1 s + K2) on the reference, H = (τs + 1)s²/(…) on \
             the gyro; L + H = 1. {loop_note}.{sway_note}"
        ),
    )
}

/// The flight profile and navigation − truth.
pub(super) fn flight(p: &mut Page, x: &Extract) -> Result<()> {
    let d = &x.outcome.flight;
    let dt = x.outcome.dt_s;
    p.figure(
        "fig-flight-profile",
        "Flight profile",
        if d.altitude_km.n >= 2 {
            Ok(Some(Chart {
                x_desc: FLIGHT_T.into(),
                log_x: false,
                log_y: false,
                panels: vec![
                    Panel {
                        y_desc: "altitude (km)".into(),
                        series: vec![Series::line("altitude", dec(&d.altitude_km), 0)],
                    },
                    Panel {
                        y_desc: "speed (m/s)".into(),
                        series: vec![Series::line("Earth-relative speed", dec(&d.speed_mps), 1)],
                    },
                    Panel {
                        y_desc: "|specific force| (m/s²)".into(),
                        series: vec![Series::line(
                            "sensed acceleration",
                            dec(&d.specific_force_mps2),
                            2,
                        )],
                    },
                ],
            }))
        } else {
            Err("no flight truth in the recording".into())
        },
        "Flight profile (truth): geodetic height above the WGS-84 ellipsoid (km), speed \
         relative to the Earth (m/s), and the magnitude of the specific force the \
         accelerometers sense (m/s²).",
    )?;
    let panel = |y_desc: &str, lines: &[Line; 3], smooth: bool| Panel {
        y_desc: y_desc.into(),
        series: (0..3)
            .flat_map(|i| {
                if smooth {
                    raw_and_mean(AXES_NED[i], &lines[i], i, dt)
                } else {
                    vec![Series::line(AXES_NED[i], dec(&lines[i]), i)]
                }
            })
            .collect(),
    };
    let f = super::fmt::unit;
    let last = d
        .last_error
        .map(|l| {
            format!(
                " At the last state (T+{} s): position {} m, velocity {} m/s, attitude {}″.",
                super::fmt::fixed(l.t_since_liftoff_s, 2),
                f(l.pos_m, "m"),
                f(l.vel_mps, "m/s"),
                f(l.att_total_arcsec, "arcsec")
            )
        })
        .unwrap_or_default();
    p.figure(
        "fig-nav-error",
        "Navigation − truth",
        if d.compared >= 2 {
            Ok(Some(Chart {
                x_desc: FLIGHT_T.into(),
                log_x: false,
                log_y: false,
                panels: vec![
                    panel("position error (m)", &d.pos_err_m, false),
                    panel("velocity error (m/s)", &d.vel_err_mps, true),
                    panel("attitude error (arcsec)", &d.att_err_arcsec, true),
                ],
            }))
        } else {
            Err("no navigation states with truth in the recording".into())
        },
        &format!(
            "Navigation − truth in flight, resolved in the local NED of the <i>true</i> \
             position: position (m), velocity (m/s), attitude error vector (arcsec, estimated − \
             true). The navigation and truth CSVs give each velocity in the NED of its own \
             position, so their difference is not this one (INTERFACES.md; <code>padnav fly \
             --nav-velocity-frame truth</code> writes the navigation's in the truth's NED).{}{last}",
            mean_note(&d.att_err_arcsec[0], dt)
        ),
    )
}

/// Step outline of a histogram `[[upper_edge, count], …]`: each bucket from the previous
/// edge to its own (the first one as wide as the second); counts of 0 sit at the log
/// axis' floor `floor`.
fn steps(hist: &[Value], log_x: bool, floor: f64) -> Vec<(f64, f64)> {
    let b: Vec<(f64, f64)> = hist
        .iter()
        .filter_map(|r| Some((r.get(0)?.as_f64()?, r.get(1)?.as_f64()?)))
        .collect();
    let mut out = Vec::with_capacity(2 * b.len());
    for (i, &(hi, c)) in b.iter().enumerate() {
        let lo = match i {
            0 if b.len() > 1 => hi - (b[1].0 - hi),
            0 => hi - 1.0,
            _ => b[i - 1].0,
        };
        let lo = if log_x && lo <= 0.0 { hi / 2.0 } else { lo };
        let y = c.max(floor);
        out.push((lo, y));
        out.push((hi, y));
    }
    out
}

/// The histograms of a summary key (`latency`, `jitter`) by name.
fn histograms_of<'a>(summary: &'a Value, key: &str) -> Vec<(&'a str, &'a Vec<Value>)> {
    summary
        .get(key)
        .and_then(Value::as_object)
        .map(|m| {
            m.iter()
                .filter_map(|(k, v)| Some((k.as_str(), v.get("histogram")?.as_array()?)))
                .filter(|(_, h)| !h.is_empty())
                .collect()
        })
        .unwrap_or_default()
}

/// How a latency histogram is drawn: its panel (0 = into the consumers: wake-up and
/// transport hops; 1 = end to end, to the consumer's publish; 2 = compute), colour (the
/// consumer's: alignment, navigation, telemetry; red for the sensor's own wake-up) and
/// line style (end to end dashed, so a hop and its end-to-end twin read as a pair).
fn hop_style(name: &str) -> Option<(usize, usize, Dash)> {
    Some(match name {
        "sensor wake-up lateness" => (0, 3, Dash::Solid),
        "sensor→alignment" => (0, 0, Dash::Solid),
        "sensor→navigation" => (0, 1, Dash::Solid),
        "sensor→telemetry" => (0, 2, Dash::Solid),
        "sensor→alignment publish" => (1, 0, Dash::Dashed),
        "sensor→navigation publish" => (1, 1, Dash::Dashed),
        "sensor→navigation→telemetry" => (1, 2, Dash::Dashed),
        "alignment compute" => (2, 0, Dash::Solid),
        "navigation compute" => (2, 1, Dash::Solid),
        _ => return None,
    })
}

/// A histogram to draw: its name, its `[[upper_edge, count], …]`, palette colour, dash.
type Hist<'a> = (&'a str, &'a Vec<Value>, usize, Dash);

/// Histograms on a log count axis (and a log x axis when every edge is positive).
fn histogram_chart(x_desc: &str, panels: Vec<(String, Vec<Hist>)>) -> Chart {
    const FLOOR: f64 = 0.5; // below one count: where empty buckets are drawn on the log axis
    let log_x = panels.iter().flat_map(|p| p.1.iter()).all(|(_, h, ..)| {
        h.iter()
            .filter_map(|r| r.get(0).and_then(Value::as_f64))
            .all(|e| e > 0.0)
    });
    Chart {
        x_desc: x_desc.into(),
        log_x,
        log_y: true,
        panels: panels
            .into_iter()
            .map(|(y_desc, hs)| Panel {
                y_desc,
                series: hs
                    .into_iter()
                    .map(|(k, h, c, dash)| Series::styled(k, steps(h, log_x, FLOOR), c, dash))
                    .collect(),
            })
            .collect(),
    }
}

/// Latency (hops; compute on its own axis) and jitter histograms from the summary.
pub(super) fn histograms(p: &mut Page, summary: &Value) -> Result<()> {
    let misses = at(summary, &["deadline_misses"])
        .filter(|v| !v.is_null())
        .and_then(super::scalar_text);
    let fast = at(summary, &["run", "mode"]).and_then(Value::as_str) == Some("fast");
    let fast_note = if fast {
        " In fast mode these are queueing times under back-pressure, not real-time latencies."
    } else {
        ""
    };
    let misses_note = match (&misses, fast) {
        (Some(m), _) => format!(" Deadline misses: {}.", esc(m)),
        (None, true) => String::new(),
        (None, false) => " Deadline misses: not reported.".into(),
    };
    let lat = histograms_of(summary, "latency");
    // hops the page does not know go with the hops, in the colours left over
    let mut panels: [Vec<Hist>; 3] = Default::default();
    let mut spare = 4..super::plot::PALETTE.len();
    for &(k, h) in &lat {
        match hop_style(k) {
            Some((panel, c, dash)) => panels[panel].push((k, h, c, dash)),
            None => {
                let c = spare.next().unwrap_or(super::plot::PALETTE.len());
                if c < super::plot::PALETTE.len() {
                    panels[0].push((k, h, c, Dash::Solid));
                } else {
                    panels[0].push((k, h, c % 4, Dash::Dotted));
                }
            }
        }
    }
    let [into, end_to_end, compute] = panels;
    let mut hop_panels = Vec::new();
    if !into.is_empty() {
        hop_panels.push(("count (hops)".to_string(), into));
    }
    if !end_to_end.is_empty() {
        hop_panels.push(("count (end to end)".to_string(), end_to_end));
    }
    let none = |what: &str| Err(format!("no data: the summary has no {what} histograms"));
    p.figure(
        "fig-latency",
        "Latency",
        if hop_panels.is_empty() {
            none("latency")
        } else {
            Ok(Some(histogram_chart("latency (µs)", hop_panels)))
        },
        &format!(
            "Latency histograms (µs, on the monotonic clock), counts on a log axis (empty \
             buckets drawn at the bottom). Top: the sensor's wake-up lateness (release deadline \
             → IMU publish, real time only) and the transport hops (IMU publish → each \
             consumer's receive). Bottom, dashed in the consumer's colour: end to end, IMU \
             publish → the consumer's own publish (<code>align/state</code>, \
             <code>nav/state</code>) and → telemetry's receive of <code>nav/state</code>.\
             {misses_note}{fast_note}"
        ),
    )?;
    p.figure(
        "fig-compute",
        "Compute time",
        if compute.is_empty() {
            none("compute")
        } else {
            Ok(Some(histogram_chart(
                "compute time per sample (µs)",
                vec![("count".to_string(), compute)],
            )))
        },
        &format!(
            "Compute time per 100 Hz step (µs, receive of the IMU sample → publish of the \
             state), on its own axis: below the hops, where their axis would squeeze it.\
             {fast_note}"
        ),
    )?;
    p.raw(&super::tables::hop_stats(summary.get("latency"), "latency"));
    let jit = histograms_of(summary, "jitter");
    if jit.is_empty() {
        let why = if fast {
            "real time only (a fast run paces nothing, so no period can err)".to_string()
        } else {
            "no data: the summary has no jitter histograms".to_string()
        };
        p.empty_figure("fig-jitter", "Jitter", &why);
        return Ok(());
    }
    let series = jit
        .into_iter()
        .enumerate()
        .map(|(i, (k, h))| (k, h, i, Dash::Solid))
        .collect();
    p.figure(
        "fig-jitter",
        "Jitter",
        Ok(Some(histogram_chart(
            "period error (µs)",
            vec![("count".to_string(), series)],
        ))),
        "Jitter histograms (µs, measured − nominal period of the sensor's publishes; \
         negative = early), counts on a log axis.",
    )?;
    p.raw(&super::tables::hop_stats(summary.get("jitter"), "jitter"));
    Ok(())
}
