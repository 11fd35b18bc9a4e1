//! The simulated character: the motion crate's [`Character`] with the run's body overrides
//! (mass and gain scales), fall-contact list and contact-fall switch applied. Names are resolved here, once.

use motion::Character;

use crate::config::SimConfig;
use crate::error::{Error, Result};

/// Applies `config`'s body overrides, fall-contact list and contact-fall switch to a copy of
/// `character`: with `contact_fall` off, no body's ground contact is a fall. The default
/// fall-contact list ([`SimConfig::humanoid_fall_contact_bodies`]) applies to characters that
/// have every body it names; any other character keeps its own `fall_contact` flags.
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
        let body = &mut out.bodies[j];
        body.mass_kg *= o.mass_scale;
        // The simulator takes each shape's own mass: they scale with the body's.
        for s in &mut body.shapes {
            s.mass_kg *= o.mass_scale;
        }
        out.joints[j].kp_nm_per_rad *= o.gain_scale;
        out.joints[j].kd_nm_s_per_rad *= o.gain_scale;
    }
    // The default list names DeepMimic's humanoid's bodies; another character keeps its own
    // flags under it (an explicit list must name the character's joints).
    let humanoid_default = config.fall_contact_bodies == SimConfig::humanoid_fall_contact_bodies()
        && config
            .fall_contact_bodies
            .iter()
            .any(|n| out.joint_index(n).is_none());
    if !config.fall_contact_bodies.is_empty() && !humanoid_default {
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
    if !config.contact_fall {
        for b in &mut out.bodies {
            b.fall_contact = false;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::BodyOverride;

    use crate::test_support::humanoid;

    #[test]
    fn heavy_left_thigh_and_fall_list() {
        let c = humanoid();
        let cfg = SimConfig {
            body_overrides: vec![BodyOverride {
                body: "left_hip".into(),
                mass_scale: 10.0,
                gain_scale: 2.0,
            }],
            ..SimConfig::default()
        };
        let out = prepare_character(&c, &cfg).unwrap_or_else(|e| panic!("{e}"));
        // The thigh weighs 4.5 kg (docs/DEEPMIMIC.md §2): 45 + 9 · 4.5 = 85.5 kg in all.
        assert!((out.total_mass_kg() - 85.5).abs() < 1e-4);
        let j = c.joint_index("left_hip").unwrap_or(0);
        assert_eq!(out.joints[j].kp_nm_per_rad, 1000.0);
        // Default fall bodies: all but the two ankles.
        let feet: Vec<_> = out
            .bodies
            .iter()
            .zip(&out.joints)
            .filter(|(b, _)| !b.fall_contact)
            .map(|(_, j)| j.name.as_str())
            .collect();
        assert_eq!(feet, ["right_ankle", "left_ankle"]);
    }

    #[test]
    fn crawl_fall_list_and_contact_fall_off() {
        let c = humanoid();
        // DeepMimic's crawl arguments: `--fall_contact_bodies 0 1 2` (root, chest, neck).
        let cfg = SimConfig {
            fall_contact_bodies: ["root", "chest", "neck"].map(String::from).to_vec(),
            ..SimConfig::default()
        };
        let out = prepare_character(&c, &cfg).unwrap_or_else(|e| panic!("{e}"));
        let falls: Vec<_> = out
            .bodies
            .iter()
            .zip(&out.joints)
            .filter(|(b, _)| b.fall_contact)
            .map(|(_, j)| j.name.as_str())
            .collect();
        assert_eq!(falls, ["root", "chest", "neck"]);
        // The roll's `--enable_char_contact_fall false`: no body is a fall body, whatever
        // the list says.
        let cfg = SimConfig {
            contact_fall: false,
            ..SimConfig::default()
        };
        let out = prepare_character(&c, &cfg).unwrap_or_else(|e| panic!("{e}"));
        assert!(out.bodies.iter().all(|b| !b.fall_contact));
    }

    #[test]
    fn another_character_keeps_its_own_fall_bodies_under_the_default() {
        let text = r#"name = "two"
[[joints]]
name = "trunk"
type = "free"
body = { shape = "sphere", radius_m = 0.1, mass_kg = 1.0, fall_contact = true }
[[joints]]
name = "leg"
type = "revolute"
parent = "trunk"
offset_m = [0.0, -0.1, 0.0]
body = { shape = "sphere", radius_m = 0.05, offset_m = [0.0, -0.1, 0.0], mass_kg = 0.5 }
"#;
        let c = motion::character_toml::parse(text, "two.toml").unwrap_or_else(|e| panic!("{e}"));
        let out = prepare_character(&c, &SimConfig::default()).unwrap_or_else(|e| panic!("{e}"));
        let falls: Vec<bool> = out.bodies.iter().map(|b| b.fall_contact).collect();
        assert_eq!(falls, [true, false]);
    }

    #[test]
    fn unknown_names_are_errors_naming_the_field() {
        let c = humanoid();
        let cfg = SimConfig {
            body_overrides: vec![BodyOverride {
                body: "left_thigh".into(),
                mass_scale: 10.0,
                gain_scale: 1.0,
            }],
            ..SimConfig::default()
        };
        let e = prepare_character(&c, &cfg)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            e.contains("sim.body_overrides[0].body") && e.contains("left_thigh"),
            "{e}"
        );
        let cfg = SimConfig {
            fall_contact_bodies: vec!["head".into()],
            ..SimConfig::default()
        };
        let e = prepare_character(&c, &cfg)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("sim.fall_contact_bodies[0]"), "{e}");
    }
}
