//! Fault campaigns (`padnav faults campaign`): every case — the scenario's `[[campaign]]`
//! list, or the standard fault matrix's set — crossed with M seeds and T fault times, each
//! through the five processes (fast mode) against the fault-free run of its seed, as in the
//! fault matrix ([`crate::matrix`]).
//!
//! Run `i` is (seed `j`, time `t`, case `c`) with `i = (j·T + t)·C + c`; the `[run] seed` of
//! seed `j` is [`run_seed`]`(campaign seed, j)`, so a run depends only on the campaign and its
//! index, whatever the shards. A shard runs its block of indices and the fault-free run of
//! each seed it touches (again, in every shard that needs it: a fault-free run is a function
//! of its seed), and writes one JSON row per run (`rows.jsonl`). The products
//! (`faults-campaign.json`, `faults-campaign.html`) are streamed from the rows in index
//! order by the same code for a single machine and for a merge; the per-case summary is a
//! fixed set of accumulators per case.
//!
//! A five-process run writes tens of MB (recording, CSV); a campaign removes each run's
//! folder once it has read it, unless asked to keep them.

use super::rows::{for_each_row, Merged};
use super::run_seed;
use super::shard::{write_shard, CampaignId, Manifest, ShardSpec};
use crate::matrix::{case_row, run_one_keep, standard_set, Case};
use crate::report::esc;
use anyhow::{bail, Context, Result};
use padnav_config::{FaultParam, FaultSpec, Scenario};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The kind of a fault campaign's shards.
pub const KIND: &str = "faults";
/// A shard's rows: one JSON object per run, in index order.
pub const ROWS: &str = "rows.jsonl";

/// The campaign's own options (part of its identity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultOptions {
    /// Seeds per case and time.
    pub seeds: u64,
    /// Mission times (s) each fault is moved to (`start_s` of a window, `at_s` of a kill);
    /// empty: each case at its own time.
    pub fault_times_s: Vec<f64>,
}

/// A campaign's plan: its cases, seeds and times.
pub struct Plan {
    cases: Vec<Case>,
    times: Vec<Option<f64>>,
    pub seed: u64,
    pub options: FaultOptions,
}

/// `spec` moved to mission time `t`: a kill's `at_s`, or a window's `start_s` (its end moved
/// with it).
pub fn at_time(spec: &str, t: Option<f64>) -> Result<String> {
    let Some(t) = t else {
        return Ok(spec.to_string());
    };
    let mut f = FaultSpec::parse_cli(spec).map_err(|e| anyhow::anyhow!("{e}"))?;
    if f.kind == "kill" {
        f.params.insert("at_s".into(), FaultParam::Float(t));
    } else {
        let start = f.start_s.unwrap_or(0.0);
        f.end_s = f.end_s.map(|e| e + (t - start));
        f.start_s = Some(t);
        // a frozen or dropped burst given as a `start_s` parameter is the same key
    }
    Ok(f.to_string())
}

impl Plan {
    /// The plan of `sc` with `options`; every case at every time is checked before any run.
    pub fn new(sc: &Scenario, origin: &str, seed: u64, options: FaultOptions) -> Result<Plan> {
        if options.seeds == 0 {
            bail!("--seeds must be at least 1");
        }
        if let Some(t) = options
            .fault_times_s
            .iter()
            .find(|t| !t.is_finite() || **t < 0.0)
        {
            bail!("--fault-time-s {t}: a mission time is a finite number ≥ 0");
        }
        let cases = if sc.campaign.is_empty() {
            standard_set(sc)
        } else {
            sc.campaign
                .iter()
                .map(|c| Case {
                    spec: c.fault.clone(),
                    twin: c.twin.clone(),
                })
                .collect()
        };
        let times: Vec<Option<f64>> = if options.fault_times_s.is_empty() {
            vec![None]
        } else {
            options.fault_times_s.iter().map(|t| Some(*t)).collect()
        };
        for (i, c) in cases.iter().enumerate() {
            for t in &times {
                for spec in std::iter::once(&c.spec).chain(c.twin.as_ref()) {
                    let what = || {
                        if sc.campaign.is_empty() {
                            format!("fault '{spec}'")
                        } else {
                            format!("{origin} [[campaign]] entry {i} ('{spec}')")
                        }
                    };
                    let moved = at_time(spec, *t).with_context(what)?;
                    let mut s = sc.clone();
                    crate::faults::prepare(&mut s, origin, &[moved]).with_context(what)?;
                }
            }
        }
        Ok(Plan {
            cases,
            times,
            seed,
            options,
        })
    }

    /// Runs of the campaign: cases × seeds × times.
    pub fn runs(&self) -> u64 {
        self.options.seeds * self.times.len() as u64 * self.cases.len() as u64
    }

    /// (seed index, time index, case index) of run `i`.
    fn unit(&self, i: u64) -> (u64, usize, usize) {
        let c = self.cases.len() as u64;
        let t = self.times.len() as u64;
        (i / (c * t), ((i / c) % t) as usize, (i % c) as usize)
    }

    fn options_text(&self) -> Result<String> {
        Ok(serde_json::to_string(&self.options)?)
    }
}

/// Run `range` of the campaign; one JSON row per run, in index order. `progress(done,
/// total)` after each five-process run.
pub fn run_rows(
    sc: &Scenario,
    origin: &str,
    plan: &Plan,
    range: std::ops::Range<u64>,
    root: &Path,
    keep_runs: bool,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Vec<String>> {
    std::fs::create_dir_all(root).with_context(|| format!("creating {}", root.display()))?;
    let mut rows = Vec::with_capacity((range.end - range.start) as usize);
    let mut free: Option<(u64, crate::matrix::Outcome)> = None;
    let total = range.end - range.start;
    for (done, i) in range.enumerate() {
        let (j, ti, ci) = plan.unit(i);
        let seed_j = run_seed(plan.seed, j);
        let mut s = sc.clone();
        s.run.seed = seed_j;
        if free.as_ref().map(|f| f.0) != Some(j) {
            let o = run_one_keep(&s, origin, &[], root, keep_runs)
                .with_context(|| format!("the fault-free run of seed {j}"))?;
            free = Some((j, o));
        }
        let Some((_, f)) = free.as_ref() else {
            bail!("no fault-free run of seed {j}");
        };
        let case = &plan.cases[ci];
        let t = plan.times[ti];
        let spec = at_time(&case.spec, t)?;
        let r = run_one_keep(&s, origin, std::slice::from_ref(&spec), root, keep_runs)
            .with_context(|| format!("run {i} ({spec}, seed {j})"))?;
        let twin = match &case.twin {
            Some(tw) => {
                let tw = at_time(tw, t)?;
                Some(run_one_keep(&s, origin, &[tw], root, keep_runs)?)
            }
            None => None,
        };
        let mut row = case_row(&s, origin, &spec, f, &r, twin.as_ref())?;
        if let Some(m) = row.as_object_mut() {
            m.insert("run".into(), i.into());
            m.insert("case".into(), ci.into());
            m.insert("seed_index".into(), j.into());
            m.insert("run_seed".into(), seed_j.into());
            m.insert("fault_time_s".into(), t.into());
        }
        rows.push(serde_json::to_string(&row)?);
        progress(done as u64 + 1, total);
    }
    Ok(rows)
}

/// What a campaign is run with.
pub struct FaultCampaignOptions {
    pub options: FaultOptions,
    /// Campaign seed; `None`: the scenario's `[run] seed`.
    pub seed: Option<u64>,
    pub scenario_name: String,
    pub keep_runs: bool,
}

fn id<'a>(plan: &Plan, opts: &'a FaultCampaignOptions, text: &'a str) -> Result<CampaignId<'a>> {
    Ok(CampaignId {
        kind: KIND,
        runs: plan.runs(),
        seed: plan.seed,
        scenario: &opts.scenario_name,
        scenario_text: text,
        options: plan.options_text()?,
    })
}

/// Run shard `spec` (the whole campaign for 1/1) into `out` (rows, scenario, manifest; the
/// five-process runs under `out/runs`).
pub fn run_shard(
    sc: &Scenario,
    text: &str,
    opts: &FaultCampaignOptions,
    spec: ShardSpec,
    out: &Path,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Manifest> {
    let seed = opts.seed.unwrap_or(sc.run.seed);
    let plan = Plan::new(sc, &opts.scenario_name, seed, opts.options.clone())?;
    spec.check(plan.runs())?;
    let m = id(&plan, opts, text)?.manifest(spec);
    let rows = run_rows(
        sc,
        &opts.scenario_name,
        &plan,
        m.first_run..m.end_run,
        &out.join("runs"),
        opts.keep_runs,
        progress,
    )?;
    write_shard(out, &m, text, |dir| {
        let p = dir.join(ROWS);
        let mut w = std::io::BufWriter::new(
            std::fs::File::create(&p).with_context(|| format!("creating {}", p.display()))?,
        );
        for r in &rows {
            writeln!(w, "{r}").with_context(|| format!("writing {}", p.display()))?;
        }
        w.flush()
            .with_context(|| format!("writing {}", p.display()))
    })?;
    Ok(m)
}

/// A whole campaign on this machine: shard 1/1 into `out/rows`, then the products from its
/// rows into `out` — the very code a merge runs.
pub fn run_local(
    sc: &Scenario,
    text: &str,
    opts: &FaultCampaignOptions,
    out: &Path,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Merged> {
    let dir = out.join("rows");
    let m = run_shard(sc, text, opts, ShardSpec::WHOLE, &dir, progress)?;
    let mut merged = merge(sc, &[(dir, m.clone())], out)?;
    merged.campaign = m.campaign;
    Ok(merged)
}

/// Per-case totals over seeds and times.
#[derive(Debug, Clone, Default, Serialize)]
struct CaseSummary {
    fault: String,
    runs: u64,
    injected: u64,
    detected: u64,
    missed: u64,
    false_alarms: u64,
    follow_on: u64,
    failed_runs: u64,
    max_alignment_effect_arcsec: Option<f64>,
    max_position_effect_m: Option<f64>,
    max_velocity_effect_mps: Option<f64>,
}

impl CaseSummary {
    /// The table's cells: fault, runs, injected, detected, missed, false alarms, follow-on,
    /// failed runs, and the largest alignment (″), position (m) and velocity (m/s) effects.
    fn cells(&self) -> [String; 11] {
        [
            self.fault.clone(),
            self.runs.to_string(),
            self.injected.to_string(),
            self.detected.to_string(),
            self.missed.to_string(),
            self.false_alarms.to_string(),
            self.follow_on.to_string(),
            self.failed_runs.to_string(),
            fmt_opt(self.max_alignment_effect_arcsec, 3),
            fmt_opt(self.max_position_effect_m, 3),
            fmt_opt(self.max_velocity_effect_mps, 4),
        ]
    }

    fn add(&mut self, row: &serde_json::Value) {
        let u = |k: &str| row[k].as_u64().unwrap_or(0);
        self.runs += 1;
        self.injected += u("injected");
        self.detected += u("detected");
        self.missed += u("missed");
        self.false_alarms += u("false_alarms");
        self.follow_on += u("follow_on");
        self.failed_runs += u64::from(!row["run_failed"].is_null());
        let max = |m: &mut Option<f64>, k: &str| {
            if let Some(x) = row[k].as_f64() {
                *m = Some(m.map_or(x.abs(), |y: f64| y.max(x.abs())));
            }
        };
        max(
            &mut self.max_alignment_effect_arcsec,
            "alignment_effect_arcsec",
        );
        max(&mut self.max_position_effect_m, "position_effect_m");
        max(&mut self.max_velocity_effect_mps, "velocity_effect_mps");
    }
}

fn fmt_opt(x: Option<f64>, prec: usize) -> String {
    x.map_or("—".into(), |x| format!("{x:.prec$}"))
}

/// The summary table (printed).
fn summary_text(s: &[CaseSummary], runs: u64, opts: &FaultOptions) -> String {
    let mut t = format!(
        "fault campaign: {runs} runs ({} cases × {} seeds × {} fault times; five processes, fast mode; Δ against the fault-free run of each seed)\n",
        s.len(),
        opts.seeds,
        opts.fault_times_s.len().max(1)
    );
    let _ = writeln!(
        t,
        "{:<58} {:>5} {:>9} {:>9} {:>7} {:>7} {:>7} {:>6} {:>12} {:>12}",
        "fault",
        "runs",
        "injected",
        "detected",
        "missed",
        "false",
        "follow",
        "failed",
        "max align″",
        "max pos (m)"
    );
    for c in s {
        let [fault, n, inj, det, mis, fa, fo, failed, al, pos, _] = c.cells();
        let _ = writeln!(
            t,
            "{fault:<58} {n:>5} {inj:>9} {det:>9} {mis:>7} {fa:>7} {fo:>7} {failed:>6} {al:>12} {pos:>12}"
        );
    }
    t
}

/// Stream the shards' rows (in shard order, each checked against its run index and seed)
/// into `faults-campaign.json` and `faults-campaign.html` in `out`.
pub fn merge(sc: &Scenario, shards: &[(PathBuf, Manifest)], out: &Path) -> Result<Merged> {
    let m0 = &shards[0].1;
    let options: FaultOptions = serde_json::from_str(&m0.options)
        .with_context(|| format!("{}: the campaign's options", shards[0].0.display()))?;
    let plan = Plan::new(sc, &m0.scenario, m0.seed, options)?;
    if plan.runs() != m0.runs {
        bail!(
            "{}: {} runs, its scenario and options give {}",
            shards[0].0.display(),
            m0.runs,
            plan.runs()
        );
    }
    let jp = out.join("faults-campaign.json");
    let hp = out.join("faults-campaign.html");
    let create = |p: &Path| -> Result<std::io::BufWriter<std::fs::File>> {
        Ok(std::io::BufWriter::with_capacity(
            1 << 16,
            std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?,
        ))
    };
    let (mut j, mut h) = (create(&jp)?, create(&hp)?);
    let cases: Vec<&str> = plan.cases.iter().map(|c| c.spec.as_str()).collect();
    let head = serde_json::json!({
        "scenario": m0.scenario,
        "seed": m0.seed,
        "seeds": plan.options.seeds,
        "fault_times_s": plan.options.fault_times_s,
        "cases": cases,
        "runs": m0.runs,
    });
    let head = serde_json::to_string_pretty(&head)?;
    let head = head.strip_suffix("\n}").unwrap_or(&head);
    let io = |p: &Path| format!("writing {}", p.display());
    write!(j, "{head},\n  \"rows\": [").with_context(|| io(&jp))?;
    write!(
        h,
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>padnav fault campaign</title>\
         <style>body{{font-family:sans-serif}}td,th{{padding:2px 8px;border-bottom:1px solid #ccc}}\
         td{{text-align:right}}td.t{{text-align:left}}</style></head><body>\
         <h1>Fault campaign</h1><p>Scenario {}; campaign seed {}; {} runs: {} cases × {} seeds × {} fault times, \
         each through the five processes (fast mode) against the fault-free run of its seed.</p>\n\
         <table id=\"tbl-fault-campaign\"><tr><th>run</th><th>fault</th><th>seed</th><th>time (s)</th>\
         <th>injected</th><th>detected</th><th>missed</th><th>false alarms</th><th>follow-on</th>\
         <th>align Δ (″)</th><th>pos Δ (m)</th><th>vel Δ (m/s)</th><th>failed</th></tr>\n",
        esc(&m0.scenario),
        m0.seed,
        m0.runs,
        plan.cases.len(),
        plan.options.seeds,
        plan.times.len()
    )
    .with_context(|| io(&hp))?;
    let mut summary: Vec<CaseSummary> = plan
        .cases
        .iter()
        .map(|c| CaseSummary {
            fault: c.spec.clone(),
            ..Default::default()
        })
        .collect();
    let mut next = 0u64;
    for (dir, m) in shards {
        let p = dir.join(ROWS);
        for_each_row(&p, None, |ln, line| {
            let row: serde_json::Value = serde_json::from_str(line)
                .map_err(|e| anyhow::anyhow!("{}:{ln}: not a JSON row: {e}", p.display()))?;
            super::rows::expect_run(&p, ln, row["run"].as_u64(), next, m)?;
            let (sj, _, ci) = plan.unit(next);
            if row["run_seed"].as_u64() != Some(run_seed(m.seed, sj))
                || row["case"].as_u64() != Some(ci as u64)
            {
                bail!(
                    "{}:{ln}: run {next} is not case {ci} with seed {sj} of campaign seed {}",
                    p.display(),
                    m.seed
                );
            }
            summary[ci].add(&row);
            write!(j, "{}\n    {line}", if next == 0 { "" } else { "," })
                .with_context(|| io(&jp))?;
            let cell = |k: &str, prec: usize| fmt_opt(row[k].as_f64(), prec);
            writeln!(
                h,
                "<tr><td>{next}</td><td class=\"t\">{}</td><td>{sj}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"t\">{}</td></tr>",
                esc(row["fault"].as_str().unwrap_or("")),
                cell("fault_time_s", 1),
                row["injected"],
                row["detected"],
                row["missed"],
                row["false_alarms"],
                row["follow_on"],
                cell("alignment_effect_arcsec", 3),
                cell("position_effect_m", 3),
                cell("velocity_effect_mps", 4),
                esc(row["run_failed"].as_str().unwrap_or(""))
            )
            .with_context(|| io(&hp))?;
            next += 1;
            Ok(())
        })?;
        super::rows::check_complete(&p, next, m)?;
    }
    let sum = serde_json::to_string_pretty(&summary)?.replace('\n', "\n  ");
    write!(j, "\n  ],\n  \"summary\": {sum}\n}}\n").with_context(|| io(&jp))?;
    h.write_all(b"</table>\n<h2>Per fault, over seeds and times</h2>\n<table id=\"tbl-fault-campaign-summary\"><tr><th>fault</th><th>runs</th><th>injected</th><th>detected</th><th>missed</th><th>false alarms</th><th>follow-on</th><th>failed runs</th><th>max |align \xce\x94| (\xe2\x80\xb3)</th><th>max |pos \xce\x94| (m)</th><th>max |vel \xce\x94| (m/s)</th></tr>\n")
        .with_context(|| io(&hp))?;
    for c in &summary {
        let [fault, rest @ ..] = c.cells();
        let cells: String = rest.iter().map(|v| format!("<td>{v}</td>")).collect();
        writeln!(h, "<tr><td class=\"t\">{}</td>{cells}</tr>", esc(&fault))
            .with_context(|| io(&hp))?;
    }
    h.write_all(b"</table></body></html>\n")
        .with_context(|| io(&hp))?;
    j.flush().with_context(|| io(&jp))?;
    h.flush().with_context(|| io(&hp))?;
    Ok(Merged {
        kind: KIND.into(),
        runs: m0.runs,
        shards: m0.shards,
        campaign: String::new(),
        files: vec![jp, hp],
        stats: None,
        table: Some(summary_text(&summary, m0.runs, &plan.options)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fault_moves_to_the_campaign_time() {
        assert_eq!(
            at_time("alignment:kill:at_s=3,restart=true", Some(7.5)).expect("kill"),
            "alignment:kill:at_s=7.5,restart=true"
        );
        // the window keeps its length: [2, 4) moved to start at 10 is [10, 12)
        assert_eq!(
            at_time("imu/samples:drop:p=0.1,start_s=2,end_s=4", Some(10.0)).expect("drop"),
            "imu/samples:drop:p=0.1,start_s=10,end_s=12"
        );
        assert_eq!(
            at_time("imu/samples:corrupt:p=0.01", None).expect("as given"),
            "imu/samples:corrupt:p=0.01"
        );
    }

    #[test]
    fn run_indices_enumerate_seeds_times_and_cases() {
        let sc = Scenario {
            campaign: vec![
                padnav_config::CampaignCase {
                    fault: "imu/samples:drop:p=0.01".into(),
                    twin: None,
                },
                padnav_config::CampaignCase {
                    fault: "optical/azimuth:corrupt:p=0.1".into(),
                    twin: None,
                },
            ],
            ..Default::default()
        };
        let plan = Plan::new(
            &sc,
            "test",
            1,
            FaultOptions {
                seeds: 3,
                fault_times_s: vec![10.0, 20.0],
            },
        )
        .expect("plan");
        assert_eq!(plan.runs(), 12);
        assert_eq!(plan.unit(0), (0, 0, 0));
        assert_eq!(plan.unit(1), (0, 0, 1));
        assert_eq!(plan.unit(2), (0, 1, 0));
        assert_eq!(plan.unit(11), (2, 1, 1));
    }
}
