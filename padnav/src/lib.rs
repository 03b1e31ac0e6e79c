//! padnav — the operator's CLI and everything behind it, in layers:
//!
//! - [`cli`]: every subcommand's arguments; [`command`]: one small file per subcommand,
//!   which imports the layers below and never another command (`main.rs` only parses the
//!   command line and calls into [`command`]);
//! - [`chain`]: the run's outcome decoded once, and the three ways to run the same service
//!   nodes (plain loop, threads, processes); [`flightctl`]: the sequencer;
//! - [`summary`]: a run's outcome in numbers and the one place the run folder's file names
//!   live; [`report`]: the run's page, from the decoded outcome;
//! - analyses of the same outcomes: [`pad`] (`align`), [`flight`] (`fly`, the error budget),
//!   [`replay`], [`campaign`] (Monte Carlo), [`matrix`] (the fault matrix), [`bare_hop`]
//!   (the transport's floor for `latency`), [`load`] (`latency --load`'s busy processes),
//!   [`tlm`] (recordings and packets as CSV);
//! - shared at the bottom: [`compare`] (error metrics), [`faults`] (the operator's view of
//!   fault injection), [`output`] (CSV and JSON files), [`scenario`] (loading).

pub mod bare_hop;
pub mod campaign;
pub mod chain;
pub mod cli;
pub mod command;
pub mod compare;
pub mod faults;
pub mod flight;
pub mod flightctl;
pub mod load;
pub mod matrix;
pub mod output;
pub mod pad;
pub mod replay;
pub mod report;
pub mod scenario;
pub mod summary;
pub mod tlm;

/// A reason a command is refused before anything starts (a bad scenario, a fault plan the
/// design cannot carry out, a bad option): the process exits with status 2 for it.
#[derive(Debug)]
pub struct Refused(pub String);

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Refused {}

pub mod verdict;

/// This build's identity: its version and a hash of the sources it was built from
/// (`build.rs`). `padnav` sets it as the process's identity at start, so every service
/// process reports it, and flightctl refuses a child of another build.
pub fn build_identity() -> padnav_runtime::build::BuildIdentity {
    let hash = u64::from_str_radix(env!("PADNAV_BUILD_HASH"), 16).unwrap_or(0);
    padnav_runtime::build::BuildIdentity::new(env!("CARGO_PKG_VERSION"), hash)
}
