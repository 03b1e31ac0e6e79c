//! What the integration tests share: scratch folders, the short missions, and running
//! `padnav` as a user does.
//!
//! Each test gets its own folder under the system temp dir. It is removed when the test
//! passes, so a full test run leaves nothing behind (a run writes tens of MB of recording and
//! CSV); it is kept, and named on stderr, when the test fails, so its files can be read.

// Each test binary compiles this module on its own and uses only part of it.
#![allow(dead_code)]

pub mod pages;

use padnav_config::{Scenario, SwayKind};
use padnav_messages::Message;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

static NEXT: AtomicUsize = AtomicUsize::new(0);

/// A test's own folder; removed on drop unless the test is failing.
pub struct Scratch {
    path: PathBuf,
}

impl Scratch {
    /// A new, empty folder `padnav-<tag>-<pid>-<n>`.
    pub fn new(tag: &str) -> Scratch {
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!("padnav-{tag}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path)
            .unwrap_or_else(|e| panic!("create scratch folder {}: {e}", path.display()));
        Scratch { path }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A path inside the folder (not created).
    pub fn join(&self, name: impl AsRef<Path>) -> PathBuf {
        self.path.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("test failed: its files are kept in {}", self.path.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

/// The chain tests' short mission with sway (translation): 20 s coarse + 80 s fine on the
/// pad, 100 s of flight (20,001 samples), the run seed given.
pub fn short_mission(seed: u64) -> Scenario {
    let mut sc = mission(20.0, 100.0, 100.0);
    sc.pad.sway.kind = SwayKind::Translation;
    sc.run.seed = seed;
    sc
}

/// The default scenario timed anew: `coarse_s` of coarse alignment, `pad_s` on the pad in
/// all, `flight_s` of flight.
pub fn mission(coarse_s: f64, pad_s: f64, flight_s: f64) -> Scenario {
    let mut sc = Scenario::default();
    sc.run.coarse_duration_s = coarse_s;
    sc.run.pad_duration_s = pad_s;
    sc.run.flight_duration_s = flight_s;
    sc
}

/// A short mission for the real processes, without downlink (see [`mission`]).
pub fn quiet_mission(coarse_s: f64, pad_s: f64, flight_s: f64) -> Scenario {
    let mut sc = mission(coarse_s, pad_s, flight_s);
    sc.telemetry.downlink = false;
    sc
}

/// A 10 s mission (3 s coarse, 2 s fine, 5 s of flight) without downlink, for real-time runs.
pub fn ten_second_mission() -> Scenario {
    quiet_mission(3.0, 5.0, 5.0)
}

/// Write `sc` as `<name>.toml` in `scratch`, where a `padnav` child process can read it.
pub fn scenario_file(scratch: &Scratch, sc: &Scenario, name: &str) -> PathBuf {
    let p = scratch.join(format!("{name}.toml"));
    std::fs::write(&p, toml::to_string(sc).expect("scenario as TOML")).expect("write scenario");
    p
}

/// The `padnav` executable of this build.
pub fn padnav() -> Command {
    Command::new(env!("CARGO_BIN_EXE_padnav"))
}

/// `padnav run --realtime` on `sc` (written to `<name>.toml`) with `extra` options, stdout
/// and stderr captured; its output folder `<name>` in `scratch` is returned with it.
pub fn spawn_realtime(
    scratch: &Scratch,
    sc: &Scenario,
    name: &str,
    extra: &[&str],
) -> (Child, PathBuf) {
    let dir = scratch.join(name);
    let run = padnav()
        .args(["run", "--realtime"])
        .args(extra)
        .arg("--scenario")
        .arg(scenario_file(scratch, sc, name))
        .arg("--out")
        .arg(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start padnav run");
    (run, dir)
}

/// `padnav run --fast --scenario <scenario> --out <out>`, run to its end.
pub fn run_fast(scenario: &Path, out: &Path) -> Output {
    padnav()
        .args(["run", "--fast", "--scenario"])
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .output()
        .expect("padnav run")
}

/// The one run folder `padnav run --out dir` made.
pub fn run_dir(dir: &Path) -> PathBuf {
    let mut runs: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    assert_eq!(runs.len(), 1, "one run folder in {}", dir.display());
    runs.pop().unwrap()
}

/// The `summary.json` of the run folder `run`.
pub fn run_summary(run: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(run.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

/// What a process printed, stdout then stderr.
pub fn all_output(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// `what` (a process run to its end) succeeded; else its exit code and stderr are shown.
pub fn assert_success(out: &Output, what: &str) {
    assert!(
        out.status.success(),
        "{what} failed (exit {:?}):\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The bytes of message `m` without the transport's stamps (t_pub_ns, t_in_ns, crc).
pub fn unstamped<M: Message>(m: &M) -> Vec<u8> {
    let mut m = *m;
    let h = m.header_mut();
    h.t_pub_ns = 0;
    h.t_in_ns = 0;
    h.crc = 0;
    bytemuck::bytes_of(&m).to_vec()
}
