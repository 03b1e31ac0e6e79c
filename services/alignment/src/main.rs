//! `padnav-align` — the alignment process: a thin shell over [`padnav_align::node`].

use anyhow::{Context, Result};
use padnav_runtime::shell;

fn main() {
    shell::main("align", run);
}

fn run(args: &shell::Args) -> Result<()> {
    let bus = args.bus("align").context("creating the iceoryx2 node")?;
    let ckpts = args.checkpoints(padnav_messages::status::ServiceId::Alignment);
    let r = padnav_align::node::run_with(&bus, &args.scenario, args.mode, &ckpts)?;
    tracing::info!(last = r.last_sample, detected = ?r.liftoff_detected_sample, "alignment done");
    if let Some(dir) = &args.out {
        r.faults
            .write(dir)
            .context("writing the alignment's fault account")?;
    }
    Ok(())
}
