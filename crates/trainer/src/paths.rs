//! Default file locations.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};

/// The default character, relative to the repository root.
pub const DEFAULT_CHARACTER: &str = "data/characters/humanoid3d.toml";

/// Resolves a data path given relative to the repository root: as given when it exists
/// (relative to the current directory), else relative to the repository this binary was built
/// from.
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

/// Loads the character given on the command line, or the default humanoid.
pub fn load_character(path: Option<&Path>, controller: Option<&Path>) -> Result<motion::Character> {
    let path = path.map_or_else(
        || resolve_data(Path::new(DEFAULT_CHARACTER)),
        Path::to_owned,
    );
    motion::load_character_file(&path, controller)
        .with_context(|| format!("loading the character {}", path.display()))
}
