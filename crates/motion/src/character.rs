//! The in-memory character: a tree of joints, one rigid body per joint, PD gains, and the
//! left/right joint pairs. Pure data with validation; it is read from our own TOML format
//! ([`crate::character_toml`]) or from DeepMimic's JSON ([`crate::deepmimic`]).
//!
//! Frames: every joint's offset is expressed in its parent joint's frame (x forward, y up,
//! z right for the humanoid), and each body's offset in its own joint's frame.

use glam::Vec3;

use crate::error::{Error, Result};

/// How far (in length) a joint axis may be from a unit vector.
pub const AXIS_TOLERANCE: f32 = 1e-5;

/// How a joint moves relative to its parent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// The floating root: 3 translations + 3 rotations (7 pose numbers, 6 DoF).
    Free,
    /// A ball joint: a local quaternion (4 pose numbers, 3 DoF).
    Spherical,
    /// A hinge about the joint's axis ([`Joint::axis`], z for DeepMimic's characters; 1 pose
    /// number, 1 DoF).
    Revolute,
    /// Welded to the parent (no pose numbers, no DoF).
    Fixed,
}

impl JointKind {
    /// Numbers this joint contributes to a pose vector (DeepMimic layout).
    pub fn pose_len(self) -> usize {
        match self {
            Self::Free => 7,
            Self::Spherical => 4,
            Self::Revolute => 1,
            Self::Fixed => 0,
        }
    }

    /// Degrees of freedom.
    pub fn dof(self) -> usize {
        match self {
            Self::Free => 6,
            Self::Spherical => 3,
            Self::Revolute => 1,
            Self::Fixed => 0,
        }
    }

    /// How many `[low, high]` limit pairs a joint of this kind may carry.
    pub fn limit_count(self) -> usize {
        match self {
            Self::Spherical => 3,
            Self::Revolute => 1,
            Self::Free | Self::Fixed => 0,
        }
    }

    /// The name used in our TOML files.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Free => "free",
            Self::Spherical => "spherical",
            Self::Revolute => "revolute",
            Self::Fixed => "fixed",
        }
    }
}

/// A collision and inertia shape, centred on its own frame (see [`BodyShape`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A ball.
    Sphere {
        /// Radius (m).
        radius_m: f32,
    },
    /// A capsule along the body's local y axis.
    Capsule {
        /// Radius (m).
        radius_m: f32,
        /// Length of the cylindrical part, between the hemisphere centres (m).
        length_m: f32,
    },
    /// A box.
    Box {
        /// Full extents along x, y, z (m).
        size_m: Vec3,
    },
    /// A cylinder along the body's local y axis.
    Cylinder {
        /// Radius (m).
        radius_m: f32,
        /// Full length (m).
        length_m: f32,
    },
    /// An ellipsoid (MJCF's `ellipsoid`; simulated as a convex hull of points on it).
    Ellipsoid {
        /// Radii along x, y, z (m).
        radii_m: Vec3,
    },
}

impl Shape {
    /// The shape's name in character files and messages.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Sphere { .. } => "sphere",
            Self::Capsule { .. } => "capsule",
            Self::Box { .. } => "box",
            Self::Cylinder { .. } => "cylinder",
            Self::Ellipsoid { .. } => "ellipsoid",
        }
    }

    /// Whether every size is positive and finite (a capsule's length may be 0).
    pub fn sizes_ok(&self) -> bool {
        match *self {
            Self::Sphere { radius_m } => radius_m > 0.0 && radius_m.is_finite(),
            Self::Capsule { radius_m, length_m } | Self::Cylinder { radius_m, length_m } => {
                radius_m > 0.0 && length_m >= 0.0 && radius_m.is_finite() && length_m.is_finite()
            }
            Self::Box { size_m } => size_m.min_element() > 0.0 && size_m.is_finite(),
            Self::Ellipsoid { radii_m } => radii_m.min_element() > 0.0 && radii_m.is_finite(),
        }
    }

    /// The lowest world-space y of the shape placed at `world_from_shape`.
    pub fn lowest_y(&self, world_from_body: &crate::math::Transform) -> f32 {
        let c = world_from_body.translation;
        let r = world_from_body.rotation;
        match *self {
            Self::Sphere { radius_m } => c.y - radius_m,
            Self::Capsule { radius_m, length_m } => {
                let axis = r * Vec3::Y * (0.5 * length_m);
                c.y - axis.y.abs() - radius_m
            }
            Self::Cylinder { radius_m, length_m } => {
                let axis = r * Vec3::Y;
                // Lowest point of the rim: centre − |axis.y|·L/2 − r·sqrt(1 − axis.y²).
                let cap = 0.5 * length_m * axis.y.abs();
                let rim = radius_m * (1.0 - axis.y * axis.y).max(0.0).sqrt();
                c.y - cap - rim
            }
            Self::Box { size_m } => {
                let h = 0.5 * size_m;
                let ex = (r * Vec3::X).y.abs() * h.x;
                let ey = (r * Vec3::Y).y.abs() * h.y;
                let ez = (r * Vec3::Z).y.abs() * h.z;
                c.y - ex - ey - ez
            }
            Self::Ellipsoid { radii_m } => {
                // The support of x²/a² + y²/b² + z²/c² = 1 along −y: the length of the
                // radii-scaled world y axis in the ellipsoid's frame.
                let down = r.conjugate() * Vec3::Y;
                c.y - (down * radii_m).length()
            }
        }
    }
}

/// One of a body's shapes: where it sits in the body and its share of the body's mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyShape {
    /// The shape.
    pub shape: Shape,
    /// The shape's frame in its body's frame (capsules and cylinders lie along its y axis).
    pub body_from_shape: crate::math::Transform,
    /// Its mass (kg), spread evenly over its volume.
    pub mass_kg: f32,
}

/// The rigid body attached to a joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Collision and inertia shapes: one for DeepMimic's characters (centred on the body
    /// frame), several for imported ones, none for a massless link between two hinges of one
    /// imported body. Their masses sum to `mass_kg` and their centres of mass average to the
    /// body frame's origin.
    pub shapes: Vec<BodyShape>,
    /// Body frame origin (= centre of mass) in the joint's frame (m); its axes are the
    /// joint's.
    pub offset_m: Vec3,
    /// Mass (kg); 0 only for a body without shapes.
    pub mass_kg: f32,
    /// Whether this body touching the ground ends an episode as a fall (the character's
    /// default; run configurations may override the list).
    pub fall_contact: bool,
    /// Display colour, linear RGBA in [0, 1].
    pub color_rgba: [f32; 4],
}

impl Body {
    /// A body of one shape centred on its frame, carrying all of its mass.
    pub fn single(shape: Shape, offset_m: Vec3, mass_kg: f32) -> Self {
        Self {
            shapes: vec![BodyShape {
                shape,
                body_from_shape: crate::math::Transform::IDENTITY,
                mass_kg,
            }],
            offset_m,
            mass_kg,
            fall_contact: false,
            color_rgba: crate::character_toml::DEFAULT_COLOR_RGBA,
        }
    }

    /// The lowest world-space y of the body's shapes with the body at `world_from_body`
    /// (infinity for a body without shapes).
    pub fn lowest_y(&self, world_from_body: &crate::math::Transform) -> f32 {
        match self.shapes.as_slice() {
            [s] if s.body_from_shape == crate::math::Transform::IDENTITY => {
                s.shape.lowest_y(world_from_body)
            }
            shapes => shapes
                .iter()
                .map(|s| s.shape.lowest_y(&world_from_body.mul(&s.body_from_shape)))
                .fold(f32::INFINITY, f32::min),
        }
    }
}

/// One joint of the kinematic tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Unique name.
    pub name: String,
    /// How the joint moves.
    pub kind: JointKind,
    /// Parent joint index (always smaller than this joint's index); `None` for the root.
    pub parent: Option<usize>,
    /// Joint origin in the parent joint's frame (m); zero for the root.
    pub offset_m: Vec3,
    /// A revolute joint's hinge axis: a unit vector in its frame, the same in its parent's
    /// frame at rest ([`Vec3::Z`] for DeepMimic's characters). Other kinds keep `Vec3::Z`.
    pub axis: Vec3,
    /// `[low, high]` limits (rad): 3 pairs (about x, y, z) for spherical joints, 1 for revolute
    /// joints, or empty for none. Revolute limits are hard limits in simulation; spherical
    /// limits only shape the action normalisation (as in DeepMimic).
    pub limits_rad: Vec<[f32; 2]>,
    /// Torque limit (N·m); for spherical joints it bounds the norm of the torque. `None` means
    /// unlimited (and is the only value for free and fixed joints).
    pub torque_limit_nm: Option<f32>,
    /// Weight of this joint in the pose and velocity reward terms (before normalisation).
    pub pose_weight: f32,
    /// Whether the joint is an end effector for the reward.
    pub end_effector: bool,
    /// PD stiffness (N·m/rad).
    pub kp_nm_per_rad: f32,
    /// PD damping (N·m·s/rad).
    pub kd_nm_s_per_rad: f32,
    /// A revolute joint's passive spring toward its rest angle 0 (N·m/rad; MJCF's joint
    /// `stiffness`); 0 for every other kind.
    pub passive_stiffness_nm_per_rad: f32,
    /// Rotor inertia added to each of the joint's DoFs (kg·m²; MJCF's `armature`), for
    /// revolute and spherical joints.
    pub armature_kg_m2: f32,
}

/// A complete character definition.
#[derive(Clone, Debug, PartialEq)]
pub struct Character {
    /// Name (informational).
    pub name: String,
    /// Joints in tree order (parents before children); joint 0 is the free root.
    pub joints: Vec<Joint>,
    /// One body per joint, same index.
    pub bodies: Vec<Body>,
    /// (right, left) joint index pairs swapped by mirroring.
    pub mirror_pairs: Vec<(usize, usize)>,
    /// Pairs of bodies (joint indices) that never touch each other, besides a parent and its
    /// child, which never do (MJCF's `<contact><exclude>`).
    pub contact_exclusions: Vec<(usize, usize)>,
}

impl Character {
    /// Number of joints.
    pub fn num_joints(&self) -> usize {
        self.joints.len()
    }

    /// Length of a pose vector in DeepMimic's layout (43 for humanoid3d).
    pub fn pose_dim(&self) -> usize {
        self.joints.iter().map(|j| j.kind.pose_len()).sum()
    }

    /// Numbers per motion-file frame: 1 (dt) + pose dimension (44 for humanoid3d).
    pub fn frame_len(&self) -> usize {
        1 + self.pose_dim()
    }

    /// Degrees of freedom (34 for humanoid3d).
    pub fn dof(&self) -> usize {
        self.joints.iter().map(|j| j.kind.dof()).sum()
    }

    /// Total mass (kg).
    pub fn total_mass_kg(&self) -> f32 {
        self.bodies.iter().map(|b| b.mass_kg).sum()
    }

    /// Index of the joint with this name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Pose-reward weights normalised to sum to 1 (DeepMimic's `CalcJointWeights`).
    pub fn pose_weights_normalized(&self) -> Vec<f32> {
        let sum: f32 = self.joints.iter().map(|j| j.pose_weight).sum();
        self.joints
            .iter()
            .map(|j| if sum > 0.0 { j.pose_weight / sum } else { 0.0 })
            .collect()
    }

    /// Children of each joint, in index order.
    pub fn children(&self) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new(); self.joints.len()];
        for (i, j) in self.joints.iter().enumerate() {
            if let Some(p) = j.parent {
                out[p].push(i);
            }
        }
        out
    }

    /// Left/right pairs guessed from names: `right_X` ↔ `left_X` (also `r_`/`l_`).
    pub fn mirror_pairs_from_names(joints: &[Joint]) -> Vec<(usize, usize)> {
        let mut pairs = Vec::new();
        for (i, j) in joints.iter().enumerate() {
            let partner = if let Some(rest) = j.name.strip_prefix("right_") {
                format!("left_{rest}")
            } else if let Some(rest) = j.name.strip_prefix("r_") {
                format!("l_{rest}")
            } else {
                continue;
            };
            if let Some(k) = joints.iter().position(|o| o.name == partner) {
                pairs.push((i, k));
            }
        }
        pairs
    }

    /// Checks every invariant the rest of the code relies on. `source` names the input.
    pub fn validate(&self, source: &str) -> Result<()> {
        let bad = |field: String, msg: String| Err(Error::invalid(source, field, msg));
        if self.joints.is_empty() {
            return bad(
                "joints".into(),
                "a character needs at least one joint".into(),
            );
        }
        if self.bodies.len() != self.joints.len() {
            return bad(
                "bodies".into(),
                format!(
                    "expected one body per joint ({} joints) but found {} bodies",
                    self.joints.len(),
                    self.bodies.len()
                ),
            );
        }
        let mut seen = std::collections::HashSet::with_capacity(self.joints.len());
        for (i, j) in self.joints.iter().enumerate() {
            let at = format!("joints[{i}] ({})", j.name);
            if !j.name.is_empty() && !seen.insert(j.name.as_str()) {
                return bad(at, format!("duplicate joint name '{}'", j.name));
            }
            self.validate_joint(source, i, &at)?;
            validate_body(source, &self.bodies[i], &format!("{at}.body"))?;
        }
        self.validate_massless(source)?;
        self.validate_mirror_pairs(source)?;
        for (k, &(a, b)) in self.contact_exclusions.iter().enumerate() {
            if a == b || a >= self.joints.len() || b >= self.joints.len() {
                return bad(
                    format!("contact_exclusions[{k}]"),
                    format!("expected two different joints, found indices ({a}, {b})"),
                );
            }
        }
        Ok(())
    }

    /// Joint `i`'s own invariants: its name, its place in the tree, offset, limits, torque
    /// limit and gains (`at` names it in errors).
    fn validate_joint(&self, source: &str, i: usize, at: &str) -> Result<()> {
        let bad = |field: String, msg: String| Err(Error::invalid(source, field, msg));
        let at = at.to_owned();
        let j = &self.joints[i];
        if j.name.is_empty() {
            return bad(at, "empty joint name".into());
        }
        match (i, j.kind, j.parent) {
            (0, JointKind::Free, None) => {}
            (0, _, _) => {
                return bad(at, "joint 0 must be the free root with no parent".into());
            }
            (_, JointKind::Free, _) => {
                return bad(at, "only joint 0 may be a free joint".into());
            }
            (_, _, None) => return bad(at, "every joint but the root needs a parent".into()),
            (_, _, Some(p)) if p >= i => {
                return bad(
                    at,
                    format!(
                        "parent index {p} must be smaller than the joint's index {i} (list parents first)"
                    ),
                );
            }
            _ => {}
        }
        if !j.offset_m.is_finite() {
            return bad(format!("{at}.offset_m"), "not finite".into());
        }
        if !j.axis.is_finite() || (j.axis.length() - 1.0).abs() > AXIS_TOLERANCE {
            return bad(
                format!("{at}.axis"),
                format!("expected a unit vector, found {:?}", j.axis.to_array()),
            );
        }
        if j.kind != JointKind::Revolute && j.axis != Vec3::Z {
            return bad(
                format!("{at}.axis"),
                format!(
                    "only revolute joints take an axis (this one is {})",
                    j.kind.as_str()
                ),
            );
        }
        if !j.limits_rad.is_empty() && j.limits_rad.len() != j.kind.limit_count() {
            return bad(
                format!("{at}.limits_rad"),
                format!(
                    "a {} joint takes {} [low, high] pairs, found {}",
                    j.kind.as_str(),
                    j.kind.limit_count(),
                    j.limits_rad.len()
                ),
            );
        }
        for (k, [lo, hi]) in j.limits_rad.iter().enumerate() {
            if !lo.is_finite() || !hi.is_finite() || lo > hi {
                return bad(
                    format!("{at}.limits_rad[{k}]"),
                    format!("expected finite low <= high, found [{lo}, {hi}]"),
                );
            }
        }
        if let Some(t) = j.torque_limit_nm {
            if t.is_nan() || t <= 0.0 {
                return bad(
                    format!("{at}.torque_limit_nm"),
                    format!("expected a positive torque limit, found {t}"),
                );
            }
            if matches!(j.kind, JointKind::Free | JointKind::Fixed) {
                return bad(
                    format!("{at}.torque_limit_nm"),
                    "free and fixed joints are not actuated and take no torque limit".into(),
                );
            }
        }
        for (name, v) in [
            ("pose_weight", j.pose_weight),
            ("kp_nm_per_rad", j.kp_nm_per_rad),
            ("kd_nm_s_per_rad", j.kd_nm_s_per_rad),
            (
                "passive_stiffness_nm_per_rad",
                j.passive_stiffness_nm_per_rad,
            ),
            ("armature_kg_m2", j.armature_kg_m2),
        ] {
            if !v.is_finite() || v < 0.0 {
                return bad(
                    format!("{at}.{name}"),
                    format!("expected a finite value >= 0, found {v}"),
                );
            }
        }
        if j.passive_stiffness_nm_per_rad != 0.0 && j.kind != JointKind::Revolute {
            return bad(
                format!("{at}.passive_stiffness_nm_per_rad"),
                format!(
                    "only revolute joints take a passive stiffness (this one is {})",
                    j.kind.as_str()
                ),
            );
        }
        if j.armature_kg_m2 != 0.0 && matches!(j.kind, JointKind::Free | JointKind::Fixed) {
            return bad(
                format!("{at}.armature_kg_m2"),
                format!(
                    "free and fixed joints take no armature (this one is {})",
                    j.kind.as_str()
                ),
            );
        }
        Ok(())
    }

    /// A massless body (one without shapes) is a link inside a chain of hinges: not the
    /// root, not a fall body, and followed by a body with mass (else its joint would move
    /// nothing and the dynamics would be singular).
    fn validate_massless(&self, source: &str) -> Result<()> {
        let n = self.joints.len();
        let mut subtree_has_mass = vec![false; n];
        for i in (0..n).rev() {
            subtree_has_mass[i] |= self.bodies[i].mass_kg > 0.0;
            if let Some(p) = self.joints[i].parent {
                let below = subtree_has_mass[i];
                subtree_has_mass[p] |= below;
            }
        }
        for (i, (j, b)) in self.joints.iter().zip(&self.bodies).enumerate() {
            if !b.shapes.is_empty() {
                continue;
            }
            let at = format!("joints[{i}] ({}).body", j.name);
            let why = if i == 0 {
                "the root's body needs a shape and a mass"
            } else if b.fall_contact {
                "a body without shapes cannot touch the ground: fall_contact must be false"
            } else if !subtree_has_mass[i] {
                "a body without shapes needs a body with mass after it in the tree"
            } else {
                continue;
            };
            return Err(Error::invalid(source, at, why));
        }
        Ok(())
    }

    /// Each mirror pair names two different joints of the same kind.
    fn validate_mirror_pairs(&self, source: &str) -> Result<()> {
        let bad = |field: String, msg: String| Err(Error::invalid(source, field, msg));
        for (k, &(r, l)) in self.mirror_pairs.iter().enumerate() {
            let (Some(jr), Some(jl)) = (self.joints.get(r), self.joints.get(l)) else {
                return bad(
                    format!("mirror_pairs[{k}]"),
                    format!("joint index out of range ({r}, {l})"),
                );
            };
            if r == l || jr.kind != jl.kind {
                return bad(
                    format!("mirror_pairs[{k}]"),
                    format!(
                        "a pair needs two different joints of the same kind, found '{}' and '{}'",
                        jr.name, jl.name
                    ),
                );
            }
        }
        Ok(())
    }
}

/// A body's mass, offset and shapes (`at` names it in errors): positive sizes and masses that
/// sum to the body's, centred on its frame; no mass only without shapes.
fn validate_body(source: &str, b: &Body, at: &str) -> Result<()> {
    let bad = |field: String, msg: String| Err(Error::invalid(source, field, msg));
    if !b.offset_m.is_finite() {
        return bad(format!("{at}.offset_m"), "not finite".into());
    }
    if b.shapes.is_empty() {
        if b.mass_kg != 0.0 {
            return bad(
                format!("{at}.mass_kg"),
                format!(
                    "a body without shapes is a massless link and takes no mass, found {}",
                    b.mass_kg
                ),
            );
        }
        return Ok(());
    }
    if b.mass_kg.is_nan() || b.mass_kg <= 0.0 || !b.mass_kg.is_finite() {
        return bad(
            format!("{at}.mass_kg"),
            format!("expected a positive mass, found {}", b.mass_kg),
        );
    }
    let mut sum_kg = 0.0;
    let mut moment = Vec3::ZERO;
    for (k, s) in b.shapes.iter().enumerate() {
        let at = if b.shapes.len() == 1 {
            at.to_owned()
        } else {
            format!("{at}.shapes[{k}]")
        };
        if !s.shape.sizes_ok() {
            return bad(
                format!("{at}.shape"),
                format!(
                    "shape sizes must be positive and finite, found {:?}",
                    s.shape
                ),
            );
        }
        if !(s.mass_kg > 0.0 && s.mass_kg.is_finite()) {
            return bad(
                format!("{at}.mass_kg"),
                format!("expected a positive mass, found {}", s.mass_kg),
            );
        }
        let t = s.body_from_shape;
        if !t.translation.is_finite()
            || !t.rotation.is_finite()
            || (t.rotation.length() - 1.0).abs() > AXIS_TOLERANCE
        {
            return bad(
                format!("{at}.offset_m"),
                "the shape's placement must be finite with a unit rotation".into(),
            );
        }
        sum_kg += s.mass_kg;
        moment += s.mass_kg * t.translation;
    }
    if (sum_kg - b.mass_kg).abs() > 1e-5 * b.mass_kg {
        return bad(
            format!("{at}.mass_kg"),
            format!(
                "the shapes' masses sum to {sum_kg} kg, not the body's {} kg",
                b.mass_kg
            ),
        );
    }
    let com = moment / sum_kg;
    if com.length() > COM_TOLERANCE_M {
        return bad(
            format!("{at}.offset_m"),
            format!(
                "the shapes' centre of mass is {:?} from the body frame's origin; it must be at it",
                com.to_array()
            ),
        );
    }
    Ok(())
}

/// How far (m) a body's shapes' centre of mass may be from its frame's origin.
pub const COM_TOLERANCE_M: f32 = 1e-5;
