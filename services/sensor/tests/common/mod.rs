//! What the sensor's tests and benches share: a recording for the file source.
//!
//! The benches include this file (`#[path]`) too.

// Each target compiles this module on its own and uses only part of it.
#![allow(dead_code)]

use padnav_config::Scenario;

/// A recording of `n` samples at 100 Hz in `dir`: IMU increments (1 g on −x_S, an Earth-rate
/// sized gyro increment), a 1 Hz optical file and a truth row per sample, at full precision
/// (the longest rows `padnav fly --imu-csv` writes); lift-off at `liftoff_s`.
pub fn recording(dir: &std::path::Path, n: u64, liftoff_s: f64) -> Scenario {
    use std::fmt::Write;
    let (mut imu, mut opt, mut truth) = (
        format!("{}\n", padnav_sensor::replay::IMU_HEADER),
        format!("{}\n", padnav_sensor::file::OPTICAL_HEADER),
        format!("{}\n", padnav_sensor::file::TRUTH_HEADER),
    );
    for k in 1..=n {
        let t = k as f64 * 0.01;
        writeln!(
            imu,
            "{t},7.292115e-7,1.5e-8,-2.25e-9,-0.0980665,1.2e-6,-3.4e-7"
        )
        .unwrap();
        if k % 100 == 0 {
            writeln!(opt, "{t},170.00055555555556,2").unwrap();
        }
        writeln!(
            truth,
            "{t},34.430000000000007,127.53000000000001,0.012345678901234,0.00012345678901234,-0.00023456789012345,0.000345678901234,0.0012345678901234,89.999876543210987,170.00012345678901"
        )
        .unwrap();
    }
    let mut sc = Scenario::default();
    sc.sensor.source = padnav_config::SourceKind::File;
    for (name, text, slot) in [
        ("imu.csv", imu, &mut sc.sensor.imu_csv),
        ("optical.csv", opt, &mut sc.sensor.optical_csv),
        ("truth.csv", truth, &mut sc.sensor.truth_csv),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        *slot = Some(p.display().to_string());
    }
    sc.sensor.liftoff_s = Some(liftoff_s);
    sc
}
