//! `padnav montecarlo [--scenario F] [--runs N] [--threads T] [--out DIR] [--seed S] [--pad-only] [--filter pi|pi-scheduled|kf]`:
//! a Monte Carlo campaign of the in-process pipeline ([`crate::montecarlo`]), with a progress
//! bar on a terminal; writes `<out>/runs.csv`, `<out>/stats.json` and `<out>/montecarlo.html`
//! (histograms as inline SVG) and prints the statistics table.

use crate::campaign::output::{print_stats, write_outputs};
use crate::campaign::{run_campaign, CampaignOptions};
use crate::cli::MonteCarloArgs;
use crate::scenario;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;

pub fn run(a: &MonteCarloArgs) -> Result<()> {
    let mut sc = scenario::load(
        a.scenario.as_deref(),
        scenario::DEFAULT_PAD,
        "built-in paper-sway-north",
    )?;
    if let Some(f) = a.filter {
        sc.alignment.filter = f.kind();
    }
    let name = a
        .scenario
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "built-in paper-sway-north".into());
    let threads = match a.threads {
        Some(t) => t,
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
    };
    let opts = CampaignOptions {
        runs: a.runs,
        threads,
        pad_only: a.pad_only,
        seed: a.seed,
        scenario_name: name,
    };
    let pb = if std::io::stderr().is_terminal() {
        let pb = ProgressBar::new(a.runs);
        pb.set_style(
            ProgressStyle::with_template(
                "{bar:40} {pos}/{len} runs  {elapsed_precise} elapsed, eta {eta}",
            )
            .context("progress bar template")?,
        );
        pb
    } else {
        ProgressBar::hidden()
    };
    let t0 = std::time::Instant::now();
    let campaign = run_campaign(&sc, &opts, &|| pb.inc(1))?;
    let wall_s = t0.elapsed().as_secs_f64();
    pb.finish_and_clear();
    print_stats(&campaign.stats);
    println!();
    println!(
        "{} runs on {} threads in {:.1} s wall time ({:.1} ms per run)",
        campaign.runs.len(),
        threads,
        wall_s,
        wall_s * 1e3 / campaign.runs.len() as f64
    );
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/montecarlo"));
    write_outputs(&out, &campaign)?;
    println!(
        "per-run results: {}\nstatistics: {}\nreport: {}",
        out.join("runs.csv").display(),
        out.join("stats.json").display(),
        out.join("montecarlo.html").display()
    );
    Ok(())
}
