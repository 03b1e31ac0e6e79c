//! CCSDS Orbit Data Messages of a run (CCSDS 502.0-B-2, KVN form): the state at satellite
//! separation as an Orbit Parameter Message (OPM) and the ascent as an Orbit Ephemeris
//! Message (OEM), from the navigation, and from the simulation's truth beside it where the
//! run has one — read from the run's recording, with the epochs of its `time/correlation`.
//!
//! Frame: the navigation's own, WGS-84 Earth-centred Earth-fixed, written as `ITRF2000` (the
//! ODM's Earth-fixed frame that WGS-84 (G1150) realises at the centimetre level) with
//! `CENTER_NAME = EARTH`; velocities are Earth-relative in that frame. Time system UTC.
//! Units: km and km/s (502.0-B-2 §3.2.4, §5.2.4), written after the values in the OPM.
//! The last state of the navigation is the state at separation (the flight ends there).
//!
//! Files: `separation-navigation.opm`, `separation-truth.opm`, `ascent-navigation.oem`,
//! `ascent-truth.oem` ([`write_products`]).

use crate::record::Recording;
use crate::timecode::format_utc;
use padnav_messages::{NavState, RunIdentity, TimeCorrelation, Truth};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// CCSDS ODM version written (502.0-B-2: OPM and OEM version 2.0).
pub const ODM_VERSION: &str = "2.0";
/// `ORIGINATOR` keyword.
pub const ORIGINATOR: &str = "PADNAV";
/// `REF_FRAME`: WGS-84 ECEF as the ODM's Earth-fixed ITRF2000 (module doc).
pub const REF_FRAME: &str = "ITRF2000";
/// The OEM's ephemeris is every this many navigation states (1 s at 100 Hz), plus the last.
pub const OEM_EVERY: usize = 100;
/// Interpolation the OEM declares: Lagrange of degree 7 (8 points, 1 s apart) reproduces an
/// ascent trajectory sampled at 1 Hz well inside the navigation's own error.
pub const OEM_INTERPOLATION_DEGREE: u32 = 7;

/// One Cartesian state at an epoch (m, m/s; mission time in ns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    pub t_ns: i64,
    pub r_m: [f64; 3],
    pub v_mps: [f64; 3],
}

impl State {
    pub fn of_nav(n: &NavState) -> State {
        State {
            t_ns: n.header.t_sample_ns,
            r_m: n.r_e_m,
            v_mps: n.v_e_mps,
        }
    }
    pub fn of_truth(t: &Truth) -> State {
        State {
            t_ns: t.header.t_sample_ns,
            r_m: t.r_e_m,
            v_mps: t.v_e_mps,
        }
    }
}

/// Who a message is about.
#[derive(Debug, Clone)]
pub struct Object {
    /// `OBJECT_NAME`.
    pub name: String,
    /// `OBJECT_ID`: the run id (a simulated vehicle has no international designator).
    pub id: String,
}

/// The UTC epoch (`YYYY-MM-DDTHH:MM:SS.ffffffZ` without the `Z`, as the ODM writes it) of
/// mission time `t_ns` under `utc_start_unix_ns`.
pub fn epoch(utc_start_unix_ns: i128, t_ns: i64) -> String {
    let s = format_utc(utc_start_unix_ns + i128::from(t_ns));
    // ODM epochs: YYYY-MM-DDThh:mm:ss.d→d, no zone designator (TIME_SYSTEM says UTC)
    s.trim_end_matches('Z').to_string()
}

fn km(x: f64) -> String {
    format!("{:.9}", x / 1e3)
}

fn header(o: &mut String, kind: &str, creation_unix_ns: i128, comment: &str) {
    let _ = writeln!(o, "CCSDS_{kind}_VERS = {ODM_VERSION}");
    let _ = writeln!(o, "COMMENT {comment}");
    let _ = writeln!(o, "CREATION_DATE = {}", epoch(creation_unix_ns, 0));
    let _ = writeln!(o, "ORIGINATOR = {ORIGINATOR}");
    o.push('\n');
}

fn metadata(o: &mut String, obj: &Object) {
    let _ = writeln!(o, "OBJECT_NAME = {}", obj.name);
    let _ = writeln!(o, "OBJECT_ID = {}", obj.id);
    o.push_str("CENTER_NAME = EARTH\n");
    let _ = writeln!(o, "REF_FRAME = {REF_FRAME}");
    o.push_str("TIME_SYSTEM = UTC\n");
}

/// An OPM of one state (KVN).
pub fn opm(obj: &Object, s: &State, utc_start_unix_ns: i128, creation_unix_ns: i128) -> String {
    let mut o = String::with_capacity(1024);
    header(
        &mut o,
        "OPM",
        creation_unix_ns,
        "padnav: state at satellite separation (the last state of the ascent)",
    );
    o.push_str("COMMENT WGS-84 Earth-fixed frame (realises ITRF2000 at the cm level); Earth-relative velocity\n");
    metadata(&mut o, obj);
    o.push('\n');
    let _ = writeln!(o, "EPOCH = {}", epoch(utc_start_unix_ns, s.t_ns));
    for (k, v) in ["X", "Y", "Z"].iter().zip(s.r_m) {
        let _ = writeln!(o, "{k} = {} [km]", km(v));
    }
    for (k, v) in ["X_DOT", "Y_DOT", "Z_DOT"].iter().zip(s.v_mps) {
        let _ = writeln!(o, "{k} = {} [km/s]", km(v));
    }
    o
}

/// An OEM of a trajectory (KVN): one segment, every state of `states` in order.
pub fn oem(
    obj: &Object,
    states: &[State],
    utc_start_unix_ns: i128,
    creation_unix_ns: i128,
) -> String {
    let mut o = String::with_capacity(128 * states.len() + 1024);
    header(
        &mut o,
        "OEM",
        creation_unix_ns,
        "padnav: the ascent from liftoff to satellite separation",
    );
    let (Some(first), Some(last)) = (states.first(), states.last()) else {
        return o;
    };
    o.push_str("META_START\n");
    o.push_str("COMMENT WGS-84 Earth-fixed frame (realises ITRF2000 at the cm level); Earth-relative velocity\n");
    metadata(&mut o, obj);
    let _ = writeln!(o, "START_TIME = {}", epoch(utc_start_unix_ns, first.t_ns));
    let _ = writeln!(o, "STOP_TIME = {}", epoch(utc_start_unix_ns, last.t_ns));
    o.push_str("INTERPOLATION = LAGRANGE\n");
    let _ = writeln!(o, "INTERPOLATION_DEGREE = {OEM_INTERPOLATION_DEGREE}");
    o.push_str("META_STOP\n\n");
    o.push_str("COMMENT epoch, X Y Z [km], X_DOT Y_DOT Z_DOT [km/s]\n");
    for s in states {
        let _ = writeln!(
            o,
            "{} {} {} {} {} {} {}",
            epoch(utc_start_unix_ns, s.t_ns),
            km(s.r_m[0]),
            km(s.r_m[1]),
            km(s.r_m[2]),
            km(s.v_mps[0]),
            km(s.v_mps[1]),
            km(s.v_mps[2])
        );
    }
    o
}

/// Every `OEM_EVERY`-th state and the last.
pub fn thin(states: &[State]) -> Vec<State> {
    let mut v: Vec<State> = states.iter().step_by(OEM_EVERY).copied().collect();
    if let Some(l) = states.last() {
        if v.last() != Some(l) {
            v.push(*l);
        }
    }
    v
}

/// What a run's recording gives the orbit messages: the ascent every [`OEM_EVERY`] states
/// and its last state (the separation).
#[derive(Debug, Clone)]
pub struct Ascent {
    pub utc_start_unix_ns: i128,
    pub run_id_fnv64: Option<u64>,
    pub navigation: Vec<State>,
    /// The truth at each navigation state's sample, where the run has one.
    pub truth: Vec<State>,
}

/// The ascent of a recording: the navigation's states (intact, in order, duplicates after a
/// restart dropped), the truth at the same samples, the epoch. `Err` says what is missing.
pub fn ascent(rec: &Recording) -> Result<Ascent, String> {
    let mut corr: Option<TimeCorrelation> = None;
    let mut ident: Option<RunIdentity> = None;
    let mut nav: Vec<NavState> = Vec::new();
    let mut truth = std::collections::HashMap::new();
    for r in &rec.records {
        if let Some(c) = r.decode::<TimeCorrelation>() {
            corr.get_or_insert(c);
        } else if let Some(i) = r.decode::<RunIdentity>() {
            ident.get_or_insert(i);
        } else if let Some(n) = r.decode::<NavState>() {
            if padnav_messages::Message::crc_ok(&n)
                && nav.last().is_none_or(|l| n.header.seq > l.header.seq)
            {
                nav.push(n);
            }
        } else if let Some(t) = r.decode::<Truth>() {
            if padnav_messages::Message::crc_ok(&t) {
                truth.insert(t.header.sample_seq, t);
            }
        }
    }
    let corr = corr.ok_or_else(|| {
        format!(
            "the recording has no {} record (its epoch is unknown)",
            padnav_messages::Topic::TimeCorrelation.name()
        )
    })?;
    if nav.is_empty() {
        return Err("the recording has no navigation state (a pad-only run has no ascent)".into());
    }
    let truth_states: Vec<State> = nav
        .iter()
        .filter_map(|n| truth.get(&n.header.sample_seq).map(State::of_truth))
        .collect();
    let navigation: Vec<State> = nav.iter().map(State::of_nav).collect();
    Ok(Ascent {
        utc_start_unix_ns: i128::from(corr.utc_start_unix_ns),
        run_id_fnv64: ident.map(|i| i.run_id_fnv64),
        navigation: thin(&navigation),
        truth: if truth_states.len() == nav.len() {
            thin(&truth_states)
        } else {
            Vec::new()
        },
    })
}

/// The state at separation as the summary reports it (the OPMs' states, in m and m/s).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Separation {
    /// UTC, as the OPM's `EPOCH`.
    pub epoch_utc: String,
    pub navigation_r_e_m: [f64; 3],
    pub navigation_v_e_mps: [f64; 3],
    /// The truth's at the same sample, where the run has one.
    pub truth_r_e_m: Option<[f64; 3]>,
    pub truth_v_e_mps: Option<[f64; 3]>,
}

/// The state at separation of a recording (see [`ascent`]).
pub fn separation(rec: &Recording) -> Result<Separation, String> {
    separation_of(&ascent(rec)?)
}

/// The state at separation of an ascent: its last navigation state (and the truth's).
pub fn separation_of(a: &Ascent) -> Result<Separation, String> {
    let Some(&n) = a.navigation.last() else {
        return Err("no navigation state".into());
    };
    let t = a.truth.last();
    Ok(Separation {
        epoch_utc: epoch(a.utc_start_unix_ns, n.t_ns),
        navigation_r_e_m: n.r_m,
        navigation_v_e_mps: n.v_mps,
        truth_r_e_m: t.map(|t| t.r_m),
        truth_v_e_mps: t.map(|t| t.v_mps),
    })
}

/// File names of the products.
pub const OPM_NAVIGATION: &str = "separation-navigation.opm";
pub const OPM_TRUTH: &str = "separation-truth.opm";
pub const OEM_NAVIGATION: &str = "ascent-navigation.oem";
pub const OEM_TRUTH: &str = "ascent-truth.oem";

/// Write the OPM and OEM of the navigation (and of the truth, where the run has it) into
/// `dir`, the run `run_id`'s folder; returns the files written.
pub fn write_products(dir: &Path, run_id: &str, rec: &Recording) -> Result<Vec<PathBuf>, String> {
    write_ascent(dir, run_id, &ascent(rec)?)
}

/// [`write_products`] of an ascent already read.
pub fn write_ascent(dir: &Path, run_id: &str, a: &Ascent) -> Result<Vec<PathBuf>, String> {
    if a.navigation.is_empty() {
        return Err("no navigation state (a pad-only run has no ascent)".into());
    }
    let created = crate::timecode::wall_clock_unix_ns();
    let mut out = Vec::new();
    let mut put = |name: &str, text: String| -> Result<(), String> {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|e| format!("writing {}: {e}", p.display()))?;
        out.push(p);
        Ok(())
    };
    let nav_obj = Object {
        name: "PADNAV NAVIGATION".into(),
        id: run_id.to_string(),
    };
    let last = a.navigation[a.navigation.len() - 1];
    put(
        OPM_NAVIGATION,
        opm(&nav_obj, &last, a.utc_start_unix_ns, created),
    )?;
    put(
        OEM_NAVIGATION,
        oem(&nav_obj, &a.navigation, a.utc_start_unix_ns, created),
    )?;
    if let Some(t) = a.truth.last() {
        let truth_obj = Object {
            name: "PADNAV TRUTH".into(),
            id: run_id.to_string(),
        };
        put(OPM_TRUTH, opm(&truth_obj, t, a.utc_start_unix_ns, created))?;
        put(
            OEM_TRUTH,
            oem(&truth_obj, &a.truth, a.utc_start_unix_ns, created),
        )?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opm_and_oem_carry_the_state_in_km() {
        let s = State {
            t_ns: 540_000_000_000,
            r_m: [-3_000_123.456789, 4_000_000.0, 5_100_000.25],
            v_mps: [7_000.5, -1.25, 0.0],
        };
        let obj = Object {
            name: "PADNAV NAVIGATION".into(),
            id: "run-1".into(),
        };
        // 2026-12-19T00:00:00Z + 540 s
        let text = opm(&obj, &s, 1_797_638_400_000_000_000, 0);
        assert!(
            text.contains("EPOCH = 2026-12-19T00:09:00.000000000\n"),
            "{text}"
        );
        assert!(text.contains("X = -3000.123456789 [km]\n"), "{text}");
        assert!(text.contains("X_DOT = 7.000500000 [km/s]\n"), "{text}");
        let e = oem(&obj, &[s, s], 1_797_638_400_000_000_000, 0);
        assert_eq!(
            e.lines()
                .filter(|l| l.starts_with("2026-12-19T00:09:00"))
                .count(),
            2
        );
        assert!(e.contains("START_TIME = 2026-12-19T00:09:00.000000000"));
        let states: Vec<State> = (0..250).map(|i| State { t_ns: i, ..s }).collect();
        let t = thin(&states);
        assert_eq!(t.len(), 4);
        assert_eq!(t.last().map(|x| x.t_ns), Some(249));
    }
}
