//! The kinematic tree as MJCF and URDF describe it, in the file's own frames and units, after
//! defaults and includes are resolved and before it becomes a [`crate::Character`].

use glam::Vec3;

use crate::math::Transform;

/// A body tree read from a file.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// The model's name (`<robot name>`, `<mujoco model>`).
    pub name: String,
    /// Links in tree order: parents before children; `links[0]` is the root.
    pub links: Vec<Link>,
    /// The root link moves freely (URDF's floating base, MJCF's free joint).
    pub root_free: bool,
    /// Pairs of bodies whose contacts the file turns off (MJCF `<contact><exclude>`): body
    /// names and the element's line.
    pub excluded_pairs: Vec<(String, String, usize)>,
    /// Elements read and left out because they do not change the dynamics (visuals, sensors,
    /// cameras, ...), one line each, for the import's note.
    pub skipped: Vec<String>,
}

/// One rigid link (URDF `<link>`, MJCF `<body>`).
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// Unique name.
    pub name: String,
    /// Line of the element in its file (for messages).
    pub line: usize,
    /// Parent link index; `None` for the root.
    pub parent: Option<usize>,
    /// The link's frame in its parent's frame at rest (the root's: in the file's world).
    pub parent_from_link: Transform,
    /// How the link moves relative to its parent, applied in order (MJCF may list several
    /// hinges in one body); empty: welded to the parent.
    pub joints: Vec<LinkJoint>,
    /// Mass properties given in the file; `None`: from the geoms.
    pub inertial: Option<Inertial>,
    /// Collision geometry (it also gives the mass where `inertial` is `None`).
    pub geoms: Vec<Geom>,
}

/// One joint between a link and its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkJoint {
    /// Unique name.
    pub name: String,
    /// Line of the element.
    pub line: usize,
    /// What the joint allows.
    pub kind: LinkJointKind,
    /// The point it turns about, in the link's frame.
    pub anchor_m: Vec3,
    /// `[low, high]` (rad): a hinge's angle range; a ball's `[0, max]` cone.
    pub range_rad: Option<[f32; 2]>,
    /// The file's torque limit (N·m): URDF `effort`, MJCF `actuatorfrcrange`.
    pub effort_nm: Option<f32>,
    /// Gain of the motor on this joint (MJCF `<motor gear>`), if any.
    pub gear: Option<f32>,
    /// Position-servo stiffness (MJCF `<position kp>`), if any (N·m/rad).
    pub kp_nm_per_rad: Option<f32>,
    /// Passive damping (N·m·s/rad).
    pub damping_nm_s_per_rad: f32,
    /// Passive stiffness toward the rest angle (N·m/rad).
    pub stiffness_nm_per_rad: f32,
    /// Rotor inertia added to the joint (kg·m²).
    pub armature_kg_m2: f32,
    /// Dry friction (N·m).
    pub friction_nm: f32,
}

/// Joint types the importer takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LinkJointKind {
    /// Six degrees of freedom (MJCF `free`); only the root.
    Free,
    /// Three rotational degrees of freedom (MJCF `ball`, pybullet's URDF `spherical`).
    Ball,
    /// One rotation about a unit axis in the link's frame (MJCF `hinge`, URDF `revolute` and
    /// `continuous`).
    Hinge {
        /// Unit axis in the link's frame.
        axis: Vec3,
    },
}

/// Mass properties given in the file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertial {
    /// Mass (kg).
    pub mass_kg: f32,
    /// Centre of mass in the link's frame (m).
    pub com_m: Vec3,
}

/// A collision shape placed in its link's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Geom {
    /// Name, or the element and its line when it has none.
    pub name: String,
    /// Line of the element.
    pub line: usize,
    /// The shape.
    pub shape: GeomShape,
    /// Its frame in the link's frame; capsules and cylinders lie along its z axis.
    pub link_from_geom: Transform,
    /// Its mass from density or an explicit mass (kg), where the file gives one.
    pub mass_kg: Option<f32>,
}

/// Shapes, sized as the file gives them (full lengths).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GeomShape {
    /// A ball.
    Sphere {
        /// Radius (m).
        radius_m: f32,
    },
    /// A capsule along the geom's z axis.
    Capsule {
        /// Radius (m).
        radius_m: f32,
        /// Length between the hemisphere centres (m).
        length_m: f32,
    },
    /// A cylinder along the geom's z axis.
    Cylinder {
        /// Radius (m).
        radius_m: f32,
        /// Full length (m).
        length_m: f32,
    },
    /// A box.
    Box {
        /// Full extents along the geom's x, y, z (m).
        size_m: Vec3,
    },
    /// An ellipsoid.
    Ellipsoid {
        /// Radii along the geom's x, y, z (m).
        radii_m: Vec3,
    },
}

impl GeomShape {
    /// Volume (m³), for mass from density.
    pub fn volume_m3(&self) -> f32 {
        use std::f32::consts::PI;
        match *self {
            Self::Sphere { radius_m } => 4.0 / 3.0 * PI * radius_m.powi(3),
            Self::Capsule { radius_m, length_m } => {
                PI * radius_m * radius_m * length_m + 4.0 / 3.0 * PI * radius_m.powi(3)
            }
            Self::Cylinder { radius_m, length_m } => PI * radius_m * radius_m * length_m,
            Self::Box { size_m } => size_m.x * size_m.y * size_m.z,
            Self::Ellipsoid { radii_m } => 4.0 / 3.0 * PI * radii_m.x * radii_m.y * radii_m.z,
        }
    }

    /// The name used in messages.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Sphere { .. } => "sphere",
            Self::Capsule { .. } => "capsule",
            Self::Cylinder { .. } => "cylinder",
            Self::Box { .. } => "box",
            Self::Ellipsoid { .. } => "ellipsoid",
        }
    }
}

impl Model {
    /// Each link's frame in the file's world at rest (parents before children).
    pub fn rest_world(&self) -> Vec<Transform> {
        let mut out: Vec<Transform> = Vec::with_capacity(self.links.len());
        for link in &self.links {
            let parent = link
                .parent
                .and_then(|p| out.get(p).copied())
                .unwrap_or(Transform::IDENTITY);
            out.push(parent.mul(&link.parent_from_link));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn volumes_match_the_closed_forms() {
        use std::f32::consts::PI;
        // A capsule of radius 1 and length 2: a cylinder of 2π plus a ball of 4π/3.
        let capsule = GeomShape::Capsule {
            radius_m: 1.0,
            length_m: 2.0,
        };
        assert!((capsule.volume_m3() - (2.0 * PI + 4.0 / 3.0 * PI)).abs() < 1e-5);
        let b = GeomShape::Box {
            size_m: Vec3::new(1.0, 2.0, 3.0),
        };
        assert_eq!(b.volume_m3(), 6.0);
        let e = GeomShape::Ellipsoid {
            radii_m: Vec3::new(1.0, 2.0, 3.0),
        };
        assert!((e.volume_m3() - 8.0 * PI).abs() < 1e-5);
    }
}
