//! A [`Model`] read from MJCF or URDF becomes a [`Character`]: scaled, turned into the
//! project's axes, every frame aligned with the root's at rest (so that a joint's offset is a
//! plain vector in its parent's frame and a hinge's axis is the same in both frames), a
//! massless base dropped, and the control parameters the file does not give filled by
//! [`super::defaults`].
//!
//! A body of several hinges (MJCF) becomes a chain: one revolute joint per hinge, in the
//! file's order, each but the last carrying a massless link named after its hinge, the last
//! carrying the body under the body's name. A body's geoms become its shapes, each with its
//! own mass. What a file says beyond the character model is refused here, naming the body or
//! joint and its line.

use glam::{Mat3, Quat, Vec3};

use super::defaults;
use super::model::{Geom, GeomShape, Link, LinkJoint, LinkJointKind, Model};
use crate::character::{Body, BodyShape, Character, Joint, JointKind, Shape};
use crate::character_toml::DEFAULT_COLOR_RGBA;
use crate::error::{Error, Result};
use crate::math::{Transform, quat_try_normalize};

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
    let mut tree = Tree::default();
    for (i, link) in links.iter().enumerate() {
        let parent = parent_of(link, first);
        tree.add_link(
            source,
            link,
            i == 0,
            parent,
            world_from_link[i],
            options.scale,
        )?;
    }
    let Tree {
        joints,
        bodies,
        efforts,
        damping,
        joint_of_link,
        replaced_inertia,
        chains,
        ..
    } = tree;
    if !chains.is_empty() {
        notes.push(format!(
            "bodies of several hinges became chains of revolute joints with massless links between them: {}",
            chains.join(", ")
        ));
    }
    if !replaced_inertia.is_empty() {
        notes.push(format!(
            "inertia from each body's shapes, not the file's inertia tensors ({} bodies); masses as in the file",
            replaced_inertia.len()
        ));
    }
    let contact_exclusions = exclusions(model, source, first, &joint_of_link)?;
    let mut character = Character {
        name: model.name.clone(),
        joints,
        bodies,
        mirror_pairs: Vec::new(),
        contact_exclusions,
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
    let count = |f: fn(&Joint) -> f32| character.joints.iter().filter(|j| f(j) != 0.0).count();
    let (stiff, armature) = (
        count(|j| j.passive_stiffness_nm_per_rad),
        count(|j| j.armature_kg_m2),
    );
    if stiff + armature > 0 {
        notes.push(format!(
            "kept the file's passive stiffness ({stiff} joints) and armature ({armature} joints)"
        ));
    }
    defaults::fill_reward_roles(&mut character);
    character.validate(source)?;
    Ok((character, notes))
}

/// The character's joints and bodies as the links are added, with what the defaults need.
#[derive(Default)]
struct Tree {
    joints: Vec<Joint>,
    bodies: Vec<Body>,
    /// Per joint: the file's torque limit.
    efforts: Vec<Option<f32>>,
    /// Per joint: the file's passive damping.
    damping: Vec<f32>,
    /// Per joint: its origin at rest in our world, unscaled.
    origins: Vec<Vec3>,
    /// Per link: the joint that carries its body (the last of its chain).
    joint_of_link: Vec<usize>,
    /// Links whose inertial gave the mass (their inertia tensors are replaced).
    replaced_inertia: Vec<String>,
    /// Links of several hinges, for the note.
    chains: Vec<String>,
}

impl Tree {
    /// Adds `link` (its parent link `parent_link`, its rest frame `world` in our axes): one
    /// joint, or a chain of one per hinge with the body on the last.
    fn add_link(
        &mut self,
        source: &str,
        link: &Link,
        is_root: bool,
        parent_link: Option<usize>,
        world: Transform,
        scale: f32,
    ) -> Result<()> {
        let parts = joints_of(source, link, is_root, world.rotation)?;
        if parts.len() > 1 {
            self.chains
                .push(format!("{} ({} hinges)", link.name, parts.len()));
        }
        let mut parent = parent_link.map(|p| self.joint_of_link[p]);
        let count = parts.len();
        for (k, part) in parts.into_iter().enumerate() {
            let carries_body = k + 1 == count;
            let origin = world.transform_point(part.anchor_m);
            let offset = parent.map_or(Vec3::ZERO, |p| origin - self.origins[p]);
            let body = if carries_body {
                let (body, inertia_replaced) = body_of(source, link, world, origin, scale)?;
                if inertia_replaced {
                    self.replaced_inertia.push(link.name.clone());
                }
                body
            } else {
                massless_link()
            };
            let passive = match part.source {
                Some(j) => passive_of(source, j, part.kind)?,
                None => Passive::default(),
            };
            self.joints.push(Joint {
                name: if carries_body {
                    link.name.clone()
                } else {
                    part.name
                },
                kind: part.kind,
                parent,
                offset_m: offset * scale,
                axis: part.axis,
                limits_rad: part.limits_rad,
                torque_limit_nm: None,
                pose_weight: 1.0,
                end_effector: false,
                kp_nm_per_rad: 0.0,
                kd_nm_s_per_rad: 0.0,
                passive_stiffness_nm_per_rad: passive.stiffness_nm_per_rad,
                armature_kg_m2: passive.armature_kg_m2,
            });
            self.origins.push(origin);
            self.bodies.push(body);
            self.efforts.push(part.effort_nm);
            self.damping.push(passive.damping_nm_s_per_rad);
            parent = Some(self.joints.len() - 1);
        }
        self.joint_of_link.push(self.joints.len() - 1);
        Ok(())
    }
}

/// A link between two hinges of one body: no shapes, no mass.
fn massless_link() -> Body {
    Body {
        shapes: Vec::new(),
        offset_m: Vec3::ZERO,
        mass_kg: 0.0,
        fall_contact: false,
        color_rgba: DEFAULT_COLOR_RGBA,
    }
}

/// The file's contact exclusions as pairs of the joints that carry the two bodies.
fn exclusions(
    model: &Model,
    source: &str,
    first: usize,
    joint_of_link: &[usize],
) -> Result<Vec<(usize, usize)>> {
    let find = |name: &str, line: usize| {
        model.links[first..]
            .iter()
            .position(|l| l.name == name)
            .map(|i| joint_of_link[i])
            .ok_or_else(|| Error::Xml {
                source_name: source.to_owned(),
                line,
                msg: format!("<exclude>: no body named '{name}'"),
            })
    };
    model
        .excluded_pairs
        .iter()
        .map(|(a, b, line)| Ok((find(a, *line)?, find(b, *line)?)))
        .collect()
}

/// A joint's passive properties as the character model holds them.
#[derive(Clone, Copy, Default)]
struct Passive {
    /// Taken into the PD damping.
    damping_nm_s_per_rad: f32,
    stiffness_nm_per_rad: f32,
    armature_kg_m2: f32,
}

/// The file joint's passive damping, stiffness and armature; negative values, stiffness on
/// a ball joint and dry friction are refused.
fn passive_of(source: &str, j: &LinkJoint, kind: JointKind) -> Result<Passive> {
    let refuse = |msg: String| Error::Xml {
        source_name: source.to_owned(),
        line: j.line,
        msg: format!("joint '{}': {msg}", j.name),
    };
    for (what, v) in [
        ("damping", j.damping_nm_s_per_rad),
        ("stiffness", j.stiffness_nm_per_rad),
        ("armature", j.armature_kg_m2),
    ] {
        if v < 0.0 || !v.is_finite() {
            return Err(refuse(format!("{what} {v} must be a finite value >= 0")));
        }
    }
    if j.friction_nm != 0.0 {
        return Err(refuse(format!(
            "dry friction (frictionloss) {} N·m is not supported (the simulator has none)",
            j.friction_nm
        )));
    }
    if j.stiffness_nm_per_rad != 0.0 && kind != JointKind::Revolute {
        return Err(refuse(format!(
            "passive stiffness {} on a {} joint is not supported (hinges only)",
            j.stiffness_nm_per_rad,
            kind.as_str()
        )));
    }
    if kind == JointKind::Free && j.armature_kg_m2 != 0.0 {
        return Err(refuse("a free joint takes no armature".into()));
    }
    Ok(Passive {
        damping_nm_s_per_rad: j.damping_nm_s_per_rad,
        stiffness_nm_per_rad: j.stiffness_nm_per_rad,
        armature_kg_m2: j.armature_kg_m2,
    })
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
/// file's inertial gave its mass (its inertia tensor is then replaced by the shapes').
fn body_of(
    source: &str,
    link: &Link,
    world: Transform,
    origin: Vec3,
    scale: f32,
) -> Result<(Body, bool)> {
    if link.geoms.is_empty() {
        return Err(err(
            source,
            link,
            "has no collision shape; the character model gives every body with a joint at least one",
        ));
    }
    // Each geom's shape, its centre relative to the joint (unscaled) and rotation, in our
    // axes.
    let mut placed = Vec::with_capacity(link.geoms.len());
    for geom in &link.geoms {
        let (shape, rotation) = shape_placed(geom, world.rotation, scale);
        let centre = world.transform_point(geom.link_from_geom.translation) - origin;
        placed.push((shape, centre, rotation));
    }
    let (masses, from_inertial) = match link.inertial {
        Some(inertial) if inertial.mass_kg > 0.0 => {
            // The file's mass, spread over the geoms by volume; its centre must be theirs.
            let volumes: Vec<f32> = link.geoms.iter().map(|g| g.shape.volume_m3()).collect();
            let total: f32 = volumes.iter().sum();
            let masses: Vec<f32> = volumes
                .iter()
                .map(|v| inertial.mass_kg * v / total)
                .collect();
            let com = world.transform_point(inertial.com_m) - origin;
            let centre = centre_of(&placed, &masses);
            if (com - centre).length() > TOLERANCE {
                return Err(err(
                    source,
                    link,
                    &format!(
                        "its centre of mass ({}) is not its shapes' centre ({}); the character model takes the centre of mass from the shapes",
                        fmt_vec(com),
                        fmt_vec(centre)
                    ),
                ));
            }
            (masses, true)
        }
        _ => {
            let mut masses = Vec::with_capacity(link.geoms.len());
            for geom in &link.geoms {
                match geom.mass_kg {
                    Some(m) if m > 0.0 => masses.push(m),
                    _ => {
                        return Err(err(
                            source,
                            link,
                            &format!(
                                "its {} '{}' (line {}) has no mass: give the body an <inertial> or the geom a mass or density",
                                geom.shape.as_str(),
                                geom.name,
                                geom.line
                            ),
                        ));
                    }
                }
            }
            (masses, false)
        }
    };
    let centre = centre_of(&placed, &masses);
    let mass_kg: f32 = masses.iter().sum();
    let shapes = placed
        .iter()
        .zip(&masses)
        .map(|(&(shape, c, rotation), &m)| BodyShape {
            shape,
            body_from_shape: Transform::new(snap((c - centre) * scale), rotation),
            mass_kg: m,
        })
        .collect();
    let body = Body {
        shapes,
        offset_m: centre * scale,
        mass_kg,
        fall_contact: false,
        color_rgba: DEFAULT_COLOR_RGBA,
    };
    Ok((body, from_inertial))
}

/// The mass-weighted centre of placed shapes.
fn centre_of(placed: &[(Shape, Vec3, Quat)], masses: &[f32]) -> Vec3 {
    if let [(_, c, _)] = placed {
        return *c;
    }
    let total: f32 = masses.iter().sum();
    placed
        .iter()
        .zip(masses)
        .map(|(p, m)| p.1 * *m)
        .sum::<Vec3>()
        / total
}

/// Components below the tolerance set to exactly 0 (a shape centred on its body stays exactly
/// centred).
fn snap(v: Vec3) -> Vec3 {
    Vec3::select(v.abs().cmplt(Vec3::splat(TOLERANCE)), Vec3::ZERO, v)
}

/// One joint of the character made from a link's joint.
struct JointParts<'m> {
    /// The hinge's own name (a chain's massless links take it).
    name: String,
    kind: JointKind,
    /// Unit hinge axis in the aligned frame (z where not revolute).
    axis: Vec3,
    /// The point it turns about, in the link's frame.
    anchor_m: Vec3,
    limits_rad: Vec<[f32; 2]>,
    effort_nm: Option<f32>,
    /// The file's joint (none for a root without one or a welded link).
    source: Option<&'m LinkJoint>,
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

/// The link's joints as the character model holds them: one for a root, a ball or a welded
/// link, one per hinge for hinges. `rotation` is the link's rest rotation in our world, which
/// the aligned frame takes out.
fn joints_of<'m>(
    source: &str,
    link: &'m Link,
    is_root: bool,
    rotation: Quat,
) -> Result<Vec<JointParts<'m>>> {
    let plain = |kind, j: Option<&'m LinkJoint>| JointParts {
        name: j.map_or_else(|| link.name.clone(), |j| j.name.clone()),
        kind,
        axis: Vec3::Z,
        anchor_m: j.map_or(Vec3::ZERO, |j| j.anchor_m),
        limits_rad: Vec::new(),
        effort_nm: None,
        source: j,
    };
    if is_root {
        return match link.joints.as_slice() {
            [] => Ok(vec![plain(JointKind::Free, None)]),
            [j] if j.kind == LinkJointKind::Free => Ok(vec![plain(JointKind::Free, Some(j))]),
            _ => Err(err(
                source,
                link,
                "the root body has joints besides its free joint",
            )),
        };
    }
    let hinges = link
        .joints
        .iter()
        .filter(|j| matches!(j.kind, LinkJointKind::Hinge { .. }))
        .count();
    match link.joints.as_slice() {
        [] => return Ok(vec![plain(JointKind::Fixed, None)]),
        [j] if j.kind == LinkJointKind::Ball => {
            let limits = j
                .range_rad
                .map_or_else(Vec::new, |[_, max]| vec![[-max, max]; 3]);
            return Ok(vec![JointParts {
                limits_rad: limits,
                effort_nm: j.effort_nm,
                ..plain(JointKind::Spherical, Some(j))
            }]);
        }
        many if hinges < many.len() => {
            let other = many
                .iter()
                .find(|j| !matches!(j.kind, LinkJointKind::Hinge { .. }))
                .map_or("", |j| match j.kind {
                    LinkJointKind::Free => "a free joint",
                    _ => "a ball joint",
                });
            return Err(err(
                source,
                link,
                &format!(
                    "has {other} beside other joints; the character model takes a free or ball joint alone, or hinges"
                ),
            ));
        }
        _ => {}
    }
    let mut out = Vec::with_capacity(link.joints.len());
    for j in &link.joints {
        let LinkJointKind::Hinge { axis } = j.kind else {
            continue;
        };
        let (axis, sign) = hinge_axis(rotation * axis);
        // About a flipped axis, the angle and its range change sign.
        let limits = j.range_rad.map_or_else(Vec::new, |[lo, hi]| {
            if sign > 0.0 {
                vec![[lo, hi]]
            } else {
                vec![[-hi, -lo]]
            }
        });
        out.push(JointParts {
            axis,
            limits_rad: limits,
            effort_nm: j.effort_nm,
            ..plain(JointKind::Revolute, Some(j))
        });
    }
    Ok(out)
}

/// A hinge axis in our world, normalised, snapped to a coordinate axis within the tolerance,
/// and turned to point along +x, +y or +z where it lies along the negative one (then `-1`:
/// its angles change sign).
fn hinge_axis(world_axis: Vec3) -> (Vec3, f32) {
    // The readers refuse a zero axis, and rotations keep lengths.
    let a = world_axis.normalize_or(Vec3::Z);
    for e in [Vec3::X, Vec3::Y, Vec3::Z] {
        if (a - e).length() < TOLERANCE {
            return (e, 1.0);
        }
        if (a + e).length() < TOLERANCE {
            return (e, -1.0);
        }
    }
    (a, 1.0)
}

/// A product of unit quaternions renormalised against rounding (left as it is where that
/// fails, for the character's validation to refuse).
fn unit(q: Quat) -> Quat {
    quat_try_normalize(q).unwrap_or(q)
}

/// The geom's shape (scaled) and its rotation in the link's aligned frame, in the character
/// model's convention: capsules and cylinders along the shape's y (the file's lie along z), a
/// box turned by quarter turns taken as an axis-aligned box with its sizes swapped, and the
/// rotation dropped where the shape does not show it (a sphere; a capsule or cylinder along
/// y).
fn shape_placed(geom: &Geom, link_rotation: Quat, scale: f32) -> (Shape, Quat) {
    let rotation = link_rotation * geom.link_from_geom.rotation;
    // The file's z axis (a capsule's) onto our y.
    let along_y = || {
        let axis = rotation * Vec3::Z;
        if (axis.abs() - Vec3::Y).length() < TOLERANCE {
            Quat::IDENTITY
        } else {
            unit(rotation * Quat::from_rotation_x(std::f32::consts::FRAC_PI_2))
        }
    };
    match geom.shape {
        GeomShape::Sphere { radius_m } => (
            Shape::Sphere {
                radius_m: radius_m * scale,
            },
            Quat::IDENTITY,
        ),
        GeomShape::Capsule { radius_m, length_m } => (
            Shape::Capsule {
                radius_m: radius_m * scale,
                length_m: length_m * scale,
            },
            along_y(),
        ),
        GeomShape::Cylinder { radius_m, length_m } => (
            Shape::Cylinder {
                radius_m: radius_m * scale,
                length_m: length_m * scale,
            },
            along_y(),
        ),
        GeomShape::Box { size_m } => {
            let m = Mat3::from_quat(rotation);
            // A box turned by a multiple of 90° about the axes is still axis-aligned.
            let abs = Mat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
            let permutation = [abs.x_axis, abs.y_axis, abs.z_axis]
                .iter()
                .all(|c| (c.max_element() - 1.0).abs() < TOLERANCE);
            if permutation {
                (
                    Shape::Box {
                        size_m: abs * size_m * scale,
                    },
                    Quat::IDENTITY,
                )
            } else {
                (
                    Shape::Box {
                        size_m: size_m * scale,
                    },
                    unit(rotation),
                )
            }
        }
        GeomShape::Ellipsoid { radii_m } => {
            if (radii_m.max_element() - radii_m.min_element()).abs()
                <= TOLERANCE * radii_m.max_element()
            {
                (
                    Shape::Sphere {
                        radius_m: radii_m.x * scale,
                    },
                    Quat::IDENTITY,
                )
            } else {
                (
                    Shape::Ellipsoid {
                        radii_m: radii_m * scale,
                    },
                    unit(rotation),
                )
            }
        }
    }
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
