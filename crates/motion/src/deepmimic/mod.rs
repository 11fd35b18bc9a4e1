//! DeepMimic's file formats: the character JSON with its PD-controller JSON, and motion clips.
//!
//! This is the only place where DeepMimic's w-first quaternion order is converted to and from
//! glam's. DeepMimic's axes (y up, x forward, z right) are the project's own, so positions and
//! vectors pass through unchanged.

mod character;
mod clip;

pub use character::{load_character, parse_character};
pub use clip::{ClipFormat, clip_to_json_string, load_clip, parse_clip, save_clip};

use glam::Quat;

/// A quaternion from DeepMimic's (w, x, y, z) order.
pub fn quat_from_wxyz(w: f32, x: f32, y: f32, z: f32) -> Quat {
    Quat::from_xyzw(x, y, z, w)
}

/// A quaternion in DeepMimic's (w, x, y, z) order.
pub fn quat_to_wxyz(q: Quat) -> [f32; 4] {
    [q.w, q.x, q.y, q.z]
}
