//! `[[faults]]`: the faults a scenario injects (ARCHITECTURE.md "Faults between services").
//!
//! Off unless asked: a scenario without `[[faults]]` entries and without `--fault` options
//! injects nothing. Each entry names a target, a kind, the kind's parameters and an optional
//! window of mission time (s since sensor power-on, the messages' `t_sample_ns`):
//!
//! ```toml
//! [[faults]]
//! target = "imu/samples"            # a topic; "imu/samples>navigation": only that subscriber
//! kind = "drop"
//! params = { p = 0.01, burst = 10 } # 1 % of the messages start a burst of 10 lost ones
//! start_s = 40.0                    # optional; default: from power-on
//! end_s = 400.0                     # optional; default: to the end of the run
//! ```
//!
//! The same on the command line: `--fault 'imu/samples:drop:p=0.01,burst=10,start_s=40,end_s=400'`
//! (`<target>:<kind>[:key=value,...]`, see [`FaultSpec::parse_cli`]).
//!
//! # Targets
//!
//! - a topic name (`padnav_messages::topics`): bus faults on every subscriber of the topic (applied on
//!   the publisher's side, after the bus stamped `seq`/`t_pub_ns` and sealed the CRC);
//! - `<topic>><subscriber>` (e.g. `imu/samples>navigation`): bus faults only that
//!   subscriber sees (applied on its receiving side);
//! - `imu`: sensor-level faults in the IMU model, before quantization;
//! - a service name ([`SERVICE_NAMES`]): process faults.
//!
//! # Kinds and their parameters
//!
//! Every bus kind but `delay` takes `p` (probability per message that an event starts, in
//! \[0, 1\], default 1: every message of the window) and `count` (most events of this fault
//! over the run, ≥ 1; default unlimited). A window is `start_s <= t < end_s`.
//!
//! | kind | target | parameters | effect |
//! |---|---|---|---|
//! | `drop` | topic | `p`, `burst` (messages per event, 1..=[`MAX_DROP_BURST`], default 1), `count` | each event loses `burst` consecutive messages (a started burst runs to its end, even past `end_s`) |
//! | `delay` | topic | `samples` (1..=[`MAX_DELAY_SAMPLES`]) or `ms` ((0, [`MAX_DELAY_MS`]] of mission time), exactly one | every message of the window is held back `samples` later messages, or until a message `ms` later in mission time |
//! | `duplicate` | topic | `p`, `count` | the message is sent twice (same `seq`) |
//! | `reorder` | topic | `p`, `depth` (1..=[`MAX_REORDER_DEPTH`], default 1), `count` | the message is held back and sent after `depth` later ones |
//! | `corrupt` | topic | `p`, `bits` (distinct bits flipped, 1..=[`MAX_CORRUPT_BITS`], default 1), `count` | bits of the sealed message flipped: the CRC check fails |
//! | `freeze` | topic | `p`, `duration_s` ([0, [`MAX_FREEZE_S`]], default 0 = one message), `count` | for `duration_s` from an event, messages keep their own header but carry the body of the last message before the event (re-sealed): a stuck producer |
//! | `nan` | topic | `p`, `field` (an `f64` field of the payload, or an array's name for any of its elements; default any `f64` field), `inf` (bool, default false: NaN; true: ±Inf), `count` | the field set to NaN or ±Inf, CRC re-sealed |
//! | `spike` | topic | `p`, `field` (an `f64` field or a `count` field, as for `nan`), `magnitude` (± this, in the field's unit) or `sigma` (1σ of a Gaussian, in the field's unit), exactly one; `count` | the value shifted, CRC re-sealed |
//! | `bias_step` | `imu` | `axis` (`x`/`y`/`z`/`all` of S, or 0..=2), `gyro_degph` (±[`MAX_GYRO_BIAS_STEP_DEGPH`]) or `accel_ug` (±[`MAX_ACCEL_BIAS_STEP_UG`]), exactly one | a bias added during the window |
//! | `stuck` | `imu` | `axis`, `sensor` (`gyro`/`accel`), optional `gyro_degps` / `accel_mps2` (the value it sticks at; default the axis's last output before the window) | the axis outputs a constant rate during the window |
//! | `saturation` | `imu` | `gyro_degps` ((0, [`MAX_GYRO_LIMIT_DEGPS`]]) and/or `accel_mps2` ((0, [`MAX_ACCEL_LIMIT_MPS2`]]) | per-axis outputs clipped to ±limit during the window; the sample's status gets `SATURATED` |
//! | `scale_step` | `imu` | `axis`, `gyro_ppm` or `accel_ppm` (±[`MAX_SCALE_STEP_PPM`]), exactly one | a scale-factor error added during the window |
//! | `kill` | service | `at_s` (mission time, s), `restart` (bool, default false), `restart_after_s` ([0, [`MAX_RESTART_AFTER_S`]], default 0, only with `restart = true`) | SIGKILL at `at_s`, restarted `restart_after_s` later; takes no `start_s`/`end_s` |
//!
//! # The module
//!
//! [`spec`]: an entry as written (TOML or `--fault`) and the CLI form's parser; [`model`]:
//! the typed fault; [`kinds`]: the table of kinds — each kind's name, target class and
//! parameter reader in one row; [`params`]: the parameter reader and the errors that name
//! an entry's keys.

mod kinds;
mod model;
mod params;
mod spec;

pub use model::{
    BiasStep, DelayBy, Fault, FaultKind, FaultTarget, ImuAxis, ImuSensor, SpikeSize, StuckAt,
};
pub use params::FaultParam;
pub use spec::{CampaignCase, FaultSpec};

use crate::ConfigError;

/// Service names a process fault or a directed bus fault may name.
pub const SERVICE_NAMES: [&str; 5] = [
    "sensor",
    "alignment",
    "navigation",
    "telemetry",
    "flightctl",
];
/// Services a `kill` may target: flightctl is the supervisor that carries the kill out.
pub const KILLABLE_SERVICES: [&str; 4] = ["sensor", "alignment", "navigation", "telemetry"];
/// Every fault kind, in the order of the table above (the names of [`kinds::KINDS`]).
pub const FAULT_KINDS: [&str; kinds::KINDS.len()] = kinds::names();

/// Longest drop burst: 1000 s of 100 Hz data, far beyond any recovery a receiver attempts.
pub const MAX_DROP_BURST: i64 = 100_000;
/// Longest delay in messages: 10 s at 100 Hz; the injector holds them in a fixed ring.
pub const MAX_DELAY_SAMPLES: i64 = 1000;
/// Longest delay in mission time: 1 s; at the highest IMU rate (1 kHz) 1000 messages,
/// within the injector's fixed ring (padnav-faults `MAX_HELD`).
pub const MAX_DELAY_MS: f64 = 1000.0;
/// Deepest reorder: 64 messages, 0.64 s at 100 Hz; the held messages sit in a fixed ring.
pub const MAX_REORDER_DEPTH: i64 = 64;
/// Most bits one corruption flips: 64; CRC-32 catches every error of up to 3 bits and the
/// injector re-draws in the 2⁻³² case a larger pattern would pass.
pub const MAX_CORRUPT_BITS: i64 = 64;
/// Longest single freeze: one hour of mission time, longer than any padnav run phase.
pub const MAX_FREEZE_S: f64 = 3600.0;
/// Largest gyro bias step: 10⁵ deg/h (28 deg/s), far outside any navigation-grade gyro.
pub const MAX_GYRO_BIAS_STEP_DEGPH: f64 = 1e5;
/// Largest accelerometer bias step: 10⁶ µg (1 g₀).
pub const MAX_ACCEL_BIAS_STEP_UG: f64 = 1e6;
/// Largest stuck gyro output: 10⁴ deg/s, beyond any strapdown gyro's range.
pub const MAX_STUCK_GYRO_DEGPS: f64 = 1e4;
/// Largest stuck accelerometer output: 10⁴ m/s² (~1000 g₀).
pub const MAX_STUCK_ACCEL_MPS2: f64 = 1e4;
/// Largest gyro saturation limit: 10⁴ deg/s (a limit above every rate the vehicle reaches).
pub const MAX_GYRO_LIMIT_DEGPS: f64 = 1e4;
/// Largest accelerometer saturation limit: 10⁴ m/s².
pub const MAX_ACCEL_LIMIT_MPS2: f64 = 1e4;
/// Largest scale-factor step: 10⁶ ppm (a 100 % error).
pub const MAX_SCALE_STEP_PPM: f64 = 1e6;
/// Longest wait before a restart: 10 minutes of mission time, a whole flight.
pub const MAX_RESTART_AFTER_S: f64 = 600.0;
/// Most events a `count` may allow: 10⁹ (unlimited is the default).
pub const MAX_EVENT_COUNT: i64 = 1_000_000_000;
/// Latest mission time a window or a kill may name when no run length is known: 10⁶ s.
pub const MAX_MISSION_TIME_S: f64 = 1e6;

/// Check every entry of a scenario (`origin` names it); `run_end_s` is the run's last
/// mission time, the latest `start_s`/`at_s` allowed.
pub fn validate_faults(
    faults: &[FaultSpec],
    origin: &str,
    run_end_s: f64,
) -> Result<(), ConfigError> {
    for (i, f) in faults.iter().enumerate() {
        f.check(&params::Label::Entry(i), origin, run_end_s)?;
    }
    Ok(())
}

/// The typed faults of a scenario, in entry order (index = position).
pub fn resolve_faults(faults: &[FaultSpec], origin: &str) -> Result<Vec<Fault>, ConfigError> {
    faults
        .iter()
        .enumerate()
        .map(|(i, f)| f.resolve(origin, i))
        .collect()
}
