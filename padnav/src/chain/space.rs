//! Whether a run's recording fits on the disk it is written to, checked before anything
//! starts: a mission that would fill the disk is refused with both figures, instead of
//! failing when the recorder's write hits "No space left on device" minutes into it.

use padnav_config::Scenario;
use padnav_messages::{AlignState, ImuSample, NavState, Truth};
use padnav_telemetry::record::RECORD_OVERHEAD;
use std::path::Path;

/// Recording bytes per sample on the pad and in flight: its `imu/samples` and `sim/truth`
/// records, and the state of the service the loop waits for (`align/state` on the pad,
/// `nav/state` in flight). The events, heartbeats and optical azimuths (a few per second)
/// are far below 1 % of it.
pub fn bytes_per_sample() -> (u64, u64) {
    let rec = |payload: usize| (payload + RECORD_OVERHEAD) as u64;
    let every = rec(size_of::<ImuSample>()) + rec(size_of::<Truth>());
    (
        every + rec(size_of::<AlignState>()),
        every + rec(size_of::<NavState>()),
    )
}

/// The recording's size (bytes) of a fault-free run of `sc` ([`bytes_per_sample`]).
pub fn recording_bytes(sc: &Scenario) -> u64 {
    let (pad, flight) = bytes_per_sample();
    sc.pad_samples() * pad + sc.flight_samples() * flight
}

/// Bytes free for an unprivileged writer on the file system that holds `dir` (or its
/// nearest existing ancestor: the run folder is made later); `None` when it cannot be told.
pub fn free_bytes(dir: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let mut d = dir;
    // a relative folder's last ancestor is "": the current folder
    while !d.as_os_str().is_empty() && !d.exists() {
        d = d.parent()?;
    }
    let d = if d.as_os_str().is_empty() {
        Path::new(".")
    } else {
        d
    };
    let c = std::ffi::CString::new(d.as_os_str().as_bytes()).ok()?;
    // SAFETY: statvfs(3) fills the struct it is given from a NUL-terminated path.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(c.as_ptr(), &mut st) } != 0 {
        return None;
    }
    Some((st.f_bavail as u64).saturating_mul(st.f_frsize as u64))
}

/// Refuse a run whose recording would not fit in `root`: the estimate with 10 % margin
/// against the space free there, both in the message.
pub fn check(sc: &Scenario, root: &Path) -> Result<(), String> {
    check_free(sc, root, free_bytes(root))
}

/// [`check`] against `free` bytes (`None`: unknown, not refused).
pub fn check_free(sc: &Scenario, root: &Path, free: Option<u64>) -> Result<(), String> {
    let need = recording_bytes(sc);
    let Some(free) = free else {
        return Ok(());
    };
    if need + need / 10 > free {
        let (pad, flight) = bytes_per_sample();
        return Err(format!(
            "the recording of this run needs about {:.2} GB ({} samples; {pad} bytes a pad sample, {flight} a flight sample) and {} has {:.2} GB free: free space, shorten the run, or give --out on a larger disk",
            need as f64 / 1e9,
            sc.pad_samples() + sc.flight_samples(),
            root.display(),
            free as f64 / 1e9
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recording_that_does_not_fit_is_refused_with_both_figures() {
        let sc = Scenario::default();
        let need = recording_bytes(&sc);
        // 97,000 samples of a few hundred bytes: tens of MB
        assert!((20e6..200e6).contains(&(need as f64)), "{need}");
        let root = Path::new("/some/out");
        let e = check_free(&sc, root, Some(need / 2)).unwrap_err();
        assert!(e.contains("GB free") && e.contains("/some/out"), "{e}");
        assert!(check_free(&sc, root, Some(need * 2)).is_ok());
        // the 10 % margin
        assert!(check_free(&sc, root, Some(need + need / 20)).is_err());
        assert!(check_free(&sc, root, None).is_ok());
    }

    #[test]
    fn free_space_is_read_from_the_nearest_existing_folder() {
        let here = std::env::temp_dir();
        let a = free_bytes(&here).expect("statvfs of the temp dir");
        let b = free_bytes(&here.join("not/made/yet")).expect("its ancestor");
        assert!(a > 0 && b > 0);
        // `--out out` (the default) before it exists: the current folder's file system
        assert!(free_bytes(Path::new("not-made-yet/out")).is_some());
    }
}
