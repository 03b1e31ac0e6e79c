//! `padnav montecarlo [--scenario F] [--runs N] [--threads T] [--out DIR] [--seed S] [--pad-only] [--filter pi|pi-scheduled|kf]`:
//! a Monte Carlo campaign of the in-process pipeline ([`crate::montecarlo`]), with a progress
//! bar on a terminal; writes `<out>/runs.csv`, `<out>/stats.json` and `<out>/montecarlo.html`
//! (histograms as inline SVG) and prints the statistics table. With `--shard K/N` it runs
//! only that shard's runs into a partial result folder (`crate::campaign::merge`).

use crate::campaign::merge::run_montecarlo_shard;
use crate::campaign::output::{print_stats, write_outputs};
use crate::campaign::{run_campaign, CampaignOptions};
use crate::cli::MonteCarloArgs;
use crate::scenario;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;

pub fn run(a: &MonteCarloArgs) -> Result<()> {
    let (mut sc, text) = scenario::load_with_text(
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
        let pb = ProgressBar::new(a.shard.map_or(a.runs, |s| {
            let r = s.range(a.runs);
            r.end - r.start
        }));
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
    if let Some(spec) = a.shard {
        let out = a.out.clone().unwrap_or_else(|| {
            PathBuf::from(format!("out/montecarlo-shard-{}-of-{}", spec.k, spec.n))
        });
        let m = run_montecarlo_shard(&sc, &text, &opts, spec, &out, &|| pb.inc(1))?;
        let wall_s = t0.elapsed().as_secs_f64();
        pb.finish_and_clear();
        let n = m.end_run - m.first_run;
        crate::say!(
            "shard {spec} of {}, {n} runs on {threads} threads in {wall_s:.1} s wall time ({:.1} ms per run)\nshard folder: {}",
            m.describe(),
            wall_s * 1e3 / n as f64,
            out.display()
        );
        return Ok(());
    }
    let campaign = run_campaign(&sc, &opts, &|| pb.inc(1))?;
    let wall_s = t0.elapsed().as_secs_f64();
    pb.finish_and_clear();
    print_stats(&campaign.stats);
    crate::say!();
    crate::say!(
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
    crate::say!(
        "per-run results: {}\nstatistics: {}\nreport: {}",
        out.join("runs.csv").display(),
        out.join("stats.json").display(),
        out.join("montecarlo.html").display()
    );
    Ok(())
}
