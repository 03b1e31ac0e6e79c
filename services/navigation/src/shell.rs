//! `padnav service navigation` — the navigation process: a thin shell over [`crate::node`].

use anyhow::{Context, Result};
use padnav_flight::FlightSoftware;
use padnav_runtime::shell;

/// The service process's body: `padnav service <name> …` runs it under the common shell
/// (`padnav_runtime::shell::run`); the caller's loader made its flight configuration of the
/// scenario.
pub fn run(args: &shell::Args<FlightSoftware>) -> Result<()> {
    let bus = args.bus("nav").context("creating the iceoryx2 node")?;
    let ckpts = args.checkpoints(padnav_messages::status::ServiceId::Navigation);
    let r = crate::node::run_with(&bus, &args.config, &args.plan, args.mode, &ckpts)?;
    tracing::info!(first = ?r.first_integrated, last = r.last_integrated, "navigation done");
    if let (Some(dir), Some(f)) = (&args.out, &r.faults) {
        f.write(dir)
            .context("writing the navigation's fault account")?;
    }
    if let (Some(dir), Some(n)) = (&args.out, &r.last_state) {
        // the navigation's own account of its last state: independent of the recorder
        let v = serde_json::json!({
            "first_integrated_sample": r.first_integrated,
            "last_integrated_sample": r.last_integrated,
            "liftoff_detected_sample": r.liftoff_detected_sample,
            "last_state": {
                "sample_seq": n.header.sample_seq,
                "status": n.header.status,
                "r_e_m": n.r_e_m,
                "v_e_mps": n.v_e_mps,
                "c_b_e": n.c_b_e,
                "samples_integrated": n.samples_integrated,
                "samples_missing": n.samples_missing,
            },
        });
        let p = dir.join(crate::FINAL_STATE_FILE);
        std::fs::write(&p, serde_json::to_string_pretty(&v)?)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
