//! Real-time pacing: the bus's clock calls (`padnav_bus::clock`), named for the pacer, and
//! the phase plan that keeps the processes of a run off each other's instants.
//!
//! On two cores, two processes waking at the same instant delay each other (measured with
//! `padnav latency`: a second wake-up at the sample instant doubled the sensor → navigation
//! hop). So every periodic wake-up of a real-time run has its own place on one grid of
//! `CLOCK_MONOTONIC`, which all processes share:
//!
//! | who | period | phase |
//! |---|---|---|
//! | sensor release (the sample instant) | 10 ms | 0 |
//! | sensor compute of the next sample | 10 ms | −[`SENSOR_COMPUTE_LEAD_NS`] |
//! | telemetry's drain | 20 ms | [`TELEMETRY_DRAIN_PHASE`] |
//! | the other passive drain (navigation on the pad, alignment in flight) | 20 ms | [`SERVICE_DRAIN_PHASE`] |
//! | `padnav latency`'s bare hop | 10 ms | [`BARE_HOP_PHASE`] |

use core::time::Duration;

pub use padnav_bus::clock::{monotonic_ns, sleep_until_ns};

/// The sensor computes a sample this long before its instant (ns): the flight step takes
/// ~30 µs (10 truth steps of 2.9 µs, `cargo bench -p padnav-sensor`); 1 ms leaves room for a
/// late wake-up and stays clear of every other phase.
pub const SENSOR_COMPUTE_LEAD_NS: u64 = 1_000_000;
/// Telemetry drains 3 ms after a sample instant: the woken service (~10 µs of compute, a
/// wake-up of ~100 µs) is long done.
pub const TELEMETRY_DRAIN_PHASE: Duration = Duration::from_millis(3);
/// The other passive drain, 3 ms after the sample instant between telemetry's.
pub const SERVICE_DRAIN_PHASE: Duration = Duration::from_millis(13);
/// The bare hop of `padnav latency`: half a period from the sample instant, 2 ms from either
/// drain (a drain of two samples takes well under 1 ms).
pub const BARE_HOP_PHASE: Duration = Duration::from_millis(5);

/// Reduce this thread's timer slack to 1 ns (the default 50 µs dominates sleep lateness,
/// measured on these machines). Returns whether the kernel accepted it.
pub fn reduce_timer_slack() -> bool {
    padnav_bus::clock::set_timer_slack_ns(1).is_ok()
}

/// The first instant at or after `t_ns` with `t ≡ phase (mod period)` (ns, `CLOCK_MONOTONIC`).
/// A zero period returns `t_ns`.
pub fn next_on_grid_ns(t_ns: u64, period: Duration, phase: Duration) -> u64 {
    let p = period.as_nanos() as u64;
    if p == 0 {
        return t_ns;
    }
    let ph = phase.as_nanos() as u64 % p;
    let base = t_ns - t_ns % p + ph;
    if base >= t_ns {
        base
    } else {
        base + p
    }
}

/// A passive drain's sleep: until its next instant on the [`crate::limits::PASSIVE_DRAIN_PERIOD`]
/// grid at `phase` ([`TELEMETRY_DRAIN_PHASE`] or [`SERVICE_DRAIN_PHASE`]).
pub fn until_drain(phase: Duration) -> Duration {
    until_on_grid(crate::limits::PASSIVE_DRAIN_PERIOD, phase)
}

/// How long from now until the next instant of the grid (`period`, `phase`); at least 1 µs,
/// so a wait never degenerates into a spin.
pub fn until_on_grid(period: Duration, phase: Duration) -> Duration {
    let now = monotonic_ns();
    let next = next_on_grid_ns(now + 1_000, period, phase);
    Duration::from_nanos(next - now)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_instants_are_the_next_ones_with_the_phase() {
        let ms = Duration::from_millis;
        let p = ms(20);
        assert_eq!(next_on_grid_ns(0, p, ms(3)), 3_000_000);
        assert_eq!(next_on_grid_ns(3_000_000, p, ms(3)), 3_000_000);
        assert_eq!(next_on_grid_ns(3_000_001, p, ms(3)), 23_000_000);
        assert_eq!(
            next_on_grid_ns(1_000_019_999_999, p, ms(0)),
            1_000_020_000_000
        );
        // a phase of a whole period is phase 0
        assert_eq!(next_on_grid_ns(5, p, p), 20_000_000);
        assert_eq!(next_on_grid_ns(7, Duration::ZERO, ms(3)), 7);
        let d = until_on_grid(ms(10), ms(5));
        assert!(d >= Duration::from_micros(1) && d <= ms(10) + Duration::from_micros(1));
    }
}
