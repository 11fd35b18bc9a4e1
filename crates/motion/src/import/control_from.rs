//! A character's control parameters taken from another character, joint by joint by name: the
//! PD gains, torque limits, joint limits, pose weights, end effectors, fall-contact bodies and
//! left/right pairs. The body (masses, shapes, frames) stays as it is. This is how an imported
//! body runs a policy trained on a hand-written character with the same joints (run.toml
//! `[character] control_from`).

use crate::character::Character;
use crate::error::{Error, Result};

/// Copies `from`'s control parameters onto `character`'s joints of the same name. Every joint
/// of `character` must be in `from`, with the same kind (`source` names `from` in errors).
pub fn take_control_from(character: &mut Character, from: &Character, source: &str) -> Result<()> {
    let mut index = Vec::with_capacity(character.joints.len());
    for joint in &character.joints {
        let k = from.joint_index(&joint.name).ok_or_else(|| {
            Error::invalid(
                source,
                "joints",
                format!("has no joint '{}' to take its control from", joint.name),
            )
        })?;
        if from.joints[k].kind != joint.kind {
            return Err(Error::invalid(
                source,
                format!("joints ({})", joint.name),
                format!(
                    "is {}, the character's joint is {}",
                    from.joints[k].kind.as_str(),
                    joint.kind.as_str()
                ),
            ));
        }
        index.push(k);
    }
    for (i, &k) in index.iter().enumerate() {
        let (src, dst) = (&from.joints[k], &mut character.joints[i]);
        dst.limits_rad.clone_from(&src.limits_rad);
        dst.torque_limit_nm = src.torque_limit_nm;
        dst.pose_weight = src.pose_weight;
        dst.end_effector = src.end_effector;
        dst.kp_nm_per_rad = src.kp_nm_per_rad;
        dst.kd_nm_s_per_rad = src.kd_nm_s_per_rad;
        character.bodies[i].fall_contact = from.bodies[k].fall_contact;
    }
    let ours = |name: &str| character.joint_index(name);
    let mut pairs = Vec::with_capacity(from.mirror_pairs.len());
    for &(r, l) in &from.mirror_pairs {
        if let (Some(r), Some(l)) = (ours(&from.joints[r].name), ours(&from.joints[l].name)) {
            pairs.push((r, l));
        }
    }
    character.mirror_pairs = pairs;
    character.validate(source)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::humanoid;

    #[test]
    fn the_same_character_takes_back_its_own_control() {
        let want = humanoid();
        let mut got = want.clone();
        for j in &mut got.joints {
            j.kp_nm_per_rad = 1.0;
            j.pose_weight = 0.0;
        }
        got.mirror_pairs.clear();
        take_control_from(&mut got, &want, "h.toml").unwrap();
        assert_eq!(got, want);
    }

    #[test]
    fn a_missing_or_different_joint_is_refused() {
        let from = humanoid();
        let mut other = humanoid();
        other.joints[3].name = "hip3".into();
        let err = take_control_from(&mut other, &from, "h.toml").unwrap_err();
        assert_eq!(
            err.to_string(),
            "h.toml: joints: has no joint 'hip3' to take its control from"
        );
        let mut other = humanoid();
        let knee = other.joint_index("right_knee").unwrap();
        let mut from = humanoid();
        from.joints[knee].kind = crate::JointKind::Spherical;
        from.joints[knee].limits_rad = vec![[-1.0, 1.0]; 3];
        let err = take_control_from(&mut other, &from, "h.toml").unwrap_err();
        assert!(
            err.to_string()
                .contains("(right_knee): is spherical, the character's joint is revolute"),
            "{err}"
        );
    }
}
