//! `padnav faults matrix [--scenario F] [--out DIR]` (the standard fault matrix, [`crate::matrix`]),
//! `padnav faults campaign … [--shard K/N]` (a fault campaign, [`crate::campaign::faults`])
//! and `padnav faults switch --run DIR --fault N --on|--off` (a fault of a running run).

use crate::campaign::faults::{run_local, run_shard, FaultCampaignOptions, FaultOptions};
use crate::cli::{FaultCampaignArgs, FaultsCommand, MatrixArgs};
use crate::scenario;
use anyhow::{Context, Result};
use std::path::PathBuf;

pub fn run(c: &FaultsCommand) -> Result<i32> {
    let a = match c {
        FaultsCommand::Matrix(a) => a,
        FaultsCommand::Switch(s) => {
            crate::say!("{}", crate::faults::switch(&s.run, s.fault, s.on)?);
            return Ok(0);
        }
        FaultsCommand::Campaign(a) => return campaign(a).map(|()| 0),
    };
    matrix(a)
}

/// Exit 0 when every case injected, was detected whole and raised no false alarm, and the
/// fault-free run counted nothing; 5 (FAILED) otherwise, each problem named.
fn matrix(a: &MatrixArgs) -> Result<i32> {
    let sc = scenario::load(
        a.scenario.as_deref(),
        scenario::DEFAULT_MISSION,
        "built-in naro1",
    )?;
    let origin = a
        .scenario
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "built-in naro1".into());
    let root = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out"))
        .join("faults-matrix");
    std::fs::create_dir_all(&root).with_context(|| format!("creating {}", root.display()))?;
    let bar = indicatif::ProgressBar::new(0);
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        bar.set_style(
            indicatif::ProgressStyle::with_template("{msg:<48} [{bar:30}] {pos}/{len} runs")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
    } else {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let m = crate::matrix::run(&sc, &origin, &root, &mut |case, done, runs| {
        bar.set_length(runs as u64);
        bar.set_position(done as u64);
        bar.set_message(case.to_string());
    })?;
    bar.finish_and_clear();
    crate::say_raw!("{}", crate::matrix::text(&m));
    let (jp, hp) = crate::matrix::write(&root, &m)?;
    crate::say!("matrix: {}   {}", jp.display(), hp.display());
    let problems = crate::matrix::problems(&m);
    if problems.is_empty() {
        crate::say!(
            "matrix: PASSED — every case injected and was detected whole, no false alarm, the fault-free run counted none"
        );
        return Ok(0);
    }
    crate::say!("matrix: FAILED — {}", problems.join("; "));
    Ok(crate::verdict::Verdict::Failed.exit_code())
}

fn campaign(a: &FaultCampaignArgs) -> Result<()> {
    let (sc, text) = scenario::load_with_text(
        a.scenario.as_deref(),
        scenario::DEFAULT_MISSION,
        "built-in naro1",
    )?;
    let opts = FaultCampaignOptions {
        options: FaultOptions {
            seeds: a.seeds,
            fault_times_s: a.fault_times_s.clone(),
        },
        seed: a.seed,
        scenario_name: a
            .scenario
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "built-in naro1".into()),
        keep_runs: a.keep_runs,
    };
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let mut progress = |done: u64, total: u64| {
        if tty {
            eprint!("\r{done}/{total} runs");
        }
    };
    let t0 = std::time::Instant::now();
    if let Some(spec) = a.shard {
        let out = a.out.clone().unwrap_or_else(|| {
            PathBuf::from(format!(
                "out/faults-campaign-shard-{}-of-{}",
                spec.k, spec.n
            ))
        });
        let m = run_shard(&sc, &text, &opts, spec, &out, &mut progress)?;
        crate::say!(
            "shard {spec} of fault {} in {:.1} s wall time\nshard folder: {}",
            m.describe(),
            t0.elapsed().as_secs_f64(),
            out.display()
        );
        return Ok(());
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/faults-campaign"));
    let m = run_local(&sc, &text, &opts, &out, &mut progress)?;
    if tty {
        eprintln!();
    }
    crate::say_raw!("{}", m.table.as_deref().unwrap_or(""));
    crate::say!(
        "{} runs in {:.1} s wall time",
        m.runs,
        t0.elapsed().as_secs_f64()
    );
    for f in &m.files {
        crate::say!("{}", f.display());
    }
    Ok(())
}
