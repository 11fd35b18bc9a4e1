//! Shared helpers of the motion crate's integration tests.
#![allow(dead_code, reason = "each test file uses a different subset")]
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

use std::path::Path;

use glam::{Quat, Vec3};
use motion::Character;

#[allow(unused_imports, reason = "each test file uses a different subset")]
pub use test_data::{deepmimic_clip, repo_root, shared_data};

/// Our humanoid definition.
pub fn humanoid() -> Character {
    motion::character_toml::load(&repo_root().join("data/characters/humanoid3d.toml")).unwrap()
}

/// A fixture under tests/fixtures as JSON.
pub fn fixture(name: &str) -> serde_json::Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name);
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

pub fn v3(v: &serde_json::Value) -> Vec3 {
    Vec3::new(
        v[0].as_f64().unwrap() as f32,
        v[1].as_f64().unwrap() as f32,
        v[2].as_f64().unwrap() as f32,
    )
}

pub fn quat_xyzw(v: &serde_json::Value) -> Quat {
    let f = |i: usize| v[i].as_f64().unwrap() as f32;
    Quat::from_xyzw(f(0), f(1), f(2), f(3))
}

pub fn quat_wxyz(v: &serde_json::Value) -> Quat {
    let f = |i: usize| v[i].as_f64().unwrap() as f32;
    Quat::from_xyzw(f(1), f(2), f(3), f(0))
}

/// Angle (rad) between two rotations, ignoring the sign of the quaternions.
pub fn rot_dist(a: Quat, b: Quat) -> f32 {
    motion::math::quat_angle(a.conjugate() * b)
}
