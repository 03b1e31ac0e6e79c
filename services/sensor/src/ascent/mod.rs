//! Ascent truth generator: a Naro-1-like flight from liftoff to satellite separation.
//!
//! Face of the module (two halves: [`profile`], the sourced Naro-1 numbers and the program
//! functions of time; [`dynamics`], the RK4 state propagation that integrates them):
//! - [`Ascent::new`] starts from the pad truth at the liftoff sample; [`Ascent::step`] advances
//!   exactly one IMU interval and returns the true increments `∫ω_ib^B dt`, `∫f^B dt` over it
//!   and the truth at its end; [`Ascent::events`] is the (open-loop, fixed) event timeline and
//!   [`Ascent::phase`] the current flight phase.
//! - [`AscentProfile`] holds every thrust-acceleration and attitude-program number, with the
//!   Naro-1-like defaults of [`AscentProfile::naro1`] (each number carries its source or reason).
//!
//! Dynamics (this module's own; navigation has its own integration and gravity model and
//! shares only the `padnav-frames` constants and frame conversions):
//! - Translational state in **ECEF** (position, Earth-relative velocity), equations of motion
//!   `ṙ = v`, `v̇ = C_B^E f^B + g(r) − 2 ω_ie × v` with `g` the truth's own field
//!   ([`crate::gravity`]: EGM2008 zonal harmonics to degree 6 plus the centrifugal term by
//!   default, richer than the navigation's WGS-84 J2). No aerodynamic drag or lift: the
//!   specific force is the thrust acceleration along the nose (`−z_B`) only (a vacuum
//!   trajectory; Naro-1's dynamic pressure is gone above ~60 km and drag would only change
//!   the tuning of this open-loop profile, not what the navigation test exercises).
//! - Attitude: quaternion `q_B^E` integrated from the prescribed body rate `ω_eb^B(t)` of the
//!   program (relative to the Earth-fixed launch-site frame), `q̇ = ½ q ⊗ ω_eb^B`.
//! - Both are advanced together with classical RK4 at `flight.truth_rate_hz` (a whole multiple
//!   of the IMU rate). The IMU increments are two more RK4 states, `θ̇ = ω_ib^B =
//!   ω_eb^B + C_E^B ω_ie^E` and `u̇ = f^B`, reset at every IMU sample: the quadrature is the
//!   integrator itself (4th order; Simpson's rule on the substep for the time-only terms).
//!   `∫ω dt` is what a rate-integrating gyro outputs, not the rotation vector (navigation applies
//!   coning compensation).
//! - All program functions (thrust, body rates) are continuous with continuous first derivative
//!   and every breakpoint of the default profile falls on a truth substep, so RK4 keeps its
//!   order across them.
//!
//! No allocation and no I/O in [`Ascent::step`].

pub mod dynamics;
pub mod profile;

pub use crate::gravity::GravityModel;
pub use dynamics::Ascent;
pub use profile::{
    AscentProfile, FlightEvent, FlightEventKind, FlightPhase, ProgramState, RateSegment,
    RollProgram, ThrustStage, N_PITCH_SEGMENTS,
};
