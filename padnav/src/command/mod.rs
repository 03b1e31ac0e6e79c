//! One file per subcommand.
pub mod align;
pub mod campaign;
pub mod faults;
pub mod fly;
pub mod gains;
pub mod latency;
pub mod montecarlo;
pub mod observability;
pub mod replay;
pub mod run;
pub mod service;
pub mod tlm;
