//! `padnav align --scenario F [--filter pi|pi-scheduled|kf] [--json F] [--timeseries F]`: the pad phase in one process.

use crate::chain::plain::{run_mission, HandoffSource};
use crate::cli::FilterArg;
use crate::output::write_json;
use crate::pad::{print_summary, summarize, write_timeseries};
use crate::scenario;
use anyhow::Result;
use std::path::Path;

pub fn run(
    path: Option<&Path>,
    filter: Option<FilterArg>,
    json: Option<&Path>,
    timeseries: Option<&Path>,
) -> Result<()> {
    let mut sc = scenario::load(path, scenario::DEFAULT_PAD, "built-in paper-sway-north")?;
    if let Some(f) = filter {
        sc.alignment.filter = f.kind();
    }
    // pad only
    sc.run.flight_duration_s = 0.0;
    let name = path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "built-in paper-sway-north".into());
    let out = run_mission(&sc, HandoffSource::Alignment, true)?;
    let pad = out
        .pad
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("no pad phase"))?;
    let s = summarize(&sc, &name, pad);
    print_summary(&s);
    if let Some(p) = timeseries {
        write_timeseries(p, &pad.rows)?;
        crate::say!("\ntime series: {}", p.display());
    }
    if let Some(p) = json {
        write_json(p, &s)?;
        crate::say!("summary: {}", p.display());
    }
    Ok(())
}
