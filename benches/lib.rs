//! Shared set-up of the benchmarks.

use std::path::{Path, PathBuf};

/// The repository root.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A DeepMimic clip by file name, from `data/motions` (scripts/setup-data.sh fills it).
pub fn find_clip(name: &str) -> Option<PathBuf> {
    Some(repo_root().join("data/motions").join(name)).filter(|p| p.is_file())
}
