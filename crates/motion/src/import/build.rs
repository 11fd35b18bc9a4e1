//! A [`Model`] read from MJCF or URDF becomes a [`Character`]: scaled, turned into the
//! project's axes, every frame aligned with the root's at rest (so that a joint's offset is a
//! plain vector in its parent's frame), a massless base dropped, and the control parameters
//! the file does not give filled by [`super::defaults`].
//!
//! The character model holds one shape per body, centred on the body's centre of mass,
//! capsules and cylinders along the body's y axis, boxes along its axes, and revolute joints
//! about z. What a file says beyond that is refused here, naming the link and its line.

use glam::{Mat3, Quat, Vec3};

use super::defaults;
use super::model::{Geom, GeomShape, Link, LinkJointKind, Model};
use crate::character::{Body, Character, Joint, JointKind, Shape};
use crate::character_toml::DEFAULT_COLOR_RGBA;
use crate::error::{Error, Result};
use crate::math::Transform;

/// Below this mass (kg) a root link with no geometry counts as a placeholder base.
pub const BASE_MASS_KG: f32 = 1e-3;
/// Angles and directions that differ by less than this are taken as equal.
const TOLERANCE: f32 = 1e-5;

/// How to read the model.
#[derive(Clone, Copy, Debug)]
pub struct BuildOptions {
    /// Every length is multiplied by this (masses are kept).
    pub scale: f32,
    /// The file's world frame in ours (from [`super::axes::ours_from_file`]).
    pub ours_from_file: Quat,
}

/// Turns `model` into a character; `source` names the file. Returns it with the notes of what
/// was changed or left out.
pub fn build(
    model: &Model,
    source: &str,
    options: &BuildOptions,
) -> Result<(Character, Vec<String>)> {
    let mut notes = Vec::new();
    if !model.root_free {
        return Err(err(
            source,
            &model.links[0],
            "the root body is fixed to the world; a character's root must move freely (give it a free joint)",
        ));
    }
    if let Some((a, b, line)) = model.excluded_pairs.first() {
        return Err(Error::Xml {
            source_name: source.to_owned(),
            line: *line,
            msg: format!(
                "<exclude body1=\"{a}\" body2=\"{b}\">: turning off contacts between two bodies is not supported yet (the character model has no collision filter beyond parent and child)"
            ),
        });
    }
    let base_dropped = placeholder_base(model);
    let first = usize::from(base_dropped);
    if base_dropped {
        notes.push(format!(
            "dropped the placeholder base link '{}' (no geometry, {} kg), fixed to '{}'",
            model.links[0].name,
            model.links[0].inertial.map_or(0.0, |i| i.mass_kg),
            model.links[1].name
        ));
    }
    let links = &model.links[first..];
    let world_from_link = rest_transforms(model, source, first, options.ours_from_file)?;
    let mut joints = Vec::with_capacity(links.len());
    let mut bodies = Vec::with_capacity(links.len());
    let mut efforts = Vec::with_capacity(links.len());
    let mut origins: Vec<Vec3> = Vec::with_capacity(links.len());
    let mut replaced_inertia = Vec::new();
    let mut damping = Vec::with_capacity(links.len());
    for (i, link) in links.iter().enumerate() {
        let world = world_from_link[i];
        let parts = joint_of(source, link, i == 0, world.rotation)?;
        damping.push(passive_damping(source, link)?);
        let origin = world.transform_point(parts.anchor_m);
        let parent = parent_of(link, first);
        let offset = parent.map_or(Vec3::ZERO, |p| origin - origins[p]);
        origins.push(origin);
        let (body, inertia_replaced) = body_of(source, link, world, origin, options.scale)?;
        if inertia_replaced {
            replaced_inertia.push(link.name.clone());
        }
        joints.push(Joint {
            name: link.name.clone(),
            kind: parts.kind,
            parent,
            offset_m: offset * options.scale,
            limits_rad: parts.limits_rad,
            torque_limit_nm: None,
            pose_weight: 1.0,
            end_effector: false,
            kp_nm_per_rad: 0.0,
            kd_nm_s_per_rad: 0.0,
        });
        bodies.push(body);
        efforts.push(parts.effort_nm);
    }
    if !replaced_inertia.is_empty() {
        notes.push(format!(
            "inertia from each body's shape, not the file's inertia tensors ({} bodies); masses as in the file",
            replaced_inertia.len()
        ));
    }
    let mut character = Character {
        name: model.name.clone(),
        joints,
        bodies,
        mirror_pairs: Vec::new(),
    };
    defaults::fill_control(&mut character, &efforts);
    let damped = damping.iter().filter(|d| **d > 0.0).count();
    for (joint, d) in character.joints.iter_mut().zip(&damping) {
        joint.kd_nm_s_per_rad += d;
    }
    if damped > 0 {
        notes.push(format!(
            "the file's passive damping is added to the PD damping ({damped} joints)"
        ));
    }
    defaults::fill_reward_roles(&mut character);
    character.validate(source)?;
    Ok((character, notes))
}

/// Each link's frame at rest in our world (the links after the first `first`).
fn rest_transforms(
    model: &Model,
    source: &str,
    first: usize,
    ours_from_file: Quat,
) -> Result<Vec<Transform>> {
    let links = &model.links[first..];
    let world = Transform::new(Vec3::ZERO, ours_from_file);
    let mut out: Vec<Transform> = Vec::with_capacity(links.len());
    for (i, link) in links.iter().enumerate() {
        let parent_world = match parent_of(link, first) {
            None if first > 0 => world.mul(&model.links[0].parent_from_link),
            None => world,
            Some(p) if p < i => out[p],
            Some(_) => {
                return Err(err(
                    source,
                    link,
                    "its parent comes after it (the model is not in tree order)",
                ));
            }
        };
        out.push(parent_world.mul(&link.parent_from_link));
    }
    Ok(out)
}

/// A link's body in its aligned frame (origin `origin`, our world axes), and whether the
/// file's inertial gave its mass (its inertia tensor is then replaced by the shape's).
fn body_of(
    source: &str,
    link: &Link,
    world: Transform,
    origin: Vec3,
    scale: f32,
) -> Result<(Body, bool)> {
    let geom = single_geom(source, link)?;
    let shape = shape_in_aligned_frame(source, link, geom, world.rotation, scale)?;
    let centre = world.transform_point(geom.link_from_geom.translation) - origin;
    let (mass_kg, from_inertial) = match (link.inertial, geom.mass_kg) {
        (Some(inertial), _) if inertial.mass_kg > 0.0 => {
            let com = world.transform_point(inertial.com_m) - origin;
            if (com - centre).length() > TOLERANCE {
                return Err(err(
                    source,
                    link,
                    &format!(
                        "its centre of mass ({}) is not its shape's centre ({}); the character model puts them together",
                        fmt_vec(com),
                        fmt_vec(centre)
                    ),
                ));
            }
            (inertial.mass_kg, true)
        }
        (_, Some(m)) if m > 0.0 => (m, false),
        _ => {
            return Err(err(
                source,
                link,
                "has no mass: give it an <inertial> or a geom with a mass or density",
            ));
        }
    };
    let body = Body {
        shape,
        offset_m: centre * scale,
        mass_kg,
        fall_contact: false,
        color_rgba: DEFAULT_COLOR_RGBA,
    };
    Ok((body, from_inertial))
}

/// A link's joint as the character model holds it.
struct JointParts {
    kind: JointKind,
    /// The point it turns about, in the link's frame.
    anchor_m: Vec3,
    limits_rad: Vec<[f32; 2]>,
    effort_nm: Option<f32>,
}

/// Whether `links[0]` is a placeholder: no geometry, next to no mass, one child welded to it.
fn placeholder_base(model: &Model) -> bool {
    let base = &model.links[0];
    let on_base = model.links.iter().filter(|l| l.parent == Some(0)).count();
    base.geoms.is_empty()
        && base.inertial.is_none_or(|i| i.mass_kg < BASE_MASS_KG)
        && on_base == 1
        && model.links[1].parent == Some(0)
        && model.links[1].joints.is_empty()
}

/// `link.parent` renumbered after the first `first` links are dropped.
fn parent_of(link: &Link, first: usize) -> Option<usize> {
    link.parent.and_then(|p| p.checked_sub(first))
}

/// The link's joint: its kind, anchor (link frame), limits and torque limit. `rotation` is the
/// link's rest rotation in our world, which the aligned frame takes out.
fn joint_of(source: &str, link: &Link, is_root: bool, rotation: Quat) -> Result<JointParts> {
    if is_root {
        return match link.joints.as_slice() {
            [] => Ok(JointParts {
                kind: JointKind::Free,
                anchor_m: Vec3::ZERO,
                limits_rad: Vec::new(),
                effort_nm: None,
            }),
            [j] if j.kind == LinkJointKind::Free => Ok(JointParts {
                kind: JointKind::Free,
                anchor_m: j.anchor_m,
                limits_rad: Vec::new(),
                effort_nm: None,
            }),
            _ => Err(err(
                source,
                link,
                "the root body has joints besides its free joint",
            )),
        };
    }
    let j = match link.joints.as_slice() {
        [] => {
            return Ok(JointParts {
                kind: JointKind::Fixed,
                anchor_m: Vec3::ZERO,
                limits_rad: Vec::new(),
                effort_nm: None,
            });
        }
        [j] => j,
        many => {
            return Err(err(
                source,
                link,
                &format!(
                    "has {} joints; the character model takes one joint per body",
                    many.len()
                ),
            ));
        }
    };
    match j.kind {
        LinkJointKind::Free => Err(err(
            source,
            link,
            &format!("joint '{}' is free; only the root may be", j.name),
        )),
        LinkJointKind::Ball => {
            let limits = j
                .range_rad
                .map_or_else(Vec::new, |[_, max]| vec![[-max, max]; 3]);
            Ok(JointParts {
                kind: JointKind::Spherical,
                anchor_m: j.anchor_m,
                limits_rad: limits,
                effort_nm: j.effort_nm,
            })
        }
        LinkJointKind::Hinge { axis } => {
            let world_axis = rotation * axis;
            let sign = if (world_axis - Vec3::Z).length() < TOLERANCE {
                1.0
            } else if (world_axis + Vec3::Z).length() < TOLERANCE {
                -1.0
            } else {
                return Err(err(
                    source,
                    link,
                    &format!(
                        "hinge '{}' turns about {} at rest; the character model's revolute joints turn about z",
                        j.name,
                        fmt_vec(world_axis)
                    ),
                ));
            };
            // About −z, the angle and its range change sign.
            let limits = j.range_rad.map_or_else(Vec::new, |[lo, hi]| {
                if sign > 0.0 {
                    vec![[lo, hi]]
                } else {
                    vec![[-hi, -lo]]
                }
            });
            Ok(JointParts {
                kind: JointKind::Revolute,
                anchor_m: j.anchor_m,
                limits_rad: limits,
                effort_nm: j.effort_nm,
            })
        }
    }
}

/// The passive damping of the link's joint (N·m·s/rad), which the PD damping takes up exactly;
/// passive stiffness, rotor inertia and dry friction are refused.
fn passive_damping(source: &str, link: &Link) -> Result<f32> {
    let mut total = 0.0;
    for j in &link.joints {
        if j.damping_nm_s_per_rad < 0.0 {
            return Err(Error::Xml {
                source_name: source.to_owned(),
                line: j.line,
                msg: format!(
                    "joint '{}': negative damping {}",
                    j.name, j.damping_nm_s_per_rad
                ),
            });
        }
        for (what, v) in [
            ("passive stiffness", j.stiffness_nm_per_rad),
            ("armature (rotor inertia)", j.armature_kg_m2),
            ("dry friction", j.friction_nm),
        ] {
            if v != 0.0 {
                return Err(Error::Xml {
                    source_name: source.to_owned(),
                    line: j.line,
                    msg: format!("joint '{}': {what} {v} is not supported yet", j.name),
                });
            }
        }
        total += j.damping_nm_s_per_rad;
    }
    Ok(total)
}

/// The link's one geom.
fn single_geom<'m>(source: &str, link: &'m Link) -> Result<&'m Geom> {
    match link.geoms.as_slice() {
        [g] => Ok(g),
        [] => Err(err(
            source,
            link,
            "has no collision shape; the character model gives every body one",
        )),
        many => Err(err(
            source,
            link,
            &format!(
                "has {} collision shapes; the character model gives every body one",
                many.len()
            ),
        )),
    }
}

/// The geom's shape in the link's aligned frame (scaled).
fn shape_in_aligned_frame(
    source: &str,
    link: &Link,
    geom: &Geom,
    link_rotation: Quat,
    scale: f32,
) -> Result<Shape> {
    let rotation = link_rotation * geom.link_from_geom.rotation;
    let along_y = || {
        let axis = rotation * Vec3::Z;
        if (axis.abs() - Vec3::Y).length() < TOLERANCE {
            Ok(())
        } else {
            Err(err(
                source,
                link,
                &format!(
                    "its {} '{}' (line {}) lies along {} at rest; the character model lays them along y",
                    geom.shape.as_str(),
                    geom.name,
                    geom.line,
                    fmt_vec(axis)
                ),
            ))
        }
    };
    Ok(match geom.shape {
        GeomShape::Sphere { radius_m } => Shape::Sphere {
            radius_m: radius_m * scale,
        },
        GeomShape::Capsule { radius_m, length_m } => {
            along_y()?;
            Shape::Capsule {
                radius_m: radius_m * scale,
                length_m: length_m * scale,
            }
        }
        GeomShape::Cylinder { radius_m, length_m } => {
            along_y()?;
            Shape::Cylinder {
                radius_m: radius_m * scale,
                length_m: length_m * scale,
            }
        }
        GeomShape::Box { size_m } => {
            let m = Mat3::from_quat(rotation);
            // A box turned by a multiple of 90° about the axes is still axis-aligned.
            let abs = Mat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
            let permutation = [abs.x_axis, abs.y_axis, abs.z_axis]
                .iter()
                .all(|c| (c.max_element() - 1.0).abs() < TOLERANCE);
            if !permutation {
                return Err(err(
                    source,
                    link,
                    &format!(
                        "its box '{}' (line {}) is turned off the body's axes; the character model keeps boxes along them",
                        geom.name, geom.line
                    ),
                ));
            }
            Shape::Box {
                size_m: abs * size_m * scale,
            }
        }
        GeomShape::Ellipsoid { radii_m } => {
            if (radii_m.max_element() - radii_m.min_element()).abs()
                > TOLERANCE * radii_m.max_element()
            {
                return Err(err(
                    source,
                    link,
                    &format!(
                        "its ellipsoid '{}' (line {}) is not a sphere; the character model has no ellipsoids",
                        geom.name, geom.line
                    ),
                ));
            }
            Shape::Sphere {
                radius_m: radii_m.x * scale,
            }
        }
    })
}

fn err(source: &str, link: &Link, msg: &str) -> Error {
    Error::Xml {
        source_name: source.to_owned(),
        line: link.line,
        msg: format!("body '{}': {msg}", link.name),
    }
}

fn fmt_vec(v: Vec3) -> String {
    format!("({:.4}, {:.4}, {:.4})", v.x, v.y, v.z)
}
