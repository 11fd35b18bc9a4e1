//! Default file locations.

use std::path::Path;

use anyhow::{Context as _, Result};

use runspec::paths::{DEFAULT_CHARACTER, resolve_data};

/// Loads the character given on the command line, or the default humanoid.
pub fn load_character(path: Option<&Path>, controller: Option<&Path>) -> Result<motion::Character> {
    let path = path.map_or_else(
        || resolve_data(Path::new(DEFAULT_CHARACTER)),
        Path::to_owned,
    );
    motion::load_character_file(&path, controller)
        .with_context(|| format!("loading the character {}", path.display()))
}
