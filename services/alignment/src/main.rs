//! `padnav-align` — the alignment process: a thin shell over [`padnav_align::node`].

use anyhow::{Context, Result};
use padnav_bus::{ipc::IpcBus, RunId};
use padnav_runtime::shell;

fn main() {
    shell::main("align", run);
}

fn run(args: &shell::Args) -> Result<()> {
    let bus =
        IpcBus::new(RunId::new(&args.run_id)?, "align").context("creating the iceoryx2 node")?;
    let r = padnav_align::node::run(&bus, &args.scenario, args.mode)?;
    tracing::info!(last = r.last_sample, detected = ?r.liftoff_detected_sample, "alignment done");
    if let Some(dir) = &args.out {
        r.faults
            .write(dir)
            .context("writing the alignment's fault account")?;
    }
    Ok(())
}
