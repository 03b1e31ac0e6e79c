//! The row files of a campaign's shards, read one bounded line at a time, and what a merge
//! reports: shared by the Monte Carlo and the fault campaign merges.

use super::shard::Manifest;
use super::CampaignStats;
use anyhow::{bail, Context, Result};
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

/// The longest line a shard's row file may have (a row is a few hundred bytes).
pub const MAX_LINE_BYTES: u64 = 1 << 20;

/// Call `f(line number, line)` for every line of `path` after the header, which must be
/// `header`; lines longer than [`MAX_LINE_BYTES`] are refused (bounded memory).
pub fn for_each_row(
    path: &Path,
    header: Option<&str>,
    mut f: impl FnMut(usize, &str) -> Result<()>,
) -> Result<()> {
    let file = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut r = BufReader::with_capacity(1 << 16, file);
    let mut buf = String::new();
    let mut ln = 0usize;
    loop {
        buf.clear();
        let n = (&mut r)
            .take(MAX_LINE_BYTES + 1)
            .read_line(&mut buf)
            .with_context(|| format!("reading {} line {}", path.display(), ln + 1))?;
        if n == 0 {
            break;
        }
        ln += 1;
        if n as u64 > MAX_LINE_BYTES {
            bail!(
                "{}:{ln}: longer than {} KiB: not a row",
                path.display(),
                MAX_LINE_BYTES / 1024
            );
        }
        let line = buf.strip_suffix('\n').unwrap_or(&buf);
        if !buf.ends_with('\n') {
            bail!(
                "{}:{ln}: the last line is cut short (no newline): an unfinished file",
                path.display()
            );
        }
        if ln == 1 {
            if let Some(h) = header {
                if line != h {
                    bail!("{}:1: not the expected header", path.display());
                }
                continue;
            }
        }
        f(ln, line)?;
    }
    if ln == 0 && header.is_some() {
        bail!("{}: empty (no header)", path.display());
    }
    Ok(())
}

/// What a merge did.
#[derive(Debug, Clone)]
pub struct Merged {
    pub kind: String,
    pub runs: u64,
    pub shards: u64,
    pub campaign: String,
    /// The products written.
    pub files: Vec<PathBuf>,
    /// A Monte Carlo campaign's statistics (printed like `padnav montecarlo`).
    pub stats: Option<CampaignStats>,
    /// A fault campaign's table.
    pub table: Option<String>,
}

/// Row `ln` of shard `m`'s row file `p` is run `run` (`None`: it names none); the merge
/// expects run `next`, which the shard's block must hold.
pub fn expect_run(p: &Path, ln: usize, run: Option<u64>, next: u64, m: &Manifest) -> Result<()> {
    if run != Some(next) || next >= m.end_run {
        let got = run.map_or_else(|| "none".to_string(), |r| r.to_string());
        let want = if next < m.end_run {
            next.to_string()
        } else {
            "no more".into()
        };
        bail!(
            "{}:{ln}: run {got}, expected {want} (shard {}/{} holds runs {}..{})",
            p.display(),
            m.shard,
            m.shards,
            m.first_run,
            m.end_run
        );
    }
    Ok(())
}

/// A shard's row file `p` read to its end must have held every run of its block: the run
/// after the last one read (`next`) is the block's end, else the shard is unfinished.
pub fn check_complete(p: &Path, next: u64, m: &Manifest) -> Result<()> {
    if next != m.end_run {
        bail!(
            "{}: ends after run {}, shard {}/{} holds runs {}..{} (an unfinished shard)",
            p.display(),
            next as i128 - 1,
            m.shard,
            m.shards,
            m.first_run,
            m.end_run
        );
    }
    Ok(())
}
