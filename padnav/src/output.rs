//! Files and tables: CSV writers with the INTERFACES.md columns, JSON, and number formatting.

use anyhow::{Context, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Navigation output / truth columns (INTERFACES.md). Velocity frames: `vn_mps, ve_mps,
/// vd_mps` are the Earth-relative velocity resolved in the local NED of *that file's own
/// position* (the navigation's for a navigation file, the truth's for a truth file). Two
/// files' velocity columns therefore differ by the rotation between the two NED frames as
/// well as by the velocity error (|v| × the angle between the verticals, ≈ |v|·Δp/R: 0.1
/// m/s for 100 m at 7.5 km/s), while the summary, the report and the Monte Carlo resolve
/// navigation − truth in the true position's NED ([`crate::compare::nav_error`]).
/// `padnav fly --nav-velocity-frame truth` writes the navigation file's velocity in the
/// truth's NED instead, so that the two files subtract to the reported error.
pub const NAV_HEADER: &str =
    "t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg";
/// Alignment time-series columns (INTERFACES.md).
pub const ALIGN_HEADER: &str = "t_s,phase,roll_err_arcsec,pitch_err_arcsec,yaw_err_arcsec,gyro_bias_x_degph,gyro_bias_y_degph,gyro_bias_z_degph,accel_bias_x_ug,accel_bias_y_ug,accel_bias_z_ug,vz_mps";

/// One navigation (or truth) row in edge units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavRow {
    pub t_s: f64,
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub h_m: f64,
    pub v_ned_mps: [f64; 3],
    pub rpy_deg: [f64; 3],
}

/// A buffered CSV file with a header.
pub struct Csv {
    w: BufWriter<File>,
    path: String,
}

impl Csv {
    pub fn create(path: &Path, header: &str) -> Result<Csv> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        let f = File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let mut w = BufWriter::with_capacity(1 << 20, f);
        writeln!(w, "{header}").with_context(|| format!("writing {}", path.display()))?;
        Ok(Csv {
            w,
            path: path.display().to_string(),
        })
    }
    /// Write one row of already formatted fields.
    pub fn row(&mut self, line: std::fmt::Arguments) -> Result<()> {
        self.w
            .write_fmt(line)
            .and_then(|_| self.w.write_all(b"\n"))
            .with_context(|| format!("writing {}", self.path))
    }
    /// Write a navigation row; floats at full round-trip precision.
    pub fn nav_row(&mut self, r: &NavRow) -> Result<()> {
        self.row(format_args!(
            "{},{},{},{},{},{},{},{},{},{}",
            r.t_s,
            r.lat_deg,
            r.lon_deg,
            r.h_m,
            r.v_ned_mps[0],
            r.v_ned_mps[1],
            r.v_ned_mps[2],
            r.rpy_deg[0],
            r.rpy_deg[1],
            r.rpy_deg[2]
        ))
    }
    pub fn finish(mut self) -> Result<()> {
        self.w
            .flush()
            .with_context(|| format!("writing {}", self.path))
    }
}

/// Write pretty JSON.
pub fn write_json<T: serde::Serialize>(path: &Path, v: &T) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let text = serde_json::to_string_pretty(v)?;
    std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))
}

/// Parse a navigation/truth CSV (NAV_HEADER columns); errors name the line.
pub fn read_nav_csv(path: &Path) -> Result<Vec<NavRow>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut rows = Vec::new();
    let mut header = false;
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        if !header {
            anyhow::ensure!(
                l.replace(' ', "") == NAV_HEADER,
                "{}:{}: expected the header `{NAV_HEADER}`",
                path.display(),
                i + 1
            );
            header = true;
            continue;
        }
        let v: Vec<f64> = l
            .split(',')
            .map(|f| f.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| anyhow::anyhow!("{}:{}: {e}", path.display(), i + 1))?;
        anyhow::ensure!(
            v.len() == 10,
            "{}:{}: expected 10 columns, found {}",
            path.display(),
            i + 1,
            v.len()
        );
        rows.push(NavRow {
            t_s: v[0],
            lat_deg: v[1],
            lon_deg: v[2],
            h_m: v[3],
            v_ned_mps: [v[4], v[5], v[6]],
            rpy_deg: [v[7], v[8], v[9]],
        });
    }
    anyhow::ensure!(header, "{}: empty file (no header)", path.display());
    Ok(rows)
}

/// Keep only the newest `keep` run folders (`run-*`, by modification time) in `root`; the
/// older ones are removed (`padnav run --keep N`).
pub fn retain_runs(root: &Path, keep: usize) -> Result<()> {
    let mut runs: Vec<(std::time::SystemTime, std::path::PathBuf)> = std::fs::read_dir(root)
        .with_context(|| format!("listing {}", root.display()))?
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with("run-"))
        .filter(|e| e.path().is_dir())
        .filter_map(|e| Some((e.metadata().ok()?.modified().ok()?, e.path())))
        .collect();
    runs.sort();
    let n = runs.len().saturating_sub(keep);
    for (_, p) in runs.into_iter().take(n) {
        std::fs::remove_dir_all(&p).with_context(|| format!("removing {}", p.display()))?;
    }
    Ok(())
}

/// `println!` that survives a reader who went away: `padnav run | head` closes stdout
/// early, and a write then fails with EPIPE (Rust ignores SIGPIPE, so `println!` would
/// panic). The first failed write stops the output for good — the command goes on and ends
/// as it would (its files written, its exit status its own) — and says so once on stderr
/// unless the reader simply left (EPIPE is the reader's choice, not an error).
#[macro_export]
macro_rules! say {
    () => {
        $crate::output::say_fmt(format_args!("\n"))
    };
    ($($t:tt)*) => {
        $crate::output::say_fmt(format_args!("{}\n", format_args!($($t)*)))
    };
}

/// [`say!`] without the newline (`print!`).
#[macro_export]
macro_rules! say_raw {
    ($($t:tt)*) => {
        $crate::output::say_fmt(format_args!($($t)*))
    };
}

/// Whether stdout failed (then nothing more is written to it).
static STDOUT_GONE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Write to stdout; see [`say!`].
pub fn say_fmt(args: std::fmt::Arguments) {
    use std::sync::atomic::Ordering;
    if STDOUT_GONE.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.flush()) {
        STDOUT_GONE.store(true, Ordering::Relaxed);
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("padnav: stdout: {e}; the rest of the output is not shown");
        }
    }
}
