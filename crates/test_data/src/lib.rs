//! Where the tests of every crate find their data, in one place: the repository root, the
//! project's own files (data/, tests/corpus), and the shared data set that may sit beside the
//! checkout (`../shared/data`), read only for what the project cannot carry. A test whose
//! data is absent prints `SKIP <test>: <why>` (scripts/test.sh counts and lists those lines)
//! and returns.

use std::path::{Path, PathBuf};

/// The repository root.
pub fn repo_root() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    root.canonicalize().unwrap_or(root)
}

/// The shared data set's folder (it may be absent).
pub fn shared_dir() -> PathBuf {
    repo_root().join("../shared/data")
}

/// The shared data set, or `None` after printing why `test` is skipped.
pub fn shared_data(test: &str) -> Option<PathBuf> {
    let dir = shared_dir();
    if dir.is_dir() {
        Some(dir)
    } else {
        println!(
            "SKIP {test}: {} is absent (the shared data set is not beside this checkout)",
            dir.display()
        );
        None
    }
}

/// The project's humanoid, data/characters/humanoid3d.toml.
pub fn humanoid_file() -> PathBuf {
    repo_root().join("data/characters/humanoid3d.toml")
}

/// DeepMimic's clip `file` (e.g. `humanoid3d_walk.txt`): from data/motions, which
/// `scripts/setup-data.sh` fills, else from the shared data set, else `None` after printing
/// why `test` is skipped.
pub fn deepmimic_clip(test: &str, file: &str) -> Option<PathBuf> {
    let found = find_deepmimic_clip(file);
    if found.is_none() {
        println!(
            "SKIP {test}: {file} is in neither data/motions (run scripts/setup-data.sh) nor the shared data set"
        );
    }
    found
}

/// [`deepmimic_clip`] without the SKIP line.
pub fn find_deepmimic_clip(file: &str) -> Option<PathBuf> {
    [
        repo_root().join("data/motions").join(file),
        shared_dir().join("deepmimic/motions").join(file),
    ]
    .into_iter()
    .find(|p| p.is_file())
}

/// A third-party character file under data/characters/imported (`rel`, e.g.
/// `pybullet/humanoid.urdf`), which `scripts/setup-characters.sh` fetches, or `None` after
/// printing why `test` is skipped.
pub fn imported_character(test: &str, rel: &str) -> Option<PathBuf> {
    let path = repo_root().join("data/characters/imported").join(rel);
    if path.is_file() {
        Some(path)
    } else {
        println!(
            "SKIP {test}: {} is absent (run scripts/setup-characters.sh)",
            path.display()
        );
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_repository_root_holds_the_workspace_and_the_humanoid() {
        assert!(repo_root().join("Cargo.toml").is_file());
        assert!(humanoid_file().is_file());
        // A clip no one ships.
        assert_eq!(find_deepmimic_clip("no_such_clip.txt"), None);
    }
}
