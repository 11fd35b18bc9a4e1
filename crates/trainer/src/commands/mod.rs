//! The offline subcommands, one file each: `trainer eval`, `export`, `plot`, `import-bvh`,
//! `inspect-motion` and `repair-motion`. Training itself is `crate::train`.

pub mod eval;
pub mod export;
pub mod import_bvh;
pub mod inspect_motion;
pub mod plot;
pub mod repair_motion;
