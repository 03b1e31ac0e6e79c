//! A `padnav` of another build, for the test that flightctl refuses it: the same services,
//! started the same way (`foreign_build service <name> …`), but reporting another build
//! identity in their heartbeats — what a stale or separately installed executable does.
//! Use: `padnav run --service-exe navigation=target/debug/examples/foreign_build`.

use clap::Parser;
use padnav::cli::{Cli, Command};
use padnav_runtime::build::BuildIdentity;

/// A version and a hash no build of this tree has (build.rs hashes the sources).
const FOREIGN: (&str, u64) = ("0.0.1", 0x0bad_b111_d000_0001);

fn main() {
    padnav_runtime::build::set(BuildIdentity::new(FOREIGN.0, FOREIGN.1));
    let code = match Cli::parse().command {
        Command::Service(a) => padnav::command::service::run(&a).unwrap_or_else(|e| {
            eprintln!("foreign_build: {e:#}");
            2
        }),
        _ => {
            eprintln!("foreign_build: only `service <name> …` is served");
            2
        }
    };
    std::process::exit(code);
}
