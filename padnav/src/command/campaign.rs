//! `padnav campaign merge DIR… --out DIR`: the shards of one campaign merged into the
//! single-machine products ([`crate::campaign::merge`]).

use crate::campaign::merge::merge;
use crate::campaign::output::print_stats;
use crate::cli::CampaignCommand;
use anyhow::Result;

pub fn run(c: &CampaignCommand) -> Result<()> {
    let CampaignCommand::Merge(a) = c;
    let t0 = std::time::Instant::now();
    let m = merge(&a.shards, &a.out)?;
    if let Some(s) = &m.stats {
        print_stats(s);
        crate::say!();
    }
    if let Some(t) = &m.table {
        crate::say_raw!("{t}");
    }
    crate::say!(
        "merged {} shards of {} campaign {} ({} runs) in {:.2} s",
        m.shards,
        m.kind,
        m.campaign,
        m.runs,
        t0.elapsed().as_secs_f64()
    );
    for f in &m.files {
        crate::say!("{}", f.display());
    }
    Ok(())
}
