//! padnav — the operator's CLI library: subcommands, the in-process runners, outputs.
//!
//! `main.rs` only parses the command line and calls into here, so every runner is
//! reachable from the integration tests.

pub mod cli;
pub mod command;
pub mod faults;
pub mod flightctl;
pub mod montecarlo;
pub mod output;
pub mod pipeline;
pub mod report;
pub mod scenario;
pub mod summary;
