//! A run's verdict — NOMINAL, DEGRADED or FAILED — from named checks on independent
//! evidence, not from the absence of complaints: what flightctl saw (how the sequence
//! ended, what became of each service), what the recording holds (the handoff, every
//! navigation state, the optical azimuth, the recording's own completeness) and what the
//! services and flightctl counted (faults injected, detections).
//!
//! Each check passes or fails with a detail in words; a failed check is either DEGRADED
//! (the products exist, something is missing or wrong in them: samples bridged, a recorder
//! lost, no optical azimuth) or FAILED (a product is missing or cannot be trusted: no
//! handoff, a navigation that stopped before the end, a fault that injected nothing, a
//! service that died for good). The verdict is the worst check. Exit codes of `padnav run`
//! follow: 0 NOMINAL, 4 DEGRADED, 5 FAILED.

use crate::chain::Outcome;
use crate::flightctl::{End, SequenceReport};
use padnav_config::Scenario;
use padnav_messages::status;
use serde::Serialize;

/// The verdict of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Verdict {
    #[serde(rename = "NOMINAL")]
    Nominal,
    #[serde(rename = "DEGRADED")]
    Degraded,
    #[serde(rename = "FAILED")]
    Failed,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Nominal => "NOMINAL",
            Verdict::Degraded => "DEGRADED",
            Verdict::Failed => "FAILED",
        }
    }

    /// The exit code of `padnav run` (INTERFACES.md): 0, 4, 5.
    pub fn exit_code(self) -> i32 {
        match self {
            Verdict::Nominal => 0,
            Verdict::Degraded => 4,
            Verdict::Failed => 5,
        }
    }
}

/// One named check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reason {
    pub check: &'static str,
    pub ok: bool,
    pub detail: String,
    /// What the run is when this check fails.
    #[serde(skip)]
    pub fails_as: Verdict,
}

/// What a fault of the plan did, as far as the verdict needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultInjection {
    pub index: usize,
    pub spec: String,
    pub injected: u64,
}

/// The evidence a verdict is drawn from.
pub struct Evidence<'a> {
    pub sc: &'a Scenario,
    pub report: &'a SequenceReport,
    /// The recording read back (`None`: there is none).
    pub outcome: Option<&'a Outcome>,
    pub faults: &'a [FaultInjection],
    /// Data-path detections counted over every service and flightctl (the process-level
    /// ones excluded: dead nodes, restarts, heartbeat losses and what a restart re-sends).
    pub detections_total: u64,
    /// The services' own accounts (written at their end, independent of the recorder).
    pub own: &'a OwnAccounts,
    /// Records the recorder dropped because the disk did not keep up (`telemetry.json`).
    pub records_dropped: u64,
}

/// What the alignment and the navigation wrote of their own products at their end
/// (`alignment.json`, `navigation.json`): the evidence when the recording lacks them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OwnAccounts {
    /// The alignment's handoff sample and status.
    pub handoff: Option<(u64, u32)>,
    /// The navigation's first and last integrated samples, its samples missing and status.
    pub nav: Option<(u64, u64, u64, u32)>,
}

fn check(check: &'static str, ok: bool, detail: String, fails_as: Verdict) -> Reason {
    Reason {
        check,
        ok,
        detail,
        fails_as,
    }
}

/// Every check of a run, in a fixed order.
pub fn checks(e: &Evidence) -> Vec<Reason> {
    let sc = e.sc;
    let o = e.outcome;
    let dt = sc.dt_s();
    let liftoff = sc.pad_samples();
    let end = liftoff + sc.flight_samples();
    let mut v = Vec::new();

    // the sequence: flightctl's own account of how the run ended
    v.push(match &e.report.end {
        End::Completed => check(
            "sequence",
            true,
            "every service stopped cleanly".into(),
            Verdict::Failed,
        ),
        End::Failed(why) => check("sequence", false, why.clone(), Verdict::Failed),
    });

    // every service alive to the end, or restarted
    let mut bad = Vec::new();
    let mut worst = Verdict::Nominal;
    let mut notes = Vec::new();
    for f in &e.report.fates {
        if f.restarts > 0 {
            notes.push(format!("{} restarted {}×", f.service, f.restarts));
        }
        if !f.down_at_end {
            if let (Some(how), true) = (&f.died, f.killed_by.is_empty()) {
                // a crash the plan did not ask for, recovered by a restart
                worst = worst.max(Verdict::Degraded);
                bad.push(format!("{} {how} (restarted)", f.service));
            }
            continue;
        }
        let how = f
            .died
            .clone()
            .or_else(|| {
                (!f.killed_by.is_empty()).then(|| format!("killed by fault {:?}", f.killed_by))
            })
            .unwrap_or_else(|| {
                format!(
                    "stopped unfinished when the run ended (last {} at sample {})",
                    f.last_state, f.last_sample
                )
            });
        let optional = padnav_runtime::plan::OPTIONAL
            .iter()
            .any(|s| s.name() == f.service);
        worst = worst.max(if optional {
            Verdict::Degraded
        } else {
            Verdict::Failed
        });
        bad.push(format!("{} {how}", f.service));
    }
    v.push(if bad.is_empty() {
        check(
            "services",
            true,
            if notes.is_empty() {
                "every service ran to the end".into()
            } else {
                format!("every service ran to the end ({})", notes.join(", "))
            },
            Verdict::Failed,
        )
    } else {
        check("services", false, bad.join("; "), worst)
    });

    // the alignment reached fine alignment and published a handoff
    let handoff = o.and_then(|o| o.handoff);
    v.push(match (o, handoff) {
        (None, _) => check(
            "alignment",
            false,
            "no recording: the alignment's products cannot be shown".into(),
            Verdict::Failed,
        ),
        (Some(_), None) if e.own.handoff.is_some() => {
            let (k, _) = e.own.handoff.unwrap_or_default();
            check(
                "alignment",
                true,
                format!("handoff at sample {k} (the alignment's own account: the recording lacks it)"),
                Verdict::Failed,
            )
        }
        (Some(o), None) => check(
            "alignment",
            false,
            match o.fine_from {
                None if o.align_states == 0 => "no alignment at liftoff: the alignment published no state".into(),
                None => format!(
                    "no alignment at liftoff: the alignment never reached fine alignment ({} states, the last at sample {})",
                    o.align_states,
                    o.align_last.map_or(0, |a| a.header.sample_seq)
                ),
                Some(k) => format!(
                    "no alignment at liftoff: fine alignment from sample {k}, but no handoff was recorded"
                ),
            },
            Verdict::Failed,
        ),
        (Some(o), Some(h)) => {
            let k = h.header.sample_seq;
            if o.fine_from.is_none() {
                check("alignment", false, format!("a handoff at sample {k} without fine alignment"), Verdict::Failed)
            } else if h.header.status & status::IMU_FAULT != 0 {
                check(
                    "alignment",
                    false,
                    format!("the handoff at sample {k} was made on a faulty IMU (IMU_FAULT)"),
                    Verdict::Degraded,
                )
            } else {
                check(
                    "alignment",
                    true,
                    format!("fine alignment from sample {}, handoff at sample {k}", o.fine_from.unwrap_or(0)),
                    Verdict::Failed,
                )
            }
        }
    });

    // the navigation received the handoff and integrated every sample to the end
    if sc.flight_samples() == 0 {
        v.push(check(
            "navigation",
            true,
            "pad only: no flight to navigate".into(),
            Verdict::Failed,
        ));
    } else {
        v.push(navigation(
            // a recording that dropped records lacks some states: the navigation's own
            // account speaks for them (the recording check names the loss)
            o.filter(|_| e.records_dropped == 0 || e.own.nav.is_none()),
            handoff
                .map(|h| h.header.sample_seq)
                .or(e.own.handoff.map(|h| h.0)),
            end,
            dt,
            liftoff,
            e.own.nav,
        ));
    }

    // the optical azimuth arrived
    v.push(match o {
        Some(o) if o.optical > 0 => check(
            "optical",
            true,
            format!("{} theodolite azimuths", o.optical),
            Verdict::Degraded,
        ),
        Some(o) => check(
            "optical",
            false,
            format!(
                "no optical azimuth arrived: the yaw at liftoff is the gyrocompass's{}",
                o.handoff.map_or(String::new(), |h| {
                    if h.header.status & status::AZIMUTH_GYROCOMPASS != 0 {
                        " (the alignment flagged it)".into()
                    } else {
                        String::new()
                    }
                })
            ),
            Verdict::Degraded,
        ),
        None => check("optical", false, "no recording".into(), Verdict::Degraded),
    });

    // every fault of the plan injected what it was asked to
    let silent: Vec<String> = e
        .faults
        .iter()
        .filter(|f| f.injected == 0)
        .map(|f| format!("fault {} ({}) injected nothing", f.index, f.spec))
        .collect();
    v.push(if e.faults.is_empty() {
        check("faults", true, "none planned".into(), Verdict::Failed)
    } else if silent.is_empty() {
        check(
            "faults",
            true,
            format!("{} fault(s), each injected", e.faults.len()),
            Verdict::Failed,
        )
    } else {
        check("faults", false, silent.join("; "), Verdict::Failed)
    });

    // detections: none expected without faults (the process-level ones — a dead node, a
    // restart, a heartbeat silence — are the services check's)
    v.push(if e.faults.is_empty() && e.detections_total > 0 {
        check(
            "detections",
            false,
            format!(
                "{} detections in a run without injected faults",
                e.detections_total
            ),
            Verdict::Degraded,
        )
    } else {
        check(
            "detections",
            true,
            format!("{} detections", e.detections_total),
            Verdict::Degraded,
        )
    });

    // the recording is complete
    v.push(match o {
        None => check(
            "recording",
            false,
            "no recording was written".into(),
            Verdict::Failed,
        ),
        Some(o) => {
            let imu = o.accounting.get(padnav_messages::Topic::ImuSamples);
            // samples of 0..=end never recorded: before the first, in gaps, after the last
            let missing = imu.map_or(end + 1, |a| {
                a.first.unwrap_or(0) + a.missing + end.saturating_sub(a.last.unwrap_or(0))
            });
            let mut why = Vec::new();
            if let Some(t) = &o.truncation {
                why.push(t.clone());
            }
            if o.damaged_bytes > 0 {
                why.push(format!("{} damaged bytes skipped", o.damaged_bytes));
            }
            if e.records_dropped > 0 {
                why.push(format!(
                    "{} records dropped: the disk did not keep up (the flight software was not held up)",
                    e.records_dropped
                ));
            }
            if imu.is_none() {
                why.push("no IMU sample recorded".into());
            } else if missing > 0 {
                why.push(format!("{missing} IMU samples of 0..={end} not recorded"));
            }
            if why.is_empty() {
                check(
                    "recording",
                    true,
                    format!("{} records in {} segment(s), closed", o.records, o.segments),
                    Verdict::Degraded,
                )
            } else {
                check("recording", false, why.join("; "), Verdict::Degraded)
            }
        }
    });
    v
}

fn navigation(
    o: Option<&Outcome>,
    handoff: Option<u64>,
    end: u64,
    dt: f64,
    liftoff: u64,
    own: Option<(u64, u64, u64, u32)>,
) -> Reason {
    let t = |k: u64| (k as f64 - liftoff as f64) * dt;
    // the recording's states, else the navigation's own account of them
    let recorded = o.and_then(|o| {
        let (f, l) = (o.nav_first?, o.nav_last?);
        Some((
            f.header.sample_seq,
            l.header.sample_seq,
            l.samples_missing,
            l.header.status,
            o.nav_breaks,
            o.nav_states,
            "",
        ))
    });
    let from_own = own.map(|(a, b, m, st)| {
        (
            a,
            b,
            m,
            st,
            0,
            b.saturating_sub(a) + 1,
            " (the navigation's own account: the recording lacks its states)",
        )
    });
    let Some((k0, k1, missing, status_bits, breaks, states, source)) = recorded.or(from_own) else {
        return check(
            "navigation",
            false,
            match handoff {
                None => "the navigation never started: no handoff".into(),
                Some(_) => "no navigation state was recorded".into(),
            },
            Verdict::Failed,
        );
    };
    if let Some(h) = handoff {
        if k0 != h + 1 {
            return check(
                "navigation",
                false,
                format!("the navigation started at sample {k0}, not at the handoff's sample + 1 ({}){source}", h + 1),
                Verdict::Degraded,
            );
        }
    }
    if k1 < end {
        return check(
            "navigation",
            false,
            format!(
                "the navigation's last state is at sample {k1} (T+{:.2} s); the flight ends at sample {end} (T+{:.2} s){source}",
                t(k1),
                t(end)
            ),
            Verdict::Failed,
        );
    }
    if missing > 0 || breaks > 0 || status_bits & status::DEGRADED != 0 {
        return check(
            "navigation",
            false,
            format!(
                "integrated samples {k0}..={k1}: {missing} samples missing, bridged by the cumulative counts{}{}{source}",
                if breaks > 0 { format!(", {breaks} breaks in the states' samples") } else { String::new() },
                if status_bits & status::DEGRADED != 0 { "; the navigation flagged itself DEGRADED" } else { "" }
            ),
            Verdict::Degraded,
        );
    }
    check(
        "navigation",
        true,
        format!("integrated every sample {k0}..={k1} ({states} states){source}"),
        Verdict::Failed,
    )
}

/// The verdict of a set of checks: the worst failed one's, NOMINAL when all pass.
pub fn verdict(reasons: &[Reason]) -> Verdict {
    reasons
        .iter()
        .filter(|r| !r.ok)
        .map(|r| r.fails_as)
        .max()
        .unwrap_or(Verdict::Nominal)
}
