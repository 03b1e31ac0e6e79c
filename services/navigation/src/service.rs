//! The message-level adapter: IMU samples and the alignment handoff in, `NavState` out.

use crate::covariance::{NavCovariance, NavSigmas, NoiseDensities};
use crate::mechanization::{NavSnapshot, Navigator};
use crate::params::{
    mat_from_rows, rows_from_mat, NavInit, NavParams, HANDOFF_ORTHONORMALITY_TOL,
    MAX_BODY_RATE_RADPS, MAX_CONSECUTIVE_IMPLAUSIBLE, MAX_SPECIFIC_FORCE_MPS2,
};
use nalgebra::{Matrix3, Vector3};
use padnav_flight::FlightSoftware;
use padnav_frames::earth::c_n_e;
use padnav_frames::units::DEG;
use padnav_messages::imu::{ImuDecoder, ImuIntake};
use padnav_messages::{status, AlignHandoff, Header, ImuSample, Intact, Message, NavState};

/// Errors of the navigation service. None is fatal: the service keeps waiting for a good
/// handoff (or keeps navigating from the first one).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NavError {
    #[error("handoff for IMU sample {sample_seq} rejected: checksum mismatch (stored {stored:#010x}, computed {computed:#010x})")]
    HandoffCorrupt {
        sample_seq: u64,
        stored: u32,
        computed: u32,
    },
    #[error("handoff for IMU sample {sample_seq} rejected: {what}")]
    HandoffImplausible { sample_seq: u64, what: &'static str },
    #[error("handoff for IMU sample {sample_seq} ignored: navigation already started from the handoff at sample {started_at}")]
    AlreadyStarted { sample_seq: u64, started_at: u64 },
}

/// Where the service is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NavPhase {
    /// On the pad: IMU samples go into the history ring.
    AwaitingHandoff,
    /// The handoff arrived before its own IMU sample: waiting for it.
    AwaitingSample,
    /// Navigating.
    Running,
}

/// Counters of the service (all monotonic).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct NavCounters {
    /// Every sample passed to `on_imu`.
    pub received: u64,
    /// Samples stored in the history ring before the handoff.
    pub buffered: u64,
    /// Ring entries overwritten because the ring was full.
    pub overwritten: u64,
    /// Samples at or before the handoff's sample, not integrated (normal on the pad).
    pub before_handoff: u64,
    /// Samples integrated (one `NavState` each).
    pub integrated: u64,
    /// Samples never seen between integrated ones, bridged by the cumulative counts.
    pub missing: u64,
    /// Number of such gaps.
    pub gaps: u64,
    pub duplicates: u64,
    pub out_of_order: u64,
    /// IMU samples with a bad CRC.
    pub corrupt: u64,
    /// Increments beyond the plausibility limits, rejected.
    pub implausible: u64,
    /// Samples with a pulse weight that is NaN, infinite or not positive, rejected.
    pub nonfinite: u64,
    /// Decoder re-referenced after `MAX_CONSECUTIVE_IMPLAUSIBLE` rejections (increment lost).
    pub rereferenced: u64,
    /// Increments lost at the start because the handoff's sample was not available.
    pub lost_at_handoff: u64,
    /// Handoffs rejected (checksum, contents).
    pub handoffs_rejected: u64,
    /// Handoffs after the first accepted one, ignored.
    pub handoffs_repeated: u64,
}

impl NavCounters {
    /// Count a sample the decoder gave no step for: a duplicate, a late, a corrupt or a
    /// non-finite one (the first sets the reference; an implausible one is counted by the
    /// integration's own test).
    fn count_refused(&mut self, intake: ImuIntake) {
        match intake {
            ImuIntake::Duplicate => self.duplicates += 1,
            ImuIntake::OutOfOrder => self.out_of_order += 1,
            ImuIntake::Corrupt => self.corrupt += 1,
            ImuIntake::NonFinite => self.nonfinite += 1,
            ImuIntake::First | ImuIntake::Implausible | ImuIntake::Step { .. } => {}
        }
    }
}

/// What `on_handoff` did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HandoffReport {
    /// The handoff's IMU sample (the state is valid at the end of its interval).
    pub sample_seq: u64,
    /// The sample the decoder references (`sample_seq` normally); `None` while waiting for it.
    pub start_seq: Option<u64>,
    /// Buffered samples integrated at once (catch-up), one `NavState` each.
    pub caught_up: u64,
    /// Increments lost because the handoff's sample was no longer (or never) available;
    /// non-zero means DEGRADED.
    pub samples_lost: u64,
}

/// Everything needed to resume the service after a restart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServiceSnapshot {
    pub nav: NavSnapshot,
    /// The last integrated IMU sample (the decoder's reference).
    pub last_sample: ImuSample,
    pub handoff_seq: u64,
    pub first_integrated_seq: Option<u64>,
    pub counters: NavCounters,
    /// Next `NavState` header sequence number.
    pub next_out_seq: u64,
    pub degraded: bool,
    /// The error covariance (`None`: not known, the handoff carried none).
    pub covariance: Option<NavCovariance>,
}

/// The navigation service logic (no I/O, no clock, no allocation after `new`).
#[derive(Debug, Clone)]
pub struct NavigationService {
    params: NavParams,
    /// Pre-handoff history, a fixed-capacity ring (allocated once in `new`).
    ring: Vec<ImuSample>,
    ring_start: usize,
    ring_len: usize,
    /// Newest sequence number accepted into the ring.
    ring_newest: Option<u64>,
    phase: NavPhase,
    handoff_seq: Option<u64>,
    navigator: Option<Navigator>,
    decoder: ImuDecoder,
    counters: NavCounters,
    first_integrated_seq: Option<u64>,
    out_seq: u64,
    degraded: bool,
    resumed: bool,
    consecutive_implausible: u32,
    /// The datasheet's white noises, for the covariance.
    noise: NoiseDensities,
    /// The error covariance from the handoff on (`None` before it, or if it carried none).
    covariance: Option<NavCovariance>,
    /// Its 1σ in the NED of the last propagation's position, published on every state.
    sigmas: NavSigmas,
}

impl NavigationService {
    /// From the flight software's configuration (see [`NavParams::from_flight`]): its
    /// datasheet's noise densities grow the covariance.
    pub fn new(fs: &FlightSoftware) -> NavigationService {
        let mut s = NavigationService::with_params(&NavParams::from_flight(fs));
        s.set_noise(noise_from_datasheet(&fs.datasheet));
        s
    }

    /// The white-noise densities the covariance grows with (default: none).
    pub fn set_noise(&mut self, noise: NoiseDensities) {
        self.noise = noise;
    }

    /// The error covariance (from the handoff on, if it carried one).
    pub fn covariance(&self) -> Option<&NavCovariance> {
        self.covariance.as_ref()
    }

    /// The 1σ figures the last state carried.
    pub fn sigmas(&self) -> NavSigmas {
        self.sigmas
    }

    /// From explicit parameters (history depth at least 1).
    pub fn with_params(p: &NavParams) -> NavigationService {
        let cap = p.history_depth.max(1);
        NavigationService {
            params: *p,
            ring: vec![ImuSample::default(); cap],
            ring_start: 0,
            ring_len: 0,
            ring_newest: None,
            phase: NavPhase::AwaitingHandoff,
            handoff_seq: None,
            navigator: None,
            decoder: ImuDecoder::new(),
            counters: NavCounters::default(),
            first_integrated_seq: None,
            out_seq: 0,
            degraded: false,
            resumed: false,
            consecutive_implausible: 0,
            noise: NoiseDensities {
                arw_rad_per_rts: 0.0,
                vrw_mps_per_rts: 0.0,
            },
            covariance: None,
            sigmas: NavSigmas::UNKNOWN,
        }
    }

    pub fn params(&self) -> &NavParams {
        &self.params
    }
    pub fn phase(&self) -> NavPhase {
        self.phase
    }
    pub fn counters(&self) -> NavCounters {
        self.counters
    }
    /// The first integrated IMU sample (handoff `sample_seq + 1` normally).
    pub fn first_integrated_seq(&self) -> Option<u64> {
        self.first_integrated_seq
    }
    /// The accepted handoff's IMU sample.
    pub fn handoff_seq(&self) -> Option<u64> {
        self.handoff_seq
    }
    /// The navigator, once the handoff is accepted.
    pub fn navigator(&self) -> Option<&Navigator> {
        self.navigator.as_ref()
    }
    /// Whether the output is flagged DEGRADED.
    /// Flag the solution degraded from now on (a restart found a gap longer than the
    /// sensor's history: the motion in it was integrated as one step).
    pub fn flag_degraded(&mut self) {
        self.degraded = true;
    }

    pub fn degraded(&self) -> bool {
        self.degraded
    }
    /// Samples currently held in the pre-handoff ring.
    pub fn buffered_len(&self) -> usize {
        self.ring_len
    }

    /// One IMU sample. Before the handoff it is kept in the history ring; after it, it is
    /// integrated and one sealed `NavState` is passed to `out` (none for a rejected sample).
    pub fn on_imu(&mut self, s: &ImuSample, out: &mut impl FnMut(&NavState)) {
        match Intact::check(s) {
            Some(s) => self.on_intact_imu(s, out),
            None => {
                self.counters.received += 1;
                self.counters.corrupt += 1;
            }
        }
    }

    /// [`NavigationService::on_imu`] of a sample whose CRC was checked already (by the
    /// node's topic watch: one check per sample).
    pub fn on_intact_imu(&mut self, s: Intact<'_, ImuSample>, out: &mut impl FnMut(&NavState)) {
        self.counters.received += 1;
        match self.phase {
            NavPhase::AwaitingHandoff => self.buffer(&s),
            NavPhase::AwaitingSample => self.await_sample(&s),
            NavPhase::Running => self.integrate(s, out),
        }
    }

    /// The alignment handoff: checked (CRC, contents), then navigation starts from it and
    /// integrates every buffered sample after its `sample_seq` at once (`out` receives their
    /// `NavState`s); later samples follow through `on_imu`.
    pub fn on_handoff(
        &mut self,
        h: &AlignHandoff,
        out: &mut impl FnMut(&NavState),
    ) -> Result<HandoffReport, NavError> {
        let sample_seq = h.header.sample_seq;
        if !h.crc_ok() {
            self.counters.handoffs_rejected += 1;
            return Err(NavError::HandoffCorrupt {
                sample_seq,
                stored: h.header.crc,
                computed: h.compute_crc(),
            });
        }
        if let Some(started_at) = self.handoff_seq {
            self.counters.handoffs_repeated += 1;
            return Err(NavError::AlreadyStarted {
                sample_seq,
                started_at,
            });
        }
        if let Err(what) = check_handoff(h) {
            self.counters.handoffs_rejected += 1;
            return Err(NavError::HandoffImplausible { sample_seq, what });
        }
        self.navigator = Some(Navigator::new(&NavInit::from_handoff(h), &self.params));
        self.handoff_seq = Some(sample_seq);
        self.covariance = handoff_covariance(h, self.noise);
        self.sigmas = match &self.covariance {
            Some(c) => c.sigmas(&c_n_e(h.lat_rad, h.lon_rad).transpose()),
            None => {
                tracing::warn!(
                    sample_seq,
                    "navigation: the handoff carries no usable covariance; 1σ unknown (infinite)"
                );
                NavSigmas::UNKNOWN
            }
        };

        let cap = self.ring.len();
        let first = (0..self.ring_len)
            .find(|&i| self.ring[(self.ring_start + i) % cap].header.seq >= sample_seq);
        let mut report = HandoffReport {
            sample_seq,
            start_seq: None,
            caught_up: 0,
            samples_lost: 0,
        };
        let own =
            first.filter(|&i| self.ring[(self.ring_start + i) % cap].header.seq == sample_seq);
        match (first, carried_sample(h)) {
            // the handoff's own sample is not here (lost, or not yet arrived) but the handoff
            // carries its counts: reference there, integrate every buffered sample after it
            (_, Some(s0)) if own.is_none() => {
                let after = first.unwrap_or(self.ring_len);
                self.counters.before_handoff += after as u64;
                self.start(&s0);
                report.start_seq = Some(sample_seq);
                report.caught_up = self.catch_up(after, out);
            }
            (None, _) => {
                self.counters.before_handoff += self.ring_len as u64;
                self.phase = NavPhase::AwaitingSample;
            }
            (Some(i), _) => {
                self.counters.before_handoff += i as u64;
                let s0 = self.ring[(self.ring_start + i) % cap];
                self.start(&s0);
                report.start_seq = Some(s0.header.seq);
                report.samples_lost = self.counters.lost_at_handoff;
                report.caught_up = self.catch_up(i + 1, out);
            }
        }
        self.ring_start = 0;
        self.ring_len = 0;
        Ok(report)
    }

    /// The state to resume from after a restart (`None` before navigation runs).
    pub fn snapshot(&self) -> Option<ServiceSnapshot> {
        let (nav, last, handoff_seq) = (
            self.navigator.as_ref()?,
            self.decoder.last()?,
            self.handoff_seq?,
        );
        if self.phase != NavPhase::Running {
            return None;
        }
        Some(ServiceSnapshot {
            nav: nav.snapshot(),
            last_sample: *last,
            handoff_seq,
            first_integrated_seq: self.first_integrated_seq,
            counters: self.counters,
            next_out_seq: self.out_seq,
            degraded: self.degraded,
            covariance: self.covariance,
        })
    }

    /// Resume from a snapshot: navigation continues from `snap.last_sample` (the cumulative
    /// counts bridge whatever was missed while down); outputs carry the RESUMED bit.
    pub fn resume(&mut self, snap: &ServiceSnapshot) {
        self.navigator = Some(Navigator::from_snapshot(&snap.nav, &self.params));
        self.decoder = ImuDecoder::starting_at(&snap.last_sample);
        self.handoff_seq = Some(snap.handoff_seq);
        self.first_integrated_seq = snap.first_integrated_seq;
        self.counters = snap.counters;
        self.out_seq = snap.next_out_seq;
        self.degraded = snap.degraded;
        self.covariance = snap.covariance;
        self.sigmas = match &self.covariance {
            Some(c) => {
                let sol = self.navigator.as_ref().map(|n| n.solution());
                match sol {
                    Some(sol) => c.sigmas(&(sol.c_b_n * sol.c_b_e.transpose())),
                    None => NavSigmas::UNKNOWN,
                }
            }
            None => NavSigmas::UNKNOWN,
        };
        self.resumed = true;
        self.consecutive_implausible = 0;
        self.ring_start = 0;
        self.ring_len = 0;
        self.phase = NavPhase::Running;
    }

    /// Integrate the ring's samples from index `from` on (at the handoff); returns how many
    /// were integrated. The ring holds only intact samples; the plain copies are checked
    /// again here, once, at the handoff, not on the 100 Hz path.
    fn catch_up(&mut self, from: usize, out: &mut impl FnMut(&NavState)) -> u64 {
        let before = self.counters.integrated;
        let cap = self.ring.len();
        for j in from..self.ring_len {
            let s = self.ring[(self.ring_start + j) % cap];
            if let Some(s) = Intact::check(&s) {
                self.integrate(s, out);
            }
        }
        self.counters.integrated - before
    }

    fn buffer(&mut self, s: &ImuSample) {
        let seq = s.header.seq;
        if let Some(newest) = self.ring_newest {
            if seq == newest {
                self.counters.duplicates += 1;
                return;
            }
            if seq < newest {
                self.counters.out_of_order += 1;
                return;
            }
        }
        let cap = self.ring.len();
        if self.ring_len == cap {
            self.ring[self.ring_start] = *s;
            self.ring_start = (self.ring_start + 1) % cap;
            self.counters.overwritten += 1;
        } else {
            self.ring[(self.ring_start + self.ring_len) % cap] = *s;
            self.ring_len += 1;
        }
        self.ring_newest = Some(seq);
        self.counters.buffered += 1;
    }

    fn await_sample(&mut self, s: &ImuSample) {
        let Some(h) = self.handoff_seq else { return };
        if s.header.seq < h {
            self.counters.before_handoff += 1;
            return;
        }
        self.start(s);
    }

    /// Reference the decoder at `s` (the handoff's sample, or the first one after it).
    fn start(&mut self, s: &ImuSample) {
        let h = self.handoff_seq.unwrap_or(s.header.seq);
        let lost = s.header.seq.saturating_sub(h);
        if lost > 0 {
            self.degraded = true;
            tracing::warn!(
                handoff_sample = h,
                start_sample = s.header.seq,
                lost,
                "navigation: the handoff's IMU sample is not available; starting later, DEGRADED"
            );
        }
        self.counters.lost_at_handoff = lost;
        self.decoder = ImuDecoder::starting_at(s);
        self.phase = NavPhase::Running;
    }

    fn integrate(&mut self, s: Intact<'_, ImuSample>, out: &mut impl FnMut(&NavState)) {
        if let (None, Some(h)) = (self.first_integrated_seq, self.handoff_seq) {
            // started from the counts the handoff carried, before its own sample came: that
            // sample is the reference itself, the ones before it are the pad's
            if s.header.seq <= h {
                if s.header.seq < h {
                    self.counters.before_handoff += 1;
                }
                return;
            }
        }
        let prev = self.decoder.last().copied();
        let intake = self.decoder.push_intact(s, |_, _, _| true);
        let ImuIntake::Step {
            dtheta_s_rad,
            dv_s_mps,
            intervals,
        } = intake
        else {
            self.counters.count_refused(intake);
            return;
        };
        let c_s_b = &self.params.c_s_b;
        let dtheta_b = c_s_b * Vector3::from(dtheta_s_rad);
        let dv_b = c_s_b * Vector3::from(dv_s_mps);
        let span_s = intervals as f64 * self.params.dt_s;
        // written so that NaN fails the test
        let plausible = dtheta_b.norm() <= MAX_BODY_RATE_RADPS * span_s
            && dv_b.norm() <= MAX_SPECIFIC_FORCE_MPS2 * span_s;
        if !plausible {
            self.counters.implausible += 1;
            self.consecutive_implausible += 1;
            if self.consecutive_implausible <= MAX_CONSECUTIVE_IMPLAUSIBLE {
                // keep the reference before the spike: the next good sample bridges it
                if let Some(p) = prev {
                    self.decoder = ImuDecoder::starting_at(&p);
                }
            } else {
                // a persistent jump: accept the new reference, lose the increment
                self.counters.rereferenced += 1;
                self.consecutive_implausible = 0;
                self.degraded = true;
                tracing::warn!(
                    sample = s.header.seq,
                    "navigation: IMU counts jumped beyond the plausibility limits; re-referenced, DEGRADED"
                );
            }
            return;
        }
        self.consecutive_implausible = 0;
        if intervals > 1 {
            self.counters.gaps += 1;
            self.counters.missing += intervals - 1;
        }
        let Some(nav) = self.navigator.as_mut() else {
            return;
        };
        nav.step(&dtheta_b, &dv_b, intervals);
        self.counters.integrated += 1;
        self.first_integrated_seq.get_or_insert(s.header.seq);

        let sol = nav.solution();
        if let Some(cov) = self.covariance.as_mut() {
            // the specific-force increment in E (the uncompensated one: the bias estimate's
            // 1e-3 m/s² against g is below the covariance's resolution)
            let dv_e = sol.c_b_e * dv_b;
            if cov.step(&dv_e, span_s, intervals, &sol.r_e_m, &sol.c_b_e) {
                self.sigmas = cov.sigmas(&(sol.c_b_n * sol.c_b_e.transpose()));
            }
        }
        let sg = &self.sigmas;
        let mut st = status::VALID | status::IN_FLIGHT | (s.header.status & status::SATURATED);
        if self.degraded {
            st |= status::DEGRADED;
        }
        if self.resumed {
            st |= status::RESUMED;
        }
        let mut m = NavState {
            header: Header {
                seq: self.out_seq,
                sample_seq: s.header.seq,
                t_sample_ns: s.header.t_sample_ns,
                t_pub_ns: 0,
                t_in_ns: 0,
                crc: 0,
                status: st,
            },
            r_e_m: sol.r_e_m.into(),
            v_e_mps: sol.v_e_mps.into(),
            c_b_e: rows_from_mat(&sol.c_b_e),
            lat_rad: sol.geodetic.lat_rad,
            lon_rad: sol.geodetic.lon_rad,
            h_m: sol.geodetic.h_m,
            v_ned_mps: sol.v_ned_mps.into(),
            rpy_rad: sol.rpy_rad.into(),
            samples_integrated: self.counters.integrated,
            samples_missing: self.counters.missing,
            pos_sigma_ned_m: sg.pos_ned_m.into(),
            vel_sigma_ned_mps: sg.vel_ned_mps.into(),
            att_sigma_ned_rad: sg.att_ned_rad.into(),
        };
        m.seal();
        self.out_seq += 1;
        out(&m);
    }
}

/// The handoff's own IMU sample, rebuilt from the counts the handoff carries (sealed, as
/// the sensor sent it, less the status bits); `None` when it carries none (pulse weights 0,
/// as a synthetic handoff) or they are not usable.
fn carried_sample(h: &AlignHandoff) -> Option<ImuSample> {
    let mut s = ImuSample {
        gyro_counts: h.imu_gyro_counts,
        accel_counts: h.imu_accel_counts,
        gyro_quantum_rad: h.imu_gyro_quantum_rad,
        accel_quantum_mps: h.imu_accel_quantum_mps,
        ..Default::default()
    };
    if !padnav_messages::imu::pulse_weights_ok(&s) {
        return None;
    }
    s.header.seq = h.header.sample_seq;
    s.header.sample_seq = h.header.sample_seq;
    s.header.t_sample_ns = h.header.t_sample_ns;
    s.header.status = status::VALID;
    s.seal();
    Some(s)
}

/// Contents check of a handoff whose CRC is good.
fn check_handoff(h: &AlignHandoff) -> Result<(), &'static str> {
    let c = mat_from_rows(&h.c_b_n);
    if !c.iter().all(|x| x.is_finite()) {
        return Err("attitude C_B^N is not finite");
    }
    let ortho = (c.transpose() * c - Matrix3::identity()).abs().max();
    if ortho.is_nan() || ortho > HANDOFF_ORTHONORMALITY_TOL || c.determinant() <= 0.0 {
        return Err("attitude C_B^N is not a rotation");
    }
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    if !finite(&h.bias_gyro_b_radps) || !finite(&h.bias_accel_b_mps2) {
        return Err("bias estimate is not finite");
    }
    if h.lat_rad.is_nan()
        || h.lat_rad.abs() > std::f64::consts::FRAC_PI_2
        || !h.lon_rad.is_finite()
        || !h.h_m.is_finite()
    {
        return Err("pad position is not a geodetic position");
    }
    Ok(())
}

/// The datasheet's ARW (deg/√h) and VRW (m/s/√h) in SI (rad/√s, m/s/√s): / 60 for √h.
pub fn noise_from_datasheet(d: &padnav_flight::Datasheet) -> NoiseDensities {
    NoiseDensities {
        arw_rad_per_rts: d.gyro_arw_deg_per_rthr * DEG / 60.0,
        vrw_mps_per_rts: d.accel_vrw_mps_per_rthr / 60.0,
    }
}

/// The handoff's covariance, if it carries one: every block finite and the attitude's
/// variances positive (a handoff from coarse alignment carries zeros: no claim).
fn handoff_covariance(h: &AlignHandoff, noise: NoiseDensities) -> Option<NavCovariance> {
    let blocks = [
        &h.p_att_rad2,
        &h.p_att_bg_rad2ps,
        &h.p_bg_rad2ps2,
        &h.p_att_ba_radmps2,
        &h.p_bg_ba_radmps3,
        &h.p_ba_m2ps4,
    ];
    let finite = blocks
        .iter()
        .all(|b| b.iter().flatten().all(|v| v.is_finite()));
    let claimed = (0..3).all(|i| h.p_att_rad2[i][i] > 0.0);
    (finite && claimed).then(|| NavCovariance::from_handoff(h, &c_n_e(h.lat_rad, h.lon_rad), noise))
}
