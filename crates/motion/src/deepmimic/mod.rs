//! DeepMimic's file formats: the character JSON with its PD-controller JSON, and motion clips.
//!
//! DeepMimic's w-first quaternion order is converted to and from glam's by
//! [`crate::math::quat_from_wxyz`] and [`crate::math::quat_to_wxyz`] (re-exported here), the one
//! place for it, which MJCF's import uses too. DeepMimic's axes (y up, x forward, z right) are the project's own, so positions and
//! vectors pass through unchanged.

mod character;
mod clip;

pub use character::{load_character, parse_character};
pub use clip::{ClipFormat, clip_to_json_string, load_clip, parse_clip, save_clip};

pub use crate::math::{quat_from_wxyz, quat_to_wxyz};
