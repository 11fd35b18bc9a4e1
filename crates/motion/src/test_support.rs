//! What the crate's unit tests share: the project's humanoid, read from data/characters.

#![allow(clippy::unwrap_used, reason = "test code")]

use crate::character::Character;

/// DeepMimic's humanoid3d as the project ships it (`data/characters/humanoid3d.toml`).
pub(crate) fn humanoid() -> Character {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/characters/humanoid3d.toml");
    crate::character_toml::load(&path).unwrap()
}
