//! `padnav replay --imu F --initial F [--out F] [--truth F]`: navigation on a recorded IMU file.

use crate::output::{read_nav_csv, Csv, NAV_HEADER};
use crate::replay::{replay_named, InitialState};
use anyhow::{Context, Result};
use padnav_sensor::replay::parse_imu;
use std::path::Path;

pub fn run(imu: &Path, initial: &Path, out: Option<&Path>, truth: Option<&Path>) -> Result<()> {
    let text = std::fs::read_to_string(initial)
        .with_context(|| format!("reading {}", initial.display()))?;
    let init: InitialState = toml::from_str(&text).map_err(|e| {
        anyhow::anyhow!(
            "{}: {}",
            initial.display(),
            e.to_string().trim_end().replace('\n', " | ")
        )
    })?;
    let file = std::fs::File::open(imu).with_context(|| format!("opening {}", imu.display()))?;
    let log = parse_imu(std::io::BufReader::new(file), &imu.display().to_string())?;
    for g in &log.gaps {
        eprintln!("warning: {}:{}: time gap {} s → {} s ({} intervals of {} s); the increment is integrated over the whole span", imu.display(), g.line, g.t_prev_s, g.t_s, ((g.t_s - g.t_prev_s) / log.dt_s).round(), log.dt_s);
    }
    let rows = replay_named(
        &init,
        &initial.display().to_string(),
        &log,
        &imu.display().to_string(),
    )?;
    if let Some(p) = out {
        let mut csv = Csv::create(p, NAV_HEADER)?;
        for r in &rows {
            csv.nav_row(r)?;
        }
        csv.finish()?;
    }
    crate::say!(
        "replayed {} samples ({} s to {} s, dt {} s, {} gaps)",
        log.rows.len(),
        log.rows[0].t_s,
        log.rows[log.rows.len() - 1].t_s,
        log.dt_s,
        log.gaps.len()
    );
    let last = rows[rows.len() - 1];
    crate::say!("final: t {} s  lat {:.7}°  lon {:.7}°  h {:.2} m  v_ned [{:.3}, {:.3}, {:.3}] m/s  rpy [{:.4}, {:.4}, {:.4}]°", last.t_s, last.lat_deg, last.lon_deg, last.h_m, last.v_ned_mps[0], last.v_ned_mps[1], last.v_ned_mps[2], last.rpy_deg[0], last.rpy_deg[1], last.rpy_deg[2]);
    if let Some(t) = truth {
        let truth = read_nav_csv(t)?;
        let cmp = crate::compare::compare_rows(&rows, &truth);
        anyhow::ensure!(
            cmp.matched > 0,
            "{}: no truth row matches a navigation time",
            t.display()
        );
        crate::say!("vs truth ({} matched rows): max |Δpos| {:.3} m, max |Δvel| {:.4} m/s, max |Δatt| {:.2}″; final |Δpos| {:.3} m, |Δvel| {:.4} m/s, |Δatt| {:.2}″", cmp.matched, cmp.max_pos_m, cmp.max_vel_mps, cmp.max_att_arcsec, cmp.final_pos_m, cmp.final_vel_mps, cmp.final_att_arcsec);
    }
    Ok(())
}
