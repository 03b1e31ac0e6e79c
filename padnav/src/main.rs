//! `padnav` — the operator's CLI, and every service of the chain (`padnav service <name>`).

use padnav::{cli, command};

use clap::Parser;
use cli::{Cli, Command};
use std::io::IsTerminal;

fn main() {
    padnav_runtime::build::set(padnav::build_identity());
    let cli = Cli::parse();
    let result: anyhow::Result<i32> = match cli.command {
        // a service sets up its own logging (PADNAV_LOG) and prints its own error line
        Command::Service(a) => command::service::run(&a),
        command => {
            let filter = tracing_subscriber::EnvFilter::try_new(&cli.log)
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
            tracing_subscriber::fmt()
                .with_env_filter(filter)
                .with_ansi(std::io::stderr().is_terminal())
                .with_writer(std::io::stderr)
                .init();
            dispatch(command)
        }
    };
    match result {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("padnav: {e:#}");
            let refused = e.downcast_ref::<padnav::Refused>().is_some()
                || e.downcast_ref::<padnav_config::ConfigError>().is_some();
            std::process::exit(if refused { 2 } else { 1 });
        }
    }
}

fn dispatch(command: Command) -> anyhow::Result<i32> {
    let ok = |r: anyhow::Result<()>| r.map(|()| 0);
    match command {
        Command::Run(a) => command::run::run(&a),
        Command::Service(a) => command::service::run(&a),
        Command::Align {
            scenario,
            filter,
            json,
            timeseries,
        } => ok(command::align::run(
            scenario.as_deref(),
            filter,
            json.as_deref(),
            timeseries.as_deref(),
        )),
        Command::Fly(a) => ok(command::fly::run(a)),
        Command::Latency(a) => command::latency::run(&a),
        Command::Tlm(c) => ok(command::tlm::run(&c)),
        Command::BareHopSub(a) => ok(command::latency::bare_hop_sub(&a)),
        Command::BusyLoad { give_up_s } => ok(command::latency::busy_load(give_up_s)),
        Command::Montecarlo(a) => ok(command::montecarlo::run(&a)),
        Command::Faults(c) => command::faults::run(&c),
        Command::Campaign(c) => ok(command::campaign::run(&c)),
        Command::Replay {
            imu,
            initial,
            out,
            truth,
        } => ok(command::replay::run(
            &imu,
            &initial,
            out.as_deref(),
            truth.as_deref(),
        )),
        Command::Observability {
            mounting,
            attitude_deg,
            lat_deg,
        } => ok(command::observability::run(
            &mounting,
            &attitude_deg,
            lat_deg,
        )),
        Command::Gains {
            period_s,
            wn,
            damping,
            lpf_tau_s,
            k1,
            k2,
        } => ok(command::gains::run(
            period_s, wn, damping, lpf_tau_s, k1, k2,
        )),
    }
}
