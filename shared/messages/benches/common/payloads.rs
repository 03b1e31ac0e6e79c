//! Flight-like payloads for the benches of the crates that carry them (messages, navigation,
//! telemetry): non-zero bytes in every field the CRC covers. Each bench target includes this
//! file (`#[path]`) and uses only part of it; none is sealed, so a bench seals where its
//! measurement wants it.

#![allow(dead_code)]

use padnav_messages::{ImuSample, NavState};

/// Gyro pulse weight (rad): 2″ (ALGORITHMS.md, IMU and AF converter).
const GYRO_QUANTUM_RAD: f64 = 9.696e-6;
/// Accelerometer pulse weight (m/s): 1.7 mm/s (ALGORITHMS.md, IMU and AF converter).
const ACCEL_QUANTUM_MPS: f64 = 0.0017;
/// Sample period (ns): 100 Hz (ALGORITHMS.md, IMU and AF converter).
const DT_NS: i64 = 10_000_000;

/// IMU sample `seq` (counts growing with it), at its 100 Hz time.
pub fn imu(seq: u64) -> ImuSample {
    let k = seq as i64;
    let mut s = ImuSample {
        gyro_counts: [3 * k, -k, 17 * k],
        accel_counts: [-147 * k, 2 * k, -k],
        gyro_quantum_rad: GYRO_QUANTUM_RAD,
        accel_quantum_mps: ACCEL_QUANTUM_MPS,
        ..Default::default()
    };
    s.header.seq = seq;
    s.header.sample_seq = seq;
    s.header.t_sample_ns = k * DT_NS;
    s
}

/// A navigation state 100 s into the flight (values only need to be non-trivial bytes).
pub fn nav(seq: u64) -> NavState {
    let x = seq as f64;
    let mut m = NavState {
        r_e_m: [-3_200_123.4 + x, 4_170_456.7, 3_587_890.1 - x],
        v_e_mps: [120.5, -310.25, 880.0 + x * 1e-3],
        c_b_e: [[0.1, -0.2, 0.97], [0.3, 0.94, 0.1], [-0.95, 0.28, 0.12]],
        lat_rad: 0.59,
        lon_rad: 2.22,
        h_m: 85_000.0 + x,
        v_ned_mps: [-800.0, 140.0, -420.0],
        rpy_rad: [0.01, 0.6, 2.9],
        samples_integrated: seq,
        samples_missing: 0,
        ..Default::default()
    };
    m.header.seq = seq;
    m.header.sample_seq = seq + 43_000;
    m
}
