//! Helpers of the cross-crate tests.

use std::path::{Path, PathBuf};

pub use test_data::{repo_root, shared_data};

/// The project's humanoid.
pub fn humanoid() -> motion::Character {
    motion::character_toml::load(&repo_root().join("data/characters/humanoid3d.toml"))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Files in `dir` whose names end with `suffix`, sorted.
pub fn files(dir: &Path, suffix: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.to_string_lossy().ends_with(suffix))
        .collect();
    out.sort();
    out
}
