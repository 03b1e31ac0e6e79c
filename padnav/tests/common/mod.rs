//! Scratch folders for the integration tests.
//!
//! Each test gets its own folder under the system temp dir. It is removed when the test
//! passes, so a full test run leaves nothing behind (a run writes tens of MB of recording and
//! CSV); it is kept, and named on stderr, when the test fails, so its files can be read.

// Each test binary compiles this module on its own and uses only part of it.
#![allow(dead_code)]

pub mod pages;

use std::path::{Path, PathBuf};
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
