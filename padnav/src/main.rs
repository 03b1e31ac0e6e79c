//! `padnav` — the operator's CLI.

use padnav::{cli, command};

use clap::Parser;
use cli::{Cli, Command};

fn main() {
    let cli = Cli::parse();
    let filter = tracing_subscriber::EnvFilter::try_new(&cli.log)
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
    let result = match cli.command {
        Command::Run {
            scenario,
            fast: _,
            realtime,
            out,
            faults,
        } => command::run::run(scenario.as_deref(), realtime, out.as_deref(), &faults),
        Command::Align {
            scenario,
            filter,
            json,
            timeseries,
        } => command::align::run(
            scenario.as_deref(),
            filter,
            json.as_deref(),
            timeseries.as_deref(),
        ),
        Command::Fly(a) => command::fly::run(a),
        Command::Latency(a) => command::latency::run(&a),
        Command::Tlm(c) => command::tlm::run(&c),
        Command::BareHopSub(a) => command::latency::bare_hop_sub(&a),
        Command::BusyLoad { give_up_s } => padnav::load::busy_loop(give_up_s),
        Command::Montecarlo(a) => command::montecarlo::run(&a),
        Command::Faults(c) => command::faults::run(&c),
        Command::Replay {
            imu,
            initial,
            out,
            truth,
        } => command::replay::run(&imu, &initial, out.as_deref(), truth.as_deref()),
        Command::Observability {
            mounting,
            attitude_deg,
            lat_deg,
        } => command::observability::run(&mounting, &attitude_deg, lat_deg),
        Command::Gains {
            period_s,
            wn,
            damping,
            lpf_tau_s,
            k1,
            k2,
        } => command::gains::run(period_s, wn, damping, lpf_tau_s, k1, k2),
    };
    if let Err(e) = result {
        tracing::error!("{e:#}");
        eprintln!("padnav: {e:#}");
        std::process::exit(1);
    }
}
