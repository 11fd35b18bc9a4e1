//! Shared set-up of the benchmarks.

use std::path::{Path, PathBuf};

/// The repository root.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A DeepMimic clip by file name: from `data/motions` (scripts/setup-data.sh) or else from
/// `../shared/data/deepmimic/motions`.
pub fn find_clip(name: &str) -> Option<PathBuf> {
    [
        repo_root().join("data/motions").join(name),
        repo_root()
            .join("../shared/data/deepmimic/motions")
            .join(name),
    ]
    .into_iter()
    .find(|p| p.is_file())
}
