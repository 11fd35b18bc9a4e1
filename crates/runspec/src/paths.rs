//! Default data locations.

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
