//! `padnav fly --scenario F [--json F] [--nav-csv F [--nav-velocity-frame own|truth]] [--truth-csv F] [--budget]`: pad + flight in one process.

use crate::chain::plain::{
    nav_row_msg, nav_row_msg_in_ned_of, run_mission, truth_row, HandoffSource, MissionOutcome,
};
use crate::cli::{FlyArgs, VelocityFrame};
use crate::flight::{print_summary, summarize};
use crate::output::{write_json, Csv, NAV_HEADER};
use crate::replay::initial_state;
use crate::scenario;
use anyhow::{Context, Result};
use padnav_config::Scenario;

pub fn run(a: FlyArgs) -> Result<()> {
    let sc = scenario::load(
        a.scenario.as_deref(),
        scenario::DEFAULT_MISSION,
        "built-in naro1",
    )?;
    anyhow::ensure!(
        sc.run.flight_duration_s > 0.0,
        "scenario has run.flight_duration_s = 0: nothing to fly (use `padnav align`)"
    );
    let name = a
        .scenario
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "built-in naro1".into());
    let out = run_mission(&sc, HandoffSource::Alignment, false)?;
    let s = summarize(&sc, &name, &out, a.budget)?;
    print_summary(&s);
    write_files(&a, &sc, &out)?;
    if let Some(p) = &a.json {
        write_json(p, &s)?;
        crate::say!("summary: {}", p.display());
    }
    Ok(())
}

fn write_files(a: &FlyArgs, sc: &Scenario, out: &MissionOutcome) -> Result<()> {
    let t0 = out.liftoff_sample as f64 * out.dt_s;
    if let Some(p) = &a.nav_csv {
        let mut csv = Csv::create(p, NAV_HEADER)?;
        for (i, n) in out.nav.iter().enumerate() {
            let t_s = t0 + (i + 1) as f64 * out.dt_s;
            let row = match a.nav_velocity_frame {
                VelocityFrame::Own => nav_row_msg(t_s, n),
                VelocityFrame::Truth => {
                    let t = out.truth.get(i).with_context(|| {
                        format!(
                            "no truth at flight sample {} for the truth-NED velocity",
                            i + 1
                        )
                    })?;
                    nav_row_msg_in_ned_of(t_s, n, &t.r_e_m)
                }
            };
            csv.nav_row(&row)?;
        }
        csv.finish()?;
        let frame = match a.nav_velocity_frame {
            VelocityFrame::Own => "its own position's NED",
            VelocityFrame::Truth => "the true position's NED",
        };
        crate::say!("navigation: {} (velocity in {frame})", p.display());
    }
    if let Some(p) = &a.truth_csv {
        let mut csv = Csv::create(p, NAV_HEADER)?;
        for (i, t) in out.truth.iter().enumerate() {
            let mut r = truth_row(t);
            r.t_s = t0 + (i + 1) as f64 * out.dt_s;
            csv.nav_row(&r)?;
        }
        csv.finish()?;
        crate::say!(
            "truth: {} (velocity in the true position's NED)",
            p.display()
        );
    }
    if let Some(p) = &a.imu_csv {
        let mut csv = Csv::create(p, padnav_sensor::replay::IMU_HEADER)?;
        for (i, (dth, dv)) in out.imu_increments_s.iter().enumerate() {
            csv.row(format_args!(
                "{},{},{},{},{},{},{}",
                t0 + (i + 1) as f64 * out.dt_s,
                dth[0],
                dth[1],
                dth[2],
                dv[0],
                dv[1],
                dv[2]
            ))?;
        }
        csv.finish()?;
        crate::say!("imu increments: {}", p.display());
    }
    if let Some(p) = &a.initial_out {
        let init = initial_state(&out.handoff, sc, t0);
        std::fs::write(p, toml::to_string(&init)?)
            .with_context(|| format!("writing {}", p.display()))?;
        crate::say!("initial state: {}", p.display());
    }
    Ok(())
}
