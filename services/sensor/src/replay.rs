//! Replay source: a user's recorded IMU increments (INTERFACES.md "IMU replay input").
//!
//! Header `t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps`: increments
//! over `(t_{k-1}, t_k]` in the IMU frame. Every malformed row is an error naming its line;
//! non-monotonic time and gaps (an interval more than 1.5× the median) are detected.

use std::io::BufRead;

/// The header every replay file starts with.
pub const IMU_HEADER: &str =
    "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps";

/// An interval this much longer than the nominal one is a gap.
pub const GAP_FACTOR: f64 = 1.5;

/// Replay errors, each naming the line.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}:{line}: {message}")]
    Malformed {
        file: String,
        line: usize,
        message: String,
    },
    #[error("{file}: no samples")]
    Empty { file: String },
}

/// One row: time and increments in the IMU frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuRow {
    pub t_s: f64,
    pub dtheta_rad: [f64; 3],
    pub dv_mps: [f64; 3],
}

/// A time anomaly found in the file (reported, not fatal for gaps).
#[derive(Debug, Clone, PartialEq)]
pub struct Gap {
    /// 1-based line of the row after the gap.
    pub line: usize,
    pub t_prev_s: f64,
    pub t_s: f64,
}

/// A parsed replay file.
#[derive(Debug, Clone)]
pub struct ImuLog {
    pub rows: Vec<ImuRow>,
    /// 1-based line number of each row.
    pub lines: Vec<usize>,
    /// Nominal interval: the median of the time steps (s).
    pub dt_s: f64,
    pub gaps: Vec<Gap>,
}

/// Parse an IMU replay file. `file` names it in errors.
pub fn parse_imu<R: BufRead>(reader: R, file: &str) -> Result<ImuLog, ReplayError> {
    let mut rows = Vec::new();
    let mut lines = Vec::new();
    let mut saw_header = false;
    for (i, line) in reader.lines().enumerate() {
        let n = i + 1;
        let line = line.map_err(|source| ReplayError::Io {
            file: file.into(),
            source,
        })?;
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        if !saw_header {
            check_header(l, n, file)?;
            saw_header = true;
            continue;
        }
        let row = parse_row(l, n, file, rows.last().map(|r: &ImuRow| r.t_s))?;
        rows.push(row);
        lines.push(n);
    }
    finish(saw_header, !rows.is_empty(), file)?;
    let mut steps: Vec<f64> = rows.windows(2).map(|w| w[1].t_s - w[0].t_s).collect();
    steps.sort_by(|a, b| a.total_cmp(b));
    let dt_s = if steps.is_empty() {
        0.01
    } else {
        steps[steps.len() / 2]
    };
    let gaps = rows
        .windows(2)
        .zip(lines.iter().skip(1))
        .filter(|(w, _)| w[1].t_s - w[0].t_s > GAP_FACTOR * dt_s)
        .map(|(w, &line)| Gap {
            line,
            t_prev_s: w[0].t_s,
            t_s: w[1].t_s,
        })
        .collect();
    Ok(ImuLog {
        rows,
        lines,
        dt_s,
        gaps,
    })
}

/// The header line `l` (line `n`), or the error naming it.
pub(crate) fn check_header(l: &str, n: usize, file: &str) -> Result<(), ReplayError> {
    if l.replace(' ', "") != IMU_HEADER {
        return Err(ReplayError::Malformed {
            file: file.into(),
            line: n,
            message: format!("expected the header `{IMU_HEADER}`, found `{l}`"),
        });
    }
    Ok(())
}

/// One data line `l` (line `n`, trimmed) after the row at `prev_t_s`, or the error naming
/// the line: 7 finite numbers, the time after the previous row's.
pub(crate) fn parse_row(
    l: &str,
    n: usize,
    file: &str,
    prev_t_s: Option<f64>,
) -> Result<ImuRow, ReplayError> {
    let mut v = [0.0f64; 7];
    let mut count = 0;
    for (j, field) in l.split(',').enumerate() {
        if j >= 7 {
            count = j + 1;
            break;
        }
        let f = field.trim();
        v[j] = f.parse::<f64>().map_err(|_| ReplayError::Malformed {
            file: file.into(),
            line: n,
            message: format!(
                "column {} (`{}`): `{f}` is not a number",
                j + 1,
                IMU_HEADER.split(',').nth(j).unwrap_or("?")
            ),
        })?;
        if !v[j].is_finite() {
            return Err(ReplayError::Malformed {
                file: file.into(),
                line: n,
                message: format!("column {}: `{f}` is not finite", j + 1),
            });
        }
        count = j + 1;
    }
    if count != 7 {
        return Err(ReplayError::Malformed {
            file: file.into(),
            line: n,
            message: format!("expected 7 columns, found {count}"),
        });
    }
    if let Some(prev) = prev_t_s {
        if v[0] <= prev {
            return Err(ReplayError::Malformed {
                file: file.into(),
                line: n,
                message: format!(
                    "time {} s is not after the previous row's {} s (non-monotonic)",
                    v[0], prev
                ),
            });
        }
    }
    Ok(ImuRow {
        t_s: v[0],
        dtheta_rad: [v[1], v[2], v[3]],
        dv_mps: [v[4], v[5], v[6]],
    })
}

/// At the end of the file: the header was there and at least one row, or the error.
pub(crate) fn finish(saw_header: bool, any_row: bool, file: &str) -> Result<(), ReplayError> {
    if !saw_header {
        return Err(ReplayError::Malformed {
            file: file.into(),
            line: 1,
            message: format!("missing header `{IMU_HEADER}`"),
        });
    }
    if !any_row {
        return Err(ReplayError::Empty { file: file.into() });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_reports_gaps() {
        let text = format!("{IMU_HEADER}\n0.01,1e-5,0,0,0,0,-0.098\n0.02,1e-5,0,0,0,0,-0.098\n0.05,3e-5,0,0,0,0,-0.294\n0.06,1e-5,0,0,0,0,-0.098\n");
        let log = parse_imu(text.as_bytes(), "x.csv").unwrap();
        assert_eq!(log.rows.len(), 4);
        assert!((log.dt_s - 0.01).abs() < 1e-12);
        assert_eq!(
            log.gaps,
            vec![Gap {
                line: 4,
                t_prev_s: 0.02,
                t_s: 0.05
            }]
        );
    }

    #[test]
    fn malformed_rows_name_their_line() {
        for (body, line, what) in [
            ("0.01,1e-5,0,0,0,0\n", 2, "7 columns"),
            (
                "0.01,1e-5,0,0,0,0,-0.098\n0.02,abc,0,0,0,0,0\n",
                3,
                "not a number",
            ),
            (
                "0.02,1e-5,0,0,0,0,-0.098\n0.01,1e-5,0,0,0,0,-0.098\n",
                3,
                "non-monotonic",
            ),
            ("0.01,1e-5,0,0,0,0,NaN\n", 2, "not finite"),
        ] {
            let text = format!("{IMU_HEADER}\n{body}");
            let e = parse_imu(text.as_bytes(), "bad.csv")
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(&format!("bad.csv:{line}:")), "{e}");
            assert!(e.contains(what), "{e}");
        }
        let e = parse_imu("t,a,b\n".as_bytes(), "bad.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.csv:1:") && e.contains("header"), "{e}");
    }
}
