//! The offline subcommands, one file each: `trainer eval`, `export`, `plot`, `import-bvh`,
//! `import-character`, `inspect-motion` and `repair-motion`. Training itself is `crate::train`.

pub mod eval;
pub mod export;
pub mod import_bvh;
pub mod import_character;
pub mod inspect_motion;
pub mod plot;
pub mod repair_motion;
