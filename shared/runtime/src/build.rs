//! The build identity every process of a run reports in its heartbeats (version and a hash
//! of the sources it was built from), so flightctl can refuse a child of another build: a
//! stale service binary left from before a pull, or one a user pointed at by hand.
//!
//! The executable sets it once at start ([`set`]; `padnav` from its build script's hash);
//! a process that never set it reports hash 0, which matches no build.

use std::sync::OnceLock;

/// Who built a process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BuildIdentity {
    /// Packed version: major × 1,000,000 + minor × 1,000 + patch.
    pub version: u64,
    /// Hash of the build's sources; 0 = unidentified.
    pub hash: u64,
}

impl BuildIdentity {
    /// An identity from a `major.minor.patch` version text and a hash.
    pub fn new(version: &str, hash: u64) -> BuildIdentity {
        let mut parts = version
            .split(['.', '-', '+'])
            .map(|p| p.parse::<u64>().unwrap_or(0));
        let (a, b, c) = (
            parts.next().unwrap_or(0),
            parts.next().unwrap_or(0),
            parts.next().unwrap_or(0),
        );
        BuildIdentity {
            version: a * 1_000_000 + b.min(999) * 1_000 + c.min(999),
            hash,
        }
    }

    /// `0.1.0 (build 1a2b3c4d5e6f7081)`.
    pub fn describe(&self) -> String {
        let v = self.version;
        format!(
            "{}.{}.{} (build {:016x})",
            v / 1_000_000,
            (v / 1_000) % 1_000,
            v % 1_000,
            self.hash
        )
    }
}

static IDENTITY: OnceLock<BuildIdentity> = OnceLock::new();

/// Set this process's identity (once, at start; later calls are ignored).
pub fn set(id: BuildIdentity) {
    let _ = IDENTITY.set(id);
}

/// This process's identity (unidentified until [`set`]).
pub fn identity() -> BuildIdentity {
    IDENTITY.get().copied().unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_pack_and_print_back() {
        let id = BuildIdentity::new("1.22.333", 0xabc);
        assert_eq!(id.version, 1_022_333);
        assert_eq!(id.describe(), "1.22.333 (build 0000000000000abc)");
        assert_eq!(BuildIdentity::new("0.1.0-rc1", 1).version, 1_000);
    }
}
