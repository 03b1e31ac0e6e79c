//! `padnav fly --scenario F [--json F] [--nav-csv F [--nav-velocity-frame own|truth]] [--truth-csv F] [--budget]`: pad + flight in one process.

use crate::chain::plain::{
    nav_row_msg, nav_row_msg_in_ned_of, run_mission_recorded, truth_row, HandoffSource,
    MissionOutcome,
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
    let out = run_mission_recorded(&sc, HandoffSource::Alignment, false, a.imu_csv.is_some())?;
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
        write_replay_files(p, sc, out)?;
    }
    if let Some(p) = &a.initial_out {
        let init = initial_state(&out.handoff, sc, t0);
        std::fs::write(p, toml::to_string(&init)?)
            .with_context(|| format!("writing {}", p.display()))?;
        crate::say!("initial state: {}", p.display());
    }
    Ok(())
}

/// The file source's inputs for the whole mission from power-on: the IMU file `p`, and
/// beside it `<stem>-optical.csv`, `<stem>-truth.csv`, `<stem>-gps.csv` and
/// `<stem>-scenario.toml` (this scenario with `[sensor] source = "file"` naming the four
/// files), so that
/// `padnav run --scenario <stem>-scenario.toml` replays the mission through the chain.
fn write_replay_files(p: &std::path::Path, sc: &Scenario, out: &MissionOutcome) -> Result<()> {
    use padnav_sensor::file::{GPS_HEADER, OPTICAL_HEADER_RAD, TRUTH_HEADER};
    let r = out
        .replay
        .as_ref()
        .context("the mission was not recorded for the replay files")?;
    let dt = out.dt_s;
    let stem = p
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "imu".into());
    let dir = p.parent().unwrap_or(std::path::Path::new(""));
    let name = |suffix: &str| dir.join(format!("{stem}-{suffix}"));
    let mut csv = Csv::create(p, padnav_sensor::replay::IMU_HEADER)?;
    for (k, dth, dv) in &r.imu {
        csv.row(format_args!(
            "{},{},{},{},{},{},{}",
            *k as f64 * dt,
            dth[0],
            dth[1],
            dth[2],
            dv[0],
            dv[1],
            dv[2]
        ))?;
    }
    csv.finish()?;
    crate::say!("imu increments (from power-on): {}", p.display());
    let opt = name("optical.csv");
    let mut csv = Csv::create(&opt, OPTICAL_HEADER_RAD)?;
    for (k, yaw_rad, sigma_rad) in &r.optical {
        csv.row(format_args!(
            "{},{},{},{}",
            *k as f64 * dt,
            yaw_rad.to_degrees(),
            sigma_rad / padnav_frames::units::ARCSEC,
            yaw_rad
        ))?;
    }
    csv.finish()?;
    crate::say!("optical azimuths: {}", opt.display());
    let tru = name("truth.csv");
    let mut csv = Csv::create(&tru, TRUTH_HEADER)?;
    for (k, t) in &r.truth {
        let mut row = truth_row(t);
        row.t_s = *k as f64 * dt;
        csv.nav_row(&row)?;
    }
    csv.finish()?;
    crate::say!("truth (from power-on, sample 0 on): {}", tru.display());
    let gps = name("gps.csv");
    let mut csv = Csv::create(&gps, GPS_HEADER)?;
    for m in &r.gps {
        let fix = m.quality == padnav_messages::status::GpsFixQuality::Fix3d as u32;
        // a no-fix row's position, velocity and 1σ are ignored by the reader: 0
        let z = |x: f64| if fix { x } else { 0.0 };
        let (s, v) = (m.pos_sigma_ned_m.map(z), m.vel_sigma_ned_mps.map(z));
        csv.row(format_args!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            m.t_fix_ns as f64 * 1e-9,
            m.quality,
            m.satellites,
            z(m.lat_rad.to_degrees()),
            z(m.lon_rad.to_degrees()),
            z(m.h_m),
            z(m.v_ned_mps[0]),
            z(m.v_ned_mps[1]),
            z(m.v_ned_mps[2]),
            s[0],
            s[1],
            s[2],
            v[0],
            v[1],
            v[2]
        ))?;
    }
    csv.finish()?;
    crate::say!("gps fixes (from power-on): {}", gps.display());
    let mut replay = sc.clone();
    let file_name = |q: &std::path::Path| {
        q.file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    replay.sensor = padnav_config::Sensor {
        source: padnav_config::SourceKind::File,
        imu_csv: Some(file_name(p)),
        optical_csv: Some(file_name(&opt)),
        truth_csv: Some(file_name(&tru)),
        gps_csv: Some(file_name(&gps)),
        liftoff_s: Some(out.liftoff_sample as f64 * dt),
    };
    let scen = name("scenario.toml");
    std::fs::write(
        &scen,
        format!(
            "# Replay of a `padnav fly` mission through the chain: `padnav run --scenario {}`\n{}",
            scen.display(),
            toml::to_string(&replay)?
        ),
    )
    .with_context(|| format!("writing {}", scen.display()))?;
    crate::say!("replay scenario: {}", scen.display());
    Ok(())
}
