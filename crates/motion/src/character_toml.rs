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
//!
//! A revolute joint turns about `axis = [x, y, z]` (a unit vector in its frame; default z). A
//! body of several shapes lists them instead of one shape, each with its mass, its centre in
//! the joint's frame and, where it is turned, a w-first `rotation_wxyz`; the body's mass is
//! their sum and its centre their centre of mass. `shapes = []` is a massless link between
//! two hinges of one imported body:
//!
//! ```toml
//! body = { shapes = [
//!   { shape = "capsule", radius_m = 0.02, length_m = 0.12, offset_m = [0.0, -0.02, 0.03], mass_kg = 0.3 },
//!   { shape = "ellipsoid", radii_m = [0.05, 0.02, 0.06], offset_m = [0.0, -0.05, 0.0],
//!     rotation_wxyz = [0.7071, 0.0, 0.0, 0.7071], mass_kg = 0.2 },
//! ] }
//! ```

use std::path::Path;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::character::{Body, BodyShape, Character, Joint, JointKind, Shape};
use crate::error::{Error, Result, read_text};
use crate::math::{Transform, quat_from_wxyz, quat_to_wxyz, quat_try_normalize};

/// Default colour of bodies that give none (DeepMimic's humanoid blue-grey).
pub const DEFAULT_COLOR_RGBA: [f32; 4] = [0.4706, 0.549, 0.6863, 1.0];

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CharacterFile {
    name: String,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    mirror_pairs: Vec<[String; 2]>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    contact_exclusions: Vec<[String; 2]>,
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
    #[serde(default, skip_serializing_if = "Option::is_none")]
    axis: Option<[f32; 3]>,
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
    #[serde(default, skip_serializing_if = "is_zero")]
    passive_stiffness_nm_per_rad: f32,
    #[serde(default, skip_serializing_if = "is_zero")]
    armature_kg_m2: f32,
    body: BodyFile,
}

/// A body: one shape (`shape` and its sizes, `offset_m`, `mass_kg`) or a list of `shapes`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BodyFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    shape: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    radius_m: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    length_m: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    size_m: Option<[f32; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    radii_m: Option<[f32; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    offset_m: Option<[f32; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mass_kg: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    shapes: Option<Vec<ShapeFile>>,
    #[serde(default)]
    fall_contact: bool,
    #[serde(default = "default_color")]
    color_rgba: [f32; 4],
}

/// One of a body's `shapes`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ShapeFile {
    shape: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    radius_m: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    length_m: Option<f32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    size_m: Option<[f32; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    radii_m: Option<[f32; 3]>,
    /// Its centre in the joint's frame (m).
    #[serde(default = "zero3")]
    offset_m: [f32; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rotation_wxyz: Option<[f32; 4]>,
    mass_kg: f32,
}

/// A shape's sizes; which ones it takes depends on the shape.
#[derive(Default)]
struct Sizes {
    radius_m: Option<f32>,
    length_m: Option<f32>,
    size_m: Option<[f32; 3]>,
    radii_m: Option<[f32; 3]>,
}

impl BodyFile {
    fn sizes(&self) -> Sizes {
        Sizes {
            radius_m: self.radius_m,
            length_m: self.length_m,
            size_m: self.size_m,
            radii_m: self.radii_m,
        }
    }
}

impl ShapeFile {
    fn sizes(&self) -> Sizes {
        Sizes {
            radius_m: self.radius_m,
            length_m: self.length_m,
            size_m: self.size_m,
            radii_m: self.radii_m,
        }
    }
}

fn is_zero(v: &f32) -> bool {
    *v == 0.0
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
        let axis = match (jf.axis, kind) {
            (None, _) => Vec3::Z,
            (Some(a), JointKind::Revolute) => Vec3::from(a),
            (Some(_), other) => {
                return Err(bad(
                    format!("{at}.axis"),
                    format!(
                        "only revolute joints take an axis (this one is {})",
                        other.as_str()
                    ),
                ));
            }
        };
        joints.push(Joint {
            name: jf.name.clone(),
            kind,
            parent,
            offset_m: Vec3::from(jf.offset_m),
            axis,
            limits_rad: jf.limits_rad.clone(),
            torque_limit_nm: jf.torque_limit_nm,
            pose_weight: jf.pose_weight,
            end_effector: jf.end_effector,
            kp_nm_per_rad: jf.kp_nm_per_rad,
            kd_nm_s_per_rad: jf.kd_nm_s_per_rad,
            passive_stiffness_nm_per_rad: jf.passive_stiffness_nm_per_rad,
            armature_kg_m2: jf.armature_kg_m2,
        });
        bodies.push(body_from_file(&jf.body, &format!("{at}.body"), source)?);
    }
    let named_pairs = |pairs: &[[String; 2]], key: &str| -> Result<Vec<(usize, usize)>> {
        let mut out = Vec::with_capacity(pairs.len());
        for (k, [a, b]) in pairs.iter().enumerate() {
            let find = |n: &String| {
                joints.iter().position(|j| &j.name == n).ok_or_else(|| {
                    Error::invalid(
                        source,
                        format!("{key}[{k}]"),
                        format!("no joint named '{n}'"),
                    )
                })
            };
            out.push((find(a)?, find(b)?));
        }
        Ok(out)
    };
    let mirror_pairs = named_pairs(&file.mirror_pairs, "mirror_pairs")?;
    let contact_exclusions = named_pairs(&file.contact_exclusions, "contact_exclusions")?;
    let character = Character {
        name: file.name,
        joints,
        bodies,
        mirror_pairs,
        contact_exclusions,
    };
    character.validate(source)?;
    Ok(character)
}

fn body_from_file(b: &BodyFile, at: &str, source: &str) -> Result<Body> {
    let invalid = |key: &str, msg: String| Error::invalid(source, format!("{at}.{key}"), msg);
    let Some(list) = &b.shapes else {
        let Some(kind) = &b.shape else {
            return Err(invalid(
                "shape",
                "a body needs a shape (sphere, capsule, box, cylinder or ellipsoid) or a list of shapes".into(),
            ));
        };
        let shape = shape_from_file(kind, &b.sizes(), at, source)?;
        let mass_kg = b
            .mass_kg
            .ok_or_else(|| invalid("mass_kg", format!("a {kind} body needs mass_kg")))?;
        let offset_m = Vec3::from(b.offset_m.unwrap_or([0.0; 3]));
        return Ok(Body {
            fall_contact: b.fall_contact,
            color_rgba: b.color_rgba,
            ..Body::single(shape, offset_m, mass_kg)
        });
    };
    for (present, key) in [
        (b.shape.is_some(), "shape"),
        (b.radius_m.is_some(), "radius_m"),
        (b.length_m.is_some(), "length_m"),
        (b.size_m.is_some(), "size_m"),
        (b.radii_m.is_some(), "radii_m"),
        (b.offset_m.is_some(), "offset_m"),
        (b.mass_kg.is_some(), "mass_kg"),
    ] {
        if present {
            return Err(invalid(
                key,
                format!(
                    "a body with a list of shapes takes no {key} of its own (each shape has its own; the body's mass and centre come from them)"
                ),
            ));
        }
    }
    let mut placed = Vec::with_capacity(list.len());
    for (k, sf) in list.iter().enumerate() {
        let at_k = format!("{at}.shapes[{k}]");
        let shape = shape_from_file(&sf.shape, &sf.sizes(), &at_k, source)?;
        let rotation = sf
            .rotation_wxyz
            .map_or(glam::Quat::IDENTITY, |[w, x, y, z]| {
                quat_from_wxyz(w, x, y, z)
            });
        let unit = quat_try_normalize(rotation)
            .filter(|_| (rotation.length() - 1.0).abs() <= 1e-4)
            .ok_or_else(|| {
                Error::invalid(
                    source,
                    format!("{at_k}.rotation_wxyz"),
                    format!(
                        "expected a unit quaternion (w, x, y, z), found {:?}",
                        sf.rotation_wxyz
                    ),
                )
            })?;
        placed.push((shape, Vec3::from(sf.offset_m), unit, sf.mass_kg));
    }
    let mass_kg: f32 = placed.iter().map(|p| p.3).sum();
    let offset_m = if mass_kg > 0.0 {
        placed.iter().map(|p| p.3 * p.1).sum::<Vec3>() / mass_kg
    } else {
        Vec3::ZERO
    };
    let shapes = placed
        .into_iter()
        .map(|(shape, centre, rotation, mass_kg)| BodyShape {
            shape,
            body_from_shape: Transform::new(centre - offset_m, rotation),
            mass_kg,
        })
        .collect();
    Ok(Body {
        shapes,
        offset_m,
        mass_kg,
        fall_contact: b.fall_contact,
        color_rgba: b.color_rgba,
    })
}

/// A shape from its name and sizes, each size required or refused by the shape.
fn shape_from_file(kind: &str, sizes: &Sizes, at: &str, source: &str) -> Result<Shape> {
    let need = |v: Option<f32>, key: &str| {
        v.ok_or_else(|| {
            Error::invalid(
                source,
                format!("{at}.{key}"),
                format!("a {kind} needs {key}"),
            )
        })
    };
    let need3 = |v: Option<[f32; 3]>, key: &str| {
        v.map(Vec3::from).ok_or_else(|| {
            Error::invalid(
                source,
                format!("{at}.{key}"),
                format!("a {kind} needs {key} = [x, y, z]"),
            )
        })
    };
    let takes: &[&str] = match kind {
        "sphere" => &["radius_m"],
        "capsule" | "cylinder" => &["radius_m", "length_m"],
        "box" => &["size_m"],
        "ellipsoid" => &["radii_m"],
        other => {
            return Err(Error::invalid(
                source,
                format!("{at}.shape"),
                format!(
                    "unknown shape '{other}'; expected sphere, capsule, box, cylinder or ellipsoid"
                ),
            ));
        }
    };
    for (present, key) in [
        (sizes.radius_m.is_some(), "radius_m"),
        (sizes.length_m.is_some(), "length_m"),
        (sizes.size_m.is_some(), "size_m"),
        (sizes.radii_m.is_some(), "radii_m"),
    ] {
        if present && !takes.contains(&key) {
            return Err(Error::invalid(
                source,
                format!("{at}.{key}"),
                format!("a {kind} takes no {key}"),
            ));
        }
    }
    Ok(match kind {
        "sphere" => Shape::Sphere {
            radius_m: need(sizes.radius_m, "radius_m")?,
        },
        "capsule" => Shape::Capsule {
            radius_m: need(sizes.radius_m, "radius_m")?,
            length_m: need(sizes.length_m, "length_m")?,
        },
        "cylinder" => Shape::Cylinder {
            radius_m: need(sizes.radius_m, "radius_m")?,
            length_m: need(sizes.length_m, "length_m")?,
        },
        "box" => Shape::Box {
            size_m: need3(sizes.size_m, "size_m")?,
        },
        _ => Shape::Ellipsoid {
            radii_m: need3(sizes.radii_m, "radii_m")?,
        },
    })
}

/// A shape's sizes as the file writes them.
fn sizes_of(shape: &Shape) -> Sizes {
    let mut s = Sizes::default();
    match *shape {
        Shape::Sphere { radius_m } => s.radius_m = Some(radius_m),
        Shape::Capsule { radius_m, length_m } | Shape::Cylinder { radius_m, length_m } => {
            s.radius_m = Some(radius_m);
            s.length_m = Some(length_m);
        }
        Shape::Box { size_m } => s.size_m = Some(size_m.to_array()),
        Shape::Ellipsoid { radii_m } => s.radii_m = Some(radii_m.to_array()),
    }
    s
}

/// A body as the file writes it: the one-shape form where it fits, else the list.
fn body_to_file(b: &Body) -> BodyFile {
    let single = match b.shapes.as_slice() {
        [s] if s.body_from_shape == Transform::IDENTITY && s.mass_kg == b.mass_kg => Some(s),
        _ => None,
    };
    let (shape, sizes, offset_m, mass_kg, shapes) = match single {
        Some(s) => (
            Some(s.shape.as_str().to_owned()),
            sizes_of(&s.shape),
            Some(b.offset_m.to_array()),
            Some(b.mass_kg),
            None,
        ),
        None => {
            let list = b
                .shapes
                .iter()
                .map(|s| {
                    let r = s.body_from_shape.rotation;
                    let sizes = sizes_of(&s.shape);
                    ShapeFile {
                        shape: s.shape.as_str().to_owned(),
                        radius_m: sizes.radius_m,
                        length_m: sizes.length_m,
                        size_m: sizes.size_m,
                        radii_m: sizes.radii_m,
                        offset_m: (b.offset_m + s.body_from_shape.translation).to_array(),
                        rotation_wxyz: (r != glam::Quat::IDENTITY).then(|| quat_to_wxyz(r)),
                        mass_kg: s.mass_kg,
                    }
                })
                .collect();
            (None, Sizes::default(), None, None, Some(list))
        }
    };
    BodyFile {
        shape,
        radius_m: sizes.radius_m,
        length_m: sizes.length_m,
        size_m: sizes.size_m,
        radii_m: sizes.radii_m,
        offset_m,
        mass_kg,
        shapes,
        fall_contact: b.fall_contact,
        color_rgba: b.color_rgba,
    }
}

/// Writes a character as TOML text (the inverse of [`parse`]).
pub fn to_toml_string(character: &Character) -> Result<String> {
    let joints = character
        .joints
        .iter()
        .zip(&character.bodies)
        .map(|(j, b)| JointFile {
            name: j.name.clone(),
            kind: j.kind.as_str().to_owned(),
            parent: j.parent.map(|p| character.joints[p].name.clone()),
            offset_m: j.offset_m.to_array(),
            axis: (j.axis != Vec3::Z).then(|| j.axis.to_array()),
            limits_rad: j.limits_rad.clone(),
            torque_limit_nm: j.torque_limit_nm,
            pose_weight: j.pose_weight,
            end_effector: j.end_effector,
            kp_nm_per_rad: j.kp_nm_per_rad,
            kd_nm_s_per_rad: j.kd_nm_s_per_rad,
            passive_stiffness_nm_per_rad: j.passive_stiffness_nm_per_rad,
            armature_kg_m2: j.armature_kg_m2,
            body: body_to_file(b),
        })
        .collect();
    let names = |pairs: &[(usize, usize)]| {
        pairs
            .iter()
            .map(|&(a, b)| {
                [
                    character.joints[a].name.clone(),
                    character.joints[b].name.clone(),
                ]
            })
            .collect()
    };
    let file = CharacterFile {
        name: character.name.clone(),
        mirror_pairs: names(&character.mirror_pairs),
        contact_exclusions: names(&character.contact_exclusions),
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
