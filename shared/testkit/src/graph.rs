//! The flight-software boundary in the crate graph (issue 15): the alignment and navigation
//! crates depend, directly or through any other crate, on neither the simulator's scenario
//! (padnav-config) nor the simulator (padnav-sensor) — the same question `cargo tree -p
//! padnav-align -e normal` answers, asked of the manifests as cargo reads them.
//!
//! Only normal dependencies count (`[dependencies]`, every `[target.*.dependencies]`
//! included): dev-dependencies build the tests, which may simulate a world, and never reach
//! a product. The walk follows the workspace's own packages: a registry crate cannot depend
//! on an unpublished workspace crate, so no path to padnav-config leaves the workspace and
//! comes back.

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Every workspace package and the workspace packages it depends on (normal dependencies),
/// from `cargo metadata --no-deps` on the workspace's manifest.
pub fn workspace_normal_deps() -> BTreeMap<String, BTreeSet<String>> {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../Cargo.toml");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let out = std::process::Command::new(&cargo)
        .args([
            "metadata",
            "--no-deps",
            "--offline",
            "--format-version",
            "1",
        ])
        .arg("--manifest-path")
        .arg(&manifest)
        .output()
        .unwrap_or_else(|e| panic!("running {} metadata: {e}", cargo.to_string_lossy()));
    assert!(
        out.status.success(),
        "cargo metadata failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: Value = serde_json::from_slice(&out.stdout).expect("cargo metadata's JSON");
    let packages = meta["packages"].as_array().expect("packages");
    let names: BTreeSet<String> = packages
        .iter()
        .map(|p| p["name"].as_str().expect("package name").to_string())
        .collect();
    packages
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .expect("dependencies")
                .iter()
                // kind null: a normal dependency ("dev", "build" otherwise)
                .filter(|d| d["kind"].is_null())
                .filter_map(|d| d["name"].as_str())
                .filter(|n| names.contains(*n))
                .map(str::to_string)
                .collect();
            (p["name"].as_str().unwrap().to_string(), deps)
        })
        .collect()
}

/// The chain of normal dependencies by which `from` reaches `to` (`[from, …, to]`), if any
/// (breadth first: a shortest one).
pub fn dependency_path(
    graph: &BTreeMap<String, BTreeSet<String>>,
    from: &str,
    to: &str,
) -> Option<Vec<String>> {
    let mut parent: BTreeMap<&str, &str> = BTreeMap::new();
    let mut queue = std::collections::VecDeque::from([from]);
    let mut seen = BTreeSet::from([from]);
    while let Some(p) = queue.pop_front() {
        if p == to {
            let mut path = vec![to.to_string()];
            let mut at = to;
            while let Some(&up) = parent.get(at) {
                path.push(up.to_string());
                at = up;
            }
            path.reverse();
            return Some(path);
        }
        for d in graph.get(p).into_iter().flatten() {
            if seen.insert(d) {
                parent.insert(d, p);
                queue.push_back(d);
            }
        }
    }
    None
}

/// Assert that `package` (a workspace package) reaches none of `forbidden` through normal
/// dependencies; the failure names the chain.
pub fn assert_no_normal_dependency(package: &str, forbidden: &[&str]) {
    let graph = workspace_normal_deps();
    assert!(
        graph.contains_key(package),
        "{package} is not a workspace package: {:?}",
        graph.keys()
    );
    for f in forbidden {
        assert!(
            graph.contains_key(*f),
            "{f} is not a workspace package (renamed?): the check would pass vacuously"
        );
        if let Some(path) = dependency_path(&graph, package, f) {
            panic!(
                "{package} depends on {f} (normal dependencies): {}",
                path.join(" → ")
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_manifests_are_read_as_cargo_reads_them() {
        let g = workspace_normal_deps();
        // direct normal dependencies, as written in services/alignment/Cargo.toml
        assert!(g["padnav-align"].contains("padnav-runtime"));
        assert!(g["padnav-align"].contains("padnav-flight"));
        // a dev-dependency is not a normal one (the alignment's tests simulate a world)
        assert!(!g["padnav-align"].contains("padnav-sensor"));
        assert!(!g["padnav-align"].contains("padnav-testkit"));
    }

    #[test]
    fn a_transitive_dependency_is_found_with_its_chain() {
        let g = workspace_normal_deps();
        // the simulator depends on the scenario directly, and reaches the plan through it
        assert_eq!(
            dependency_path(&g, "padnav-sensor", "padnav-config").unwrap(),
            ["padnav-sensor", "padnav-config"]
        );
        let p = dependency_path(&g, "padnav", "padnav-plan").unwrap();
        assert!(p.len() >= 3 && p[0] == "padnav" && p[p.len() - 1] == "padnav-plan");
        assert_eq!(dependency_path(&g, "padnav-flight", "padnav-config"), None);
    }

    #[test]
    #[should_panic(
        expected = "padnav-sensor depends on padnav-config (normal dependencies): padnav-sensor → padnav-config"
    )]
    fn a_crate_that_knows_the_world_fails_the_check() {
        assert_no_normal_dependency("padnav-sensor", &["padnav-config"]);
    }

    #[test]
    #[should_panic(expected = "is not a workspace package")]
    fn a_misspelled_crate_does_not_pass_vacuously() {
        assert_no_normal_dependency("padnav-align", &["padnav-confg"]);
    }
}
