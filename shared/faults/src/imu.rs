//! Sensor-level faults (target `imu`): applied to one sample's measured increments in the
//! sensor frame S, after the IMU error model and before the AF converter's quantization.
//!
//! Where: `padnav-sensor`'s `SensorSim::next_sample`, between
//! `let (dth_s, dv_s) = self.model.measure(..)` and the quantizer pushes, for samples
//! `k ≥ 1` at `t_s = k·T`:
//!
//! ```text
//! let mut dth = [dth_s.x, dth_s.y, dth_s.z];
//! let mut dv = [dv_s.x, dv_s.y, dv_s.z];
//! let bits = imu_faults.apply(k as f64 * dt_s, dt_s, &mut dth, &mut dv);
//! ... quantize dth, dv ...
//! imu.header.status |= bits;   // before imu.seal()
//! ```
//!
//! Stages run in a fixed order whatever the entry order: `scale_step`, `bias_step`, `stuck`,
//! `saturation` (the physical chain: scale and bias errors are inside the sensor, a stuck
//! output replaces them, and the converter's range clips last).

use padnav_frames::units::{DEG, DEGPH, UG};
use padnav_messages::status;
use padnav_plan::faults::{BiasStep, ImuAxis, ImuSensor, StuckAt};
use padnav_plan::{ConfigError, Fault, FaultKind, FaultSpec, FaultTarget};

use crate::bus::{
    counters_in, kinds_of, reports_of, set_enabled_in, FaultCounters, FaultStage, Tally,
};
use crate::FaultReport;

/// What a `scale_step` or a `bias_step` does to each increment of the axes it selects.
#[derive(Debug, Clone, Copy)]
enum Step {
    /// Relative scale error added (ppm · 1e-6).
    Scale(f64),
    /// Bias added, rad/s (gyro) or m/s² (accel), over the sample's interval.
    Bias(f64),
}

impl Step {
    /// Increment `x` over `dt_s`, stepped.
    fn apply(self, x: f64, dt_s: f64) -> f64 {
        match self {
            Step::Scale(factor) => x * (1.0 + factor),
            Step::Bias(bias_si) => x + bias_si * dt_s,
        }
    }
}

enum ImuOp {
    /// `scale_step`, `bias_step`.
    Step {
        axes: [bool; 3],
        sensor: ImuSensor,
        step: Step,
    },
    Stuck {
        axes: [bool; 3],
        sensor: ImuSensor,
        /// Fixed rate in SI, or `None`: the last rate before the window.
        at_si: Option<f64>,
        /// The rate (SI) output while stuck.
        held: [f64; 3],
        /// The last rate (SI) that reached this stage outside the window.
        last: [f64; 3],
    },
    Saturation {
        gyro_radps: Option<f64>,
        accel_mps2: Option<f64>,
    },
}

struct ImuStage {
    tally: Tally,
    rank: u8,
    was_active: bool,
    op: ImuOp,
}

fn mask(axis: ImuAxis) -> [bool; 3] {
    [axis.includes(0), axis.includes(1), axis.includes(2)]
}

/// Each component `i` of `v` that the mask `axes` selects becomes `f(i, v[i])`.
fn on_axes(axes: &[bool; 3], v: &mut [f64; 3], f: impl Fn(usize, f64) -> f64) {
    for i in 0..3 {
        if axes[i] {
            v[i] = f(i, v[i]);
        }
    }
}

/// The `imu` faults of a scenario.
pub struct ImuFaults {
    stages: Vec<ImuStage>,
}

impl core::fmt::Debug for ImuFaults {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("ImuFaults")
            .field("stages", &kinds_of(&self.stages))
            .finish()
    }
}

impl ImuFaults {
    /// The faults of `faults` whose target is `imu` (a fault's index is its position).
    pub fn new(faults: &[FaultSpec]) -> Result<Self, ConfigError> {
        let mut stages = Vec::new();
        for (i, spec) in faults.iter().enumerate() {
            let f = spec.resolve("scenario", i)?;
            if let Some(s) = stage(i, &f) {
                stages.push(s);
            }
        }
        stages.sort_by_key(|s| s.rank);
        Ok(ImuFaults { stages })
    }

    /// No `imu` fault: `apply` changes nothing.
    pub fn is_empty(&self) -> bool {
        self.stages.is_empty()
    }

    /// Apply the faults active at mission time `t_s` (the sample's time, end of its
    /// interval) to one sample's increments in S over `dt_s` (> 0): integrated angle
    /// `dtheta_s_rad` and velocity `dv_s_mps`, changed in place. Returns the status bits to
    /// OR into the sample's header: [`status::SATURATED`] when a saturation clipped an axis.
    /// Allocation-free; a `dt_s` that is not positive and finite changes nothing.
    pub fn apply(
        &mut self,
        t_s: f64,
        dt_s: f64,
        dtheta_s_rad: &mut [f64; 3],
        dv_s_mps: &mut [f64; 3],
    ) -> u32 {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return 0;
        }
        let mut bits = 0;
        for s in &mut self.stages {
            let active = s.tally.active_at(t_s);
            let onset = active && !s.was_active;
            s.was_active = active;
            if onset {
                s.tally.counters.events += 1;
            }
            let touched = match &mut s.op {
                ImuOp::Step { axes, sensor, step } => {
                    if active {
                        let v = pick(*sensor, dtheta_s_rad, dv_s_mps);
                        on_axes(axes, v, |_, x| step.apply(x, dt_s));
                    }
                    active
                }
                ImuOp::Stuck {
                    axes,
                    sensor,
                    at_si,
                    held,
                    last,
                } => {
                    let v = pick(*sensor, dtheta_s_rad, dv_s_mps);
                    if onset {
                        *held = match at_si {
                            Some(x) => [*x; 3],
                            None => *last,
                        };
                    }
                    if active {
                        on_axes(axes, v, |i, _| held[i] * dt_s);
                    } else {
                        for i in 0..3 {
                            last[i] = v[i] / dt_s;
                        }
                    }
                    active
                }
                ImuOp::Saturation {
                    gyro_radps,
                    accel_mps2,
                } => {
                    let mut clipped = false;
                    if active {
                        if let Some(l) = gyro_radps {
                            clipped |= clip(dtheta_s_rad, *l * dt_s);
                        }
                        if let Some(l) = accel_mps2 {
                            clipped |= clip(dv_s_mps, *l * dt_s);
                        }
                    }
                    if clipped {
                        bits |= status::SATURATED;
                    }
                    clipped
                }
            };
            if touched {
                s.tally.counters.injected += 1;
            }
        }
        bits
    }

    /// Enable or disable fault `index`; `false` if it is not an `imu` fault here.
    pub fn set_enabled(&mut self, index: usize, on: bool) -> bool {
        set_enabled_in(&mut self.stages, index, on)
    }

    /// Counters of fault `index`: `events` = windows entered, `injected` = samples changed
    /// (for `saturation`: samples clipped on at least one axis).
    pub fn counters(&self, index: usize) -> Option<FaultCounters> {
        counters_in(&self.stages, index)
    }

    /// Every fault's counters, in stage order.
    pub fn report(&self) -> Vec<FaultReport> {
        reports_of(&self.stages)
    }
}

impl FaultStage for ImuStage {
    fn tally(&self) -> &Tally {
        &self.tally
    }

    fn set_enabled(&mut self, on: bool) {
        self.tally.enabled = on;
    }

    fn report(&self) -> FaultReport {
        self.tally
            .report("imu".to_string(), crate::bus::Withheld::default())
    }
}

fn pick<'a>(sensor: ImuSensor, g: &'a mut [f64; 3], a: &'a mut [f64; 3]) -> &'a mut [f64; 3] {
    match sensor {
        ImuSensor::Gyro => g,
        ImuSensor::Accel => a,
    }
}

/// Clip every component to ±`limit`; whether any was clipped.
fn clip(v: &mut [f64; 3], limit: f64) -> bool {
    let mut any = false;
    for x in v.iter_mut() {
        if x.abs() > limit {
            *x = limit.copysign(*x);
            any = true;
        }
    }
    any
}

fn stage(index: usize, f: &Fault) -> Option<ImuStage> {
    if f.target != FaultTarget::Imu {
        return None;
    }
    let (rank, op) = match &f.kind {
        FaultKind::ScaleStep { axis, sensor, ppm } => (
            0,
            ImuOp::Step {
                axes: mask(*axis),
                sensor: *sensor,
                step: Step::Scale(ppm * 1e-6),
            },
        ),
        FaultKind::BiasStep { axis, step } => {
            let (sensor, bias_si) = match step {
                BiasStep::GyroDegph(b) => (ImuSensor::Gyro, b * DEGPH),
                BiasStep::AccelUg(b) => (ImuSensor::Accel, b * UG),
            };
            (
                1,
                ImuOp::Step {
                    axes: mask(*axis),
                    sensor,
                    step: Step::Bias(bias_si),
                },
            )
        }
        FaultKind::Stuck { axis, sensor, at } => (
            2,
            ImuOp::Stuck {
                axes: mask(*axis),
                sensor: *sensor,
                at_si: match at {
                    StuckAt::Last => None,
                    StuckAt::GyroDegps(w) => Some(w * DEG),
                    StuckAt::AccelMps2(a) => Some(*a),
                },
                held: [0.0; 3],
                last: [0.0; 3],
            },
        ),
        FaultKind::Saturation {
            gyro_degps,
            accel_mps2,
        } => (
            3,
            ImuOp::Saturation {
                gyro_radps: gyro_degps.map(|w| w * DEG),
                accel_mps2: *accel_mps2,
            },
        ),
        _ => return None,
    };
    Some(ImuStage {
        tally: Tally::new(index, f),
        rank,
        was_active: false,
        op,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT_S: f64 = 0.01;

    fn faults(texts: &[&str]) -> ImuFaults {
        let specs: Vec<FaultSpec> = texts
            .iter()
            .map(|t| FaultSpec::parse_cli(t).unwrap())
            .collect();
        ImuFaults::new(&specs).unwrap()
    }

    /// A steady input: 10 deg/s on every gyro axis, specific force (9.8, 0.5, -0.2) m/s².
    fn input() -> ([f64; 3], [f64; 3]) {
        (
            [10.0 * DEG * DT_S; 3],
            [9.8 * DT_S, 0.5 * DT_S, -0.2 * DT_S],
        )
    }

    #[test]
    fn no_fault_changes_nothing() {
        let mut f = faults(&["imu/samples:drop", "navigation:kill:at_s=2"]);
        assert!(f.is_empty());
        let (mut g, mut a) = input();
        assert_eq!(f.apply(1.0, DT_S, &mut g, &mut a), 0);
        assert_eq!((g, a), input());
    }

    #[test]
    fn bias_step_adds_the_bias_in_its_window_only() {
        let mut f = faults(&["imu:bias_step:axis=y,gyro_degph=36,start_s=1,end_s=2"]);
        for (t, on) in [(0.99, false), (1.0, true), (1.5, true), (2.0, false)] {
            let (mut g, mut a) = input();
            f.apply(t, DT_S, &mut g, &mut a);
            let (g0, a0) = input();
            assert_eq!(a, a0);
            assert_eq!((g[0], g[2]), (g0[0], g0[2]));
            // 36 deg/h over 10 ms = 1e-4 deg
            let want = if on { 36.0 * DEGPH * DT_S } else { 0.0 };
            assert!((g[1] - g0[1] - want).abs() < 1e-18, "t = {t}");
        }
        assert_eq!(
            f.counters(0),
            Some(FaultCounters {
                events: 1,
                injected: 2
            })
        );
        let mut f = faults(&["imu:bias_step:axis=all,accel_ug=-500"]);
        let (mut g, mut a) = input();
        f.apply(0.5, DT_S, &mut g, &mut a);
        let (_, a0) = input();
        for i in 0..3 {
            assert!((a[i] - a0[i] + 500.0 * UG * DT_S).abs() < 1e-15);
        }
    }

    #[test]
    fn scale_step_scales_one_axis_by_ppm() {
        let mut f = faults(&["imu:scale_step:axis=x,accel_ppm=1000"]);
        let (mut g, mut a) = input();
        f.apply(0.0, DT_S, &mut g, &mut a);
        let (g0, a0) = input();
        assert_eq!(g, g0);
        assert!((a[0] / a0[0] - 1.001).abs() < 1e-12);
        assert_eq!(a[1..], a0[1..]);
    }

    #[test]
    fn stuck_holds_the_last_rate_or_the_given_value() {
        let mut f = faults(&["imu:stuck:axis=z,sensor=gyro,start_s=1"]);
        // the rate ramps; at 1 s the z gyro sticks at the rate of the sample before (0.99 s)
        let rate = |t: f64| (1.0 + t) * DEG;
        for k in 1..200 {
            let t = k as f64 * DT_S;
            let mut g = [rate(t) * DT_S; 3];
            let mut a = [0.0; 3];
            f.apply(t, DT_S, &mut g, &mut a);
            let want_z = if t < 1.0 { rate(t) } else { rate(0.99) };
            assert!((g[2] / DT_S - want_z).abs() < 1e-12, "t = {t}");
            assert!((g[0] / DT_S - rate(t)).abs() < 1e-12);
        }
        let mut f = faults(&["imu:stuck:axis=all,sensor=accel,accel_mps2=-3"]);
        let (mut g, mut a) = input();
        f.apply(0.0, DT_S, &mut g, &mut a);
        assert_eq!(g, input().0);
        assert!(a.iter().all(|v| (v / DT_S + 3.0).abs() < 1e-12));
    }

    #[test]
    fn saturation_clips_and_flags_the_sample() {
        let mut f = faults(&["imu:saturation:gyro_degps=5,accel_mps2=9,start_s=1"]);
        let (mut g, mut a) = input();
        assert_eq!(f.apply(0.5, DT_S, &mut g, &mut a), 0, "before the window");
        assert_eq!((g, a), input());
        let bits = f.apply(1.0, DT_S, &mut g, &mut a);
        assert_eq!(bits, status::SATURATED);
        for v in g {
            assert!((v / DT_S - 5.0 * DEG).abs() < 1e-12);
        }
        assert!((a[0] / DT_S - 9.0).abs() < 1e-12);
        assert_eq!(a[1..], input().1[1..], "within the limit: untouched");
        // nothing to clip: no flag, not counted
        let (mut g, mut a) = ([0.0; 3], [0.0; 3]);
        assert_eq!(f.apply(1.5, DT_S, &mut g, &mut a), 0);
        assert_eq!(f.counters(0).unwrap().injected, 1);
    }

    #[test]
    fn stages_run_in_physical_order_whatever_the_entry_order() {
        // saturation written first still clips the biased output
        let mut f = faults(&[
            "imu:saturation:gyro_degps=10.5",
            "imu:bias_step:axis=x,gyro_degph=7200",
        ]);
        let (mut g, mut a) = input();
        assert_eq!(f.apply(0.0, DT_S, &mut g, &mut a), status::SATURATED);
        assert!((g[0] / DT_S - 10.5 * DEG).abs() < 1e-12);
        let kinds: Vec<&str> = f.report().iter().map(|r| r.kind).collect();
        assert_eq!(kinds, ["bias_step", "saturation"]);
        // disabled: nothing happens
        assert!(f.set_enabled(0, false) && f.set_enabled(1, false));
        let (mut g, mut a) = input();
        assert_eq!(f.apply(0.0, DT_S, &mut g, &mut a), 0);
        assert_eq!((g, a), input());
    }
}
