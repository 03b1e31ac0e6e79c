//! `padnav faults matrix [--scenario F] [--out DIR]` (the standard fault matrix, [`crate::matrix`])
//! and `padnav faults switch --run DIR --fault N --on|--off` (a fault of a running run).

use crate::cli::{FaultsCommand, MatrixArgs};
use crate::scenario;
use anyhow::{Context, Result};
use std::path::PathBuf;

pub fn run(c: &FaultsCommand) -> Result<i32> {
    let a = match c {
        FaultsCommand::Matrix(a) => a,
        FaultsCommand::Switch(s) => {
            println!("{}", crate::faults::switch(&s.run, s.fault, s.on)?);
            return Ok(0);
        }
    };
    matrix(a).map(|()| 0)
}

fn matrix(a: &MatrixArgs) -> Result<()> {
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
    print!("{}", crate::matrix::text(&m));
    let (jp, hp) = crate::matrix::write(&root, &m)?;
    println!("matrix: {}   {}", jp.display(), hp.display());
    Ok(())
}
