//! The build identity: a hash of every source the executable is built from (the workspace's
//! Rust sources, manifests and lock file), so that each process of a run can report which
//! build it is and flightctl can refuse a child of another one (`padnav_runtime::build`).

use std::hash::Hasher;
use std::path::{Path, PathBuf};

/// FNV-1a, 64 bit: a stable hash with no dependency (the identity must be the same for the
/// same sources on every machine and toolchain run).
struct Fnv(u64);
impl Hasher for Fnv {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= *b as u64;
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if p.is_dir() {
            if !matches!(name, "target" | ".git" | "out") {
                collect(&p, out);
            }
        } else if name.ends_with(".rs") || name == "Cargo.toml" || name.ends_with(".toml") {
            out.push(p);
        }
    }
}

/// The crates of the workspace: `shared/*`, `services/*` and `padnav`.
fn crates(root: &Path) -> Vec<PathBuf> {
    let mut v = vec![root.join("padnav")];
    for group in ["shared", "services"] {
        if let Ok(rd) = std::fs::read_dir(root.join(group)) {
            v.extend(
                rd.flatten()
                    .map(|e| e.path())
                    .filter(|p| p.join("Cargo.toml").is_file()),
            );
        }
    }
    v
}

fn main() {
    let crate_dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default());
    let root = crate_dir.parent().unwrap_or(&crate_dir).to_path_buf();
    let mut files = Vec::new();
    // what the executable is made of: each crate's sources and manifest, the built-in
    // scenarios it embeds, the workspace manifest and the lock file
    let mut watched: Vec<PathBuf> = vec![
        root.join("config"),
        root.join("Cargo.toml"),
        root.join("Cargo.lock"),
    ];
    for c in crates(&root) {
        watched.push(c.join("src"));
        watched.push(c.join("Cargo.toml"));
    }
    watched.push(crate_dir.join("build.rs"));
    for w in &watched {
        if w.is_dir() {
            collect(w, &mut files);
        } else {
            files.push(w.clone());
        }
        println!("cargo:rerun-if-changed={}", w.display());
    }
    files.sort();
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    for f in &files {
        let rel = f.strip_prefix(&root).unwrap_or(f);
        h.write(rel.to_string_lossy().as_bytes());
        h.write(&std::fs::read(f).unwrap_or_default());
    }
    println!("cargo:rustc-env=PADNAV_BUILD_HASH={:016x}", h.finish());
}
