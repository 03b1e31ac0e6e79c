//! Latency and jitter of the 100 Hz loop, from the stamps every hop carries.
//!
//! Every message header carries `t_pub_ns` (publisher's clock at publish) and `t_in_ns`
//! (when the publisher had its input: the IMU sample's receive time for alignment and
//! navigation, the release deadline for the sensor in real time); telemetry adds its own
//! receive time. Joining the derived messages with the IMU sample of the same
//! `sample_seq` gives, in HDR histograms (`hdrhistogram`, 3 significant digits, 1 ns–100 s):
//!
//! | name | interval |
//! |---|---|
//! | `sensor wake-up lateness` | release deadline → IMU publish (real time only) |
//! | `sensor→alignment` | IMU publish → alignment receive |
//! | `sensor→navigation` | IMU publish → navigation receive |
//! | `sensor→telemetry` | IMU publish → telemetry receive |
//! | `alignment compute` | alignment receive → `align/state` publish |
//! | `navigation compute` | navigation receive → `nav/state` publish |
//! | `sensor→alignment publish` | IMU publish → `align/state` publish (end to end, pad) |
//! | `sensor→navigation publish` | IMU publish → `nav/state` publish (end to end, flight) |
//! | `sensor→navigation→telemetry` | IMU publish → telemetry receive of `nav/state` |
//!
//! plus the sensor's publish period (its error against the nominal period is the jitter),
//! and the deadline misses: samples whose release → last consumer's publish exceeds the
//! loop budget. Recording is allocation-free; all memory is taken in [`LatencyStats::new`].

use hdrhistogram::Histogram;
use padnav_messages::{AlignState, ImuSample, Message, NavState};
use serde::{Deserialize, Serialize};

/// The 100 Hz loop's budget: one IMU period (ARCHITECTURE.md, Latency).
pub const LOOP_BUDGET_NS: u64 = 10_000_000;
/// Largest value a histogram holds: 100 s; anything later is clamped there (and shows as max).
const MAX_TRACKABLE_NS: u64 = 100_000_000_000;
/// Significant digits of every histogram: 0.1 % resolution at any magnitude.
const SIGFIG: u8 = 3;
/// IMU samples remembered for the join: 20 s at 100 Hz, far beyond any live consumer's lag
/// (the subscriber buffers hold 512 samples).
const RING: usize = 2048;

/// The histograms, in report order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hop {
    SensorLateness = 0,
    SensorToAlignment,
    SensorToNavigation,
    SensorToTelemetry,
    AlignmentCompute,
    NavigationCompute,
    EndToEndAlignment,
    EndToEndNavigation,
    EndToEndTelemetry,
}

impl Hop {
    /// Every hop, in report order.
    pub const ALL: [Hop; 9] = [
        Hop::SensorLateness,
        Hop::SensorToAlignment,
        Hop::SensorToNavigation,
        Hop::SensorToTelemetry,
        Hop::AlignmentCompute,
        Hop::NavigationCompute,
        Hop::EndToEndAlignment,
        Hop::EndToEndNavigation,
        Hop::EndToEndTelemetry,
    ];
    /// The hop's name in reports and `latency.json`.
    pub const fn name(self) -> &'static str {
        match self {
            Hop::SensorLateness => "sensor wake-up lateness",
            Hop::SensorToAlignment => "sensor→alignment",
            Hop::SensorToNavigation => "sensor→navigation",
            Hop::SensorToTelemetry => "sensor→telemetry",
            Hop::AlignmentCompute => "alignment compute",
            Hop::NavigationCompute => "navigation compute",
            Hop::EndToEndAlignment => "sensor→alignment publish",
            Hop::EndToEndNavigation => "sensor→navigation publish",
            Hop::EndToEndTelemetry => "sensor→navigation→telemetry",
        }
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct ImuStamp {
    seq: u64,
    valid: bool,
    t_pub_ns: u64,
    t_in_ns: u64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Derived {
    seq: u64,
    valid: bool,
    t_in_ns: u64,
    t_pub_ns: u64,
    t_recv_ns: u64,
}

/// Which consumer a derived message comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Consumer {
    Alignment,
    Navigation,
}

/// Percentiles of one histogram, in µs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Percentiles {
    pub count: u64,
    pub min_us: f64,
    pub p50_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
    pub mean_us: f64,
    /// `[upper edge (µs), count]` buckets (logarithmic for latencies, linear for jitter).
    pub histogram: Vec<(f64, u64)>,
}

/// What [`LatencyStats::summary`] writes to `latency.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatencySummary {
    /// `fast` (the figures are queueing under back-pressure, not latency) or `realtime`.
    pub mode: String,
    pub budget_us: f64,
    /// Samples whose release → last consumer publish exceeded the budget (real time only).
    pub deadline_misses: u64,
    /// Samples joined end to end.
    pub joined: u64,
    /// Derived messages whose IMU sample never arrived at telemetry (not joined).
    pub unjoined: u64,
    pub hops: Vec<(String, Percentiles)>,
    /// Sensor publish period minus the nominal period (µs, signed).
    pub period_error: Option<Percentiles>,
}

/// The live latency statistics of a run.
pub struct LatencyStats {
    hist: Vec<Histogram<u64>>,
    period: Histogram<u64>,
    imu: Vec<ImuStamp>,
    pending: [Vec<Derived>; 2],
    last_imu: Option<(u64, u64)>,
    nominal_period_ns: u64,
    realtime: bool,
    deadline_misses: u64,
    joined: u64,
    unjoined: u64,
}

impl core::fmt::Debug for LatencyStats {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("LatencyStats")
            .field("joined", &self.joined)
            .field("deadline_misses", &self.deadline_misses)
            .finish_non_exhaustive()
    }
}

fn new_hist() -> Histogram<u64> {
    // bounds are constants within hdrhistogram's limits
    Histogram::new_with_bounds(1, MAX_TRACKABLE_NS, SIGFIG).expect("valid histogram bounds")
}

impl LatencyStats {
    /// `nominal_period_ns`: the IMU period; `realtime`: whether deadlines apply.
    pub fn new(nominal_period_ns: u64, realtime: bool) -> Self {
        LatencyStats {
            hist: Hop::ALL.iter().map(|_| new_hist()).collect(),
            period: new_hist(),
            imu: vec![ImuStamp::default(); RING],
            pending: [
                vec![Derived::default(); RING],
                vec![Derived::default(); RING],
            ],
            last_imu: None,
            nominal_period_ns,
            realtime,
            deadline_misses: 0,
            joined: 0,
            unjoined: 0,
        }
    }

    fn rec(&mut self, hop: Hop, from: u64, to: u64) {
        if from == 0 || to == 0 {
            return;
        }
        self.hist[hop as usize].saturating_record(to.saturating_sub(from).max(1));
    }

    /// An IMU sample as telemetry received it.
    pub fn push_imu(&mut self, s: &ImuSample, t_recv_ns: u64) {
        let h = s.header();
        if h.t_pub_ns == 0 {
            return;
        }
        if h.t_in_ns != 0 {
            self.rec(Hop::SensorLateness, h.t_in_ns, h.t_pub_ns);
        }
        self.rec(Hop::SensorToTelemetry, h.t_pub_ns, t_recv_ns);
        if let Some((seq, t)) = self.last_imu.filter(|_| self.realtime) {
            // the period is the pacer's in real time; in fast mode there is none
            if h.seq == seq + 1 && h.t_pub_ns > t {
                self.period.saturating_record(h.t_pub_ns - t);
            }
        }
        self.last_imu = Some((h.seq, h.t_pub_ns));
        let slot = (h.seq as usize) % RING;
        let stamp = ImuStamp {
            seq: h.seq,
            valid: true,
            t_pub_ns: h.t_pub_ns,
            t_in_ns: h.t_in_ns,
        };
        // a derived message that overtook its sample at telemetry's receive is joined now
        for c in [Consumer::Alignment, Consumer::Navigation] {
            let d = self.pending[c as usize][slot];
            if d.valid && d.seq == h.seq {
                self.pending[c as usize][slot].valid = false;
                self.join(c, &stamp, &d);
            }
        }
        self.imu[slot] = stamp;
    }

    /// An `align/state` as telemetry received it.
    pub fn push_align(&mut self, m: &AlignState, t_recv_ns: u64) {
        self.push_derived(Consumer::Alignment, m.header(), t_recv_ns);
    }

    /// A `nav/state` as telemetry received it.
    pub fn push_nav(&mut self, m: &NavState, t_recv_ns: u64) {
        self.push_derived(Consumer::Navigation, m.header(), t_recv_ns);
    }

    fn push_derived(&mut self, c: Consumer, h: &padnav_messages::Header, t_recv_ns: u64) {
        if h.t_pub_ns == 0 || h.t_in_ns == 0 {
            return;
        }
        let d = Derived {
            seq: h.sample_seq,
            valid: true,
            t_in_ns: h.t_in_ns,
            t_pub_ns: h.t_pub_ns,
            t_recv_ns,
        };
        let slot = (h.sample_seq as usize) % RING;
        let s = self.imu[slot];
        if s.valid && s.seq == h.sample_seq {
            self.join(c, &s, &d);
        } else {
            let p = &mut self.pending[c as usize][slot];
            if p.valid {
                self.unjoined += 1;
            }
            *p = d;
        }
    }

    fn join(&mut self, c: Consumer, s: &ImuStamp, d: &Derived) {
        self.joined += 1;
        let (hop, compute, e2e) = match c {
            Consumer::Alignment => (
                Hop::SensorToAlignment,
                Hop::AlignmentCompute,
                Hop::EndToEndAlignment,
            ),
            Consumer::Navigation => (
                Hop::SensorToNavigation,
                Hop::NavigationCompute,
                Hop::EndToEndNavigation,
            ),
        };
        self.rec(hop, s.t_pub_ns, d.t_in_ns);
        self.rec(compute, d.t_in_ns, d.t_pub_ns);
        self.rec(e2e, s.t_pub_ns, d.t_pub_ns);
        if c == Consumer::Navigation {
            self.rec(Hop::EndToEndTelemetry, s.t_pub_ns, d.t_recv_ns);
        }
        if self.realtime {
            let release = if s.t_in_ns != 0 {
                s.t_in_ns
            } else {
                s.t_pub_ns
            };
            if d.t_pub_ns.saturating_sub(release) > LOOP_BUDGET_NS {
                self.deadline_misses += 1;
            }
        }
    }

    /// Deadline misses so far.
    pub fn deadline_misses(&self) -> u64 {
        self.deadline_misses
    }

    /// The histogram of a hop.
    pub fn histogram(&self, hop: Hop) -> &Histogram<u64> {
        &self.hist[hop as usize]
    }

    /// The percentiles of every hop with data, and of the period error.
    pub fn summary(&self) -> LatencySummary {
        let unjoined = self.unjoined
            + self
                .pending
                .iter()
                .flat_map(|p| p.iter())
                .filter(|d| d.valid)
                .count() as u64;
        let hops = Hop::ALL
            .iter()
            .filter(|h| !self.hist[**h as usize].is_empty())
            .map(|h| {
                (
                    h.name().to_string(),
                    percentiles(&self.hist[*h as usize], 0),
                )
            })
            .collect();
        let period_error = (!self.period.is_empty())
            .then(|| percentiles(&self.period, self.nominal_period_ns as i64));
        LatencySummary {
            mode: if self.realtime { "realtime" } else { "fast" }.into(),
            budget_us: LOOP_BUDGET_NS as f64 / 1e3,
            deadline_misses: self.deadline_misses,
            joined: self.joined,
            unjoined,
            hops,
            period_error,
        }
    }
}

/// Percentiles in µs of `h` after subtracting `offset_ns` from every value.
pub fn percentiles(h: &Histogram<u64>, offset_ns: i64) -> Percentiles {
    let us = |v: u64| (v as i64 - offset_ns) as f64 / 1e3;
    let histogram = if offset_ns == 0 {
        // logarithmic buckets from 1 µs, ×1.25 each
        h.iter_log(1_000, 1.25)
            .map(|v| (us(v.value_iterated_to()), v.count_since_last_iteration()))
            .collect()
    } else {
        // linear buckets: ~100 across the recorded range
        let span = h.max().saturating_sub(h.min()).max(1);
        let step = (span / 100).max(1_000);
        h.iter_linear(step)
            .map(|v| (us(v.value_iterated_to()), v.count_since_last_iteration()))
            .collect()
    };
    Percentiles {
        count: h.len(),
        min_us: us(h.min()),
        p50_us: us(h.value_at_quantile(0.50)),
        p99_us: us(h.value_at_quantile(0.99)),
        p999_us: us(h.value_at_quantile(0.999)),
        max_us: us(h.max()),
        mean_us: h.mean() / 1e3 - offset_ns as f64 / 1e3,
        histogram,
    }
}

/// The one-screen table of a summary: hop, count, p50 / p99 / p99.9 / max (µs).
pub fn table(s: &LatencySummary) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{:<30} {:>8} {:>10} {:>10} {:>10} {:>10}",
        "latency (µs)", "count", "p50", "p99", "p99.9", "max"
    );
    let row = |o: &mut String, name: &str, p: &Percentiles| {
        let _ = writeln!(
            o,
            "{:<30} {:>8} {:>10.1} {:>10.1} {:>10.1} {:>10.1}",
            name, p.count, p.p50_us, p.p99_us, p.p999_us, p.max_us
        );
    };
    for (n, p) in &s.hops {
        row(&mut o, n, p);
    }
    if let Some(p) = &s.period_error {
        row(&mut o, "sensor period error", p);
    }
    if s.mode == "realtime" {
        let _ = writeln!(
            o,
            "deadline misses (release → last publish > {:.0} ms): {}",
            s.budget_us / 1e3,
            s.deadline_misses
        );
    } else {
        let _ = writeln!(
            o,
            "(fast mode: the hops are queueing under back-pressure, not latency; compute times hold)"
        );
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    fn imu(seq: u64, t_in: u64, t_pub: u64) -> ImuSample {
        let mut s = ImuSample::default();
        s.header.seq = seq;
        s.header.sample_seq = seq;
        s.header.t_in_ns = t_in;
        s.header.t_pub_ns = t_pub;
        s
    }
    fn nav(sample: u64, t_in: u64, t_pub: u64) -> NavState {
        let mut n = NavState::default();
        n.header.sample_seq = sample;
        n.header.t_in_ns = t_in;
        n.header.t_pub_ns = t_pub;
        n
    }

    /// Known stamps give known intervals whichever of the pair telemetry receives first;
    /// a sample over the budget is one deadline miss.
    #[test]
    fn joins_in_either_order_and_counts_misses() {
        let mut l = LatencyStats::new(10_000_000, true);
        let base = 1_000_000_000u64;
        for k in 0..100u64 {
            let rel = base + k * 10_000_000;
            let pub_ = rel + 20_000; // 20 µs late
            let nav_in = pub_ + 50_000; // 50 µs hop
            let nav_pub = nav_in + if k == 7 { 11_000_000 } else { 5_000 };
            if k % 2 == 0 {
                l.push_imu(&imu(k, rel, pub_), pub_ + 30_000);
                l.push_nav(&nav(k, nav_in, nav_pub), nav_pub + 40_000);
            } else {
                l.push_nav(&nav(k, nav_in, nav_pub), nav_pub + 40_000);
                l.push_imu(&imu(k, rel, pub_), pub_ + 30_000);
            }
        }
        let s = l.summary();
        assert_eq!(s.joined, 100);
        assert_eq!(s.unjoined, 0);
        assert_eq!(s.deadline_misses, 1);
        let get = |n: &str| &s.hops.iter().find(|(h, _)| h == n).unwrap().1;
        // 3 significant digits: within 0.1 %
        assert!((get("sensor→navigation").p50_us - 50.0).abs() < 0.05);
        assert!((get("sensor wake-up lateness").p50_us - 20.0).abs() < 0.02);
        assert!((get("navigation compute").p50_us - 5.0).abs() < 0.005);
        assert!((get("sensor→telemetry").max_us - 30.0).abs() < 0.03);
        let pe = s.period_error.unwrap();
        assert_eq!(pe.count, 99);
        assert!(pe.max_us.abs() < 10.0, "period error {pe:?}");
    }
}
