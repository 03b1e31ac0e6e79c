//! `padnav observability [--mounting ...] [--attitude-deg r,p,y] [--lat-deg L]`.

use anyhow::{bail, Context, Result};
use nalgebra::Matrix3;
use padnav_frames::rot::dcm_from_euler321;
use padnav_frames::units::DEG;

fn numbers(s: &str, n: usize, what: &str) -> Result<Vec<f64>> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .with_context(|| format!("{what}: `{x}` is not a number"))
        })
        .collect::<Result<_>>()?;
    if v.len() != n {
        bail!(
            "{what}: expected {n} comma-separated numbers, got {}",
            v.len()
        );
    }
    Ok(v)
}

/// Parse `--mounting`: `default`, `level`/`identity`, or nine numbers row by row.
pub fn parse_mounting(s: &str) -> Result<Matrix3<f64>> {
    let m = match s {
        "default" => {
            let d = padnav_config::Imu::default().mounting;
            Matrix3::from_fn(|i, j| d[i][j])
        }
        "level" | "identity" => Matrix3::identity(),
        _ => {
            let v = numbers(s, 9, "--mounting")?;
            Matrix3::from_row_slice(&v)
        }
    };
    let err = (m.transpose() * m - Matrix3::identity()).abs().max();
    if err > 1e-9 || (m.determinant() - 1.0).abs() > 1e-9 {
        bail!("--mounting must be a proper rotation (orthonormal, det +1); orthonormality error {err:.1e}, det {:.6}", m.determinant());
    }
    Ok(m)
}

pub fn run(mounting: &str, attitude_deg: &str, lat_deg: f64) -> Result<()> {
    let c_s_b = parse_mounting(mounting)?;
    let a = numbers(attitude_deg, 3, "--attitude-deg")?;
    if !(-89.9..=89.9).contains(&lat_deg) {
        bail!("--lat-deg {lat_deg} must be in [-89.9, 89.9]");
    }
    let c_b_n = dcm_from_euler321(a[0] * DEG, a[1] * DEG, a[2] * DEG);
    let r = padnav_align::observability::analyze(&c_b_n, lat_deg * DEG, &c_s_b);
    crate::say!("{r}");
    Ok(())
}
