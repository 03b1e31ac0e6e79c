//! `padnav campaign merge`: the shards of a campaign streamed, in run order, into the
//! products a single-machine campaign writes — the same bytes, since both feed the same
//! rows (whose floats round-trip exactly through the CSV) in the same order to the same
//! [`Summary`] and writers. Memory is one line and the fixed accumulators and bins, whatever
//! the number of runs.

use super::output::{parse_runs_csv_line, runs_csv_line, write_products, RUNS_HEADER};
use super::rows::{for_each_row, Merged};
use super::shard::{check_set, read_manifest, read_scenario, Manifest, ShardSpec};
use super::summary::Summary;
use super::{run_range, run_seed};
use crate::output::Csv;
use anyhow::{bail, Context, Result};
use padnav_config::{FilterKind, Scenario};
use std::path::{Path, PathBuf};

/// Merge the shard folders `dirs` into `out`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Merged> {
    let mut shards = Vec::with_capacity(dirs.len());
    for d in dirs {
        shards.push((d.clone(), read_manifest(d)?));
    }
    let shards = check_set(shards)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let out_c = out
        .canonicalize()
        .with_context(|| format!("resolving {}", out.display()))?;
    for (d, _) in &shards {
        if d.canonicalize().ok().as_deref() == Some(out_c.as_path()) {
            bail!(
                "--out {} is one of the shard folders: the merge would overwrite its rows",
                out.display()
            );
        }
    }
    let m0 = shards[0].1.clone();
    let text = read_scenario(&shards[0].0, &m0)?;
    for (d, m) in &shards[1..] {
        read_scenario(d, m)?;
    }
    let sc = Scenario::from_toml(&text, &m0.scenario)
        .with_context(|| format!("the scenario of shard {}", shards[0].0.display()))?;
    let mut merged = match m0.kind.as_str() {
        super::KIND => merge_montecarlo(&sc, &shards, out)?,
        super::faults::KIND => super::faults::merge(&sc, &shards, out)?,
        k => bail!("{}: a campaign of kind '{k}'", shards[0].0.display()),
    };
    merged.campaign = m0.campaign;
    Ok(merged)
}

fn merge_montecarlo(sc: &Scenario, shards: &[(PathBuf, Manifest)], out: &Path) -> Result<Merged> {
    let m0 = &shards[0].1;
    // the options the shards ran with (`--pad-only`, `--filter`) over the scenario's own
    let mut sc = sc.clone();
    let pad_only = [true, false]
        .into_iter()
        .find_map(|p| {
            [FilterKind::Pi, FilterKind::PiScheduled, FilterKind::Kf]
                .into_iter()
                .find(|f| options(p, *f) == m0.options)
                .map(|f| (p, f))
        })
        .map(|(p, f)| {
            sc.alignment.filter = f;
            p
        })
        .with_context(|| format!("{}: options '{}'", shards[0].0.display(), m0.options))?;
    let sc = &sc;
    let mut summary = Summary::new(sc);
    let csv_path = out.join("runs.csv");
    let mut csv = Csv::create(&csv_path, RUNS_HEADER)?;
    let mut next = 0u64;
    for (dir, m) in shards {
        let p = dir.join("runs.csv");
        for_each_row(&p, Some(RUNS_HEADER), |ln, line| {
            let r = parse_runs_csv_line(line)
                .map_err(|e| anyhow::anyhow!("{}:{ln}: {e}", p.display()))?;
            super::rows::expect_run(&p, ln, Some(r.draw.run), next, m)?;
            if r.draw.run_seed != run_seed(m.seed, next) {
                bail!(
                    "{}:{ln}: run {next} has run seed {}, not the one campaign seed {} gives it",
                    p.display(),
                    r.draw.run_seed,
                    m.seed
                );
            }
            summary.push(&r);
            csv.row(format_args!("{}", runs_csv_line(&r)))?;
            next += 1;
            Ok(())
        })?;
        super::rows::check_complete(&p, next, m)?;
    }
    csv.finish()?;
    summary.second_pass();
    for_each_row(&csv_path, Some(RUNS_HEADER), |ln, line| {
        let r = parse_runs_csv_line(line)
            .map_err(|e| anyhow::anyhow!("{}:{ln}: {e}", csv_path.display()))?;
        summary.push(&r);
        Ok(())
    })?;
    let (stats, hists) = summary.finish(sc, &m0.scenario, m0.seed, pad_only);
    let files = write_products(out, &stats, &hists)?;
    Ok(Merged {
        kind: super::KIND.into(),
        runs: m0.runs,
        shards: m0.shards,
        campaign: String::new(),
        files: std::iter::once(csv_path).chain(files).collect(),
        stats: Some(stats),
        table: None,
    })
}

/// The options of a Monte Carlo campaign that its scenario file does not hold, as its
/// shards' manifests record them.
fn options(pad_only: bool, filter: FilterKind) -> String {
    format!(
        "pad_only={pad_only} filter={}",
        crate::pad::filter_name(filter)
    )
}

/// Run shard `spec` of a Monte Carlo campaign and write its folder (`runs.csv` of its runs,
/// `scenario.toml`, `shard.json`); returns the manifest.
#[allow(clippy::too_many_arguments)]
pub fn run_montecarlo_shard(
    sc: &Scenario,
    scenario_text: &str,
    opts: &super::CampaignOptions,
    spec: ShardSpec,
    out: &Path,
    on_run_done: &(dyn Fn() + Sync),
) -> Result<Manifest> {
    anyhow::ensure!(opts.runs >= 1, "--runs must be at least 1");
    spec.check(opts.runs)?;
    let seed = opts.seed.unwrap_or(sc.montecarlo.seed);
    let pad_only = opts.pad_only || sc.run.flight_duration_s <= 0.0;
    let id = super::shard::CampaignId {
        kind: super::KIND,
        runs: opts.runs,
        seed,
        scenario: &opts.scenario_name,
        scenario_text,
        options: options(pad_only, sc.alignment.filter),
    };
    let m = id.manifest(spec);
    let runs = run_range(
        sc,
        seed,
        pad_only,
        opts.threads,
        m.first_run..m.end_run,
        on_run_done,
    )?;
    super::shard::write_shard(out, &m, scenario_text, |dir| {
        super::output::write_runs_csv(&dir.join("runs.csv"), &runs)
    })?;
    Ok(m)
}
