//! The report's charts: one function per group of figures.

use super::data::{cf_frequencies_hz, cf_response, db, Extract};
use super::plot::{Chart, Panel, Series};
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
                        Series {
                            label: "still pad: sensed rate × t / quantum".into(),
                            points: vec![(t0, 0.0), (t1, rate[i] * (t1 - t0) / q)],
                            color: super::plot::REFERENCE,
                            dashed: true,
                        },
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

/// Figs. 7–12: the fine alignment's estimates against the truth.
pub(super) fn alignment(p: &mut Page, sc: &Scenario, x: &Extract) -> Result<()> {
    let d = &x.outcome.pad;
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
        if have {
            Ok(Some(one_panel(
                PAD_T,
                "V̂z (mm/s, down positive)",
                vec![
                    Series::line("V̂z estimate", dec(&d.vz_mmps), 0),
                    Series::reference("±1 mm/s (paper: error after settling)", t0, t1, 1.0),
                    Series::reference("", t0, t1, -1.0),
                ],
            )))
        } else {
            none()
        },
        &format!(
            "<b>Fig. 7 (paper)</b> — vertical velocity estimate of the alignment's vertical \
             channel (reference 0 on the pad). {fine_note}"
        ),
    )?;
    p.figure(
        "fig-accel-bias",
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
             {:.2} µg. {fine_note}",
            tr.vertical_accel_bias_ug
        ),
    )?;
    for (id, fig, axis, i, offset) in [
        (
            "fig-pitch-error",
            9,
            "pitch",
            1,
            tr.unobservable_pitch_arcsec,
        ),
        ("fig-roll-error", 10, "roll", 0, tr.unobservable_roll_arcsec),
    ] {
        p.figure(
            id,
            if have {
                Ok(Some(one_panel(
                    PAD_T,
                    &format!("{axis} error (arcsec)"),
                    vec![
                        Series::line("estimated − true", dec(&d.err_arcsec[i]), 0),
                        Series::reference(
                            "expected offset (unobservable accel bias)",
                            t0,
                            t1,
                            offset,
                        ),
                    ],
                )))
            } else {
                none()
            },
            &format!(
                "<b>Fig. {fig} (paper)</b> — {axis} alignment error, estimated − true Euler angle \
                 of B in N (arcsec). The dashed line is the steady offset the unobservable \
                 horizontal accelerometer biases leave, {offset:.2}″ (ALGORITHMS.md). {fine_note}"
            ),
        )?;
    }
    for i in 0..3 {
        let truth = tr.gyro_bias_s_degph[i];
        p.figure(
            &format!("fig-gyro-bias-{}", ["x", "y", "z"][i]),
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
    p.figure(
        "fig-flight-profile",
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
    let panel = |y_desc: &str, lines: &[Line; 3]| Panel {
        y_desc: y_desc.into(),
        series: (0..3)
            .map(|i| Series::line(AXES_NED[i], dec(&lines[i]), i))
            .collect(),
    };
    let last = d
        .last_error
        .map(|l| {
            format!(
                " At the last state (T+{:.2} s): position {:.2} m, velocity {:.4} m/s, attitude {:.2}″.",
                l.t_since_liftoff_s, l.pos_m, l.vel_mps, l.att_total_arcsec
            )
        })
        .unwrap_or_default();
    p.figure(
        "fig-nav-error",
        if d.compared >= 2 {
            Ok(Some(Chart {
                x_desc: FLIGHT_T.into(),
                log_x: false,
                log_y: false,
                panels: vec![
                    panel("position error (m)", &d.pos_err_m),
                    panel("velocity error (m/s)", &d.vel_err_mps),
                    panel("attitude error (arcsec)", &d.att_err_arcsec),
                ],
            }))
        } else {
            Err("no navigation states with truth in the recording".into())
        },
        &format!(
            "Navigation − truth in flight, resolved in the local NED of the true position: \
             position (m), velocity (m/s), attitude error vector (arcsec, estimated − true).{last}"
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

/// Histogram figure for one summary key (`latency`, `jitter`).
fn histogram(
    p: &mut Page,
    summary: &Value,
    (key, id, x_desc): (&str, &str, &str),
    caption: &str,
) -> Result<()> {
    const FLOOR: f64 = 0.5; // below one count: where empty buckets are drawn on the log axis
    let hops: Vec<(&String, &Vec<Value>)> = summary
        .get(key)
        .and_then(Value::as_object)
        .map(|m| {
            m.iter()
                .filter_map(|(k, v)| Some((k, v.get("histogram")?.as_array()?)))
                .filter(|(_, h)| !h.is_empty())
                .collect()
        })
        .unwrap_or_default();
    let log_x = hops.iter().all(|(_, h)| {
        h.iter()
            .filter_map(|r| r.get(0).and_then(Value::as_f64))
            .all(|e| e > 0.0)
    });
    let chart = if hops.is_empty() {
        Err(format!("the summary has no {key} histograms"))
    } else {
        Ok(Some(Chart {
            x_desc: format!("{x_desc} (µs)"),
            log_x,
            log_y: true,
            panels: vec![Panel {
                y_desc: "count".into(),
                series: hops
                    .iter()
                    .enumerate()
                    .map(|(i, (k, h))| Series::line(k.as_str(), steps(h, log_x, FLOOR), i))
                    .collect(),
            }],
        }))
    };
    p.figure(id, chart, caption)?;
    p.raw(&super::tables::hop_stats(summary.get(key), key));
    Ok(())
}

/// Latency and jitter histograms from the summary.
pub(super) fn histograms(p: &mut Page, summary: &Value) -> Result<()> {
    let misses = at(summary, &["deadline_misses"])
        .filter(|v| !v.is_null())
        .and_then(super::scalar_text)
        .unwrap_or_else(|| "not reported".into());
    let fast = at(summary, &["run", "mode"]).and_then(Value::as_str) == Some("fast");
    let fast_note = if fast {
        " In fast mode these are queueing times under back-pressure, not real-time latencies."
    } else {
        ""
    };
    histogram(
        p,
        summary,
        ("latency", "fig-latency", "latency"),
        &format!(
            "Latency histograms per hop (µs, publish → receive on the monotonic clock), counts on \
             a log axis (empty buckets drawn at the bottom). Deadline misses: {}.{fast_note}",
            esc(&misses)
        ),
    )?;
    histogram(
        p,
        summary,
        ("jitter", "fig-jitter", "period error"),
        &format!(
            "Jitter histograms (µs, measured − nominal period; negative = early), counts on a \
             log axis.{fast_note}"
        ),
    )
}
