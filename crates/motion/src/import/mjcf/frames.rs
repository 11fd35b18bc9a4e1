//! MJCF's ways to give a frame: `pos` with one of `quat`, `axisangle`, `euler`, `xyaxes`,
//! `zaxis`, under the compiler's angle unit and Euler sequence; and a geom's `fromto`.

use glam::{Mat3, Quat, Vec3};
use roxmltree::Node;

use crate::error::Result;
use crate::import::xml::Source;
use crate::math::{Transform, quat_from_wxyz, quat_try_normalize};

/// The `<compiler>` settings that frames depend on.
#[derive(Clone, Debug, PartialEq)]
pub struct Angles {
    /// Radians per unit of the file's angles (π/180 for `angle="degree"`, MuJoCo's default).
    pub rad_per_unit: f32,
    /// `eulerseq`: three of x, y, z; lower case turns about the moving axes, upper case about
    /// the fixed ones (MuJoCo's default `xyz`).
    pub euler_seq: [char; 3],
}

impl Default for Angles {
    fn default() -> Self {
        Self {
            rad_per_unit: std::f32::consts::PI / 180.0,
            euler_seq: ['x', 'y', 'z'],
        }
    }
}

/// The rotation an element gives with one of the five orientation attributes (identity when it
/// gives none; an error when it gives two).
pub fn orientation(src: &Source<'_>, node: Node<'_, '_>, angles: &Angles) -> Result<Quat> {
    let given: Vec<&str> = ["quat", "axisangle", "euler", "xyaxes", "zaxis"]
        .into_iter()
        .filter(|a| node.attribute(*a).is_some())
        .collect();
    if given.len() > 1 {
        return Err(src.error(
            node,
            format!("gives its orientation twice ({})", given.join(" and ")),
        ));
    }
    let Some(&attr) = given.first() else {
        return Ok(Quat::IDENTITY);
    };
    let zero = || src.attr_error(node, attr, "has zero length");
    match attr {
        "quat" => {
            let [w, x, y, z] = src.array::<4>(node, attr)?.unwrap_or([1.0, 0.0, 0.0, 0.0]);
            quat_try_normalize(quat_from_wxyz(w, x, y, z)).ok_or_else(zero)
        }
        "axisangle" => {
            let [x, y, z, a] = src.array::<4>(node, attr)?.unwrap_or([0.0, 0.0, 1.0, 0.0]);
            let axis = Vec3::new(x, y, z).try_normalize().ok_or_else(zero)?;
            Ok(Quat::from_axis_angle(axis, a * angles.rad_per_unit))
        }
        "euler" => {
            let e = src.vec3(node, attr)?.unwrap_or(Vec3::ZERO);
            Ok(from_euler(e * angles.rad_per_unit, angles.euler_seq))
        }
        "xyaxes" => {
            let v = src
                .array::<6>(node, attr)?
                .unwrap_or([1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
            let x = Vec3::new(v[0], v[1], v[2])
                .try_normalize()
                .ok_or_else(zero)?;
            let y = Vec3::new(v[3], v[4], v[5]);
            let y = (y - x * x.dot(y)).try_normalize().ok_or_else(|| {
                src.attr_error(node, attr, "its y axis is parallel to its x axis")
            })?;
            Ok(Quat::from_mat3(&Mat3::from_cols(x, y, x.cross(y))))
        }
        _ => {
            let z = src
                .vec3(node, attr)?
                .unwrap_or(Vec3::Z)
                .try_normalize()
                .ok_or_else(zero)?;
            Ok(Quat::from_rotation_arc(Vec3::Z, z))
        }
    }
}

/// An Euler rotation as MuJoCo composes it: for each axis of the sequence in turn, a lower-case
/// axis multiplies on the right (it turns with the frame), an upper-case one on the left.
pub fn from_euler(rad: Vec3, seq: [char; 3]) -> Quat {
    let mut q = Quat::IDENTITY;
    for (angle, c) in [rad.x, rad.y, rad.z].into_iter().zip(seq) {
        let axis = match c.to_ascii_lowercase() {
            'x' => Vec3::X,
            'y' => Vec3::Y,
            _ => Vec3::Z,
        };
        let r = Quat::from_axis_angle(axis, angle);
        q = if c.is_ascii_lowercase() { q * r } else { r * q };
    }
    q
}

/// An element's `pos` and orientation as a transform from its frame to its parent's.
pub fn frame(src: &Source<'_>, node: Node<'_, '_>, angles: &Angles) -> Result<Transform> {
    let pos = src.vec3(node, "pos")?.unwrap_or(Vec3::ZERO);
    Ok(Transform::new(pos, orientation(src, node, angles)?))
}

/// A `fromto` segment as the frame of a shape along its z axis from the first point to the
/// second, and the segment's length.
pub fn from_to(src: &Source<'_>, node: Node<'_, '_>, v: [f32; 6]) -> Result<(Transform, f32)> {
    let a = Vec3::new(v[0], v[1], v[2]);
    let b = Vec3::new(v[3], v[4], v[5]);
    let d = b - a;
    let dir = d
        .try_normalize()
        .ok_or_else(|| src.attr_error(node, "fromto", "its two points are the same"))?;
    Ok((
        Transform::new(0.5 * (a + b), Quat::from_rotation_arc(Vec3::Z, dir)),
        d.length(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node_quat(attrs: &str, angles: &Angles) -> Quat {
        let text = format!("<body {attrs}/>");
        let src = Source::parse("m.xml", &text).unwrap();
        orientation(&src, src.doc.root_element(), angles).unwrap()
    }

    fn close(a: Quat, b: Quat) -> bool {
        a.dot(b).abs() > 1.0 - 1e-6
    }

    #[test]
    fn every_way_of_giving_ninety_degrees_about_x_agrees() {
        let want = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
        let deg = Angles::default();
        // quat is w first: cos 45°, sin 45° about x.
        assert!(close(node_quat("quat=\"1 1 0 0\"", &deg), want));
        assert!(close(node_quat("axisangle=\"1 0 0 90\"", &deg), want));
        assert!(close(node_quat("euler=\"90 0 0\"", &deg), want));
        // The frame's x stays x and its y becomes the old z.
        assert!(close(node_quat("xyaxes=\"1 0 0 0 0 1\"", &deg), want));
        // z goes to −y.
        assert!(close(node_quat("zaxis=\"0 -1 0\"", &deg), want));
        let rad = Angles {
            rad_per_unit: 1.0,
            ..Angles::default()
        };
        assert!(close(node_quat("euler=\"1.5707963 0 0\"", &rad), want));
    }

    #[test]
    fn euler_sequences_compose_as_mujoco_does() {
        let (a, b) = (0.3_f32, -0.7_f32);
        // Intrinsic xyz: Rx(a)·Ry(b); extrinsic XYZ: Ry(b)·Rx(a).
        let intrinsic = from_euler(Vec3::new(a, b, 0.0), ['x', 'y', 'z']);
        assert!(close(
            intrinsic,
            Quat::from_rotation_x(a) * Quat::from_rotation_y(b)
        ));
        let extrinsic = from_euler(Vec3::new(a, b, 0.0), ['X', 'Y', 'Z']);
        assert!(close(
            extrinsic,
            Quat::from_rotation_y(b) * Quat::from_rotation_x(a)
        ));
    }

    #[test]
    fn two_orientations_are_refused() {
        let src = Source::parse("m.xml", "<geom quat=\"1 0 0 0\" euler=\"0 0 0\"/>").unwrap();
        let err = orientation(&src, src.doc.root_element(), &Angles::default()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "m.xml:1: <geom>: gives its orientation twice (quat and euler)"
        );
    }

    #[test]
    fn fromto_centres_and_aims_the_shape() {
        let src = Source::parse("m.xml", "<geom/>").unwrap();
        let (t, len) = from_to(
            &src,
            src.doc.root_element(),
            [0.0, 0.0, 0.0, 0.0, -0.4, 0.0],
        )
        .unwrap();
        assert!((len - 0.4).abs() < 1e-6);
        assert!((t.translation - Vec3::new(0.0, -0.2, 0.0)).length() < 1e-6);
        assert!((t.rotation * Vec3::Z - Vec3::NEG_Y).length() < 1e-6);
    }
}
