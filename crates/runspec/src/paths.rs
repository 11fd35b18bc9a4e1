//! Default data locations, and how paths are written into a run folder's config.toml.

use std::path::{Path, PathBuf};

/// The default character, relative to the repository root.
pub const DEFAULT_CHARACTER: &str = "data/characters/humanoid3d.toml";

/// The default clip, relative to the repository root.
pub const DEFAULT_MOTION: &str = "data/motions/humanoid3d_walk.txt";

/// Resolves a data path given relative to the repository root: as given when it exists
/// (relative to the current directory), else relative to the repository this crate was built
/// from, else unchanged (so the error names the path the user wrote).
pub fn resolve_data(path: &Path) -> PathBuf {
    if path.is_absolute() || path.exists() {
        return path.to_owned();
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path);
    if built.exists() {
        built
    } else {
        path.to_owned()
    }
}

/// The repository this crate was built from (canonical), when it still exists.
pub fn repo_root() -> Option<PathBuf> {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .ok()
}

/// How `path` is written into a run folder's config.toml so that the folder stays valid
/// when moved or copied, and whatever the directory the training was started from: relative
/// to `run_dir` when the file lies inside it, else relative to the repository root when it
/// lies in the repository (the shipped data), else absolute. A path that does not exist is
/// returned unchanged.
pub fn portable(path: &Path, run_dir: &Path) -> PathBuf {
    let Ok(abs) = path.canonicalize() else {
        return path.to_owned();
    };
    if let Ok(dir) = run_dir.canonicalize()
        && let Ok(rel) = abs.strip_prefix(&dir)
    {
        return rel.to_owned();
    }
    if let Some(root) = repo_root()
        && let Ok(rel) = abs.strip_prefix(&root)
    {
        return rel.to_owned();
    }
    abs
}
