//! File source (`[sensor] source = "file"`): a recorded IMU stream replayed through the
//! chain as the same `imu/samples` the simulator publishes (INTERFACES.md "File source").
//!
//! - **IMU** (`imu_csv`, the replay format of [`crate::replay`]): increments over
//!   `(t_{k−1}, t_k]` in S, pad and flight, from power-on. Row time `t_s` is sample
//!   `k = t_s/T` (T = 1/`imu.rate_hz`), which must lie on that grid to 1e-6 of an interval.
//!   Sample 0 (power-on, all counts 0) is published first, as the simulator does; then one
//!   sample per row with the cumulative counts of the AF converter at the datasheet's pulse
//!   weights (`imu.gyro_quantum_arcsec`, `imu.accel_quantum_mps`), the sub-pulse remainder
//!   carried on (a file written from counts, as `padnav fly --imu-csv` writes it, gives back
//!   exactly its counts). A missing row is a gap: its sample is not published (the
//!   consumers count it as lost, as for a dropped message) and the gap is counted with its
//!   line. Malformed rows, non-monotonic or off-grid times are errors naming the line.
//! - **Liftoff**: `liftoff_s` (the last pad sample is `liftoff_s/T`), else detected from
//!   the accelerometers (the shared `LiftoffDetector`: the sample before sustained specific
//!   force above 1.1 g).
//! - **Optical** (`optical_csv`, optional): `t_s,azimuth_deg,sigma_arcsec[,azimuth_rad]`,
//!   published with the IMU sample at `t_s` (the exact `azimuth_rad`, when given, wins).
//! - **Truth** (`truth_csv`, optional): the navigation/truth columns
//!   `t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg`, published
//!   as `sim/truth` at its sample (specific force: the recorded accelerometers'). Without
//!   it nothing is published on `sim/truth` and the errors against truth are unavailable.
//! - **GPS** (`gps_csv`, optional): [`GPS_HEADER`], one fix per row at its fix time
//!   `t_fix_s` (any time, not only the IMU grid), published on `gps/fix` with the first
//!   IMU sample at or after it (one per sample; a later one waits for the next sample),
//!   `header.sample_seq` the sample at or before it. ECEF position and velocity follow from
//!   the geodetic and NED columns. A row of quality 0 (no fix) has its position, velocity
//!   and 1σ columns ignored (written 0): it is published with position and velocity 0 and
//!   an infinite 1σ, as the simulated receiver's outages are.
//!
//! The files are read whole at start (the default mission's 97,000 rows are 8 MB as
//! samples); the 100 Hz step then only indexes them.

use crate::imu_model::{IDEAL_ACCEL_QUANTUM_MPS, IDEAL_GYRO_QUANTUM_RAD};
use crate::replay::{parse_imu, ReplayError};
use crate::SensorError;
use nalgebra::{Matrix3, Vector3};
use padnav_config::Scenario;
use padnav_frames::earth::{c_n_e, geodetic_to_ecef, Geodetic};
use padnav_frames::rot::dcm_from_euler321;
use padnav_frames::units::{ARCSEC, DEG};
use padnav_messages::imu::LiftoffDetector;
use padnav_messages::status::GpsFixQuality;
use padnav_messages::{status, GpsFix, Header, ImuSample, Message, OpticalAzimuth, Truth};
use std::io::BufRead;

/// Header of the optical file (the fourth column is optional).
pub const OPTICAL_HEADER: &str = "t_s,azimuth_deg,sigma_arcsec";
/// Header of the optical file with the exact azimuth in radians.
pub const OPTICAL_HEADER_RAD: &str = "t_s,azimuth_deg,sigma_arcsec,azimuth_rad";
/// Header of the truth file (INTERFACES.md navigation/truth columns).
pub const TRUTH_HEADER: &str =
    "t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg";
/// Header of the GPS file (the `gps/fix` fields in edge units; INTERFACES.md "GPS file").
pub const GPS_HEADER: &str = "t_fix_s,quality,satellites,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,sigma_n_m,sigma_e_m,sigma_d_m,sigma_vn_mps,sigma_ve_mps,sigma_vd_mps";
/// A row time must be within this fraction of an interval of the sample grid.
pub const GRID_TOLERANCE: f64 = 1e-6;

/// A gap in the IMU file: samples missing before the row at `line`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FileGap {
    pub line: usize,
    /// Samples missing before it.
    pub missing: u64,
}

/// What the file source read.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FileSummary {
    pub imu_rows: u64,
    pub optical_rows: u64,
    pub truth_rows: u64,
    pub gps_rows: u64,
    pub gaps: Vec<FileGap>,
    /// The liftoff sample and whether it was given (`liftoff_s`) or detected.
    pub liftoff_sample: u64,
    pub liftoff_detected: bool,
    pub last_sample: u64,
}

/// One sample of the file source.
#[derive(Debug, Clone, Copy)]
pub struct FileOutput {
    pub imu: ImuSample,
    pub optical: Option<OpticalAzimuth>,
    pub truth: Option<Truth>,
    pub gps: Option<GpsFix>,
}

/// The file source, read and checked at start.
pub struct FileSource {
    /// One entry per published sample (sample 0 first), in order.
    samples: Vec<ImuSample>,
    optical: Vec<(u64, f64, f64)>,
    truth: Vec<Truth>,
    /// GPS fixes and the sample each is due at (the first at or after its fix time).
    gps: Vec<(u64, GpsFix)>,
    next_gps: usize,
    gps_seq: u64,
    next: usize,
    next_optical: usize,
    next_truth: usize,
    optical_seq: u64,
    dt_s: f64,
    summary: FileSummary,
}

fn malformed(file: &str, line: usize, message: String) -> SensorError {
    SensorError::Replay(ReplayError::Malformed {
        file: file.into(),
        line,
        message,
    })
}

fn open(path: &str) -> Result<std::io::BufReader<std::fs::File>, SensorError> {
    std::fs::File::open(path)
        .map(std::io::BufReader::new)
        .map_err(|source| {
            SensorError::Replay(ReplayError::Io {
                file: path.into(),
                source,
            })
        })
}

/// Sample number of a row time on the grid of `dt_s`, or an error naming the line.
fn sample_of(t_s: f64, dt_s: f64, file: &str, line: usize) -> Result<u64, SensorError> {
    let x = t_s / dt_s;
    let k = x.round();
    if !(k >= 0.0 && (x - k).abs() <= GRID_TOLERANCE && k < 1e15) {
        return Err(malformed(
            file,
            line,
            format!("time {t_s} s is not on the IMU's sample grid (every {dt_s} s from power-on)"),
        ));
    }
    Ok(k as u64)
}

/// Numeric rows of a small CSV with one of the given headers: `(line, values)`.
fn parse_table<R: BufRead>(
    reader: R,
    file: &str,
    headers: &[&str],
) -> Result<Vec<(usize, Vec<f64>)>, SensorError> {
    let mut cols = 0;
    let mut rows = Vec::new();
    for (i, line) in reader.lines().enumerate() {
        let n = i + 1;
        let line = line.map_err(|source| {
            SensorError::Replay(ReplayError::Io {
                file: file.into(),
                source,
            })
        })?;
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        if cols == 0 {
            let h = l.replace(' ', "");
            match headers.iter().find(|x| **x == h) {
                Some(x) => cols = x.split(',').count(),
                None => {
                    return Err(malformed(
                        file,
                        n,
                        format!("expected the header `{}`, found `{l}`", headers[0]),
                    ))
                }
            }
            continue;
        }
        let v: Vec<&str> = l.split(',').collect();
        if v.len() != cols {
            return Err(malformed(
                file,
                n,
                format!("expected {cols} columns, found {}", v.len()),
            ));
        }
        let mut row = Vec::with_capacity(cols);
        for (j, f) in v.iter().enumerate() {
            let f = f.trim();
            match f.parse::<f64>() {
                Ok(x) if x.is_finite() => row.push(x),
                _ => {
                    return Err(malformed(
                        file,
                        n,
                        format!("column {}: `{f}` is not a finite number", j + 1),
                    ))
                }
            }
        }
        if let Some((_, prev)) = rows.last() {
            let prev: &Vec<f64> = prev;
            if row[0] <= prev[0] {
                return Err(malformed(
                    file,
                    n,
                    format!(
                        "time {} s is not after the previous row's {} s (non-monotonic)",
                        row[0], prev[0]
                    ),
                ));
            }
        }
        rows.push((n, row));
    }
    if cols == 0 {
        return Err(malformed(
            file,
            1,
            format!("missing header `{}`", headers[0]),
        ));
    }
    Ok(rows)
}

/// Cumulative counts of increments at pulse weight `q`, the remainder carried on: an
/// increment that is a whole number of pulses (to 1e-9 of one) gives exactly that number.
#[derive(Debug, Clone, Copy)]
struct Counter {
    q: f64,
    counts: i64,
    residual_pulses: f64,
}
impl Counter {
    fn push(&mut self, d: f64) -> i64 {
        let x = self.residual_pulses + d / self.q;
        let n = (x + 1e-9).floor();
        self.residual_pulses = x - n;
        self.counts += n as i64;
        self.counts
    }
}

impl FileSource {
    /// Read and check the files of `sc.sensor` (validated scenario, `source = "file"`).
    pub fn open(sc: &Scenario) -> Result<FileSource, SensorError> {
        let cfg = &sc.sensor;
        let dt_s = sc.dt_s();
        let dt_ns = (1e9 / sc.imu.rate_hz).round() as i64;
        let imu_path = cfg
            .imu_csv
            .as_deref()
            .ok_or_else(|| SensorError::Scenario("sensor.imu_csv is required".into()))?;
        let log = parse_imu(open(imu_path)?, imu_path)?;
        let qg = if sc.imu.gyro_quantum_arcsec > 0.0 {
            sc.imu.gyro_quantum_arcsec * ARCSEC
        } else {
            IDEAL_GYRO_QUANTUM_RAD
        };
        let qa = if sc.imu.accel_quantum_mps > 0.0 {
            sc.imu.accel_quantum_mps
        } else {
            IDEAL_ACCEL_QUANTUM_MPS
        };
        let header = |k: u64| Header {
            seq: k,
            sample_seq: k,
            t_sample_ns: k as i64 * dt_ns,
            status: status::VALID,
            ..Default::default()
        };
        let mut gyro = [Counter {
            q: qg,
            counts: 0,
            residual_pulses: 0.0,
        }; 3];
        let mut accel = [Counter {
            q: qa,
            counts: 0,
            residual_pulses: 0.0,
        }; 3];
        let mut samples = Vec::with_capacity(log.rows.len() + 1);
        let mut s0 = ImuSample {
            header: header(0),
            gyro_quantum_rad: qg,
            accel_quantum_mps: qa,
            ..Default::default()
        };
        s0.seal();
        samples.push(s0);
        let mut summary = FileSummary::default();
        let mut prev_k = 0u64;
        let mut f_b = Vec::with_capacity(log.rows.len() + 1);
        f_b.push((0u64, Vector3::zeros()));
        let c_s_b = Matrix3::from_fn(|i, j| sc.imu.mounting[i][j]);
        for (r, &line) in log.rows.iter().zip(&log.lines) {
            let k = sample_of(r.t_s, dt_s, imu_path, line)?;
            if k <= prev_k {
                return Err(malformed(
                    imu_path,
                    line,
                    format!(
                        "time {} s is sample {k}, not after the previous row's sample {prev_k} (power-on is sample 0)",
                        r.t_s
                    ),
                ));
            }
            if k > prev_k + 1 {
                summary.gaps.push(FileGap {
                    line,
                    missing: k - prev_k - 1,
                });
            }
            let mut s = ImuSample {
                header: header(k),
                gyro_quantum_rad: qg,
                accel_quantum_mps: qa,
                ..Default::default()
            };
            for i in 0..3 {
                s.gyro_counts[i] = gyro[i].push(r.dtheta_rad[i]);
                s.accel_counts[i] = accel[i].push(r.dv_mps[i]);
            }
            f_b.push((
                k,
                c_s_b * Vector3::from(r.dv_mps) / (dt_s * (k - prev_k) as f64),
            ));
            samples.push(s);
            prev_k = k;
        }
        summary.imu_rows = log.rows.len() as u64;
        summary.last_sample = prev_k;
        // liftoff: given, or the sample before sustained thrust
        let liftoff = match cfg.liftoff_s {
            Some(t) => {
                let k = (t / dt_s).round() as u64;
                if k == 0 || k > prev_k {
                    return Err(SensorError::Scenario(format!(
                        "sensor.liftoff_s = {t} s is outside the IMU file ({} s to {} s)",
                        dt_s,
                        prev_k as f64 * dt_s
                    )));
                }
                k
            }
            None => {
                // the detector decodes sealed samples
                for s in samples.iter_mut() {
                    s.seal();
                }
                let mut det = LiftoffDetector::new();
                let found = samples.iter().find_map(|s| det.push(s, dt_s));
                summary.liftoff_detected = true;
                match found {
                    Some(k) if k >= 2 => k - 1,
                    _ => {
                        return Err(SensorError::Scenario(format!(
                            "{imu_path}: no liftoff found (no sustained specific force above {:.2} m/s²); give sensor.liftoff_s",
                            padnav_messages::imu::LIFTOFF_SPECIFIC_FORCE_MPS2
                        )))
                    }
                }
            }
        };
        summary.liftoff_sample = liftoff;
        for s in samples.iter_mut() {
            if s.header.seq > liftoff {
                s.header.status |= status::IN_FLIGHT;
            }
            s.seal();
        }
        let mut optical = Vec::new();
        if let Some(p) = cfg.optical_csv.as_deref() {
            for (line, v) in parse_table(open(p)?, p, &[OPTICAL_HEADER, OPTICAL_HEADER_RAD])? {
                let k = sample_of(v[0], dt_s, p, line)?;
                let yaw_rad = if v.len() == 4 { v[3] } else { v[1] * DEG };
                optical.push((k, yaw_rad, v[2] * ARCSEC));
            }
            summary.optical_rows = optical.len() as u64;
        }
        let mut truth = Vec::new();
        if let Some(p) = cfg.truth_csv.as_deref() {
            let mut j = 0;
            for (line, v) in parse_table(open(p)?, p, &[TRUTH_HEADER])? {
                let k = sample_of(v[0], dt_s, p, line)?;
                while j + 1 < f_b.len() && f_b[j].0 < k {
                    j += 1;
                }
                let f = if f_b[j].0 == k {
                    f_b[j].1
                } else {
                    Vector3::zeros()
                };
                truth.push(truth_of(&v, k, k as i64 * dt_ns, &f));
            }
            summary.truth_rows = truth.len() as u64;
        }
        let mut gps = Vec::new();
        if let Some(p) = cfg.gps_csv.as_deref() {
            for (line, v) in parse_table(open(p)?, p, &[GPS_HEADER])? {
                gps.push(gps_of(&v, dt_s, p, line)?);
            }
            summary.gps_rows = gps.len() as u64;
        }
        Ok(FileSource {
            samples,
            optical,
            truth,
            gps,
            next_gps: 0,
            gps_seq: 0,
            next: 0,
            next_optical: 0,
            next_truth: 0,
            optical_seq: 0,
            dt_s,
            summary,
        })
    }

    /// What was read (rows, gaps, liftoff).
    pub fn summary(&self) -> &FileSummary {
        &self.summary
    }
    /// Sample interval (s).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }
    /// The last sample's number.
    pub fn last_sample(&self) -> u64 {
        self.summary.last_sample
    }

    /// The next sample (with the optical reading and truth at it), `None` after the last.
    pub fn next_sample(&mut self) -> Option<FileOutput> {
        let imu = *self.samples.get(self.next)?;
        self.next += 1;
        let k = imu.header.seq;
        let mut optical = None;
        // readings between published samples (a gap) go out with the next sample
        while let Some(&(ko, yaw_rad, sigma_rad)) = self.optical.get(self.next_optical) {
            if ko > k {
                break;
            }
            self.next_optical += 1;
            let mut m = OpticalAzimuth {
                header: Header {
                    seq: self.optical_seq,
                    sample_seq: k,
                    t_sample_ns: imu.header.t_sample_ns,
                    status: status::VALID,
                    ..Default::default()
                },
                yaw_rad,
                sigma_rad,
            };
            self.optical_seq += 1;
            m.seal();
            optical = Some(m);
        }
        let mut truth = None;
        while let Some(t) = self.truth.get(self.next_truth) {
            if t.header.sample_seq > k {
                break;
            }
            self.next_truth += 1;
            if t.header.sample_seq == k {
                truth = Some(*t);
            }
        }
        let mut gps = None;
        if let Some(&(due, m)) = self.gps.get(self.next_gps) {
            if due <= k {
                self.next_gps += 1;
                let mut m = m;
                m.header.seq = self.gps_seq;
                self.gps_seq += 1;
                m.seal();
                gps = Some(m);
            }
        }
        Some(FileOutput {
            imu,
            optical,
            truth,
            gps,
        })
    }
}

/// The `sim/truth` message of a truth row (NAV_HEADER columns).
fn truth_of(v: &[f64], k: u64, t_sample_ns: i64, f_b: &Vector3<f64>) -> Truth {
    let g = Geodetic {
        lat_rad: v[1] * DEG,
        lon_rad: v[2] * DEG,
        h_m: v[3],
    };
    let c_ne = c_n_e(g.lat_rad, g.lon_rad);
    let v_ned = Vector3::new(v[4], v[5], v[6]);
    let rpy = [v[7] * DEG, v[8] * DEG, v[9] * DEG];
    let c_b_e = c_ne * dcm_from_euler321(rpy[0], rpy[1], rpy[2]);
    let mut m = Truth {
        header: Header {
            seq: k,
            sample_seq: k,
            t_sample_ns,
            status: status::VALID,
            ..Default::default()
        },
        r_e_m: geodetic_to_ecef(&g).into(),
        v_e_mps: (c_ne * v_ned).into(),
        c_b_e: crate::rows(&c_b_e),
        lat_rad: g.lat_rad,
        lon_rad: g.lon_rad,
        h_m: g.h_m,
        v_ned_mps: v_ned.into(),
        rpy_rad: rpy,
        f_b_mps2: (*f_b).into(),
    };
    m.seal();
    m
}

/// A GPS row ([`GPS_HEADER`]) as the fix it records and the sample it is due at.
fn gps_of(v: &[f64], dt_s: f64, file: &str, line: usize) -> Result<(u64, GpsFix), SensorError> {
    let t = v[0];
    if !(0.0..1e7).contains(&t) {
        return Err(malformed(
            file,
            line,
            format!("fix time {t} s is not a mission time (s since power-on)"),
        ));
    }
    let x = t / dt_s;
    // at or before / at or after, to 1e-6 of an interval (a time on the grid is its sample)
    let k_at = (x + GRID_TOLERANCE).floor() as u64;
    let due = (x - GRID_TOLERANCE).ceil() as u64;
    let t_fix_ns = (t * 1e9).round() as i64;
    let quality = if v[1] == 0.0 {
        GpsFixQuality::NoFix
    } else if v[1] == 1.0 {
        GpsFixQuality::Fix3d
    } else {
        return Err(malformed(
            file,
            line,
            format!("quality {} is not 0 (no fix) or 1 (3-D fix)", v[1]),
        ));
    };
    let sats = v[2];
    if !((0.0..=64.0).contains(&sats) && sats.fract() == 0.0) {
        return Err(malformed(
            file,
            line,
            format!("satellites {sats} is not a count in 0..=64"),
        ));
    }
    let mut m = GpsFix {
        header: Header {
            sample_seq: k_at,
            t_sample_ns: (k_at as f64 * dt_s * 1e9).round() as i64,
            status: status::VALID,
            ..Default::default()
        },
        t_fix_ns,
        quality: quality as u32,
        satellites: sats as u32,
        ..Default::default()
    };
    if quality == GpsFixQuality::NoFix {
        m.satellites = 0;
        m.pos_sigma_ned_m = [f64::INFINITY; 3];
        m.vel_sigma_ned_mps = [f64::INFINITY; 3];
        return Ok((due, m));
    }
    if !(v[3].abs() <= 90.0 && v[9..].iter().all(|s| *s >= 0.0)) {
        return Err(malformed(
            file,
            line,
            "latitude beyond ±90° or a negative 1σ".into(),
        ));
    }
    let g = Geodetic {
        lat_rad: v[3] * DEG,
        lon_rad: v[4] * DEG,
        h_m: v[5],
    };
    let v_ned = Vector3::new(v[6], v[7], v[8]);
    m.r_e_m = geodetic_to_ecef(&g).into();
    m.lat_rad = g.lat_rad;
    m.lon_rad = g.lon_rad;
    m.h_m = g.h_m;
    m.v_e_mps = (c_n_e(g.lat_rad, g.lon_rad) * v_ned).into();
    m.v_ned_mps = v_ned.into();
    m.pos_sigma_ned_m = [v[9], v[10], v[11]];
    m.vel_sigma_ned_mps = [v[12], v[13], v[14]];
    Ok((due, m))
}

/// The timeline of a file source, for the scenario every process reads: the liftoff
/// sample and the last sample (reads the IMU file).
pub fn timeline(sc: &Scenario) -> Result<FileSummary, SensorError> {
    FileSource::open(sc).map(|f| f.summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    }

    fn scenario(imu: String) -> Scenario {
        let mut sc = Scenario::default();
        sc.sensor.source = padnav_config::SourceKind::File;
        sc.sensor.imu_csv = Some(imu);
        sc
    }

    #[test]
    fn counts_gaps_and_bad_rows() {
        let dir = std::env::temp_dir().join(format!("padnav-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let q = 2.0 * ARCSEC;
        // 3 pulses, then a gap of 2 samples, then 1 pulse; dv 0.0017 m/s pulses
        let text = format!(
            "{}\n0.01,{},0,0,0,0,-0.0170\n0.02,{},0,0,0,0,-0.0170\n0.05,{},0,0,0,0,-0.0170\n",
            crate::replay::IMU_HEADER,
            3.0 * q,
            3.0 * q,
            q
        );
        let mut sc = scenario(write(&dir, "imu.csv", &text));
        sc.sensor.liftoff_s = Some(0.02);
        let mut f = FileSource::open(&sc).unwrap();
        assert_eq!(
            f.summary().gaps,
            vec![FileGap {
                line: 4,
                missing: 2
            }]
        );
        assert_eq!(f.summary().liftoff_sample, 2);
        let seqs: Vec<(u64, i64, i64, bool)> = std::iter::from_fn(|| f.next_sample())
            .map(|o| {
                (
                    o.imu.header.seq,
                    o.imu.gyro_counts[0],
                    o.imu.accel_counts[2],
                    o.imu.header.status & status::IN_FLIGHT != 0,
                )
            })
            .collect();
        assert_eq!(
            seqs,
            vec![
                (0, 0, 0, false),
                (1, 3, -10, false),
                (2, 6, -20, false),
                (5, 7, -30, true)
            ]
        );
        // off the grid, before power-on, non-monotonic: errors naming the line
        for (body, line, what) in [
            ("0.015,0,0,0,0,0,0\n", 2, "sample grid"),
            (
                "0.01,0,0,0,0,0,0\n0.01000000001,0,0,0,0,0,0\n",
                3,
                "not after",
            ),
            ("0.02,0,0,0,0,0,0\n0.01,0,0,0,0,0,0\n", 3, "non-monotonic"),
        ] {
            let sc = scenario(write(
                &dir,
                "bad.csv",
                &format!("{}\n{body}", crate::replay::IMU_HEADER),
            ));
            let e = FileSource::open(&sc).err().expect("refused").to_string();
            assert!(
                e.contains(&format!("bad.csv:{line}:")) && e.contains(what),
                "{e}"
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn liftoff_is_detected_from_the_accelerometers_or_refused() {
        let dir = std::env::temp_dir().join(format!("padnav-file-lo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // 1 g along −x_S for 200 samples, then 2 g (above the 1.1 g threshold) for 50
        let mut text = format!("{}\n", crate::replay::IMU_HEADER);
        for k in 1..=250u32 {
            let g = if k <= 200 { 9.80665 } else { 2.0 * 9.80665 };
            text += &format!("{},0,0,0,{},0,0\n", k as f64 * 0.01, -g * 0.01);
        }
        let sc = scenario(write(&dir, "lo.csv", &text));
        let f = FileSource::open(&sc).unwrap();
        // sample 201 is the first of sustained thrust: the pad phase ends at 200
        assert_eq!(f.summary().liftoff_sample, 200);
        assert!(f.summary().liftoff_detected);
        // no thrust at all: refused, not a liftoff at the end of the file
        let still: String = text.lines().take(201).map(|l| format!("{l}\n")).collect();
        let sc = scenario(write(&dir, "still.csv", &still));
        let e = FileSource::open(&sc).err().expect("refused").to_string();
        assert!(
            e.contains("no liftoff found") && e.contains("sensor.liftoff_s"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// The GPS file: each fix goes out with the first sample at or after its time (one per
    /// sample), carries the sample at or before it, its ECEF position from the geodetic
    /// columns; a no-fix row is published without a fix; bad rows name their line.
    #[test]
    fn gps_rows_are_published_at_their_time_or_refused_by_line() {
        let dir = std::env::temp_dir().join(format!("padnav-file-gps-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut imu = format!("{}\n", crate::replay::IMU_HEADER);
        for k in 1..=10u32 {
            imu += &format!("{},0,0,0,0,0,-0.098\n", k as f64 * 0.01);
        }
        let mut sc = scenario(write(&dir, "imu.csv", &imu));
        sc.sensor.liftoff_s = Some(0.05);
        let gps = format!(
            "{GPS_HEADER}\n0.025,1,9,34.43,127.53,10.0,1.0,2.0,-3.0,5,5,8,0.1,0.1,0.2\n0.03,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n"
        );
        sc.sensor.gps_csv = Some(write(&dir, "gps.csv", &gps));
        let mut f = FileSource::open(&sc).unwrap();
        assert_eq!(f.summary().gps_rows, 2);
        let out: Vec<(u64, GpsFix)> = std::iter::from_fn(|| f.next_sample())
            .filter_map(|o| o.gps.map(|g| (o.imu.header.seq, g)))
            .collect();
        assert_eq!(out.len(), 2);
        // 0.025 s: published with sample 3 (0.03 s), valid at sample 2 (0.02 s)
        let (k, g) = out[0];
        assert_eq!((k, g.header.sample_seq, g.t_fix_ns), (3, 2, 25_000_000));
        assert_eq!(g.quality, GpsFixQuality::Fix3d as u32);
        let r = geodetic_to_ecef(&Geodetic {
            lat_rad: 34.43 * DEG,
            lon_rad: 127.53 * DEG,
            h_m: 10.0,
        });
        assert!((Vector3::from(g.r_e_m) - r).norm() < 1e-6);
        assert_eq!(g.pos_sigma_ned_m, [5.0, 5.0, 8.0]);
        // 0.03 s, on the grid: due at sample 3 too, so it waits for sample 4
        let (k, g) = out[1];
        assert_eq!((k, g.header.sample_seq, g.header.seq), (4, 3, 1));
        assert_eq!(g.quality, GpsFixQuality::NoFix as u32);
        assert!(g.pos_sigma_ned_m[0].is_infinite());
        for (row, what) in [
            ("0.02,2,9,0,0,0,0,0,0,1,1,1,1,1,1", "quality"),
            ("0.02,1,9,95,0,0,0,0,0,1,1,1,1,1,1", "latitude"),
            ("0.02,1,9.5,0,0,0,0,0,0,1,1,1,1,1,1", "satellites"),
            ("0.02,1,9,0,0,0,0,0,0,1,1", "columns"),
        ] {
            sc.sensor.gps_csv = Some(write(
                &dir,
                "bad-gps.csv",
                &format!("{GPS_HEADER}\n{row}\n"),
            ));
            let e = FileSource::open(&sc).err().expect("refused").to_string();
            assert!(e.contains("bad-gps.csv:2:") && e.contains(what), "{e}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
