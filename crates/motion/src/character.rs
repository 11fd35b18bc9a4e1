//! The in-memory character: a tree of joints, one rigid body per joint, PD gains, and the
//! left/right joint pairs. Pure data with validation; it is read from our own TOML format
//! ([`crate::character_toml`]) or from DeepMimic's JSON ([`crate::deepmimic`]).
//!
//! Frames: every joint's offset is expressed in its parent joint's frame (x forward, y up,
//! z right for the humanoid), and each body's offset in its own joint's frame.

use glam::Vec3;

use crate::error::{Error, Result};

/// How a joint moves relative to its parent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// The floating root: 3 translations + 3 rotations (7 pose numbers, 6 DoF).
    Free,
    /// A ball joint: a local quaternion (4 pose numbers, 3 DoF).
    Spherical,
    /// A hinge about the joint's local z axis (1 pose number, 1 DoF).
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

/// A collision and inertia shape, centred on its body frame.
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
}

impl Shape {
    /// The lowest world-space y of the shape placed at `world_from_body`.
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
        }
    }
}

/// The rigid body attached to a joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Shape (collision and inertia).
    pub shape: Shape,
    /// Body centre (= centre of mass) in the joint's frame (m).
    pub offset_m: Vec3,
    /// Mass (kg).
    pub mass_kg: f32,
    /// Whether this body touching the ground ends an episode as a fall (the character's
    /// default; run configurations may override the list).
    pub fall_contact: bool,
    /// Display colour, linear RGBA in [0, 1].
    pub color_rgba: [f32; 4],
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
        self.validate_mirror_pairs(source)?;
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
        ] {
            if !v.is_finite() || v < 0.0 {
                return bad(
                    format!("{at}.{name}"),
                    format!("expected a finite value >= 0, found {v}"),
                );
            }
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

/// A body's mass, offset and shape sizes (`at` names it in errors).
fn validate_body(source: &str, b: &Body, at: &str) -> Result<()> {
    let bad = |field: String, msg: String| Err(Error::invalid(source, field, msg));
    if b.mass_kg.is_nan() || b.mass_kg <= 0.0 || !b.mass_kg.is_finite() {
        return bad(
            format!("{at}.mass_kg"),
            format!("expected a positive mass, found {}", b.mass_kg),
        );
    }
    if !b.offset_m.is_finite() {
        return bad(format!("{at}.offset_m"), "not finite".into());
    }
    let sizes_ok = match b.shape {
        Shape::Sphere { radius_m } => radius_m > 0.0 && radius_m.is_finite(),
        Shape::Capsule { radius_m, length_m } | Shape::Cylinder { radius_m, length_m } => {
            radius_m > 0.0 && length_m >= 0.0 && radius_m.is_finite() && length_m.is_finite()
        }
        Shape::Box { size_m } => size_m.min_element() > 0.0 && size_m.is_finite(),
    };
    if !sizes_ok {
        return bad(
            format!("{at}.shape"),
            format!(
                "shape sizes must be positive and finite, found {:?}",
                b.shape
            ),
        );
    }
    Ok(())
}
