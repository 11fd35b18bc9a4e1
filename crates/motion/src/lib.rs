//! Characters, motion clips and kinematics for deepmimic-rs: formats, skeleton, sampling,
//! forward kinematics, BVH import and retargeting.
//!
//! # What this crate does
//! - Reads and writes characters in our TOML format ([`character_toml`]) and reads DeepMimic's
//!   character + PD-controller JSON ([`deepmimic`]) into one in-memory [`Character`].
//! - Reads, validates and writes DeepMimic motion clips, and samples them at any time exactly
//!   as DeepMimic does ([`MotionClip`]), with filtered reference velocities ([`velocity`]).
//! - Forward kinematics of poses and velocities ([`Kinematics`]), a pose's inertia and
//!   angular momentum ([`inertia`]), mirroring ([`mirror`]).
//! - Imports characters from MJCF and URDF files ([`import`]).
//! - Measures a character's time off the ground and its flight ([`airborne`]).
//! - The offline motion-capture tools, in [`mocap`]: parses and writes BVH, retargets BVH
//!   takes onto a character with a quality report, inspects clips and repairs a hop whose
//!   cycle is incomplete.
//!
//! # What this crate does not do
//! No physics, no learning, no rendering: it depends on glam, roxmltree, serde, serde_json, toml, thiserror and the
//! workspace's atomic_write only.
//!
//! # Layout
//! The core (`character`, `character_toml`, `deepmimic`, `clip`, `pose`, `velocity`,
//! `kinematics`, `inertia`, `mirror`, `math`, `airborne`, `error`) never uses [`mocap`]; `character`
//! does not use `kinematics` (what needs a character's rest pose, such as its feet, is in
//! `kinematics`).
//!
//! # Conventions
//! Metres, kilograms, seconds, radians. y is up, characters face +x, +z is their right.
//! Quaternions are glam's; the w-first order of DeepMimic's and MJCF's files is converted only
//! by [`math::quat_from_wxyz`] and [`math::quat_to_wxyz`]. An imported file's axes become ours
//! only in [`import::axes`].

pub mod airborne;
pub mod character;
pub mod character_toml;
pub mod clip;
pub mod deepmimic;
pub mod error;
pub mod import;
pub mod inertia;
pub mod kinematics;
pub mod math;
pub mod mirror;
pub mod mocap;
pub mod pose;
#[cfg(test)]
mod test_support;
pub mod velocity;

pub use character::{Body, Character, Joint, JointKind, Shape};
pub use clip::{LoopMode, MotionClip};
pub use error::{Error, Result};
pub use kinematics::Kinematics;
pub use math::Transform;
pub use pose::{JointCoord, JointRate, Pose, PoseVel};

/// Loads a character from a `.toml` file (our format) or a DeepMimic `.txt`/`.json` character
/// file together with its PD-controller file.
pub fn load_character_file(
    path: &std::path::Path,
    controller: Option<&std::path::Path>,
) -> Result<Character> {
    match (path.extension().and_then(|e| e.to_str()), controller) {
        (Some("toml"), None) => character_toml::load(path),
        (Some("toml"), Some(_)) => Err(Error::invalid(
            path.display().to_string(),
            "controller",
            "TOML characters carry their own PD gains; give no controller file",
        )),
        (_, Some(ctrl)) => deepmimic::load_character(path, ctrl),
        (_, None) => Err(Error::invalid(
            path.display().to_string(),
            "controller",
            "a DeepMimic character file needs its PD-controller file too",
        )),
    }
}
