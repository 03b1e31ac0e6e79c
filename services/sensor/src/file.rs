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
//! The files are streamed, never held: at start one pass reads every file through, checks
//! every row (the errors above, before anything is published) and finds the liftoff; the
//! 100 Hz step then reads the next row of each file again, through one reused line buffer
//! per file (at most [`MAX_LINE_BYTES`] a line). Memory does not grow with the recording's
//! length: the default mission's 97,000 IMU rows (about 40 MB of IMU and truth CSV) are
//! never in memory at once. A file that changes between the check and the replay is an
//! error naming it, not a different run.

use crate::replay::{check_header, finish, parse_row, ImuRow, ReplayError};
use crate::SensorError;
use nalgebra::{Matrix3, Vector3};
use padnav_config::Scenario;
use padnav_frames::earth::{c_n_e, geodetic_to_ecef, Geodetic};
use padnav_frames::rot::dcm_from_euler321;
use padnav_frames::units::{ARCSEC, DEG};
use padnav_messages::imu::LiftoffDetector;
use padnav_messages::status::GpsFixQuality;
use padnav_messages::{status, GpsFix, Header, ImuSample, Message, OpticalAzimuth, Truth};
use std::io::{BufRead, Read};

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
/// Longest line of a file source's CSV (bytes): a row of ten numbers at full precision is
/// under 300 bytes; a longer line is refused naming it, so a file without line breaks is
/// never read whole.
pub const MAX_LINE_BYTES: usize = 4096;
/// Gaps the summary lists by line (all of them are counted, [`FileSummary::gap_count`]):
/// the first hundred locate a recording's trouble; a file of gaps would otherwise list one
/// per row.
pub const MAX_LISTED_GAPS: usize = 100;
/// Most columns of a table file (the truth file's ten).
const MAX_COLS: usize = 15;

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
    /// The first [`MAX_LISTED_GAPS`] gaps, in file order.
    pub gaps: Vec<FileGap>,
    /// Every gap, and the samples they miss.
    pub gap_count: u64,
    pub missing_samples: u64,
    /// The liftoff sample and whether it was given (`liftoff_s`) or detected.
    pub liftoff_sample: u64,
    pub liftoff_detected: bool,
    pub last_sample: u64,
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

/// The data lines of a CSV file, one at a time through one reused buffer: blank lines and
/// `#` comments are skipped, every physical line counts in the numbering.
struct Lines {
    reader: std::io::BufReader<std::fs::File>,
    buf: Vec<u8>,
    /// Lines read so far (the number of the last one).
    n: usize,
    file: String,
}

impl Lines {
    fn open(path: &str) -> Result<Lines, SensorError> {
        Ok(Lines {
            reader: open(path)?,
            buf: Vec::with_capacity(256),
            n: 0,
            file: path.into(),
        })
    }

    /// The next data line: its 1-based number and its text, trimmed; `None` at the end.
    fn next(&mut self) -> Result<Option<(usize, &str)>, SensorError> {
        loop {
            self.buf.clear();
            let got = (&mut self.reader)
                .take(MAX_LINE_BYTES as u64 + 1)
                .read_until(b'\n', &mut self.buf)
                .map_err(|source| {
                    SensorError::Replay(ReplayError::Io {
                        file: self.file.clone(),
                        source,
                    })
                })?;
            if got == 0 {
                return Ok(None);
            }
            self.n += 1;
            if self.buf.len() > MAX_LINE_BYTES && self.buf.last() != Some(&b'\n') {
                return Err(malformed(
                    &self.file,
                    self.n,
                    format!("line longer than {MAX_LINE_BYTES} bytes (MAX_LINE_BYTES)"),
                ));
            }
            match std::str::from_utf8(&self.buf) {
                Ok(text) if is_blank_or_comment(text) => continue,
                Ok(_) => break,
                Err(_) => return Err(malformed(&self.file, self.n, "not UTF-8 text".into())),
            }
        }
        // checked above; the borrow is taken after the loop, which reuses the buffer
        let text = std::str::from_utf8(&self.buf).unwrap_or_default();
        Ok(Some((self.n, text.trim())))
    }
}

fn is_blank_or_comment(text: &str) -> bool {
    let l = text.trim();
    l.is_empty() || l.starts_with('#')
}

/// The rows of an IMU file (the replay format, [`crate::replay`]) one at a time, checked as
/// [`crate::replay::parse_imu`] checks them: the header, seven finite numbers, increasing
/// time; the end without a header or without a row is an error.
struct ImuRows {
    lines: Lines,
    file: String,
    saw_header: bool,
    prev_t_s: Option<f64>,
    rows: u64,
}

impl ImuRows {
    fn open(path: &str) -> Result<ImuRows, SensorError> {
        Ok(ImuRows {
            lines: Lines::open(path)?,
            file: path.into(),
            saw_header: false,
            prev_t_s: None,
            rows: 0,
        })
    }

    /// The next row and its line; `None` at the end.
    fn next(&mut self) -> Result<Option<(usize, ImuRow)>, SensorError> {
        while let Some((n, l)) = self.lines.next()? {
            if !self.saw_header {
                check_header(l, n, &self.file)?;
                self.saw_header = true;
                continue;
            }
            let row = parse_row(l, n, &self.file, self.prev_t_s)?;
            self.prev_t_s = Some(row.t_s);
            self.rows += 1;
            return Ok(Some((n, row)));
        }
        finish(self.saw_header, self.rows > 0, &self.file)?;
        Ok(None)
    }
}

/// The numeric rows of a small CSV with one of the given headers, one at a time: its
/// columns (up to [`MAX_COLS`]), the first a time that increases row by row.
struct TableRows {
    lines: Lines,
    file: String,
    headers: &'static [&'static str],
    /// Columns of the header found; 0 before it.
    cols: usize,
    prev_t_s: Option<f64>,
}

impl TableRows {
    fn open(path: &str, headers: &'static [&'static str]) -> Result<TableRows, SensorError> {
        Ok(TableRows {
            lines: Lines::open(path)?,
            file: path.into(),
            headers,
            cols: 0,
            prev_t_s: None,
        })
    }

    /// The next row: its line, its values and how many there are; `None` at the end.
    fn next(&mut self) -> Result<Option<(usize, [f64; MAX_COLS], usize)>, SensorError> {
        let file = &self.file;
        while let Some((n, l)) = self.lines.next()? {
            if self.cols == 0 {
                let h = l.replace(' ', "");
                match self.headers.iter().find(|x| **x == h) {
                    Some(x) => self.cols = x.split(',').count(),
                    None => {
                        return Err(malformed(
                            file,
                            n,
                            format!("expected the header `{}`, found `{l}`", self.headers[0]),
                        ))
                    }
                }
                continue;
            }
            let cols = self.cols;
            let found = l.split(',').count();
            if found != cols {
                return Err(malformed(
                    file,
                    n,
                    format!("expected {cols} columns, found {found}"),
                ));
            }
            let mut row = [0.0; MAX_COLS];
            for (j, f) in l.split(',').enumerate() {
                let f = f.trim();
                match f.parse::<f64>() {
                    Ok(x) if x.is_finite() => row[j] = x,
                    _ => {
                        return Err(malformed(
                            file,
                            n,
                            format!("column {}: `{f}` is not a finite number", j + 1),
                        ))
                    }
                }
            }
            if let Some(prev) = self.prev_t_s {
                if row[0] <= prev {
                    return Err(malformed(
                        file,
                        n,
                        format!(
                            "time {} s is not after the previous row's {} s (non-monotonic)",
                            row[0], prev
                        ),
                    ));
                }
            }
            self.prev_t_s = Some(row[0]);
            return Ok(Some((n, row, cols)));
        }
        if self.cols == 0 {
            return Err(malformed(
                file,
                1,
                format!("missing header `{}`", self.headers[0]),
            ));
        }
        Ok(None)
    }
}

const OPTICAL_HEADERS: &[&str] = &[OPTICAL_HEADER, OPTICAL_HEADER_RAD];
const TRUTH_HEADERS: &[&str] = &[TRUTH_HEADER];
const GPS_HEADERS: &[&str] = &[GPS_HEADER];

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

/// One sample of the file source.
#[derive(Debug, Clone, Copy)]
pub struct FileOutput {
    pub imu: ImuSample,
    pub optical: Option<OpticalAzimuth>,
    pub truth: Option<Truth>,
    pub gps: Option<GpsFix>,
}

/// The file source: checked at start, then streamed sample by sample.
pub struct FileSource {
    imu: ImuRows,
    optical: Option<TableRows>,
    truth: Option<TableRows>,
    /// The next optical reading (its sample, azimuth, σ), read ahead of its sample.
    pending_optical: Option<(u64, f64, f64)>,
    /// The next truth row (its sample, its values), read ahead of its sample.
    pending_truth: Option<(u64, [f64; MAX_COLS])>,
    gps: Option<TableRows>,
    /// The next GPS fix and the sample it is due at (the first at or after its fix time).
    pending_gps: Option<(u64, GpsFix)>,
    gps_seq: u64,
    gyro: [Counter; 3],
    accel: [Counter; 3],
    gyro_quantum_rad: f64,
    accel_quantum_mps: f64,
    c_s_b: Matrix3<f64>,
    /// The last sample published (0 once power-on was), `None` before.
    prev_k: Option<u64>,
    optical_seq: u64,
    dt_s: f64,
    dt_ns: i64,
    summary: FileSummary,
}

fn counters(q: f64) -> [Counter; 3] {
    [Counter {
        q,
        counts: 0,
        residual_pulses: 0.0,
    }; 3]
}

/// Sample `k` with the counts so far (status VALID, not sealed).
fn sample(
    k: u64,
    dt_ns: i64,
    q: (f64, f64),
    gyro: &[Counter; 3],
    accel: &[Counter; 3],
) -> ImuSample {
    ImuSample {
        header: Header::valid(k, k, k as i64 * dt_ns),
        gyro_quantum_rad: q.0,
        accel_quantum_mps: q.1,
        gyro_counts: gyro.map(|c| c.counts),
        accel_counts: accel.map(|c| c.counts),
    }
}

/// The sample of row `r` (at `line`) after sample `prev_k`, or the error naming the line.
fn row_sample(
    r: &ImuRow,
    line: usize,
    prev_k: u64,
    dt_s: f64,
    file: &str,
) -> Result<u64, SensorError> {
    let k = sample_of(r.t_s, dt_s, file, line)?;
    if k <= prev_k {
        return Err(malformed(
            file,
            line,
            format!(
                "time {} s is sample {k}, not after the previous row's sample {prev_k} (power-on is sample 0)",
                r.t_s
            ),
        ));
    }
    Ok(k)
}

impl FileSource {
    /// Read and check the files of `sc.sensor` (validated scenario, `source = "file"`):
    /// every row of every file once, and the liftoff; nothing is kept but the summary.
    pub fn open(sc: &Scenario) -> Result<FileSource, SensorError> {
        let cfg = &sc.sensor;
        let dt_s = sc.dt_s();
        let dt_ns = (1e9 / sc.imu.rate_hz).round() as i64;
        let imu_path = cfg
            .imu_csv
            .as_deref()
            .ok_or_else(|| SensorError::Scenario("sensor.imu_csv is required".into()))?;
        let q = crate::imu_model::quanta(&sc.imu);
        let mut rows = ImuRows::open(imu_path)?;
        let (mut gyro, mut accel) = (counters(q.0), counters(q.1));
        let mut summary = FileSummary::default();
        // liftoff: given, or the sample before sustained thrust (the detector decodes the
        // sealed samples, power-on's first, until it finds it)
        let mut detector = cfg.liftoff_s.is_none().then(LiftoffDetector::new);
        let mut detected = None;
        let mut detect = |mut s: ImuSample, detected: &mut Option<u64>| {
            if let (Some(d), None) = (detector.as_mut(), *detected) {
                s.seal();
                *detected = d.push(&s, dt_s);
            }
        };
        detect(sample(0, dt_ns, q, &gyro, &accel), &mut detected);
        let mut prev_k = 0u64;
        while let Some((line, r)) = rows.next()? {
            let k = row_sample(&r, line, prev_k, dt_s, imu_path)?;
            if k > prev_k + 1 {
                let missing = k - prev_k - 1;
                if summary.gaps.len() < MAX_LISTED_GAPS {
                    summary.gaps.push(FileGap { line, missing });
                }
                summary.gap_count += 1;
                summary.missing_samples += missing;
            }
            for i in 0..3 {
                gyro[i].push(r.dtheta_rad[i]);
                accel[i].push(r.dv_mps[i]);
            }
            detect(sample(k, dt_ns, q, &gyro, &accel), &mut detected);
            prev_k = k;
        }
        summary.imu_rows = rows.rows;
        summary.last_sample = prev_k;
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
                summary.liftoff_detected = true;
                match detected {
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
        // the other files: every row checked and counted; the replay reads them again
        for (path, headers, count) in [
            (
                cfg.optical_csv.as_deref(),
                OPTICAL_HEADERS,
                &mut summary.optical_rows,
            ),
            (
                cfg.truth_csv.as_deref(),
                TRUTH_HEADERS,
                &mut summary.truth_rows,
            ),
        ] {
            if let Some(p) = path {
                let mut t = TableRows::open(p, headers)?;
                while let Some((line, v, _)) = t.next()? {
                    sample_of(v[0], dt_s, p, line)?;
                    *count += 1;
                }
            }
        }
        if let Some(p) = cfg.gps_csv.as_deref() {
            let mut t = TableRows::open(p, GPS_HEADERS)?;
            while let Some((line, v, cols)) = t.next()? {
                gps_of(&v[..cols], dt_s, p, line)?;
                summary.gps_rows += 1;
            }
        }
        let reopen = |p: Option<&str>, h| p.map(|p| TableRows::open(p, h)).transpose();
        Ok(FileSource {
            imu: ImuRows::open(imu_path)?,
            optical: reopen(cfg.optical_csv.as_deref(), OPTICAL_HEADERS)?,
            truth: reopen(cfg.truth_csv.as_deref(), TRUTH_HEADERS)?,
            pending_optical: None,
            pending_truth: None,
            gps: reopen(cfg.gps_csv.as_deref(), GPS_HEADERS)?,
            pending_gps: None,
            gps_seq: 0,
            gyro: counters(q.0),
            accel: counters(q.1),
            gyro_quantum_rad: q.0,
            accel_quantum_mps: q.1,
            c_s_b: Matrix3::from_fn(|i, j| sc.imu.mounting[i][j]),
            prev_k: None,
            optical_seq: 0,
            dt_s,
            dt_ns,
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

    /// The next sample (with the optical reading and truth at it), `None` after the last;
    /// an error naming the file if it no longer reads as it did when it was checked.
    pub fn next_sample(&mut self) -> Result<Option<FileOutput>, SensorError> {
        let changed = |file: &str, what: String| {
            SensorError::Scenario(format!(
                "{file} changed since the file source checked it at start: {what}"
            ))
        };
        let (k, f_b) = match self.prev_k {
            None => (0, Vector3::zeros()),
            Some(prev_k) => {
                let Some((line, r)) = self.imu.next()? else {
                    let s = &self.summary;
                    if prev_k != s.last_sample || self.imu.rows != s.imu_rows {
                        return Err(changed(
                            &self.imu.file,
                            format!(
                                "it ends at sample {prev_k} after {} rows, not at {} after {}",
                                self.imu.rows, s.last_sample, s.imu_rows
                            ),
                        ));
                    }
                    return Ok(None);
                };
                let k = row_sample(&r, line, prev_k, self.dt_s, &self.imu.file)?;
                if k > self.summary.last_sample {
                    return Err(changed(
                        &self.imu.file,
                        format!(
                            "line {line} is sample {k}, after its last, {}",
                            self.summary.last_sample
                        ),
                    ));
                }
                for i in 0..3 {
                    self.gyro[i].push(r.dtheta_rad[i]);
                    self.accel[i].push(r.dv_mps[i]);
                }
                let f = self.c_s_b * Vector3::from(r.dv_mps) / (self.dt_s * (k - prev_k) as f64);
                (k, f)
            }
        };
        self.prev_k = Some(k);
        let q = (self.gyro_quantum_rad, self.accel_quantum_mps);
        let mut imu = sample(k, self.dt_ns, q, &self.gyro, &self.accel);
        if k > self.summary.liftoff_sample {
            imu.header.status |= status::IN_FLIGHT;
        }
        imu.seal();
        let mut optical = None;
        // readings between published samples (a gap) go out with the next sample
        loop {
            if self.pending_optical.is_none() {
                if let Some(t) = self.optical.as_mut() {
                    if let Some((line, v, cols)) = t.next()? {
                        let ko = sample_of(v[0], self.dt_s, &t.file, line)?;
                        let yaw_rad = if cols == 4 { v[3] } else { v[1] * DEG };
                        self.pending_optical = Some((ko, yaw_rad, v[2] * ARCSEC));
                    }
                }
            }
            let Some((ko, yaw_rad, sigma_rad)) = self.pending_optical else {
                break;
            };
            if ko > k {
                break;
            }
            self.pending_optical = None;
            let mut m = OpticalAzimuth {
                header: Header::valid(self.optical_seq, k, imu.header.t_sample_ns),
                yaw_rad,
                sigma_rad,
            };
            self.optical_seq += 1;
            m.seal();
            optical = Some(m);
        }
        let mut truth = None;
        // truth at a sample the IMU file lacks (a gap) is never published
        loop {
            if self.pending_truth.is_none() {
                if let Some(t) = self.truth.as_mut() {
                    if let Some((line, v, _)) = t.next()? {
                        let kt = sample_of(v[0], self.dt_s, &t.file, line)?;
                        self.pending_truth = Some((kt, v));
                    }
                }
            }
            let Some((kt, v)) = self.pending_truth else {
                break;
            };
            if kt > k {
                break;
            }
            self.pending_truth = None;
            if kt == k {
                truth = Some(truth_of(&v, k, k as i64 * self.dt_ns, &f_b));
            }
        }
        // a fix goes out with the first sample at or after its time, one per sample (a later
        // one waits for the next sample)
        if self.pending_gps.is_none() {
            if let Some(t) = self.gps.as_mut() {
                if let Some((line, v, cols)) = t.next()? {
                    self.pending_gps = Some(gps_of(&v[..cols], self.dt_s, &t.file, line)?);
                }
            }
        }
        let mut gps = None;
        if let Some((due, mut m)) = self.pending_gps {
            if due <= k {
                self.pending_gps = None;
                m.header.seq = self.gps_seq;
                self.gps_seq += 1;
                m.seal();
                gps = Some(m);
            }
        }
        Ok(Some(FileOutput {
            imu,
            optical,
            truth,
            gps,
        }))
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
        header: Header::valid(k, k, t_sample_ns),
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
        header: Header::valid(0, k_at, (k_at as f64 * dt_s * 1e9).round() as i64),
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
        let seqs: Vec<(u64, i64, i64, bool)> = std::iter::from_fn(|| f.next_sample().unwrap())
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
    fn a_file_that_changes_after_its_check_is_an_error_not_a_shorter_run() {
        let dir = std::env::temp_dir().join(format!("padnav-file-ch-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // 2,000 rows (~70 kB, more than the reader's buffer), liftoff given
        let mut text = format!("{}\n", crate::replay::IMU_HEADER);
        for k in 1..=2000u32 {
            text += &format!("{},0,0,0,-0.0980665,0,0\n", k as f64 * 0.01);
        }
        let imu = write(&dir, "ch.csv", &text);
        let mut sc = scenario(imu.clone());
        sc.sensor.liftoff_s = Some(10.0);
        let mut f = FileSource::open(&sc).unwrap();
        assert_eq!(f.summary().last_sample, 2000);
        // the recording is cut to its first half while it is replayed
        let half: String = text.lines().take(1001).map(|l| format!("{l}\n")).collect();
        std::fs::write(&imu, half).unwrap();
        let mut published = 0;
        let e = loop {
            match f.next_sample() {
                Ok(Some(_)) => published += 1,
                Ok(None) => panic!("ended after {published} samples without an error"),
                Err(e) => break e.to_string(),
            }
        };
        assert!(
            e.contains("ch.csv changed since the file source checked it")
                && e.contains("not at 2000"),
            "{e}"
        );
        // power-on and at most the first half's 1,000 rows went out
        assert!(published <= 1001, "{published}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_line_without_end_is_refused_naming_it_not_read_whole() {
        let dir = std::env::temp_dir().join(format!("padnav-file-ll-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let text = format!(
            "{}\n0.01,0,0,0,0,0,0\n{}",
            crate::replay::IMU_HEADER,
            "1".repeat(MAX_LINE_BYTES + 1)
        );
        let sc = scenario(write(&dir, "long.csv", &text));
        let e = FileSource::open(&sc).err().expect("refused").to_string();
        assert!(
            e.contains("long.csv:3:") && e.contains("longer than 4096"),
            "{e}"
        );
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
        let out: Vec<(u64, GpsFix)> = std::iter::from_fn(|| f.next_sample().unwrap())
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
