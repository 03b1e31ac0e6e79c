//! Command-line definitions (INTERFACES.md "Command line").

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(
    name = "padnav",
    version,
    about = "Pad-to-orbit strapdown INS: Naro-1 PI fine alignment, ascent navigation, multi-process chain on iceoryx2"
)]
pub struct Cli {
    /// Log filter (tracing EnvFilter syntax), e.g. `info` or `padnav=debug`.
    #[arg(long, global = true, default_value = "warn")]
    pub log: String,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FilterArg {
    Pi,
    /// The PI loop with scheduled gains.
    #[value(name = "pi-scheduled")]
    PiScheduled,
    Kf,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The whole chain as separate processes on iceoryx2: pad alignment, liftoff, flight.
    Run {
        /// Scenario file (TOML); default: the built-in Naro-1 mission.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// As fast as possible, lossless (the default).
        #[arg(long, conflicts_with = "realtime")]
        fast: bool,
        /// The sensor paces 100 Hz with absolute deadlines.
        #[arg(long)]
        realtime: bool,
        /// Output folder; each run writes into `<out>/<run-id>/` (default `out`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Inject a fault, `target:kind[:key=value,...]` (repeatable; added to the
        /// scenario's `[[faults]]`), e.g. `imu/samples:drop:p=0.01,burst=10`.
        #[arg(long = "fault", value_name = "SPEC")]
        faults: Vec<String>,
    },
    /// Recordings and live CCSDS packets: decode to CSV, sequence accounting.
    #[command(subcommand)]
    Tlm(crate::command::tlm::TlmCommand),
    /// A real-time run of the chain for N seconds beside a bare iceoryx2 hop: latencies and ratios.
    Latency(crate::command::latency::LatencyArgs),
    /// The bare iceoryx2 hop's subscriber process (started by `padnav latency`).
    #[command(hide = true)]
    BareHopSub(crate::command::latency::BareHopSubArgs),
    /// Pad phase only, in one process: coarse + fine alignment, printed table, JSON and CSV.
    Align {
        /// Scenario file (TOML); default: the built-in paper sway-north case.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Override `[alignment] filter`.
        #[arg(long, value_enum)]
        filter: Option<FilterArg>,
        /// Write the summary JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write the per-sample time series CSV here.
        #[arg(long)]
        timeseries: Option<PathBuf>,
    },
    /// Pad + flight in one process: alignment, liftoff handoff, ascent navigation, errors and orbit.
    Fly(FlyArgs),
    /// Monte Carlo campaign of the in-process pipeline: per-run CSV, statistics, HTML histograms.
    Montecarlo(crate::command::montecarlo::MonteCarloArgs),
    /// Fault injection: the standard fault matrix.
    #[command(subcommand)]
    Faults(crate::command::faults::FaultsCommand),
    /// Navigation on a recorded IMU file from a known initial state.
    Replay {
        /// IMU increments CSV (`t_s,dtheta_x_rad,…,dv_z_mps`, IMU frame).
        #[arg(long)]
        imu: PathBuf,
        /// Initial state TOML (`lat_deg`, `lon_deg`, `h_m`, `v_ned_mps`, `rpy_deg`, optional `mounting`, `t_s`).
        #[arg(long)]
        initial: PathBuf,
        /// Navigation output CSV.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Truth CSV (navigation columns) to compare against.
        #[arg(long)]
        truth: Option<PathBuf>,
    },
    /// Rank and null space of the 10-state alignment error model.
    Observability {
        /// `C_S^B` as nine numbers row by row, or `default` / `level` (identity).
        #[arg(long, default_value = "default")]
        mounting: String,
        /// Attitude of B in N: roll,pitch,yaw (deg).
        #[arg(
            long = "attitude-deg",
            default_value = "0,0,0",
            allow_hyphen_values = true
        )]
        attitude_deg: String,
        /// Latitude (deg).
        #[arg(long = "lat-deg", default_value_t = 34.43, allow_hyphen_values = true)]
        lat_deg: f64,
    },
    /// PI gain design, both directions.
    Gains {
        /// Natural period 2π/ωn (s).
        #[arg(long = "period-s", conflicts_with_all = ["wn", "k1", "k2"])]
        period_s: Option<f64>,
        /// Natural frequency ωn (rad/s).
        #[arg(long, conflicts_with_all = ["k1", "k2"])]
        wn: Option<f64>,
        /// Damping ratio ζ.
        #[arg(long, default_value_t = 0.7)]
        damping: f64,
        /// LPF time constant τ (s) on the error vector.
        #[arg(long = "lpf-tau-s", default_value_t = 0.0)]
        lpf_tau_s: f64,
        /// Analyse these gains instead of designing.
        #[arg(long, requires = "k2")]
        k1: Option<f64>,
        #[arg(long, requires = "k1")]
        k2: Option<f64>,
    },
}

/// `padnav fly` arguments.
#[derive(Debug, Args)]
pub struct FlyArgs {
    /// Scenario file (TOML); default: the built-in Naro-1 mission.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Navigation output CSV (one row per flight sample).
    #[arg(long = "nav-csv")]
    pub nav_csv: Option<PathBuf>,
    /// Truth CSV in the same columns.
    #[arg(long = "truth-csv")]
    pub truth_csv: Option<PathBuf>,
    /// Write the flight's IMU increments in the replay format (for `padnav replay`).
    #[arg(long = "imu-csv")]
    pub imu_csv: Option<PathBuf>,
    /// Write navigation's initial state (the handoff) in the replay `--initial` format.
    #[arg(long = "initial-out")]
    pub initial_out: Option<PathBuf>,
    /// Also run the error budget: each error source alone.
    #[arg(long)]
    pub budget: bool,
}
