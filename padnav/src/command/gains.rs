//! `padnav gains [--period-s P | --wn W] [--damping Z] [--lpf-tau-s T] | --k1 A --k2 B`.

use anyhow::Result;
use padnav_align::gains::{analyze, design, Bandwidth};

pub fn run(
    period_s: Option<f64>,
    wn: Option<f64>,
    damping: f64,
    tau_s: f64,
    k1: Option<f64>,
    k2: Option<f64>,
) -> Result<()> {
    match (k1, k2) {
        (Some(k1), Some(k2)) => {
            let r = analyze(k1, k2, tau_s)?;
            crate::say!("{r}");
        }
        _ => {
            let bw = match (period_s, wn) {
                (Some(p), _) => Bandwidth::PeriodS(p),
                (None, Some(w)) => Bandwidth::WnRadps(w),
                // the paper's design: 200 s natural period (ζ = 0.7 settles in "about 200 s")
                (None, None) => Bandwidth::PeriodS(200.0),
            };
            let d = design(bw, damping, tau_s)?;
            crate::say!("{d}");
            crate::say!();
            crate::say!("{}", analyze(d.k1_comp, d.k2_comp, tau_s)?);
        }
    }
    Ok(())
}
