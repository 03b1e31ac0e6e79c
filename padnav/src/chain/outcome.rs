//! What a chain run leaves, and its outcome read back from the recording — once, as a
//! stream, in bounded memory.
//!
//! [`Outcome::read`] goes through every segment of a run's recording one record at a time
//! and keeps only what the summary, the verdict and the report need: the handoff and the
//! truth at its sample, the first and last navigation states and the truth at the last, the
//! sequence accounting, the events (the first [`MAX_EVENTS`], and the first of each kind
//! and source), and every time series of the report min/max-decimated into a fixed number
//! of buckets over the mission's samples ([`Line`]). The truth a navigation or alignment
//! state is compared with is found in a ring of the most recent truth samples
//! ([`TRUTH_RING`]), so memory does not grow with the mission's length.

pub use super::line::{Line, MAX_POINTS_PER_SERIES};
use super::plain::{pad_row, PadRow};
use crate::compare::{nav_error, NavError};
use crate::flightctl::SequenceReport;
use anyhow::{Context, Result};
use nalgebra::{Matrix3, Vector3};
use padnav_config::Scenario;
use padnav_frames::earth::c_n_e;
use padnav_frames::units::{DEG, UG};
use padnav_messages::status::AlignPhase;
use padnav_messages::{
    AlignHandoff, AlignState, ImuSample, NavState, OpticalAzimuth, SequenceEvent, Topic, Truth,
};
use padnav_runtime::Mode;
use padnav_sensor::truth::TruthState;
use padnav_telemetry::accounting::Accounting;
use padnav_telemetry::reader::RecordReader;
use padnav_telemetry::record::Recording;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Events kept for the report's table (the counts go on past it).
pub const MAX_EVENTS: usize = 2000;
/// Truth samples kept to match navigation and alignment states with (the recorder writes a
/// sample's truth before the states derived from it; in fast mode the chain runs at most a
/// few subscriber buffers, ~1,500 samples, behind the clock master).
pub const TRUTH_RING: usize = 8192;

/// What a chain run leaves.
pub struct ChainRun {
    /// The run's folder (`<out>/<run-id>/`).
    pub dir: PathBuf,
    pub mode: Mode,
    /// Wall time of the whole run (s).
    pub wall_s: f64,
    /// What flightctl saw: how the run ended, each service's fate, the detections.
    pub report: SequenceReport,
    /// The recording read while it was written ([`Outcome::follow`], fast mode), for the
    /// products to take; `None`: they read it after the run.
    pub followed: Option<Result<Option<Outcome>>>,
}

impl ChainRun {
    /// Every segment of the run's recording, whole, in memory (tests and tools; a run's
    /// products stream it with [`Outcome::read`]).
    pub fn recording(&self) -> Result<Recording> {
        padnav_telemetry::read_run_recording(&self.dir).map_err(anyhow::Error::msg)
    }
}

/// The fine alignment's estimates against the truth on the pad (the paper's Figs. 7–12),
/// against time since power-on (s).
#[derive(Debug, Clone)]
pub struct PadSeries {
    /// Estimated − true roll, pitch, yaw (arcsec), with 1 s means.
    pub err_arcsec: [Line; 3],
    /// Gyro bias estimate in S (deg/h).
    pub bias_gyro_s_degph: [Line; 3],
    /// The estimator's vertical accelerometer bias (µg).
    pub vertical_bias_ug: Line,
    /// Vertical velocity estimate (mm/s), with 1 s means.
    pub vz_mmps: Line,
    /// The last fine-alignment row.
    pub last: Option<PadRow>,
}

/// The IMU's cumulative pulse counts on the pad since its first sample, per S axis (the
/// paper's Figs. 5–6), against time since power-on (s).
#[derive(Debug, Clone)]
pub struct ImuSeries {
    pub gyro_counts: [Line; 3],
    pub accel_counts: [Line; 3],
    pub gyro_quantum_rad: f64,
    pub accel_quantum_mps: f64,
    /// Pad samples seen (0..=liftoff, each once).
    pub samples: u64,
    /// Times (s since power-on) of the first and the last pad sample.
    pub t_first_s: f64,
    pub t_last_s: f64,
    /// Counts of the last pad sample since the first: gyro, accel per S axis.
    pub last_counts: ([i64; 3], [i64; 3]),
}

/// The flight: the true profile and navigation − truth, against time since liftoff (s).
#[derive(Debug, Clone)]
pub struct FlightSeries {
    pub altitude_km: Line,
    pub speed_mps: Line,
    /// |specific force| the accelerometers sense (m/s²).
    pub specific_force_mps2: Line,
    /// Navigation − truth, N/E/D: position (m), velocity (m/s), attitude (arcsec); velocity
    /// and attitude with 1 s means.
    pub pos_err_m: [Line; 3],
    pub vel_err_mps: [Line; 3],
    pub att_err_arcsec: [Line; 3],
    /// Navigation states compared with their truth.
    pub compared: u64,
    /// The error at the last compared state.
    pub last_error: Option<NavError>,
}

/// Everything the summary, the verdict and the report take from a recording.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The first intact handoff recorded, and how many were recorded.
    pub handoff: Option<AlignHandoff>,
    pub handoffs: u64,
    /// The truth at the handoff's sample.
    pub truth_at_handoff: Option<Truth>,
    /// Navigation states: the first and the last (in sample order), how many.
    pub nav_first: Option<NavState>,
    pub nav_last: Option<NavState>,
    pub nav_states: u64,
    /// Navigation states whose sample does not follow the previous one's (a skipped or
    /// repeated sample).
    pub nav_breaks: u64,
    /// The truth at the last navigation state's sample.
    pub truth_at_nav_last: Option<Truth>,
    /// The last alignment state, how many, the sample fine alignment was first seen at.
    pub align_last: Option<AlignState>,
    pub align_states: u64,
    pub fine_from: Option<u64>,
    /// Theodolite azimuths recorded.
    pub optical: u64,
    pub optical_last: Option<OpticalAzimuth>,
    /// IMU samples recorded (intact ones) and the last one's sequence number.
    pub imu_samples: u64,
    pub imu_last: Option<u64>,
    /// Truth samples recorded.
    pub truth_samples: u64,
    /// Events: the first [`MAX_EVENTS`] (sorted by sample), how many in all, the sample of
    /// the first of each (kind, source).
    pub events: Vec<SequenceEvent>,
    pub events_total: u64,
    pub first_event: BTreeMap<(u32, u32), u64>,
    pub accounting: Accounting,
    /// Records read, segments, and what reading found (damage, a truncation).
    pub records: u64,
    pub segments: usize,
    pub truncation: Option<String>,
    pub trailing_bytes: u64,
    pub damaged_bytes: u64,
    /// The telemetry's view of the detections: what a ground station finds decoding the
    /// recording (CRC, gaps, duplicates, late messages per topic and publisher).
    pub tlm_detections: padnav_runtime::detect::Detections,
    /// The ascent for the orbit messages (every `OEM_EVERY`-th navigation state and the
    /// last, with the truth at the same samples), when the recording has its time
    /// correlation.
    pub ascent: Option<padnav_telemetry::odm::Ascent>,
    /// The report's series.
    pub pad: PadSeries,
    pub imu: ImuSeries,
    pub flight: FlightSeries,
    /// The flight-test view (Figs. 13–20): the alignment's own states and INS − GPS.
    pub flight_test: super::flight_test::FlightTest,
    pub liftoff_sample: u64,
    pub dt_s: f64,
}

fn lines3(k0: u64, k1: u64) -> [Line; 3] {
    [Line::new(k0, k1), Line::new(k0, k1), Line::new(k0, k1)]
}

/// Three lines that also keep their `window`-sample means.
fn mean_lines3(k0: u64, k1: u64, window: u64) -> [Line; 3] {
    [0, 1, 2].map(|_| Line::with_mean(k0, k1, window))
}

/// States whose truth was not recorded yet kept for when it comes (the recorder may take a
/// state from one queue before its sample's truth from another); older ones are given up.
const PENDING: usize = 4096;

/// A fixed ring of the most recent truth samples, by sample number.
struct TruthRing {
    slots: Vec<Option<Truth>>,
}

impl TruthRing {
    fn new() -> Self {
        TruthRing {
            slots: vec![None; TRUTH_RING],
        }
    }
    fn put(&mut self, t: Truth) {
        let i = (t.header.sample_seq % TRUTH_RING as u64) as usize;
        self.slots[i] = Some(t);
    }
    fn get(&self, k: u64) -> Option<&Truth> {
        self.slots[(k % TRUTH_RING as u64) as usize]
            .as_ref()
            .filter(|t| t.header.sample_seq == k)
    }
}

/// The truth message as the truth state the metrics compare with.
pub fn truth_state(t: &Truth) -> TruthState {
    TruthState {
        t_s: t.header.t_sample_ns as f64 * 1e-9,
        r_e_m: Vector3::from(t.r_e_m),
        v_e_mps: Vector3::from(t.v_e_mps),
        a_e_mps2: Vector3::zeros(),
        c_b_e: Matrix3::from_fn(|i, j| t.c_b_e[i][j]),
        f_b_mps2: Vector3::from(t.f_b_mps2),
    }
}

/// Builds an [`Outcome`] from records fed in file order.
struct Builder {
    o: Outcome,
    ring: TruthRing,
    site_c_n_e: Matrix3<f64>,
    c_s_b: Matrix3<f64>,
    first_imu: Option<ImuSample>,
    last_pad_imu: Option<u64>,
    last_truth_flight: Option<u64>,
    watch: crate::faults::RecordingWatch,
    pending_nav: std::collections::VecDeque<NavState>,
    pending_align: std::collections::VecDeque<AlignState>,
    /// The handoff's sample, when its truth had not been recorded yet (the recorder drains
    /// the topics in its own order: the handoff can precede its sample's truth).
    pending_handoff_truth: Option<u64>,
    /// The orbit messages' inputs.
    corr: Option<padnav_messages::TimeCorrelation>,
    ident: Option<padnav_messages::RunIdentity>,
    oem_samples: Vec<u64>,
    oem_nav: Vec<padnav_telemetry::odm::State>,
    oem_truth: Vec<Option<padnav_telemetry::odm::State>>,
}

impl Builder {
    /// The outcome, once every record is in.
    fn finish(mut self) -> Outcome {
        self.o
            .events
            .sort_by_key(|e| (e.header.sample_seq, e.header.t_pub_ns));
        self.o.tlm_detections = self.watch.detections().clone();
        self.o.flight_test.finish();
        if let (Some(c), Some(last)) = (self.corr, self.o.nav_last) {
            use padnav_telemetry::odm::State;
            let mut nav = std::mem::take(&mut self.oem_nav);
            let mut truth = std::mem::take(&mut self.oem_truth);
            if self.oem_samples.last() != Some(&last.header.sample_seq) {
                nav.push(State::of_nav(&last));
                truth.push(self.o.truth_at_nav_last.as_ref().map(State::of_truth));
            }
            let truth: Option<Vec<State>> = truth.into_iter().collect();
            self.o.ascent = Some(padnav_telemetry::odm::Ascent {
                utc_start_unix_ns: i128::from(c.utc_start_unix_ns),
                run_id_fnv64: self.ident.map(|i| i.run_id_fnv64),
                navigation: nav,
                truth: truth.unwrap_or_default(),
            });
        }
        self.o
    }

    /// A navigation state against the truth at its sample.
    fn compare_nav(&mut self, n: &NavState, t: &Truth) {
        let o = &mut self.o;
        let k = n.header.sample_seq;
        let x = (k as f64 - o.liftoff_sample as f64) * o.dt_s;
        let e = nav_error(n, &truth_state(t), x);
        let f = &mut o.flight;
        for i in 0..3 {
            f.pos_err_m[i].push(k, x, e.pos_ned_m[i]);
            f.vel_err_mps[i].push(k, x, e.vel_ned_mps[i]);
            f.att_err_arcsec[i].push(k, x, e.att_arcsec[i]);
        }
        f.compared += 1;
        if f.last_error.is_none_or(|l| l.t_since_liftoff_s <= x) {
            f.last_error = Some(e);
        }
        if o.nav_last.is_some_and(|l| l.header.sample_seq == k) {
            o.truth_at_nav_last = Some(*t);
        }
        if let Ok(j) = self.oem_samples.binary_search(&k) {
            self.oem_truth[j] = Some(padnav_telemetry::odm::State::of_truth(t));
        }
    }

    /// A fine-alignment state against the truth at its sample.
    fn compare_align(&mut self, st: &AlignState, t: &Truth) {
        let o = &mut self.o;
        let k = st.header.sample_seq;
        let t_s = k as f64 * o.dt_s;
        let row = pad_row(st, &truth_state(t), &self.site_c_n_e, &self.c_s_b, t_s);
        let p = &mut o.pad;
        for i in 0..3 {
            p.err_arcsec[i].push(k, t_s, row.err_arcsec[i]);
            p.bias_gyro_s_degph[i].push(k, t_s, row.bias_gyro_s_degph[i]);
        }
        p.vertical_bias_ug
            .push(k, t_s, st.bias_accel_vertical_mps2 / UG);
        p.vz_mmps.push(k, t_s, st.vz_mps * 1e3);
        if p.last.is_none_or(|l| l.t_s <= t_s) {
            p.last = Some(row);
        }
    }

    fn new(sc: &Scenario) -> Builder {
        let dt_s = sc.dt_s();
        let liftoff = sc.pad_samples();
        let end = liftoff + sc.flight_samples();
        let fine0 = sc.coarse_samples();
        // the smoothed traces' window: 1 s of samples
        let second = (1.0 / dt_s).round().max(1.0) as u64;
        Builder {
            o: Outcome {
                handoff: None,
                handoffs: 0,
                truth_at_handoff: None,
                nav_first: None,
                nav_last: None,
                nav_states: 0,
                nav_breaks: 0,
                truth_at_nav_last: None,
                align_last: None,
                align_states: 0,
                fine_from: None,
                optical: 0,
                optical_last: None,
                imu_samples: 0,
                imu_last: None,
                truth_samples: 0,
                events: Vec::new(),
                events_total: 0,
                first_event: BTreeMap::new(),
                accounting: Accounting::new(),
                records: 0,
                segments: 0,
                truncation: None,
                trailing_bytes: 0,
                damaged_bytes: 0,
                ascent: None,
                tlm_detections: padnav_runtime::detect::Detections::new(
                    padnav_messages::status::ServiceId::Telemetry,
                ),
                pad: PadSeries {
                    err_arcsec: mean_lines3(fine0, liftoff, second),
                    bias_gyro_s_degph: lines3(fine0, liftoff),
                    vertical_bias_ug: Line::new(fine0, liftoff),
                    vz_mmps: Line::with_mean(fine0, liftoff, second),
                    last: None,
                },
                imu: ImuSeries {
                    gyro_counts: lines3(0, liftoff),
                    accel_counts: lines3(0, liftoff),
                    gyro_quantum_rad: 0.0,
                    accel_quantum_mps: 0.0,
                    samples: 0,
                    t_first_s: 0.0,
                    t_last_s: 0.0,
                    last_counts: ([0; 3], [0; 3]),
                },
                flight: FlightSeries {
                    altitude_km: Line::new(liftoff + 1, end),
                    speed_mps: Line::new(liftoff + 1, end),
                    specific_force_mps2: Line::new(liftoff + 1, end),
                    pos_err_m: lines3(liftoff + 1, end),
                    vel_err_mps: mean_lines3(liftoff + 1, end, second),
                    att_err_arcsec: mean_lines3(liftoff + 1, end, second),
                    compared: 0,
                    last_error: None,
                },
                flight_test: super::flight_test::FlightTest::new(
                    fine0,
                    liftoff,
                    end,
                    dt_s,
                    Matrix3::from_fn(|i, j| sc.imu.mounting[i][j]),
                    sc.gps.rate_hz,
                ),
                liftoff_sample: liftoff,
                dt_s,
            },
            ring: TruthRing::new(),
            site_c_n_e: c_n_e(sc.site.lat_deg * DEG, sc.site.lon_deg * DEG),
            c_s_b: Matrix3::from_fn(|i, j| sc.imu.mounting[i][j]),
            first_imu: None,
            last_pad_imu: None,
            last_truth_flight: None,
            watch: crate::faults::RecordingWatch::default(),
            pending_nav: std::collections::VecDeque::new(),
            pending_align: std::collections::VecDeque::new(),
            pending_handoff_truth: None,
            corr: None,
            ident: None,
            oem_samples: Vec::new(),
            oem_nav: Vec::new(),
            oem_truth: Vec::new(),
        }
    }

    fn since_liftoff(&self, k: u64) -> f64 {
        (k as f64 - self.o.liftoff_sample as f64) * self.o.dt_s
    }

    fn push(&mut self, topic: Topic, payload: &[u8], rec: &padnav_telemetry::reader::RecordRef) {
        // one CRC check of the message for every consumer of the record
        let intact = padnav_messages::raw_crc_ok(payload);
        self.watch.push_checked(topic, payload, intact);
        let o = &mut self.o;
        o.records += 1;
        o.accounting.push_checked(topic, payload, intact);
        if !intact {
            return;
        }
        match topic {
            Topic::SimTruth => {
                let Some(t) = rec.decode::<Truth>() else {
                    return;
                };
                o.truth_samples += 1;
                let k = t.header.sample_seq;
                if k > o.liftoff_sample && self.last_truth_flight.is_none_or(|l| k > l) {
                    self.last_truth_flight = Some(k);
                    let x = self.since_liftoff(k);
                    let f = &mut self.o.flight;
                    f.altitude_km.push(k, x, t.h_m / 1e3);
                    f.speed_mps.push(k, x, Vector3::from(t.v_ned_mps).norm());
                    f.specific_force_mps2
                        .push(k, x, Vector3::from(t.f_b_mps2).norm());
                }
                self.ring.put(t);
                if self.pending_handoff_truth == Some(k) {
                    self.pending_handoff_truth = None;
                    self.o.truth_at_handoff = Some(t);
                }
                if self.pending_nav.iter().any(|n| n.header.sample_seq == k) {
                    let (now, rest): (Vec<_>, Vec<_>) = self
                        .pending_nav
                        .drain(..)
                        .partition(|n| n.header.sample_seq == k);
                    self.pending_nav.extend(rest);
                    for n in now {
                        self.compare_nav(&n, &t);
                    }
                }
                if self.pending_align.iter().any(|a| a.header.sample_seq == k) {
                    let (now, rest): (Vec<_>, Vec<_>) = self
                        .pending_align
                        .drain(..)
                        .partition(|a| a.header.sample_seq == k);
                    self.pending_align.extend(rest);
                    for a in now {
                        self.compare_align(&a, &t);
                    }
                }
            }
            Topic::ImuSamples => {
                let Some(s) = rec.decode::<ImuSample>() else {
                    return;
                };
                let k = s.header.seq;
                o.imu_samples += 1;
                o.imu_last = Some(o.imu_last.map_or(k, |l| l.max(k)));
                if k > o.liftoff_sample || self.last_pad_imu.is_some_and(|l| k <= l) {
                    return;
                }
                self.last_pad_imu = Some(k);
                let s0 = *self.first_imu.get_or_insert(s);
                let t = s.header.t_sample_ns as f64 * 1e-9;
                let im = &mut o.imu;
                if im.samples == 0 {
                    im.t_first_s = t;
                }
                im.samples += 1;
                im.t_last_s = t;
                let mut g = [0i64; 3];
                let mut a = [0i64; 3];
                for i in 0..3 {
                    g[i] = s.gyro_counts[i].wrapping_sub(s0.gyro_counts[i]);
                    a[i] = s.accel_counts[i].wrapping_sub(s0.accel_counts[i]);
                    im.gyro_counts[i].push(k, t, g[i] as f64);
                    im.accel_counts[i].push(k, t, a[i] as f64);
                }
                im.last_counts = (g, a);
                im.gyro_quantum_rad = s.gyro_quantum_rad;
                im.accel_quantum_mps = s.accel_quantum_mps;
            }
            Topic::AlignState => {
                let Some(st) = rec.decode::<AlignState>() else {
                    return;
                };
                o.align_states += 1;
                let k = st.header.sample_seq;
                if st.phase != AlignPhase::Coarse as u32 && o.fine_from.is_none() {
                    o.fine_from = Some(k);
                }
                o.align_last = Some(st);
                o.flight_test.push_align(&st);
                if st.phase == AlignPhase::Coarse as u32 {
                    return;
                }
                match self.ring.get(k).copied() {
                    Some(t) => self.compare_align(&st, &t),
                    None => {
                        if self.pending_align.len() == PENDING {
                            self.pending_align.pop_front();
                        }
                        self.pending_align.push_back(st);
                    }
                }
            }
            Topic::AlignHandoff => {
                let Some(h) = rec.decode::<AlignHandoff>() else {
                    return;
                };
                o.handoffs += 1;
                if o.handoff.is_none() {
                    let k = h.header.sample_seq;
                    o.truth_at_handoff = self.ring.get(k).copied();
                    if o.truth_at_handoff.is_none() {
                        self.pending_handoff_truth = Some(k);
                    }
                    o.handoff = Some(h);
                }
            }
            Topic::NavState => {
                let Some(n) = rec.decode::<NavState>() else {
                    return;
                };
                let k = n.header.sample_seq;
                match o.nav_last {
                    // a replacement re-publishes from its checkpoint: not new
                    Some(l) if k <= l.header.sample_seq => return,
                    Some(l) if k != l.header.sample_seq + 1 => o.nav_breaks += 1,
                    _ => {}
                }
                o.nav_states += 1;
                o.nav_first.get_or_insert(n);
                o.nav_last = Some(n);
                let ring = &self.ring;
                self.o.flight_test.push_nav(&n, &|k| ring.get(k).copied());
                let o = &mut self.o;
                if (o.nav_states - 1).is_multiple_of(padnav_telemetry::odm::OEM_EVERY as u64) {
                    self.oem_samples.push(k);
                    self.oem_nav.push(padnav_telemetry::odm::State::of_nav(&n));
                    self.oem_truth.push(None);
                }
                match self.ring.get(k).copied() {
                    Some(t) => self.compare_nav(&n, &t),
                    None => {
                        if self.pending_nav.len() == PENDING {
                            self.pending_nav.pop_front();
                        }
                        self.pending_nav.push_back(n);
                    }
                }
            }
            Topic::GpsFix => {
                if let Some(m) = rec.decode::<padnav_messages::GpsFix>() {
                    let ring = &self.ring;
                    self.o.flight_test.push_gps(&m, &|k| ring.get(k).copied());
                }
            }
            Topic::OpticalAzimuth => {
                if let Some(m) = rec.decode::<OpticalAzimuth>() {
                    o.optical += 1;
                    o.optical_last = Some(m);
                }
            }
            Topic::SequenceEvents => {
                let Some(e) = rec.decode::<SequenceEvent>() else {
                    return;
                };
                o.events_total += 1;
                o.first_event
                    .entry((e.kind, e.source))
                    .or_insert(e.header.sample_seq);
                if o.events.len() < MAX_EVENTS {
                    o.events.push(e);
                }
            }
            Topic::TimeCorrelation => {
                if let Some(c) = rec.decode::<padnav_messages::TimeCorrelation>() {
                    self.corr.get_or_insert(c);
                }
            }
            Topic::RunIdentity => {
                if let Some(i) = rec.decode::<padnav_messages::RunIdentity>() {
                    self.ident.get_or_insert(i);
                }
            }
            _ => {}
        }
    }
}

impl Outcome {
    /// An outcome with nothing in it (a run that left no recording).
    pub fn empty(sc: &Scenario) -> Outcome {
        Builder::new(sc).o
    }

    /// The outcome of an in-memory recording (tests, in-process runs).
    pub fn from_recording(rec: &Recording, sc: &Scenario) -> Outcome {
        let mut b = Builder::new(sc);
        b.o.segments = 1;
        for r in &rec.records {
            let Some(topic) = Topic::from_id(r.topic) else {
                continue;
            };
            let rr = padnav_telemetry::reader::RecordRef {
                topic: r.topic,
                flags: r.flags,
                t_recv_ns: r.t_recv_ns,
                payload: &r.payload,
            };
            b.push(topic, &r.payload, &rr);
        }
        b.o.truncation = rec.truncation.clone();
        b.o.trailing_bytes = rec.trailing_bytes as u64;
        b.finish()
    }

    /// Read every segment of the recording in `dir` once and keep what the run's products
    /// need. `None` when there is no recording at all (the recorder never wrote one).
    pub fn read(dir: &Path, sc: &Scenario) -> Result<Option<Outcome>> {
        Self::read_following(dir, sc, &|| true)
    }

    /// [`Outcome::read`] while the recording is still being written, in a thread: a fast
    /// run's products are then read during the mission, not after it (the default mission's
    /// 70 MB took 0.15 s after the run). It waits at the recording's end for more until
    /// `ended` is set (every service has exited: nothing more will be written); the result
    /// is the one [`Outcome::read`] gives after the run, from the same bytes.
    pub fn follow(
        dir: PathBuf,
        sc: Scenario,
        ended: Arc<AtomicBool>,
    ) -> std::io::Result<std::thread::JoinHandle<Result<Option<Outcome>>>> {
        std::thread::Builder::new()
            .name("outcome-follow".into())
            .spawn(move || Self::read_following(&dir, &sc, &|| ended.load(Ordering::Acquire)))
    }

    /// Every segment, each read up to its end once `ended()` holds or the next segment
    /// exists (its recorder died and a new one took over).
    fn read_following(
        dir: &Path,
        sc: &Scenario,
        ended: &(dyn Fn() -> bool + Sync),
    ) -> Result<Option<Outcome>> {
        let mut b = Builder::new(sc);
        let mut notes = Vec::new();
        // (segment, its truncation) — whether another segment follows is known at the end
        let mut truncations: Vec<(usize, String)> = Vec::new();
        let mut seg = 0;
        loop {
            let path = dir.join(padnav_telemetry::segment_file(seg));
            // the segment exists, or the run is over without it
            while !path.exists() {
                if ended() {
                    break;
                }
                std::thread::sleep(FOLLOW_POLL);
            }
            if !path.exists() {
                break;
            }
            let next = dir.join(padnav_telemetry::segment_file(seg + 1));
            let f = std::fs::File::open(&path)
                .with_context(|| format!("opening {}", path.display()))?;
            let finished = || ended() || next.exists();
            let follow = Follow { f, finished };
            let mut rd = match RecordReader::new(std::io::BufReader::with_capacity(1 << 16, follow))
            {
                Ok(r) => r,
                Err(e) => {
                    notes.push(format!("segment {seg} unreadable: {e}"));
                    seg += 1;
                    continue;
                }
            };
            b.o.segments += 1;
            while let Some(r) = rd
                .next_record()
                .with_context(|| format!("reading {}", path.display()))?
            {
                let Some(topic) = Topic::from_id(r.topic) else {
                    continue;
                };
                b.push(topic, r.payload, &r);
            }
            let st = rd.stats();
            b.o.trailing_bytes += st.trailing_bytes;
            b.o.damaged_bytes += st.skipped_bytes;
            if st.damaged > 0 {
                notes.push(format!(
                    "segment {seg}: {} damaged stretch(es), {} bytes skipped",
                    st.damaged, st.skipped_bytes
                ));
            }
            if let Some(t) = &st.truncation {
                truncations.push((seg, t.clone()));
            }
            seg += 1;
        }
        let n = seg;
        if n == 0 {
            return Ok(None);
        }
        for (seg, t) in truncations {
            if seg + 1 < n {
                notes.push(format!(
                    "segment {seg} ends early (its recorder was killed; segment {} follows): {t}",
                    seg + 1
                ));
            } else {
                notes.push(format!("segment {seg}: {t}"));
            }
        }
        b.o.truncation = (!notes.is_empty()).then(|| notes.join("; "));
        Ok(Some(b.finish()))
    }
}

/// How often a followed recording is looked at again at its end (a fast run writes it in
/// 64 KiB blocks, ~0.5 ms apart).
const FOLLOW_POLL: std::time::Duration = std::time::Duration::from_millis(2);

/// A file still being written: a read at its end waits for more, every [`FOLLOW_POLL`],
/// until `finished()` says nothing more will come (then one last read takes what came
/// before it said so).
struct Follow<F> {
    f: std::fs::File,
    finished: F,
}

impl<F: Fn() -> bool> std::io::Read for Follow<F> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        loop {
            let n = self.f.read(buf)?;
            if n > 0 || buf.is_empty() {
                return Ok(n);
            }
            if (self.finished)() {
                return self.f.read(buf);
            }
            std::thread::sleep(FOLLOW_POLL);
        }
    }
}

/// Everything a recording holds, decoded in memory: for tests and tools that look at every
/// state (the run's products use the bounded [`Outcome::read`]).
pub struct Decoded {
    pub handoff: Option<AlignHandoff>,
    /// nav/state by IMU sample, in order.
    pub nav: Vec<NavState>,
    /// sim/truth by IMU sample.
    pub truth: std::collections::HashMap<u64, Truth>,
    pub events: Vec<SequenceEvent>,
    pub accounting: Accounting,
}

/// Decode a whole in-memory recording (tests and tools).
pub fn decode(rec: &Recording) -> Decoded {
    let mut o = Decoded {
        handoff: None,
        nav: Vec::new(),
        truth: std::collections::HashMap::new(),
        events: Vec::new(),
        accounting: Accounting::new(),
    };
    for r in &rec.records {
        let Some(topic) = Topic::from_id(r.topic) else {
            continue;
        };
        if let Some(h) = r.decode::<AlignHandoff>() {
            o.handoff = Some(h);
        }
        if let Some(n) = r.decode::<NavState>() {
            o.nav.push(n);
        }
        if let Some(e) = r.decode::<SequenceEvent>() {
            o.events.push(e);
        }
        if let Some(t) = r.decode::<Truth>() {
            o.truth.insert(t.header.sample_seq, t);
        }
        o.accounting.push_raw(topic, &r.payload);
    }
    o
}
