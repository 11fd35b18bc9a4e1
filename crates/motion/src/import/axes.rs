//! The one place where an imported file's axes become the project's (y up, the character
//! facing +x, +z its right). MJCF and URDF are z-up by convention; pybullet's copy of
//! DeepMimic's humanoid is y-up and faces +x, so both are options of the import.

use std::fmt;
use std::str::FromStr;

use glam::{Mat3, Quat, Vec3};

/// A signed coordinate axis of the file's world frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// +x
    PosX,
    /// −x
    NegX,
    /// +y
    PosY,
    /// −y
    NegY,
    /// +z
    PosZ,
    /// −z
    NegZ,
}

impl Axis {
    /// The unit vector.
    pub fn vector(self) -> Vec3 {
        match self {
            Self::PosX => Vec3::X,
            Self::NegX => Vec3::NEG_X,
            Self::PosY => Vec3::Y,
            Self::NegY => Vec3::NEG_Y,
            Self::PosZ => Vec3::Z,
            Self::NegZ => Vec3::NEG_Z,
        }
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::PosX => "+x",
            Self::NegX => "-x",
            Self::PosY => "+y",
            Self::NegY => "-y",
            Self::PosZ => "+z",
            Self::NegZ => "-z",
        })
    }
}

impl FromStr for Axis {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.trim().to_ascii_lowercase().as_str() {
            "x" | "+x" => Self::PosX,
            "-x" => Self::NegX,
            "y" | "+y" => Self::PosY,
            "-y" => Self::NegY,
            "z" | "+z" => Self::PosZ,
            "-z" => Self::NegZ,
            other => {
                return Err(format!(
                    "'{other}' is not an axis (expected x, -x, y, -y, z or -z)"
                ));
            }
        })
    }
}

/// The rotation taking the file's world frame to the project's: `up` to +y, `forward` to +x
/// (and so `forward × up` to +z, the character's right). `None` when the two are parallel.
pub fn ours_from_file(up: Axis, forward: Axis) -> Option<Quat> {
    let u = up.vector();
    let f = forward.vector();
    if u.cross(f).length_squared() < 0.5 {
        return None;
    }
    let r = f.cross(u);
    // Rows f, u, r: the matrix takes f to x, u to y, r to z.
    Some(Quat::from_mat3(&Mat3::from_cols(f, u, r).transpose()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_up_x_forward_turns_minus_ninety_degrees_about_x() {
        // MuJoCo's z-up world: z becomes our y, x stays forward, and −y (MuJoCo's right of a
        // character facing +x) becomes our +z.
        let q = ours_from_file(Axis::PosZ, Axis::PosX).unwrap();
        assert!((q * Vec3::Z - Vec3::Y).length() < 1e-6);
        assert!((q * Vec3::X - Vec3::X).length() < 1e-6);
        assert!((q * Vec3::NEG_Y - Vec3::Z).length() < 1e-6);
        let by_hand = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
        assert!(q.dot(by_hand).abs() > 1.0 - 1e-6);
    }

    #[test]
    fn our_own_axes_are_the_identity() {
        let q = ours_from_file(Axis::PosY, Axis::PosX).unwrap();
        assert!(q.dot(Quat::IDENTITY).abs() > 1.0 - 1e-6);
    }

    #[test]
    fn parallel_axes_and_bad_names_are_refused() {
        assert_eq!(ours_from_file(Axis::PosZ, Axis::NegZ), None);
        assert_eq!("-Y".parse::<Axis>(), Ok(Axis::NegY));
        assert!(
            "w".parse::<Axis>()
                .unwrap_err()
                .contains("'w' is not an axis")
        );
    }
}
