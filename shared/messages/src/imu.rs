//! Decoding the cumulative pulse counts of [`ImuSample`]s into increments.
//!
//! Every IMU consumer (alignment, navigation, telemetry) uses this one decoder, so the
//! rules for gaps, duplicates and reordering are the same everywhere:
//! - a gap of `n` missing samples yields one increment over `n + 1` intervals — the
//!   cumulative counts carry the whole integrated angle and velocity across it;
//! - a duplicate (same `seq` again) or an older sample is ignored and counted;
//! - a sample whose CRC does not match is rejected and counted.

use crate::{ImuSample, Intact};

/// What one pushed sample yields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ImuIntake {
    /// The first sample: it sets the reference counts, no increment yet.
    First,
    /// Increments in S since the previous accepted sample.
    Step {
        /// Integrated angle per S axis (rad).
        dtheta_s_rad: [f64; 3],
        /// Integrated velocity per S axis (m/s).
        dv_s_mps: [f64; 3],
        /// Number of nominal sample intervals covered (1 unless samples were lost).
        intervals: u64,
    },
    /// Same `seq` as an accepted sample: ignored.
    Duplicate,
    /// Older than the last accepted sample: ignored.
    OutOfOrder,
    /// CRC mismatch: rejected.
    Corrupt,
    /// A pulse weight is NaN, infinite or not positive: rejected.
    NonFinite,
    /// The increments failed the caller's plausibility test ([`ImuDecoder::push_checked`]):
    /// rejected, and the reference stays on the last accepted sample, so the next good
    /// sample's increment bridges it without losing integrated motion.
    Implausible,
}

/// Counters of a decoder.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ImuCounters {
    pub accepted: u64,
    /// Samples never seen between accepted ones (sum of gap lengths).
    pub missing: u64,
    /// Number of gaps.
    pub gaps: u64,
    pub duplicates: u64,
    pub out_of_order: u64,
    pub corrupt: u64,
    /// Pulse weights not finite and positive.
    pub nonfinite: u64,
    /// Increments refused by the plausibility test.
    pub implausible: u64,
    /// The reference moved onto an implausible sample after
    /// [`MAX_CONSECUTIVE_IMPLAUSIBLE`] in a row (a persistent jump: that increment is lost).
    pub rereferenced: u64,
}

/// Implausible samples in a row after which the decoder accepts the jump as its new
/// reference: 10 samples (0.1 s) is longer than any spike burst of a corrupted link, and a
/// persistent offset (a re-powered IMU) must not stop the consumer forever.
pub const MAX_CONSECUTIVE_IMPLAUSIBLE: u32 = 10;

/// WGS-84 earth rotation rate on the most exposed of three orthogonal axes (rad/s):
/// `ω_ie / √3` — however the IMU is mounted, one of its gyros sees at least this much.
const EARTH_RATE_MIN_AXIS_RADPS: f64 = 7.292_115e-5 / 1.732_050_807_568_877_2;

/// Shortest frozen window (s): half a second, longer than any dropout burst the link
/// faults model, at every sample rate.
pub const FROZEN_MIN_WINDOW_S: f64 = 0.5;

/// How long every count of a live IMU can stand still (s): the time the earth rate alone
/// needs to move the most exposed gyro channel by 2 pulses, `2 q / (ω_ie/√3)`, and at least
/// [`FROZEN_MIN_WINDOW_S`]. A window in time, not in samples, so a 1 kHz IMU is held to the
/// same physics as a 100 Hz one, and a coarse quantum gets the longer window it needs
/// (2″: 0.46 s → 0.5 s; 20″: 4.6 s).
pub fn frozen_window_s(gyro_quantum_rad: f64) -> f64 {
    (2.0 * gyro_quantum_rad / EARTH_RATE_MIN_AXIS_RADPS).max(FROZEN_MIN_WINDOW_S)
}

/// Whether both pulse weights of a sample are finite and positive (a NaN, an infinity or a
/// zero weight makes every increment meaningless).
pub fn pulse_weights_ok(s: &ImuSample) -> bool {
    let ok = |q: f64| q.is_finite() && q > 0.0;
    ok(s.gyro_quantum_rad) && ok(s.accel_quantum_mps)
}

/// Stateful decoder of cumulative counts.
#[derive(Debug, Clone, Default)]
pub struct ImuDecoder {
    last: Option<ImuSample>,
    counters: ImuCounters,
    consecutive_implausible: u32,
}

impl ImuDecoder {
    pub fn new() -> Self {
        Self::default()
    }

    /// A decoder whose reference is `sample` (e.g. navigation starting at the handoff's sample).
    pub fn starting_at(sample: &ImuSample) -> Self {
        ImuDecoder {
            last: Some(*sample),
            ..Default::default()
        }
    }

    /// The last accepted sample.
    pub fn last(&self) -> Option<&ImuSample> {
        self.last.as_ref()
    }

    pub fn counters(&self) -> ImuCounters {
        self.counters
    }

    /// Take one sample.
    pub fn push(&mut self, s: &ImuSample) -> ImuIntake {
        self.push_checked(s, |_, _, _| true)
    }

    /// Take one sample whose increments (angle, velocity in S, intervals) must pass
    /// `plausible`; a refused one leaves the reference where it was ([`ImuIntake::Implausible`]).
    pub fn push_checked(
        &mut self,
        s: &ImuSample,
        plausible: impl FnOnce(&[f64; 3], &[f64; 3], u64) -> bool,
    ) -> ImuIntake {
        match Intact::check(s) {
            Some(s) => self.push_intact(s, plausible),
            None => {
                self.counters.corrupt += 1;
                ImuIntake::Corrupt
            }
        }
    }

    /// [`ImuDecoder::push_checked`] of a sample whose CRC was checked already.
    pub fn push_intact(
        &mut self,
        s: Intact<'_, ImuSample>,
        plausible: impl FnOnce(&[f64; 3], &[f64; 3], u64) -> bool,
    ) -> ImuIntake {
        let s: &ImuSample = &s;
        if !pulse_weights_ok(s) {
            self.counters.nonfinite += 1;
            return ImuIntake::NonFinite;
        }
        let Some(prev) = self.last else {
            self.last = Some(*s);
            self.counters.accepted += 1;
            return ImuIntake::First;
        };
        let (seq, prev_seq) = (s.header.seq, prev.header.seq);
        if seq == prev_seq {
            self.counters.duplicates += 1;
            return ImuIntake::Duplicate;
        }
        if seq < prev_seq {
            self.counters.out_of_order += 1;
            return ImuIntake::OutOfOrder;
        }
        let intervals = seq - prev_seq;
        let mut dtheta_s_rad = [0.0; 3];
        let mut dv_s_mps = [0.0; 3];
        for i in 0..3 {
            // wrapping: a spiked count must not overflow; the plausibility test refuses it
            dtheta_s_rad[i] =
                s.gyro_counts[i].wrapping_sub(prev.gyro_counts[i]) as f64 * s.gyro_quantum_rad;
            dv_s_mps[i] =
                s.accel_counts[i].wrapping_sub(prev.accel_counts[i]) as f64 * s.accel_quantum_mps;
        }
        if !plausible(&dtheta_s_rad, &dv_s_mps, intervals) {
            self.counters.implausible += 1;
            self.consecutive_implausible += 1;
            // a sample with the reference's very counts (a frozen stream) is never a new
            // reference: when the counts move again, the increment from the reference
            // carries the whole interval
            let same = s.gyro_counts == prev.gyro_counts && s.accel_counts == prev.accel_counts;
            if self.consecutive_implausible <= MAX_CONSECUTIVE_IMPLAUSIBLE || same {
                return ImuIntake::Implausible;
            }
            // a persistent jump: take it as the new reference, the increment is lost
            self.counters.rereferenced += 1;
            self.consecutive_implausible = 0;
            self.last = Some(*s);
            return ImuIntake::Implausible;
        }
        self.consecutive_implausible = 0;
        if intervals > 1 {
            self.counters.gaps += 1;
            self.counters.missing += intervals - 1;
        }
        self.last = Some(*s);
        self.counters.accepted += 1;
        ImuIntake::Step {
            dtheta_s_rad,
            dv_s_mps,
            intervals,
        }
    }
}

/// Detection of a frozen IMU stream: fresh sequence numbers whose counts stopped changing
/// on every axis for longer than [`frozen_window_s`] of the stream's own pulse weight, in
/// sample time. Fed every new (in-order, CRC-good) sample, whatever the consumer then does
/// with it.
#[derive(Debug, Clone, Copy, Default)]
pub struct FreezeMonitor {
    last: Option<(u64, [i64; 3], [i64; 3])>,
    /// Sample time of the last sample whose counts changed (ns).
    changed_ns: i64,
    frozen: bool,
}

impl FreezeMonitor {
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether the stream is frozen now.
    pub fn frozen(&self) -> bool {
        self.frozen
    }

    /// How long the counts have stood still at the last sample (s).
    pub fn still_s(&self, s: &ImuSample) -> f64 {
        s.header.t_sample_ns.saturating_sub(self.changed_ns) as f64 * 1e-9
    }

    /// Feed one new sample; `Some(true)` when the stream has just been found frozen (its
    /// counts unchanged for longer than the window), `Some(false)` when it moves again.
    pub fn push(&mut self, s: &ImuSample) -> Option<bool> {
        let cur = (s.header.seq, s.gyro_counts, s.accel_counts);
        let Some((seq, g, a)) = self.last.replace(cur) else {
            self.changed_ns = s.header.t_sample_ns;
            return None;
        };
        if s.header.seq <= seq {
            self.last = Some((seq, g, a));
            return None;
        }
        if g != s.gyro_counts || a != s.accel_counts {
            self.changed_ns = s.header.t_sample_ns;
        }
        let now = self.still_s(s) >= frozen_window_s(s.gyro_quantum_rad) - 1e-9;
        if now != self.frozen {
            self.frozen = now;
            return Some(now);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Message;

    #[test]
    fn a_frozen_stream_is_found_at_the_limit_and_released_when_it_moves() {
        let mut m = FreezeMonitor::new();
        let mut onset = None;
        for k in 0..200u64 {
            // counts move until 100, stand still from 100 to 169, move again
            let c = if k < 100 {
                k as i64
            } else if k < 170 {
                100
            } else {
                k as i64
            };
            let r = m.push(&sample(k, c, c));
            if r == Some(true) {
                onset = Some(k);
            }
            if k == 170 {
                assert_eq!(r, Some(false));
            }
        }
        // 100 Hz, q = 1e-5 rad: the window is max(0.5 s, 2q/(ω_ie/√3) = 0.475 s) = 0.5 s;
        // the counts of sample 100 repeat from 101 on: 0.5 s after sample 100 is sample 150
        assert_eq!(onset, Some(150));
    }

    #[test]
    fn the_window_is_in_time_and_follows_the_quantum() {
        // 2″ (ALGORITHMS.md's gyro pulse weight): 0.46 s of earth rate → the 0.5 s floor
        let q2 = 2.0 / 206_264.806;
        assert_eq!(frozen_window_s(q2), FROZEN_MIN_WINDOW_S);
        // 20″: 2 pulses of ω_ie/√3 = 8.68″/s take 4.61 s
        let w = frozen_window_s(10.0 * q2);
        assert!((w - 4.608).abs() < 0.01, "{w}");
        // a live 1 kHz stream standing still 100 samples (0.1 s) between pulses is not frozen
        let mut m = FreezeMonitor::new();
        for k in 0..5_000u64 {
            let c = (k / 100) as i64;
            let mut s = sample(k, c, c);
            s.header.t_sample_ns = k as i64 * 1_000_000;
            s.seal();
            assert_ne!(m.push(&s), Some(true), "false alarm at sample {k}");
        }
    }

    fn sample(seq: u64, g: i64, a: i64) -> ImuSample {
        let mut s = ImuSample {
            gyro_counts: [g, 2 * g, -g],
            accel_counts: [a, 0, -a],
            gyro_quantum_rad: 1e-5,
            accel_quantum_mps: 1e-3,
            ..Default::default()
        };
        s.header.seq = seq;
        s.header.t_sample_ns = seq as i64 * 10_000_000;
        s.seal();
        s
    }

    #[test]
    fn a_gap_carries_the_whole_increment_and_is_counted() {
        let mut d = ImuDecoder::new();
        assert_eq!(d.push(&sample(0, 0, 0)), ImuIntake::First);
        assert!(matches!(
            d.push(&sample(1, 10, 5)),
            ImuIntake::Step { intervals: 1, .. }
        ));
        // samples 2..=4 lost
        match d.push(&sample(5, 50, 25)) {
            ImuIntake::Step {
                dtheta_s_rad,
                dv_s_mps,
                intervals,
            } => {
                assert_eq!(intervals, 4);
                assert!((dtheta_s_rad[0] - 40.0 * 1e-5).abs() < 1e-18);
                assert!((dtheta_s_rad[1] - 80.0 * 1e-5).abs() < 1e-18);
                assert!((dv_s_mps[2] + 20.0 * 1e-3).abs() < 1e-15);
            }
            other => panic!("{other:?}"),
        }
        let c = d.counters();
        assert_eq!((c.gaps, c.missing, c.accepted), (1, 3, 3));
    }

    #[test]
    fn duplicates_reordering_and_corruption_are_rejected_and_counted() {
        let mut d = ImuDecoder::new();
        d.push(&sample(0, 0, 0));
        d.push(&sample(2, 20, 10));
        assert_eq!(d.push(&sample(2, 20, 10)), ImuIntake::Duplicate);
        assert_eq!(d.push(&sample(1, 10, 5)), ImuIntake::OutOfOrder);
        let mut bad = sample(3, 30, 15);
        bad.gyro_counts[1] ^= 1 << 7;
        assert_eq!(d.push(&bad), ImuIntake::Corrupt);
        let c = d.counters();
        assert_eq!((c.duplicates, c.out_of_order, c.corrupt), (1, 1, 1));
        assert_eq!(d.last().map(|s| s.header.seq), Some(2));
    }
}

/// Specific force a vehicle on the pad never exceeds: 1 g plus sway (≤ 0.4 m/s² for the
/// paper's 1 cm at 1 Hz) stays below 1.1 g₀; Naro-1-like thrust at liftoff is ≥ 1.2 g₀.
pub const LIFTOFF_SPECIFIC_FORCE_MPS2: f64 = 1.1 * 9.806_65;
/// Samples the specific force must stay above the threshold: 0.1 s at 100 Hz rejects a
/// single spike or a corrupted sample.
pub const LIFTOFF_PERSISTENCE_SAMPLES: u32 = 10;

/// Liftoff confirmation from the accelerometers (sustained specific force above a
/// threshold), as flight software does beside the sequencer's command.
#[derive(Debug, Clone, Default)]
pub struct LiftoffDetector {
    decoder: ImuDecoder,
    run: u32,
    first_above: u64,
    detected: Option<u64>,
}

impl LiftoffDetector {
    pub fn new() -> Self {
        Self::default()
    }
    /// Feed one sample; returns the sample at which the sustained specific force began,
    /// once, when the persistence is reached.
    pub fn push(&mut self, s: &ImuSample, dt_s: f64) -> Option<u64> {
        if self.detected.is_some() {
            return None;
        }
        match Intact::check(s) {
            Some(s) => self.push_intact(s, dt_s),
            None => {
                // counted by the decoder as corrupt
                let _ = self.decoder.push(s);
                None
            }
        }
    }

    /// [`LiftoffDetector::push`] of a sample whose CRC was checked already.
    pub fn push_intact(&mut self, s: Intact<'_, ImuSample>, dt_s: f64) -> Option<u64> {
        if self.detected.is_some() {
            return None;
        }
        if let ImuIntake::Step {
            dv_s_mps,
            intervals,
            ..
        } = self.decoder.push_intact(s, |_, _, _| true)
        {
            let t = dt_s * intervals as f64;
            let f =
                (dv_s_mps[0] * dv_s_mps[0] + dv_s_mps[1] * dv_s_mps[1] + dv_s_mps[2] * dv_s_mps[2])
                    .sqrt()
                    / t;
            if f.is_finite() && f > LIFTOFF_SPECIFIC_FORCE_MPS2 {
                if self.run == 0 {
                    self.first_above = s.header.seq;
                }
                self.run += 1;
                if self.run >= LIFTOFF_PERSISTENCE_SAMPLES {
                    self.detected = Some(self.first_above);
                    return self.detected;
                }
            } else {
                self.run = 0;
            }
        }
        None
    }
    /// The detected liftoff sample, if any.
    pub fn detected(&self) -> Option<u64> {
        self.detected
    }
}
