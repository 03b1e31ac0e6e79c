//! `padnav service alignment` — the alignment process: a thin shell over [`crate::node`].

use crate::node::AlignSetup;
use anyhow::{Context, Result};
use padnav_runtime::shell;

/// The service process's body: `padnav service <name> …` runs it under the common shell
/// (`padnav_runtime::shell::run`); the caller's loader made its [`AlignSetup`] of the scenario.
pub fn run(args: &shell::Args<AlignSetup>) -> Result<()> {
    let bus = args.bus("align").context("creating the iceoryx2 node")?;
    let ckpts = args.checkpoints(padnav_messages::status::ServiceId::Alignment);
    let r = crate::node::run_with(&bus, &args.config, &args.plan, args.mode, &ckpts)?;
    tracing::info!(last = r.last_sample, detected = ?r.liftoff_detected_sample, "alignment done");
    if let Some(dir) = &args.out {
        r.faults
            .write(dir)
            .context("writing the alignment's fault account")?;
        // the alignment's own account of its handoff: independent of the recorder
        let v = serde_json::json!({
            "last_sample": r.last_sample,
            "liftoff_detected_sample": r.liftoff_detected_sample,
            "handoff": r.handoff.map(|h| serde_json::json!({
                "sample_seq": h.header.sample_seq,
                "status": h.header.status,
                "filter": h.filter,
                "c_b_n": h.c_b_n,
                "bias_gyro_b_radps": h.bias_gyro_b_radps,
                "bias_accel_vertical_mps2": h.bias_accel_vertical_mps2,
            })),
        });
        let p = dir.join(crate::HANDOFF_FILE);
        std::fs::write(&p, serde_json::to_string_pretty(&v)?)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
