//! Sharded campaigns: the merge of N = 1, 3 and 4 shards equals the single-machine campaign
//! byte for byte (`runs.csv`, `stats.json`, `montecarlo.html`), and a missing, duplicate,
//! foreign or unfinished shard is refused with an error naming it.

mod common;
use common::Scratch;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A short pad + flight that exercises every draw: sway on, sensor noise on (each run's seed
/// gives its realization), a 20 s flight after a 60 s pad.
const SHORT_MISSION: &str = "[run]\npad_duration_s = 60.0\nflight_duration_s = 20.0\n\
[pad.sway]\nkind = \"translation\"\n\
[imu]\ngyro_arw_deg_per_rthr = 0.005\naccel_vrw_mps_per_rthr = 0.01\n\
[datasheet]\ngyro_arw_deg_per_rthr = 0.005\naccel_vrw_mps_per_rthr = 0.01\n\
[montecarlo]\nseed = 11\n";

const RUNS: &str = "12";

fn padnav(args: &[&str], cwd: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_padnav"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run padnav")
}

fn ok(o: &std::process::Output, what: &str) {
    assert!(
        o.status.success(),
        "{what}: {}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Run shard `k` of `n` of the short mission (seed `seed`) into `<dir>/<name>`, on
/// `threads` threads.
fn shard(
    dir: &Path,
    name: &str,
    k: u64,
    n: u64,
    threads: usize,
    seed: &str,
    runs: &str,
) -> PathBuf {
    let out = dir.join(name);
    let o = padnav(
        &[
            "montecarlo",
            "--scenario",
            "short.toml",
            "--runs",
            runs,
            "--seed",
            seed,
            "--threads",
            &threads.to_string(),
            "--shard",
            &format!("{k}/{n}"),
            "--out",
            out.to_str().expect("utf-8"),
        ],
        dir,
    );
    ok(&o, &format!("shard {k}/{n}"));
    out
}

fn merge(dir: &Path, shards: &[&Path], out: &str) -> std::process::Output {
    let mut args = vec!["campaign", "merge"];
    args.extend(shards.iter().map(|p| p.to_str().expect("utf-8")));
    args.extend(["--out", out]);
    padnav(&args, dir)
}

fn setup(tag: &str) -> Scratch {
    let s = Scratch::new(tag);
    std::fs::write(s.join("short.toml"), SHORT_MISSION).expect("write scenario");
    s
}

#[test]
fn merged_shards_equal_the_single_machine_campaign_byte_for_byte() {
    let s = setup("campaign-merge");
    let dir = s.path();
    // the single-machine campaign, on 2 threads
    ok(
        &padnav(
            &[
                "montecarlo",
                "--scenario",
                "short.toml",
                "--runs",
                RUNS,
                "--seed",
                "11",
                "--threads",
                "2",
                "--out",
                "local",
            ],
            dir,
        ),
        "local campaign",
    );
    let local_csv = std::fs::read(dir.join("local/runs.csv")).expect("runs.csv");
    // every run flew: 12 rows with the flight's columns filled
    let text = String::from_utf8_lossy(&local_csv);
    assert_eq!(text.lines().count(), 13);
    assert!(
        text.lines().skip(1).all(|l| !l.ends_with(',')),
        "a run without flight"
    );
    for n in [1u64, 3, 4] {
        // shards in reverse order on alternating thread counts: neither may matter
        let shards: Vec<PathBuf> = (1..=n)
            .rev()
            .map(|k| {
                shard(
                    dir,
                    &format!("n{n}-k{k}"),
                    k,
                    n,
                    1 + (k as usize % 2),
                    "11",
                    RUNS,
                )
            })
            .collect();
        let refs: Vec<&Path> = shards.iter().map(|p| p.as_path()).collect();
        let out = format!("merged-{n}");
        ok(&merge(dir, &refs, &out), &format!("merge of {n}"));
        for f in ["runs.csv", "stats.json", "montecarlo.html"] {
            let a = std::fs::read(dir.join("local").join(f)).expect("local product");
            let b = std::fs::read(dir.join(&out).join(f)).expect("merged product");
            assert!(
                a == b,
                "N = {n}: {f} differs from the single-machine campaign"
            );
        }
    }
}

#[test]
fn missing_duplicate_foreign_and_unfinished_shards_are_refused_by_name() {
    let s = setup("campaign-refuse");
    let dir = s.path();
    let a = shard(dir, "a", 1, 3, 1, "11", "6");
    let b = shard(dir, "b", 2, 3, 1, "11", "6");
    let c = shard(dir, "c", 3, 3, 1, "11", "6");
    let err = |o: std::process::Output| -> String {
        assert!(
            !o.status.success(),
            "accepted: {}",
            String::from_utf8_lossy(&o.stdout)
        );
        let e = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(!e.contains("panicked"), "{e}");
        e
    };
    // missing: shard 2 of 3
    let e = err(merge(dir, &[&a, &c], "m"));
    assert!(e.contains("missing shard 2/3"), "{e}");
    // duplicate: b twice (and a copy of it under another name)
    let b2 = dir.join("b-copy");
    std::fs::create_dir_all(&b2).expect("mkdir");
    for f in ["runs.csv", "scenario.toml", "shard.json"] {
        std::fs::copy(b.join(f), b2.join(f)).expect("copy");
    }
    let e = err(merge(dir, &[&a, &b, &b2, &c], "m"));
    assert!(
        e.contains("shard 2/3 given 2 times") && e.contains("b-copy"),
        "{e}"
    );
    // foreign: shard 2/3 of a campaign with another seed, and one of another run count
    let x = shard(dir, "x", 2, 3, 1, "12", "6");
    let e = err(merge(dir, &[&a, &x, &c], "m"));
    assert!(
        e.contains("foreign shard") && e.contains("/x ") && e.contains("seed 12"),
        "{e}"
    );
    let y = shard(dir, "y", 2, 3, 1, "11", "7");
    let e = err(merge(dir, &[&a, &y, &c], "m"));
    assert!(
        e.contains("foreign shard") && e.contains("/y ") && e.contains("runs 7"),
        "{e}"
    );
    // a shard whose rows were cut short: named with the line
    let csv = std::fs::read_to_string(b.join("runs.csv")).expect("rows");
    let cut: String = csv.lines().take(2).map(|l| format!("{l}\n")).collect();
    std::fs::write(b2.join("runs.csv"), cut).expect("truncate");
    let e = err(merge(dir, &[&a, &b2, &c], "m"));
    assert!(
        e.contains("b-copy/runs.csv") && e.contains("unfinished"),
        "{e}"
    );
    // a folder that is not a (finished) shard
    std::fs::remove_file(b2.join("shard.json")).expect("rm");
    let e = err(merge(dir, &[&a, &b2, &c], "m"));
    assert!(
        e.contains("b-copy") && e.contains("not a finished shard"),
        "{e}"
    );
    // a merge into a shard's own folder would overwrite its rows
    let e = err(merge(dir, &[&a, &b, &c], a.to_str().expect("utf-8")));
    assert!(e.contains("is one of the shard folders"), "{e}");
    // and the three together merge
    ok(&merge(dir, &[&c, &a, &b], "m"), "the complete set");
    // more shards than runs, and a bad spec
    for (spec, what) in [("7/7", "at most one shard per run"), ("0/3", "--shard")] {
        let o = padnav(
            &[
                "montecarlo",
                "--scenario",
                "short.toml",
                "--runs",
                "6",
                "--shard",
                spec,
            ],
            dir,
        );
        let e = err(o);
        assert!(e.contains(what), "{spec}: {e}");
    }
}

/// Two cases on a short mission: a drop on the IMU stream (with its alignment-only twin) and
/// a corrupted optical azimuth.
const FAULT_CAMPAIGN: &str = "[run]\npad_duration_s = 60.0\nflight_duration_s = 20.0\n\
[[campaign]]\nfault = \"imu/samples:drop:p=0.01,burst=10\"\n\
twin = \"imu/samples>alignment:drop:p=0.01,burst=10\"\n\
[[campaign]]\nfault = \"optical/azimuth:corrupt:p=0.1\"\n";

#[test]
fn a_sharded_fault_campaign_merges_into_the_single_machine_products() {
    let s = Scratch::new("campaign-faults");
    let dir = s.path();
    std::fs::write(dir.join("f.toml"), FAULT_CAMPAIGN).expect("write scenario");
    let base = [
        "faults",
        "campaign",
        "--scenario",
        "f.toml",
        "--seeds",
        "2",
        "--fault-time-s",
        "20",
        "--seed",
        "3",
    ];
    let run = |extra: &[&str]| {
        let mut a = base.to_vec();
        a.extend(extra);
        let o = padnav(&a, dir);
        ok(&o, &format!("{extra:?}"));
    };
    run(&["--out", "local"]);
    // shard 1/2 holds seed 0's two runs, shard 2/2 seed 1's: each runs its seed's fault-free run
    run(&["--shard", "2/2", "--out", "s2"]);
    run(&["--shard", "1/2", "--out", "s1"]);
    ok(
        &merge(dir, &[&dir.join("s2"), &dir.join("s1")], "merged"),
        "merge",
    );
    for f in ["faults-campaign.json", "faults-campaign.html"] {
        let a = std::fs::read(dir.join("local").join(f)).expect("local product");
        let b = std::fs::read(dir.join("merged").join(f)).expect("merged product");
        assert!(
            a == b,
            "{f} of the merge differs from the single-machine campaign"
        );
    }
    let v: serde_json::Value = serde_json::from_slice(
        &std::fs::read(dir.join("merged/faults-campaign.json")).expect("json"),
    )
    .expect("faults-campaign.json is JSON");
    let rows = v["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 4, "2 cases × 2 seeds × 1 time");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r["run"], i as u64);
        assert_eq!(r["case"], (i % 2) as u64);
        assert_eq!(r["seed_index"], (i / 2) as u64);
        assert_eq!(r["fault_time_s"], 20.0);
        // the fault moved to T = 20 s: its window starts there
        assert!(
            r["fault"].as_str().expect("fault").contains("start_s=20"),
            "{r}"
        );
        assert!(r["run_failed"].is_null(), "{r}");
        // every injected fault is detected (a dropped sample is a gap, a corrupted payload
        // fails its check)
        assert_eq!(r["missed"], 0, "{r}");
        assert_eq!(r["injected"], r["detected"], "{r}");
        if i % 2 == 0 {
            // bursts of 10 starting with p = 0.01 per sample over the 6,000 samples from
            // T = 20 s to the end at 80 s: a burst every 1/p + 10 = 110 samples on average,
            // 6000/110 ≈ 54.5 bursts, 545 drops; Poisson spread of the burst count √54.5 ≈ 7.4
            // (13.5 %), so within ±40 % (3σ)
            let n = r["injected"].as_u64().expect("injected") as f64;
            assert!((n / 545.0 - 1.0).abs() < 0.4, "{n} drops: {r}");
        }
    }
    // the two seeds are different realizations
    assert_ne!(rows[0]["run_seed"], rows[2]["run_seed"]);
    assert_ne!(rows[0]["injected"], rows[2]["injected"]);
}
