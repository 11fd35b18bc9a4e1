//! Our readable TOML character format (see `data/characters/humanoid3d.toml` for a complete,
//! commented example). Units are in the key names; joints name their parent; every unknown key
//! is an error.
//!
//! ```toml
//! name = "humanoid3d"
//! mirror_pairs = [["right_hip", "left_hip"]]
//!
//! [[joints]]
//! name = "root"
//! type = "free"                     # free | spherical | revolute | fixed
//! pose_weight = 1.0
//! body = { shape = "sphere", radius_m = 0.09, offset_m = [0.0, 0.07, 0.0], mass_kg = 6.0 }
//! ```

use std::path::Path;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::character::{Body, Character, Joint, JointKind, Shape};
use crate::error::{Error, Result, read_text};

/// Default colour of bodies that give none (DeepMimic's humanoid blue-grey).
pub const DEFAULT_COLOR_RGBA: [f32; 4] = [0.4706, 0.549, 0.6863, 1.0];

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CharacterFile {
    name: String,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    mirror_pairs: Vec<[String; 2]>,
    joints: Vec<JointFile>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointFile {
    name: String,
    #[serde(rename = "type")]
    kind: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    parent: Option<String>,
    #[serde(default = "zero3")]
    offset_m: [f32; 3],
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    limits_rad: Vec<[f32; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    torque_limit_nm: Option<f32>,
    #[serde(default = "one")]
    pose_weight: f32,
    #[serde(default)]
    end_effector: bool,
    #[serde(default)]
    kp_nm_per_rad: f32,
    #[serde(default)]
    kd_nm_s_per_rad: f32,
    body: BodyFile,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BodyFile {
    shape: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    radius_m: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    length_m: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    size_m: Option<[f32; 3]>,
    #[serde(default = "zero3")]
    offset_m: [f32; 3],
    mass_kg: f32,
    #[serde(default)]
    fall_contact: bool,
    #[serde(default = "default_color")]
    color_rgba: [f32; 4],
}

fn zero3() -> [f32; 3] {
    [0.0; 3]
}
fn one() -> f32 {
    1.0
}
fn default_color() -> [f32; 4] {
    DEFAULT_COLOR_RGBA
}

/// Reads a character from a TOML file.
pub fn load(path: &Path) -> Result<Character> {
    let text = read_text(path)?;
    parse(&text, &path.display().to_string())
}

/// Parses a character from TOML text. `source` names the input in errors.
pub fn parse(text: &str, source: &str) -> Result<Character> {
    let file: CharacterFile = toml::from_str(text).map_err(|e| Error::toml(source, text, &e))?;
    let bad = |field: String, msg: String| Error::invalid(source, field, msg);
    let mut joints: Vec<Joint> = Vec::with_capacity(file.joints.len());
    let mut bodies = Vec::with_capacity(file.joints.len());
    for (i, jf) in file.joints.iter().enumerate() {
        let at = format!("joints[{i}] ({})", jf.name);
        let kind = match jf.kind.as_str() {
            "free" => JointKind::Free,
            "spherical" => JointKind::Spherical,
            "revolute" => JointKind::Revolute,
            "fixed" => JointKind::Fixed,
            other => {
                return Err(bad(
                    format!("{at}.type"),
                    format!(
                        "unknown joint type '{other}'; expected free, spherical, revolute or fixed"
                    ),
                ));
            }
        };
        let parent = match &jf.parent {
            None => None,
            Some(p) => Some(joints.iter().position(|j| &j.name == p).ok_or_else(|| {
                bad(
                    format!("{at}.parent"),
                    format!("no joint named '{p}' listed before this one (parents come first)"),
                )
            })?),
        };
        joints.push(Joint {
            name: jf.name.clone(),
            kind,
            parent,
            offset_m: Vec3::from(jf.offset_m),
            limits_rad: jf.limits_rad.clone(),
            torque_limit_nm: jf.torque_limit_nm,
            pose_weight: jf.pose_weight,
            end_effector: jf.end_effector,
            kp_nm_per_rad: jf.kp_nm_per_rad,
            kd_nm_s_per_rad: jf.kd_nm_s_per_rad,
        });
        bodies.push(body_from_file(&jf.body, &format!("{at}.body"), source)?);
    }
    let mut mirror_pairs = Vec::with_capacity(file.mirror_pairs.len());
    for (k, [r, l]) in file.mirror_pairs.iter().enumerate() {
        let find = |n: &String| {
            joints.iter().position(|j| &j.name == n).ok_or_else(|| {
                bad(
                    format!("mirror_pairs[{k}]"),
                    format!("no joint named '{n}'"),
                )
            })
        };
        mirror_pairs.push((find(r)?, find(l)?));
    }
    let character = Character {
        name: file.name,
        joints,
        bodies,
        mirror_pairs,
    };
    character.validate(source)?;
    Ok(character)
}

fn body_from_file(b: &BodyFile, at: &str, source: &str) -> Result<Body> {
    let need = |v: Option<f32>, key: &str| {
        v.ok_or_else(|| {
            Error::invalid(
                source,
                format!("{at}.{key}"),
                format!("a {} body needs {key}", b.shape),
            )
        })
    };
    let forbid = |present: bool, key: &str| {
        if present {
            Err(Error::invalid(
                source,
                format!("{at}.{key}"),
                format!("a {} body takes no {key}", b.shape),
            ))
        } else {
            Ok(())
        }
    };
    let shape = match b.shape.as_str() {
        "sphere" => {
            forbid(b.length_m.is_some(), "length_m")?;
            forbid(b.size_m.is_some(), "size_m")?;
            Shape::Sphere {
                radius_m: need(b.radius_m, "radius_m")?,
            }
        }
        "capsule" | "cylinder" => {
            forbid(b.size_m.is_some(), "size_m")?;
            let radius_m = need(b.radius_m, "radius_m")?;
            let length_m = need(b.length_m, "length_m")?;
            if b.shape == "capsule" {
                Shape::Capsule { radius_m, length_m }
            } else {
                Shape::Cylinder { radius_m, length_m }
            }
        }
        "box" => {
            forbid(b.radius_m.is_some(), "radius_m")?;
            forbid(b.length_m.is_some(), "length_m")?;
            let size = b.size_m.ok_or_else(|| {
                Error::invalid(
                    source,
                    format!("{at}.size_m"),
                    "a box body needs size_m = [x, y, z]",
                )
            })?;
            Shape::Box {
                size_m: Vec3::from(size),
            }
        }
        other => {
            return Err(Error::invalid(
                source,
                format!("{at}.shape"),
                format!("unknown shape '{other}'; expected sphere, capsule, box or cylinder"),
            ));
        }
    };
    Ok(Body {
        shape,
        offset_m: Vec3::from(b.offset_m),
        mass_kg: b.mass_kg,
        fall_contact: b.fall_contact,
        color_rgba: b.color_rgba,
    })
}

/// Writes a character as TOML text (the inverse of [`parse`]).
pub fn to_toml_string(character: &Character) -> Result<String> {
    let joints = character
        .joints
        .iter()
        .zip(&character.bodies)
        .map(|(j, b)| {
            let (shape, radius_m, length_m, size_m) = match b.shape {
                Shape::Sphere { radius_m } => ("sphere", Some(radius_m), None, None),
                Shape::Capsule { radius_m, length_m } => {
                    ("capsule", Some(radius_m), Some(length_m), None)
                }
                Shape::Cylinder { radius_m, length_m } => {
                    ("cylinder", Some(radius_m), Some(length_m), None)
                }
                Shape::Box { size_m } => ("box", None, None, Some(size_m.to_array())),
            };
            JointFile {
                name: j.name.clone(),
                kind: j.kind.as_str().to_owned(),
                parent: j.parent.map(|p| character.joints[p].name.clone()),
                offset_m: j.offset_m.to_array(),
                limits_rad: j.limits_rad.clone(),
                torque_limit_nm: j.torque_limit_nm,
                pose_weight: j.pose_weight,
                end_effector: j.end_effector,
                kp_nm_per_rad: j.kp_nm_per_rad,
                kd_nm_s_per_rad: j.kd_nm_s_per_rad,
                body: BodyFile {
                    shape: shape.to_owned(),
                    radius_m,
                    length_m,
                    size_m,
                    offset_m: b.offset_m.to_array(),
                    mass_kg: b.mass_kg,
                    fall_contact: b.fall_contact,
                    color_rgba: b.color_rgba,
                },
            }
        })
        .collect();
    let file = CharacterFile {
        name: character.name.clone(),
        mirror_pairs: character
            .mirror_pairs
            .iter()
            .map(|&(r, l)| {
                [
                    character.joints[r].name.clone(),
                    character.joints[l].name.clone(),
                ]
            })
            .collect(),
        joints,
    };
    toml::to_string(&file).map_err(|e| {
        Error::invalid(
            &character.name,
            "character",
            format!("cannot write TOML: {e}"),
        )
    })
}
