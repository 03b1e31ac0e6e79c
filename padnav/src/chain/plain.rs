//! The plain-loop runner: sensor → alignment → (handoff at liftoff) → navigation, in one
//! process and one thread, running exactly the service logic the processes run.
//!
//! Used by `padnav align`, `padnav fly`, the error budget, the determinism contract and
//! (later) Monte Carlo.

use crate::compare::euler_error_arcsec;
use crate::output::NavRow;
use anyhow::{Context, Result};
use nalgebra::{Matrix3, Vector3};
use padnav_align::AlignmentService;
use padnav_config::Scenario;
use padnav_frames::earth::{c_n_e, ecef_to_geodetic};
use padnav_frames::rot::euler321_from_dcm;
use padnav_frames::units::{ARCSEC, DEGPH, UG};
use padnav_messages::{status::AlignPhase, AlignHandoff, AlignState, NavState};
use padnav_nav::NavigationService;
use padnav_sensor::truth::TruthState;
use padnav_sensor::{SensorSim, SimOutput, SimPhase};

/// One alignment time-series row (INTERFACES.md columns), edge units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadRow {
    pub t_s: f64,
    pub fine: bool,
    /// Estimated − true roll, pitch, yaw (arcsec).
    pub err_arcsec: [f64; 3],
    /// Gyro bias estimate in S (deg/h).
    pub bias_gyro_s_degph: [f64; 3],
    /// Accelerometer bias estimate in S (µg), unobservable components 0.
    pub bias_accel_s_ug: [f64; 3],
    pub vz_mps: f64,
}

/// Truth the reports compare against (from the simulation's error model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadTruthFacts {
    pub bias_gyro_s_degph: [f64; 3],
    pub bias_accel_s_ug: [f64; 3],
    pub bias_gyro_b_radps: Vector3<f64>,
    pub bias_accel_b_mps2: Vector3<f64>,
    pub optical_error_arcsec: f64,
    pub c_s_b: Matrix3<f64>,
}

/// The outcome of the pad phase.
pub struct PadOutcome {
    pub rows: Vec<PadRow>,
    pub handoff: AlignHandoff,
    pub last_state: AlignState,
    pub truth_at_liftoff: TruthState,
    pub facts: PadTruthFacts,
    pub align: AlignmentService,
}

/// The outcome of a whole mission.
pub struct MissionOutcome {
    pub pad: Option<PadOutcome>,
    pub handoff: AlignHandoff,
    /// Every navigation state, in order.
    pub nav: Vec<NavState>,
    /// Truth at every flight sample (index = sample − liftoff sample − 1).
    pub truth: Vec<TruthState>,
    pub liftoff_sample: u64,
    pub dt_s: f64,
    pub events: Vec<(String, f64)>,
    /// Flight IMU increments in S per flight sample (for the replay file).
    pub imu_increments_s: Vec<([f64; 3], [f64; 3])>,
    /// The whole mission as the sensor published it, for the file source's files
    /// ([`run_mission_recorded`]); `None` unless asked for.
    pub replay: Option<ReplayRecord>,
}

/// What `padnav fly --imu-csv` writes: every sample from power-on.
#[derive(Debug, Clone, Default)]
pub struct ReplayRecord {
    /// `(sample, Δθ in S, Δv in S)` for samples 1..=last, exactly as the decoder computes
    /// them from the published counts.
    pub imu: Vec<(u64, [f64; 3], [f64; 3])>,
    /// `(sample, azimuth (rad), σ (rad))` of every optical message.
    pub optical: Vec<(u64, f64, f64)>,
    /// `(sample, truth)` for samples 0..=last.
    pub truth: Vec<(u64, TruthState)>,
    /// Every GPS fix the sensor published, in order.
    pub gps: Vec<padnav_messages::GpsFix>,
}

fn facts(sim: &SensorSim) -> PadTruthFacts {
    let m = sim.model();
    let c_s_b = sim.c_s_b();
    PadTruthFacts {
        bias_gyro_s_degph: (m.bias_gyro_s_radps / DEGPH).into(),
        bias_accel_s_ug: (m.bias_accel_s_mps2 / UG).into(),
        bias_gyro_b_radps: c_s_b * m.bias_gyro_s_radps,
        bias_accel_b_mps2: c_s_b * m.bias_accel_s_mps2,
        optical_error_arcsec: sim.optical_error_rad() / ARCSEC,
        c_s_b,
    }
}

/// One alignment row (errors vs truth, biases in S) from an alignment state and the truth.
pub fn pad_row(
    st: &AlignState,
    truth: &TruthState,
    site_c_n_e: &Matrix3<f64>,
    c_s_b: &Matrix3<f64>,
    t_s: f64,
) -> PadRow {
    let c_true = site_c_n_e.transpose() * truth.c_b_e;
    let c_est = Matrix3::from_fn(|i, j| st.c_b_n[i][j]);
    let c_b_s = c_s_b.transpose();
    let bg_s = c_b_s * Vector3::from(st.bias_gyro_b_radps) / DEGPH;
    let ba_s = c_b_s * Vector3::from(st.bias_accel_b_mps2) / UG;
    PadRow {
        t_s,
        fine: st.phase != AlignPhase::Coarse as u32,
        err_arcsec: euler_error_arcsec(&c_est, &c_true),
        bias_gyro_s_degph: bg_s.into(),
        bias_accel_s_ug: ba_s.into(),
        vz_mps: st.vz_mps,
    }
}

/// The simulated world of an in-process run and the facts the rows are computed with.
struct World {
    sim: SensorSim,
    site_c_n_e: Matrix3<f64>,
    c_s_b: Matrix3<f64>,
    liftoff: u64,
    dt_s: f64,
}

impl World {
    fn start(sc: &Scenario) -> Result<World> {
        anyhow::ensure!(
            sc.sensor.source == padnav_config::SourceKind::Sim,
            "the in-process runner simulates its world; a scenario with [sensor] source = \"file\" runs through the chain (`padnav run`)"
        );
        let sim = SensorSim::new(sc).context("starting the sensor simulation")?;
        let site = sim.site();
        Ok(World {
            site_c_n_e: c_n_e(site.lat_rad, site.lon_rad),
            c_s_b: sim.c_s_b(),
            liftoff: sim.liftoff_sample(),
            dt_s: sim.dt_s(),
            sim,
        })
    }
}

/// One alignment service on the simulated pad, and the rows it makes against the truth.
struct PadAlign {
    align: AlignmentService,
    rows: Vec<PadRow>,
    keep_rows: bool,
    last_state: AlignState,
}

impl PadAlign {
    fn new(sc: &Scenario, w: &World, keep_rows: bool) -> PadAlign {
        PadAlign {
            align: AlignmentService::new(&sc.flight_software())
                .with_coarse_perturbation_for_test(sc.coarse_perturbation_rad()),
            rows: Vec::with_capacity(if keep_rows { w.liftoff as usize + 1 } else { 0 }),
            keep_rows,
            last_state: AlignState::default(),
        }
    }

    /// One pad sample (at or before liftoff): its optical measurement, then its IMU sample.
    fn step(&mut self, out: &SimOutput, w: &World) {
        if let Some(o) = out.optical.as_ref() {
            self.align.on_optical(o);
        }
        let k = out.imu.header.seq;
        if let Some(st) = self.align.on_imu(&out.imu) {
            if self.keep_rows {
                self.rows.push(pad_row(
                    &st,
                    &out.truth,
                    &w.site_c_n_e,
                    &w.c_s_b,
                    k as f64 * w.dt_s,
                ));
            }
            self.last_state = st;
        }
    }

    fn outcome(
        self,
        handoff: AlignHandoff,
        truth_at_liftoff: TruthState,
        facts: PadTruthFacts,
    ) -> PadOutcome {
        PadOutcome {
            rows: self.rows,
            handoff,
            last_state: self.last_state,
            truth_at_liftoff,
            facts,
            align: self.align,
        }
    }
}

/// How the navigation gets its handoff.
#[derive(Debug, Clone)]
pub enum HandoffSource {
    /// From the alignment service at the liftoff sample (the flight software's way).
    Alignment,
    /// A given handoff (error-budget runs); the alignment is not run.
    Given(Box<AlignHandoff>),
}

/// Run the pad phase and, if the scenario has one, the flight.
pub fn run_mission(
    sc: &Scenario,
    source: HandoffSource,
    keep_pad_rows: bool,
) -> Result<MissionOutcome> {
    run_mission_recorded(sc, source, keep_pad_rows, false)
}

/// [`run_mission`], keeping the whole mission's samples for the file source's files when
/// `record` is set.
pub fn run_mission_recorded(
    sc: &Scenario,
    source: HandoffSource,
    keep_pad_rows: bool,
    record: bool,
) -> Result<MissionOutcome> {
    let mut replay = record.then(ReplayRecord::default);
    let mut w = World::start(sc)?;
    let (liftoff, dt_s) = (w.liftoff, w.dt_s);
    let mut align = match &source {
        HandoffSource::Alignment => Some(PadAlign::new(sc, &w, keep_pad_rows)),
        HandoffSource::Given(_) => None,
    };
    let mut nav = NavigationService::new(&sc.flight_software());
    let mut handoff: Option<AlignHandoff> = None;
    let mut truth_at_liftoff = None;
    let mut nav_out: Vec<NavState> = Vec::with_capacity(sc.flight_samples() as usize);
    let mut truth = Vec::with_capacity(sc.flight_samples() as usize);
    let mut incs = Vec::with_capacity(sc.flight_samples() as usize);
    let mut prev_imu = None;
    let f = facts(&w.sim);
    while let Some(out) = w.sim.next_sample() {
        let k = out.imu.header.seq;
        if let Some(al) = align.as_mut() {
            if k <= liftoff {
                al.step(&out, &w);
            } else if let Some(o) = out.optical.as_ref() {
                al.align.on_optical(o);
            }
        }
        if k == liftoff {
            truth_at_liftoff = Some(out.truth);
            let h = match (&source, align.as_ref()) {
                (HandoffSource::Given(h), _) => **h,
                (HandoffSource::Alignment, Some(al)) => al.align.handoff(1),
                (HandoffSource::Alignment, None) => {
                    unreachable!("alignment exists for this source")
                }
            };
            nav.on_imu(&out.imu, &mut |_| {});
            nav.on_handoff(&h, &mut |s| nav_out.push(*s))
                .context("navigation rejected the handoff")?;
            handoff = Some(h);
        } else {
            nav.on_imu(&out.imu, &mut |s| nav_out.push(*s));
        }
        if let Some(r) = replay.as_mut() {
            if let Some(o) = out.optical.as_ref() {
                r.optical.push((k, o.yaw_rad, o.sigma_rad));
            }
            if let Some(p) = prev_imu.as_ref() {
                let (dth, dv) = increments_s(p, &out.imu);
                r.imu.push((k, dth, dv));
            }
            r.truth.push((k, out.truth));
            r.gps.extend(out.gps);
        }
        if out.phase == SimPhase::Flight {
            truth.push(out.truth);
            if let Some(p) = prev_imu {
                incs.push(increments_s(&p, &out.imu));
            }
        }
        prev_imu = Some(out.imu);
    }
    let handoff = handoff.context("the run ended before liftoff")?;
    let events = w
        .sim
        .ascent()
        .map(|a| {
            a.events()
                .iter()
                .map(|e| (format!("{:?}", e.kind), e.t_since_liftoff_s))
                .collect()
        })
        .unwrap_or_default();
    let pad = match align {
        Some(al) => Some(al.outcome(handoff, truth_at_liftoff.context("no liftoff sample")?, f)),
        None => None,
    };
    Ok(MissionOutcome {
        pad,
        handoff,
        nav: nav_out,
        truth,
        liftoff_sample: liftoff,
        dt_s,
        events,
        imu_increments_s: incs,
        replay,
    })
}

/// The pad phase of several fine-alignment filters on one simulated pad: one sensor
/// simulation, one alignment service per filter fed the same samples, so the filters
/// differ in the filter only (the report's comparison). The outcomes come in `filters`'
/// order, each as [`run_mission`]'s pad phase with that filter would give it.
pub fn run_pads(sc: &Scenario, filters: &[padnav_config::FilterKind]) -> Result<Vec<PadOutcome>> {
    let mut w = World::start(sc)?;
    let liftoff = w.liftoff;
    let mut pads: Vec<PadAlign> = filters
        .iter()
        .map(|f| {
            let mut s = sc.clone();
            s.alignment.filter = *f;
            PadAlign::new(&s, &w, true)
        })
        .collect();
    let mut truth_at_liftoff = None;
    let f = facts(&w.sim);
    while let Some(out) = w.sim.next_sample() {
        if out.imu.header.seq > liftoff {
            break;
        }
        for p in &mut pads {
            p.step(&out, &w);
        }
        if out.imu.header.seq == liftoff {
            truth_at_liftoff = Some(out.truth);
        }
    }
    let truth_at_liftoff = truth_at_liftoff.context("the run ended before liftoff")?;
    Ok(pads
        .into_iter()
        .map(|p| {
            let h = p.align.handoff(1);
            p.outcome(h, truth_at_liftoff, f)
        })
        .collect())
}

/// Increments in S between two consecutive samples, exactly as the decoder computes them.
pub fn increments_s(
    prev: &padnav_messages::ImuSample,
    s: &padnav_messages::ImuSample,
) -> ([f64; 3], [f64; 3]) {
    let mut d = padnav_messages::imu::ImuDecoder::starting_at(prev);
    match d.push(s) {
        padnav_messages::imu::ImuIntake::Step {
            dtheta_s_rad,
            dv_s_mps,
            ..
        } => (dtheta_s_rad, dv_s_mps),
        _ => ([0.0; 3], [0.0; 3]),
    }
}

/// A navigation row from a solution.
pub fn nav_row(t_s: f64, s: &padnav_nav::NavSolution) -> NavRow {
    NavRow {
        t_s,
        lat_deg: s.geodetic.lat_rad.to_degrees(),
        lon_deg: s.geodetic.lon_rad.to_degrees(),
        h_m: s.geodetic.h_m,
        v_ned_mps: s.v_ned_mps.into(),
        rpy_deg: [
            s.rpy_rad[0].to_degrees(),
            s.rpy_rad[1].to_degrees(),
            s.rpy_rad[2].to_degrees(),
        ],
    }
}

/// A navigation row from a nav/state message.
pub fn nav_row_msg(t_s: f64, s: &NavState) -> NavRow {
    NavRow {
        t_s,
        lat_deg: s.lat_rad.to_degrees(),
        lon_deg: s.lon_rad.to_degrees(),
        h_m: s.h_m,
        v_ned_mps: s.v_ned_mps,
        rpy_deg: s.rpy_rad.map(f64::to_degrees),
    }
}

/// A navigation row from a nav/state message with its velocity resolved in the local NED
/// of another position `r_e_m` (ECEF, m), e.g. the truth's at the same sample: then the
/// velocity columns of this row minus the truth row's are the navigation − truth velocity
/// error the summary and the report give ([`crate::compare::nav_error`], in the true
/// position's NED). Position and attitude columns are the navigation's own.
pub fn nav_row_msg_in_ned_of(t_s: f64, s: &NavState, r_e_m: &Vector3<f64>) -> NavRow {
    let g = ecef_to_geodetic(r_e_m);
    let c_e_n = c_n_e(g.lat_rad, g.lon_rad).transpose();
    NavRow {
        v_ned_mps: (c_e_n * Vector3::from(s.v_e_mps)).into(),
        ..nav_row_msg(t_s, s)
    }
}

/// A truth row in the navigation columns.
pub fn truth_row(t: &TruthState) -> NavRow {
    let g = ecef_to_geodetic(&t.r_e_m);
    let c_e_n = c_n_e(g.lat_rad, g.lon_rad).transpose();
    let v = c_e_n * t.v_e_mps;
    let (r, p, y) = euler321_from_dcm(&(c_e_n * t.c_b_e));
    NavRow {
        t_s: t.t_s,
        lat_deg: g.lat_rad.to_degrees(),
        lon_deg: g.lon_rad.to_degrees(),
        h_m: g.h_m,
        v_ned_mps: v.into(),
        rpy_deg: [r.to_degrees(), p.to_degrees(), y.to_degrees()],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use padnav_config::FilterKind;

    /// One simulated pad feeding three filters gives each filter exactly the pad phase it
    /// has when flown alone (same rows, same handoff, bit for bit).
    #[test]
    fn pads_flown_together_equal_each_pad_flown_alone() {
        let mut sc = Scenario::from_toml(crate::scenario::DEFAULT_MISSION, "default").unwrap();
        sc.run.pad_duration_s = 45.0;
        sc.run.flight_duration_s = 0.0;
        let filters = [FilterKind::Pi, FilterKind::PiScheduled, FilterKind::Kf];
        let together = run_pads(&sc, &filters).unwrap();
        for (f, t) in filters.iter().zip(&together) {
            let mut s = sc.clone();
            s.alignment.filter = *f;
            let alone = run_mission(&s, HandoffSource::Alignment, true)
                .unwrap()
                .pad
                .unwrap();
            assert_eq!(t.rows.len(), 4501, "{f:?}");
            assert!(t.rows == alone.rows, "{f:?}: rows differ");
            assert_eq!(t.handoff.c_b_n, alone.handoff.c_b_n, "{f:?}");
            assert_eq!(t.last_state.c_b_n, alone.last_state.c_b_n, "{f:?}");
        }
    }
}
