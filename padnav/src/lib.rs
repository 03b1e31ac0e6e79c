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
