//! The chain: its outcome decoded once ([`outcome`]), and the three ways to run the same
//! service nodes — the plain loop ([`plain`]: the step logic in one thread, for `align`,
//! `fly`, the error budget and Monte Carlo), threads on crossbeam ([`threads`]) and
//! processes on iceoryx2 ([`processes`]). The determinism test checks that all three give
//! byte-identical navigation states.

pub mod flight_test;
pub mod line;
pub mod outcome;
pub mod plain;
pub mod processes;
pub mod space;
pub mod threads;

pub use outcome::{decode, truth_state, ChainRun, Decoded, Outcome};
