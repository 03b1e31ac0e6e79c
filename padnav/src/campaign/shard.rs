//! Shards of a campaign: `--shard K/N` picks a contiguous block of run indices, and the
//! shard's folder holds its rows, the scenario it ran (verbatim) and a manifest
//! (`shard.json`, written last: a folder without it is an unfinished shard) naming the
//! campaign it belongs to. A merge accepts a set of shards only if they are one campaign
//! (same identity), each shard once, none missing.

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The manifest's format tag.
pub const FORMAT: &str = "padnav campaign shard 1";
/// The manifest's file name.
pub const MANIFEST: &str = "shard.json";
/// The scenario the shard ran, byte for byte.
pub const SCENARIO: &str = "scenario.toml";

/// Shard `k` of `n` (1-based: `--shard 1/4` … `--shard 4/4`; Slurm's `--array=1-4`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardSpec {
    pub k: u64,
    pub n: u64,
}

impl std::str::FromStr for ShardSpec {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Self> {
        let form = "the form is K/N with 1 ≤ K ≤ N (e.g. 3/8)";
        let (k, n) = s
            .split_once('/')
            .with_context(|| format!("--shard '{s}': {form}"))?;
        let num = |t: &str| -> Result<u64> {
            t.trim()
                .parse::<u64>()
                .with_context(|| format!("--shard '{s}': '{t}' is not a whole number; {form}"))
        };
        let (k, n) = (num(k)?, num(n)?);
        if n == 0 || k == 0 || k > n {
            bail!("--shard '{s}': {form}");
        }
        Ok(ShardSpec { k, n })
    }
}

impl std::fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl ShardSpec {
    /// The whole campaign as one shard.
    pub const WHOLE: ShardSpec = ShardSpec { k: 1, n: 1 };

    /// Its run indices of a campaign of `runs`: [⌊(K−1)·R/N⌋, ⌊K·R/N⌋), so the N blocks
    /// tile 0..R in order and differ in size by at most one.
    pub fn range(&self, runs: u64) -> std::ops::Range<u64> {
        let at = |k: u64| (k as u128 * runs as u128 / self.n as u128) as u64;
        at(self.k - 1)..at(self.k)
    }

    /// Refuse more shards than runs (a shard with nothing to do is a mistake in the job).
    pub fn check(&self, runs: u64) -> Result<()> {
        if self.n > runs {
            bail!(
                "--shard {self}: {} shards for {runs} runs; at most one shard per run",
                self.n
            );
        }
        Ok(())
    }
}

/// FNV-1a, 64 bit: a stable identity of a campaign's definition (the same on every machine).
pub fn fnv64(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.iter().chain(b"\x1f") {
            h ^= *b as u64;
            h = h.wrapping_mul(0x100_0000_01b3);
        }
    }
    h
}

/// A shard's manifest (`shard.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub format: String,
    /// `montecarlo` or `faults`.
    pub kind: String,
    /// Identity of the campaign (hex of [`fnv64`] over everything below but the shard and its
    /// range): equal for every shard of one campaign.
    pub campaign: String,
    pub shard: u64,
    pub shards: u64,
    /// Runs of the whole campaign.
    pub runs: u64,
    /// This shard's runs: `first_run..end_run`.
    pub first_run: u64,
    pub end_run: u64,
    /// Campaign seed.
    pub seed: u64,
    /// Scenario name as the products print it.
    pub scenario: String,
    /// [`fnv64`] of the scenario text (hex).
    pub scenario_hash: String,
    /// The padnav build that ran it (version and source hash).
    pub build: String,
    /// The kind's own options, as canonical text (Monte Carlo: `pad_only=…`; faults: the
    /// cases, seeds and times).
    pub options: String,
}

impl Manifest {
    /// `campaign C (scenario, seed S, N runs): runs A..B`, as the shard commands print it.
    pub fn describe(&self) -> String {
        format!(
            "campaign {} ({}, seed {}, {} runs): runs {}..{}",
            self.campaign, self.scenario, self.seed, self.runs, self.first_run, self.end_run
        )
    }
}

/// What defines a campaign, for its manifests.
#[derive(Debug, Clone)]
pub struct CampaignId<'a> {
    pub kind: &'a str,
    pub runs: u64,
    pub seed: u64,
    pub scenario: &'a str,
    pub scenario_text: &'a str,
    pub options: String,
}

impl CampaignId<'_> {
    /// The manifest of shard `spec` of this campaign.
    pub fn manifest(&self, spec: ShardSpec) -> Manifest {
        let build = crate::build_identity().describe();
        let scenario_hash = format!("{:016x}", fnv64(&[self.scenario_text.as_bytes()]));
        let id = fnv64(&[
            FORMAT.as_bytes(),
            self.kind.as_bytes(),
            &self.runs.to_le_bytes(),
            &spec.n.to_le_bytes(),
            &self.seed.to_le_bytes(),
            self.scenario.as_bytes(),
            scenario_hash.as_bytes(),
            build.as_bytes(),
            self.options.as_bytes(),
        ]);
        let r = spec.range(self.runs);
        Manifest {
            format: FORMAT.into(),
            kind: self.kind.into(),
            campaign: format!("{id:016x}"),
            shard: spec.k,
            shards: spec.n,
            runs: self.runs,
            first_run: r.start,
            end_run: r.end,
            seed: self.seed,
            scenario: self.scenario.into(),
            scenario_hash,
            build,
            options: self.options.clone(),
        }
    }
}

/// Write a shard's folder: the scenario, the rows (`write_rows` into the folder), then the
/// manifest (atomically, last). A manifest left from an earlier run is removed first.
pub fn write_shard(
    dir: &Path,
    m: &Manifest,
    scenario_text: &str,
    write_rows: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mp = dir.join(MANIFEST);
    match std::fs::remove_file(&mp) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(e).with_context(|| format!("removing {}", mp.display())),
    }
    let sp = dir.join(SCENARIO);
    std::fs::write(&sp, scenario_text).with_context(|| format!("writing {}", sp.display()))?;
    write_rows(dir)?;
    let tmp = dir.join(".shard.json.tmp");
    std::fs::write(&tmp, serde_json::to_string_pretty(m)? + "\n")
        .with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, &mp).with_context(|| format!("writing {}", mp.display()))
}

/// A shard folder's manifest; errors name the folder.
pub fn read_manifest(dir: &Path) -> Result<Manifest> {
    let mp = dir.join(MANIFEST);
    let text = match std::fs::read(&mp) {
        Ok(t) if t.len() <= 1 << 20 => t,
        Ok(_) => bail!("{}: larger than 1 MiB, not a shard manifest", mp.display()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!(
            "{}: not a finished shard (no {MANIFEST}: not a shard folder, or its shard did not finish)",
            dir.display()
        ),
        Err(e) => return Err(e).with_context(|| format!("reading {}", mp.display())),
    };
    let m: Manifest = serde_json::from_slice(&text)
        .with_context(|| format!("{}: not a shard manifest", mp.display()))?;
    if m.format != FORMAT {
        bail!(
            "{}: format '{}', this padnav reads '{FORMAT}'",
            mp.display(),
            m.format
        );
    }
    let spec = ShardSpec {
        k: m.shard,
        n: m.shards,
    };
    if m.shards == 0 || m.shard == 0 || m.shard > m.shards {
        bail!("{}: shard {spec} is not K/N with 1 ≤ K ≤ N", mp.display());
    }
    if spec.range(m.runs) != (m.first_run..m.end_run) {
        bail!(
            "{}: shard {spec} of {} runs covers runs {}..{}, not {:?}",
            mp.display(),
            m.runs,
            m.first_run,
            m.end_run,
            spec.range(m.runs)
        );
    }
    Ok(m)
}

/// The scenario text a shard ran, checked against its manifest's hash.
pub fn read_scenario(dir: &Path, m: &Manifest) -> Result<String> {
    let sp = dir.join(SCENARIO);
    let text = std::fs::read_to_string(&sp).with_context(|| format!("reading {}", sp.display()))?;
    let h = format!("{:016x}", fnv64(&[text.as_bytes()]));
    if h != m.scenario_hash {
        bail!(
            "{}: hash {h}, its manifest says {} (the file was changed after the shard ran)",
            sp.display(),
            m.scenario_hash
        );
    }
    Ok(text)
}

/// How `b` differs from `a` (the campaign's defining fields).
fn differences(a: &Manifest, b: &Manifest) -> String {
    let mut d = Vec::new();
    let mut f = |name: &str, x: String, y: String| {
        if x != y {
            d.push(format!("{name} {y} (the others: {x})"));
        }
    };
    f("kind", a.kind.clone(), b.kind.clone());
    f("seed", a.seed.to_string(), b.seed.to_string());
    f("runs", a.runs.to_string(), b.runs.to_string());
    f("shards", a.shards.to_string(), b.shards.to_string());
    f("scenario", a.scenario.clone(), b.scenario.clone());
    f(
        "scenario file hash",
        a.scenario_hash.clone(),
        b.scenario_hash.clone(),
    );
    f("build", a.build.clone(), b.build.clone());
    f("options", a.options.clone(), b.options.clone());
    if d.is_empty() {
        format!("campaign {} (the others: {})", b.campaign, a.campaign)
    } else {
        d.join(", ")
    }
}

/// Check that `shards` (folder, manifest) are exactly the N shards of one campaign, each
/// once, and return them in shard order. Errors name the foreign, duplicate or missing
/// shards.
pub fn check_set(shards: Vec<(PathBuf, Manifest)>) -> Result<Vec<(PathBuf, Manifest)>> {
    if shards.is_empty() {
        bail!("no shard folders given");
    }
    // the campaign most of them belong to
    let mut count: BTreeMap<&str, usize> = BTreeMap::new();
    for (_, m) in &shards {
        *count.entry(m.campaign.as_str()).or_default() += 1;
    }
    let (major, n_major) = count
        .iter()
        .max_by_key(|(_, n)| **n)
        .map(|(c, n)| (c.to_string(), *n))
        .unwrap_or_default();
    if n_major < shards.len() {
        let Some((_, reference)) = shards.iter().find(|(_, m)| m.campaign == major) else {
            bail!("no shard of campaign {major}");
        };
        let tie = count.values().filter(|n| **n == n_major).count() > 1;
        let foreign: Vec<String> = shards
            .iter()
            .filter(|(_, m)| m.campaign != major)
            .map(|(d, m)| {
                format!(
                    "{} (shard {}/{}): {}",
                    d.display(),
                    m.shard,
                    m.shards,
                    differences(reference, m)
                )
            })
            .collect();
        bail!(
            "foreign shard{}: {} {} not of campaign {major} ({}){}",
            if foreign.len() > 1 { "s" } else { "" },
            foreign.join("; "),
            if foreign.len() > 1 { "are" } else { "is" },
            reference.scenario,
            if tie {
                " — as many shards belong to another campaign: which set is meant?"
            } else {
                ""
            }
        );
    }
    let n = shards[0].1.shards;
    let mut by_k: BTreeMap<u64, Vec<&Path>> = BTreeMap::new();
    for (d, m) in &shards {
        by_k.entry(m.shard).or_default().push(d);
    }
    let dup: Vec<String> = by_k
        .iter()
        .filter(|(_, ds)| ds.len() > 1)
        .map(|(k, ds)| {
            format!(
                "shard {k}/{n} given {} times: {}",
                ds.len(),
                ds.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(" and ")
            )
        })
        .collect();
    if !dup.is_empty() {
        bail!("duplicate shard: {}", dup.join("; "));
    }
    let missing: Vec<String> = (1..=n)
        .filter(|k| !by_k.contains_key(k))
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        bail!(
            "missing shard{} {} of campaign {major} (given {} of {n}: {})",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", "),
            shards.len(),
            shards
                .iter()
                .map(|(d, m)| format!("{} = {}/{n}", d.display(), m.shard))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let mut v = shards;
    v.sort_by_key(|(_, m)| m.shard);
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_tile_the_runs_in_order() {
        for (runs, n) in [(10u64, 3u64), (7, 7), (100_000, 4), (5, 1)] {
            let mut next = 0;
            for k in 1..=n {
                let r = ShardSpec { k, n }.range(runs);
                assert_eq!(r.start, next);
                let len = r.end - r.start;
                // sizes ⌊R/N⌋ or ⌈R/N⌉
                assert!(
                    len == runs / n || len == runs.div_ceil(n),
                    "{runs} {n} {r:?}"
                );
                next = r.end;
            }
            assert_eq!(next, runs);
        }
    }

    #[test]
    fn shard_specs_parse_and_refuse() {
        let s: ShardSpec = "3/8".parse().expect("3/8");
        assert_eq!((s.k, s.n), (3, 8));
        for bad in ["0/4", "5/4", "1/0", "x/2", "3", ""] {
            let e = bad.parse::<ShardSpec>().expect_err(bad).to_string();
            assert!(e.contains("--shard"), "{e}");
        }
        assert!(ShardSpec { k: 1, n: 5 }.check(4).is_err());
    }
}
