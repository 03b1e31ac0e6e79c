//! padnav-nav — strapdown navigation in flight, from the alignment handoff.
//!
//! Face of the service (what the process shell wires to the bus):
//! - subscribes to `imu/samples` ([`ImuSample`](padnav_messages::ImuSample), 100 Hz) and
//!   `align/handoff` ([`AlignHandoff`](padnav_messages::AlignHandoff), once at liftoff);
//! - publishes `nav/state` ([`NavState`](padnav_messages::NavState)) once per integrated
//!   IMU sample: `header.sample_seq` = the IMU sample, `header.t_sample_ns` = its time,
//!   own `header.seq` from 0, status VALID | IN_FLIGHT, plus DEGRADED (handoff sample lost,
//!   counts re-referenced), RESUMED (restarted from a snapshot), SATURATED (from the IMU);
//!   `t_pub_ns` is left 0 for the shell to stamp (and re-seal);
//! - counts ([`NavCounters`]): received, buffered, overwritten, integrated, missing (gaps
//!   bridged by the cumulative counts), duplicates, out-of-order, corrupt, implausible,
//!   lost at the handoff, handoffs rejected/repeated;
//! - on the pad it keeps the last `history_depth` IMU samples in a preallocated ring, so
//!   that a late handoff loses nothing: navigation integrates every sample after the
//!   handoff's `sample_seq`.
//!
//! Layers: [`params`] (configuration, initial state, named limits) → [`mechanization`]
//! (the Earth-fixed strapdown [`Navigator`]) and [`covariance`] (its error covariance, grown
//! from the handoff's) → [`service`] (messages) ; [`orbit`] turns a
//! state into orbital elements. The mechanization shares only constants and frame
//! conversions (`padnav-frames`) with the truth generator, never dynamics code.

pub mod checkpoint;
pub mod covariance;
pub mod mechanization;
pub mod node;
pub mod orbit;
pub mod params;
pub mod service;
pub mod shell;

pub use covariance::{NavCovariance, NavSigmas, NoiseDensities};
pub use mechanization::{NavSnapshot, NavSolution, Navigator};
pub use orbit::{elements_from_ecef, OrbitalElements};
pub use params::{NavInit, NavParams, DEFAULT_HISTORY_DEPTH};

/// The navigation process's own account of its last state, beside the recording (JSON).
pub const FINAL_STATE_FILE: &str = "navigation.json";
pub use service::{
    HandoffReport, NavCounters, NavError, NavPhase, NavigationService, ServiceSnapshot,
};
