//! Command-line definitions (INTERFACES.md "Command line").

use clap::{Args, Parser, Subcommand, ValueEnum};
use padnav_config::WaitStrategy;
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

impl FilterArg {
    /// The filter the choice names.
    pub fn kind(self) -> padnav_config::FilterKind {
        match self {
            FilterArg::Pi => padnav_config::FilterKind::Pi,
            FilterArg::PiScheduled => padnav_config::FilterKind::PiScheduled,
            FilterArg::Kf => padnav_config::FilterKind::Kf,
        }
    }
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The whole chain as separate processes on iceoryx2: pad alignment, liftoff, flight.
    Run(RunArgs),
    /// Run one service of the chain in this process (flightctl starts each service as
    /// `padnav service <name> …`; see `padnav service <name> --help`).
    Service(ServiceArgs),
    /// Recordings and live CCSDS packets: decode to CSV, sequence accounting.
    #[command(subcommand)]
    Tlm(TlmCommand),
    /// A real-time run of the chain for N seconds beside a bare iceoryx2 hop: latencies and ratios.
    Latency(LatencyArgs),
    /// The bare iceoryx2 hop's subscriber process (started by `padnav latency`).
    #[command(hide = true)]
    BareHopSub(BareHopSubArgs),
    /// A busy background process at normal priority (started by `padnav latency --load`).
    #[command(hide = true)]
    BusyLoad {
        /// End after this long (s) if not killed first.
        #[arg(long = "give-up-s")]
        give_up_s: f64,
    },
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
    Montecarlo(MonteCarloArgs),
    /// Fault injection: the standard fault matrix, fault campaigns.
    #[command(subcommand)]
    Faults(FaultsCommand),
    /// Sharded campaigns: merge the shards' partial results.
    #[command(subcommand)]
    Campaign(CampaignCommand),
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
    /// Truth CSV in the same columns (velocity in the NED of the true position).
    #[arg(long = "truth-csv")]
    pub truth_csv: Option<PathBuf>,
    /// The frame of the navigation CSV's velocity columns: `own` = the local NED of the
    /// navigation's own position (INTERFACES.md); `truth` = the local NED of the true
    /// position at the same sample, so that the navigation CSV minus the truth CSV is the
    /// velocity error the summary reports.
    #[arg(long = "nav-velocity-frame", value_enum, default_value = "own")]
    pub nav_velocity_frame: VelocityFrame,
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

/// Which local NED a navigation CSV's velocity is resolved in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum VelocityFrame {
    /// The NED of the navigation's own position.
    Own,
    /// The NED of the true position at the same sample.
    Truth,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WaitArg {
    Event,
    Poll,
}

impl From<WaitArg> for WaitStrategy {
    fn from(w: WaitArg) -> Self {
        match w {
            WaitArg::Event => WaitStrategy::Event,
            WaitArg::Poll => WaitStrategy::Poll,
        }
    }
}

#[derive(Debug, Args)]
pub struct LatencyArgs {
    /// Length of the real-time run (s): the flight takes up to 540 s of it, the pad the rest
    /// (at least 10 s).
    #[arg(long, default_value_t = 60.0)]
    pub seconds: f64,
    /// How every service (and the bare subscriber) waits for its next sample.
    #[arg(long, value_enum, default_value = "event")]
    pub wait: WaitArg,
    /// Scenario file (TOML) whose durations are replaced; default: the built-in mission.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Output folder; the run writes into `<out>/<run-id>/` (default `out`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Busy background processes at normal priority for the run's length (0 = none).
    #[arg(long, default_value_t = 0)]
    pub load: usize,
    /// Every service and the bare hop at normal scheduling, memory not locked (to compare).
    #[arg(long = "no-rt")]
    pub no_rt: bool,
}

#[derive(Debug, Args)]
pub struct BareHopSubArgs {
    /// iceoryx2 service name of the bare hop.
    #[arg(long)]
    pub service: String,
    #[arg(long, value_enum)]
    pub wait: WaitArg,
    /// Its scheduling, a `padnav_runtime::realtime::Request` as JSON (the navigation's).
    #[arg(long)]
    pub scheduling: String,
}

#[derive(Debug, Subcommand)]
pub enum TlmCommand {
    /// Decode a recording or live UDP packets to CSV.
    Decode(DecodeArgs),
    /// Print the sequence accounting of a recording (received, gaps, duplicates, order).
    Stats {
        /// A recording (`recording.pnr`).
        recording: PathBuf,
    },
    /// Send one telecommand to a running `padnav run --realtime` (its uplink).
    Send(SendArgs),
}

#[derive(Debug, Args)]
pub struct SendArgs {
    /// The run's uplink, `ADDR:PORT` (`[uplink]`; `run/identity` in its downlink says the
    /// port).
    #[arg(long)]
    pub to: String,
    /// Packet sequence count (0..=16383).
    #[arg(long, default_value_t = 0)]
    pub seq: u16,
    /// The command: noop, fault_on, fault_off, optical_azimuth, countdown_hold,
    /// countdown_resume.
    pub command: String,
    /// Its arguments in order: fault_on/fault_off FAULT_INDEX; optical_azimuth AZIMUTH_RAD
    /// SIGMA_RAD.
    #[arg(allow_hyphen_values = true)]
    pub args: Vec<String>,
}

#[derive(Debug, Args)]
pub struct DecodeArgs {
    /// A recording (`recording.pnr`); or give `--udp`.
    #[arg(required_unless_present = "udp", conflicts_with = "udp")]
    pub recording: Option<PathBuf>,
    /// Listen for CCSDS space packets on `[ADDR:]PORT` (any interface unless ADDR is given;
    /// port 0: any free one, printed) until interrupted, or for `--seconds`; reports per
    /// APID the packets, gaps and missing packets, and the kernel's drops.
    #[arg(long)]
    pub udp: Option<String>,
    /// How long to listen with `--udp` (s); default: until Ctrl-C.
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Only this topic (`imu/samples`, `nav/state`, …).
    #[arg(long)]
    pub topic: Option<String>,
    /// Write CSV here: a file with `--topic`, else a folder with one `<topic>.csv` each.
    /// Without it, `--topic` prints to stdout.
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

/// `padnav montecarlo` arguments.
#[derive(Debug, clap::Args)]
pub struct MonteCarloArgs {
    /// Scenario file (TOML) with its `[montecarlo]` σ's; default: the built-in paper
    /// sway-north pad case. A scenario with a flight runs pad + flight per run.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Number of runs.
    #[arg(long, default_value_t = 100)]
    pub runs: u64,
    /// Worker threads; default: the machine's cores. Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output folder for runs.csv, stats.json and montecarlo.html (default `out/montecarlo`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Campaign seed; default: `[montecarlo] seed`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Pad phase only, even if the scenario has a flight.
    #[arg(long = "pad-only")]
    pub pad_only: bool,
    /// Override `[alignment] filter`.
    #[arg(long, value_enum)]
    pub filter: Option<FilterArg>,
    /// Run only shard K of N (1 ≤ K ≤ N): its block of run indices, written as a partial
    /// result folder (`runs.csv`, `scenario.toml`, `shard.json`; default
    /// `out/montecarlo-shard-K-of-N`) for `padnav campaign merge`. A run's seed depends only
    /// on the campaign seed and its index.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<crate::campaign::shard::ShardSpec>,
}

#[derive(Debug, clap::Subcommand)]
pub enum CampaignCommand {
    /// Merge the shard folders of one campaign (`montecarlo --shard`, `faults campaign
    /// --shard`) into the products of the single-machine campaign, byte for byte; a missing,
    /// duplicate or foreign shard is refused, named.
    Merge(MergeArgs),
}

#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The shard folders, every shard of the campaign once (any order).
    #[arg(required = true, value_name = "DIR")]
    pub shards: Vec<PathBuf>,
    /// Output folder for the merged products.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, clap::Subcommand)]
pub enum FaultsCommand {
    /// Run the standard fault set, each against the same fault-free run, and tabulate.
    Matrix(MatrixArgs),
    /// A fault campaign: every case (the scenario's `[[campaign]]` list, or the matrix's
    /// set) crossed with seeds and fault times, each against the fault-free run of its seed;
    /// shardable (`--shard K/N`, merged by `padnav campaign merge`).
    Campaign(FaultCampaignArgs),
    /// Switch a fault of a running `padnav run` on or off (a `control/command` to every
    /// service; the recording keeps it).
    Switch(SwitchArgs),
}

#[derive(Debug, clap::Args)]
pub struct SwitchArgs {
    /// The running run's folder (`<out>/run-…`, printed when the run starts).
    #[arg(long)]
    pub run: PathBuf,
    /// Index of the fault in the run's `[[faults]]` list (0 = the first; `--fault`
    /// options of `padnav run` come after the scenario's own entries).
    #[arg(long)]
    pub fault: usize,
    /// Switch it on.
    #[arg(long, conflicts_with = "off", required_unless_present = "off")]
    pub on: bool,
    /// Switch it off.
    #[arg(long)]
    pub off: bool,
}

#[derive(Debug, clap::Args)]
pub struct MatrixArgs {
    /// Scenario file (TOML); default: the built-in Naro-1 mission.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Output folder (default `out`); the runs and the matrix land in `<out>/faults-matrix/`.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct FaultCampaignArgs {
    /// Scenario file (TOML), with an optional `[[campaign]]` list of cases (`fault = "SPEC"`,
    /// optional `twin = "SPEC"`); default: the built-in Naro-1 mission and the matrix's set.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Seeds per case and fault time; seed j's `[run] seed` derives from the campaign seed
    /// and j only.
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// Move every fault to this mission time (s): a window's `start_s` (its end with it), a
    /// kill's `at_s` (repeatable: each case at each time); default: each case's own time.
    #[arg(long = "fault-time-s", value_name = "T")]
    pub fault_times_s: Vec<f64>,
    /// Campaign seed; default: the scenario's `[run] seed`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Run only shard K of N: its block of run indices, into a partial result folder.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<crate::campaign::shard::ShardSpec>,
    /// Output folder (default `out/faults-campaign`, or `out/faults-campaign-shard-K-of-N`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Keep every five-process run's folder (tens of MB each) under `<out>/runs`.
    #[arg(long = "keep-runs")]
    pub keep_runs: bool,
    /// Ignored (the five-process runs are sequential); accepted for the Slurm job script.
    #[arg(long, hide = true)]
    pub threads: Option<usize>,
}

/// `padnav run` arguments.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario file (TOML); default: the built-in Naro-1 mission.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// As fast as possible, lossless (the default).
    #[arg(long, conflicts_with = "realtime")]
    pub fast: bool,
    /// The sensor paces 100 Hz with absolute deadlines.
    #[arg(long)]
    pub realtime: bool,
    /// Output folder; each run writes into `<out>/<run-id>/` (default `out`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Inject a fault, `target:kind[:key=value,...]` (repeatable; added to the
    /// scenario's `[[faults]]`), e.g. `imu/samples:drop:p=0.01,burst=10`.
    #[arg(long = "fault", value_name = "SPEC")]
    pub faults: Vec<String>,
    /// Run the services with another `padnav` executable: `PATH` for every service or
    /// `NAME=PATH` for one (repeatable); default: this executable. A child of another build
    /// is refused.
    #[arg(long = "service-exe", value_name = "[NAME=]PATH")]
    pub service_exe: Vec<String>,
    /// Keep only the newest N run folders in the output folder (older `run-*` folders are
    /// removed after this run); default: keep every one.
    #[arg(long, value_name = "N")]
    pub keep: Option<usize>,
}

/// `padnav service` arguments: the service and its own arguments.
#[derive(Debug, Args)]
pub struct ServiceArgs {
    /// sensor | alignment | navigation | telemetry
    pub name: String,
    /// The service's arguments: `--run-id ID --scenario FILE [--mode fast|realtime]
    /// [--out DIR] [--resume]`.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub args: Vec<String>,
}
