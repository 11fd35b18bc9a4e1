//! The simulated character: the motion crate's [`Character`] with the run's body overrides
//! (mass and gain scales) and fall-contact list applied. Names are resolved here, once.

use motion::Character;

use crate::config::SimConfig;
use crate::error::{Error, Result};

/// Applies `config`'s body overrides and fall-contact list to a copy of `character`.
///
/// Unknown joint names are errors naming the config field.
pub fn prepare_character(character: &Character, config: &SimConfig) -> Result<Character> {
    let mut out = character.clone();
    for (i, o) in config.body_overrides.iter().enumerate() {
        let j = out.joint_index(&o.body).ok_or_else(|| {
            Error::config(
                format!("sim.body_overrides[{i}].body"),
                format!(
                    "no joint named {:?} in character {:?} (joints: {})",
                    o.body,
                    out.name,
                    joint_names(&out)
                ),
            )
        })?;
        out.bodies[j].mass_kg *= o.mass_scale;
        out.joints[j].kp_nm_per_rad *= o.gain_scale;
        out.joints[j].kd_nm_s_per_rad *= o.gain_scale;
    }
    if !config.fall_contact_bodies.is_empty() {
        let mut flags = vec![false; out.num_joints()];
        for (i, name) in config.fall_contact_bodies.iter().enumerate() {
            let j = out.joint_index(name).ok_or_else(|| {
                Error::config(
                    format!("sim.fall_contact_bodies[{i}]"),
                    format!(
                        "no joint named {name:?} in character {:?} (joints: {})",
                        out.name,
                        joint_names(&out)
                    ),
                )
            })?;
            flags[j] = true;
        }
        for (b, f) in out.bodies.iter_mut().zip(flags) {
            b.fall_contact = f;
        }
    }
    Ok(out)
}

fn joint_names(c: &Character) -> String {
    c.joints
        .iter()
        .map(|j| j.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}
