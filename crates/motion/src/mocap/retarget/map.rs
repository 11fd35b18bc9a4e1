//! The joint map of a retarget: which BVH joint drives which character joint.
//!
//! File format (TOML; character joint = BVH joint; unmapped character joints keep their parent's
//! world rotation):
//! ```toml
//! [joints]
//! root = "Hips"
//! chest = "Chest2"
//! right_hip = "RightHip"
//! ```
//!
//! The legs (hip, knee, ankle joints of the character, right and left) scale the take; they
//! default to DeepMimic's humanoid's `right_hip`, `right_knee`, ... and another character names
//! its own:
//! ```toml
//! [legs]
//! right = ["rfemur", "rtibia", "rfoot"]
//! left = ["lfemur", "ltibia", "lfoot"]
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::character::Character;
use crate::error::{Error, Result, read_text};
use crate::mocap::bvh::Bvh;

/// A BVH → character joint map.
#[derive(Clone, Debug, PartialEq)]
pub struct JointMap {
    /// (character joint index, BVH joint index), in character joint order.
    pub pairs: Vec<(usize, usize)>,
    /// The naming scheme the map was guessed from, when it was guessed.
    pub scheme: Option<&'static str>,
    /// The character's legs (hip, knee, ankle; right, then left), when the file names them;
    /// `None`: DeepMimic's humanoid's names.
    pub legs: Option<[[usize; 3]; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    joints: BTreeMap<String, String>,
    #[serde(default)]
    legs: Option<LegsFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LegsFile {
    right: [String; 3],
    left: [String; 3],
}

/// DeepMimic's humanoid's legs: hip, knee, ankle; right, then left.
pub const HUMANOID_LEGS: [[&str; 3]; 2] = [
    ["right_hip", "right_knee", "right_ankle"],
    ["left_hip", "left_knee", "left_ankle"],
];

impl JointMap {
    /// The BVH joint mapped to character joint `j`.
    pub fn bvh_joint(&self, j: usize) -> Option<usize> {
        self.pairs.iter().find(|(c, _)| *c == j).map(|(_, b)| *b)
    }

    /// Reads a TOML joint map and resolves its names against the character and the BVH.
    pub fn load(path: &Path, character: &Character, bvh: &Bvh) -> Result<Self> {
        let text = read_text(path)?;
        Self::parse(&text, &path.display().to_string(), character, bvh)
    }

    /// Parses a TOML joint map. `source` names the input in errors.
    pub fn parse(text: &str, source: &str, character: &Character, bvh: &Bvh) -> Result<Self> {
        let file: MapFile = toml::from_str(text).map_err(|e| Error::toml(source, text, &e))?;
        let mut pairs = Vec::new();
        for (char_name, bvh_name) in &file.joints {
            let c = character.joint_index(char_name).ok_or_else(|| {
                Error::invalid(
                    source,
                    format!("joints.{char_name}"),
                    format!("the character has no joint '{char_name}'"),
                )
            })?;
            let b = bvh.joint_index(bvh_name).ok_or_else(|| {
                Error::invalid(
                    source,
                    format!("joints.{char_name}"),
                    format!("the BVH has no joint '{bvh_name}'"),
                )
            })?;
            pairs.push((c, b));
        }
        pairs.sort_unstable();
        let legs = match &file.legs {
            None => None,
            Some(l) => {
                let find = |side: &str, k: usize, name: &str| {
                    character.joint_index(name).ok_or_else(|| {
                        Error::invalid(
                            source,
                            format!("legs.{side}[{k}]"),
                            format!("the character has no joint '{name}'"),
                        )
                    })
                };
                let mut out = [[0usize; 3]; 2];
                for (o, (side, names)) in
                    out.iter_mut().zip([("right", &l.right), ("left", &l.left)])
                {
                    for (k, name) in names.iter().enumerate() {
                        o[k] = find(side, k, name)?;
                    }
                }
                Some(out)
            }
        };
        let map = Self {
            pairs,
            scheme: None,
            legs,
        };
        map.check(source, character)?;
        Ok(map)
    }

    /// Guesses the map: joint to joint when the BVH has every one of the character's joint
    /// names (exactly); else from common naming schemes: CMU as converted in DeepMimic's
    /// collection and plain `LeftHip/LeftKnee/LeftAnkle` names; Mixamo and the CMU BVH
    /// conversions with `LeftUpLeg/LeftLeg/LeftFoot`, `LeftArm/LeftForeArm/LeftHand`.
    /// Name matching ignores case, `_`, spaces and any `prefix:` (e.g. `mixamorig:`).
    pub fn auto(character: &Character, bvh: &Bvh) -> Result<Self> {
        // A take with every one of the character's joint names (`trainer export` writes
        // them) maps joint to joint.
        let own: Option<Vec<(usize, usize)>> = character
            .joints
            .iter()
            .enumerate()
            .map(|(c, j)| bvh.joint_index(&j.name).map(|b| (c, b)))
            .collect();
        if let Some(pairs) = own {
            let map = Self {
                pairs,
                scheme: Some("the character's own"),
                legs: None,
            };
            map.check("--map auto", character)?;
            return Ok(map);
        }
        let norm = |s: &str| -> String {
            let s = s.rsplit(':').next().unwrap_or(s);
            s.chars()
                .filter(|c| c.is_alphanumeric())
                .flat_map(char::to_lowercase)
                .collect()
        };
        let names: Vec<String> = bvh.joints.iter().map(|j| norm(&j.name)).collect();
        let find = |cands: &[&str]| cands.iter().find_map(|c| names.iter().position(|n| n == c));
        let has = |n: &str| names.iter().any(|x| x == n);
        let upleg_style = has("leftupleg") || has("leftarm");
        let mut pairs = Vec::new();
        for (ci, joint) in character.joints.iter().enumerate() {
            let (side, base) = if let Some(b) = joint.name.strip_prefix("right_") {
                ("right", b)
            } else if let Some(b) = joint.name.strip_prefix("left_") {
                ("left", b)
            } else {
                ("", joint.name.as_str())
            };
            let s = |suffixes: &[&str]| -> Vec<String> {
                let short = &side[..1.min(side.len())];
                suffixes
                    .iter()
                    .flat_map(|x| [format!("{side}{x}"), format!("{short}{x}")])
                    .collect()
            };
            let cands: Vec<String> = match base {
                "root" => ["hips", "hip", "pelvis", "root"].map(String::from).to_vec(),
                "chest" => ["spine2", "chest2", "spine1", "chest", "spine", "upperchest"]
                    .map(String::from)
                    .to_vec(),
                "neck" => ["lowerneck", "neck", "neck1"].map(String::from).to_vec(),
                "hip" => s(&["upleg", "thigh", "upperleg", "hip"]),
                "knee" => s(&["leg", "knee", "shin", "lowerleg", "calf"]),
                "ankle" => s(&["foot", "ankle"]),
                "shoulder" if upleg_style => s(&["arm", "upperarm"]),
                "shoulder" => s(&["shoulder", "upperarm", "arm"]),
                "elbow" => s(&["forearm", "elbow", "lowerarm"]),
                "wrist" => s(&["wrist", "hand"]),
                _ => Vec::new(),
            };
            let cands: Vec<&str> = cands
                .iter()
                .map(String::as_str)
                .filter(|c| !c.is_empty())
                .collect();
            if let Some(b) = find(&cands) {
                pairs.push((ci, b));
            }
        }
        let map = Self {
            pairs,
            legs: None,
            scheme: Some(if upleg_style {
                "Mixamo / CMU (UpLeg, Arm)"
            } else {
                "plain / CMU (Hip, Knee, Ankle)"
            }),
        };
        map.check("--map auto", character)?;
        Ok(map)
    }

    /// The legs' joints: the file's, else DeepMimic's humanoid's by name (an error naming the
    /// first missing one, and the `[legs]` entry that would name them).
    pub fn leg_joints(&self, character: &Character, source: &str) -> Result<[[usize; 3]; 2]> {
        if let Some(legs) = self.legs {
            return Ok(legs);
        }
        let mut out = [[0usize; 3]; 2];
        for (o, names) in out.iter_mut().zip(HUMANOID_LEGS) {
            for (k, name) in names.iter().enumerate() {
                o[k] = character.joint_index(name).ok_or_else(|| {
                    Error::invalid(
                        source,
                        "legs",
                        format!(
                            "the character has no joint '{name}': name its legs in the map's [legs] (right = [hip, knee, ankle], left = [...])"
                        ),
                    )
                })?;
            }
        }
        Ok(out)
    }

    /// Requires the root and both legs (hip, knee, ankle) to be mapped and no BVH joint to be
    /// used twice.
    fn check(&self, source: &str, character: &Character) -> Result<()> {
        let legs: Vec<&str> = match self.legs {
            Some(l) => l
                .iter()
                .flatten()
                .map(|&j| character.joints[j].name.as_str())
                .collect(),
            None => HUMANOID_LEGS.iter().flatten().copied().collect(),
        };
        for need in std::iter::once("root").chain(legs) {
            if character
                .joint_index(need)
                .is_some_and(|j| self.bvh_joint(j).is_none())
            {
                return Err(Error::invalid(
                    source,
                    format!("joints.{need}"),
                    format!(
                        "'{need}' must be mapped (the root and both legs are required for scaling and grounding)"
                    ),
                ));
            }
        }
        if self.bvh_joint(0).is_none() {
            return Err(Error::invalid(
                source,
                "joints",
                "the character's root must be mapped",
            ));
        }
        let mut seen: Vec<usize> = self.pairs.iter().map(|p| p.1).collect();
        seen.sort_unstable();
        if seen.windows(2).any(|w| w[0] == w[1]) {
            return Err(Error::invalid(
                source,
                "joints",
                "a BVH joint is mapped to two character joints",
            ));
        }
        Ok(())
    }

    /// The map as TOML text (for printing and saving).
    pub fn to_toml(&self, character: &Character, bvh: &Bvh) -> String {
        let mut s = String::from("[joints]\n");
        for &(c, b) in &self.pairs {
            s.push_str(&format!(
                "{} = \"{}\"\n",
                character.joints[c].name, bvh.joints[b].name
            ));
        }
        if let Some(legs) = self.legs {
            let names = |side: [usize; 3]| {
                side.map(|j| format!("\"{}\"", character.joints[j].name))
                    .join(", ")
            };
            s.push_str(&format!(
                "\n[legs]\nright = [{}]\nleft = [{}]\n",
                names(legs[0]),
                names(legs[1])
            ));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::humanoid;

    /// A Mixamo-style hierarchy (names only matter here; one frame of zeros).
    fn mixamo() -> Bvh {
        let names = [
            ("mixamorig:Hips", None),
            ("mixamorig:Spine", Some(0)),
            ("mixamorig:Spine1", Some(1)),
            ("mixamorig:Spine2", Some(2)),
            ("mixamorig:Neck", Some(3)),
            ("mixamorig:Head", Some(4)),
            ("mixamorig:RightShoulder", Some(3)),
            ("mixamorig:RightArm", Some(6)),
            ("mixamorig:RightForeArm", Some(7)),
            ("mixamorig:RightHand", Some(8)),
            ("mixamorig:LeftShoulder", Some(3)),
            ("mixamorig:LeftArm", Some(10)),
            ("mixamorig:LeftForeArm", Some(11)),
            ("mixamorig:LeftHand", Some(12)),
            ("mixamorig:RightUpLeg", Some(0)),
            ("mixamorig:RightLeg", Some(14)),
            ("mixamorig:RightFoot", Some(15)),
            ("mixamorig:LeftUpLeg", Some(0)),
            ("mixamorig:LeftLeg", Some(17)),
            ("mixamorig:LeftFoot", Some(18)),
        ];
        let joints = names
            .iter()
            .enumerate()
            .map(|(i, (n, p))| crate::mocap::bvh::BvhJoint {
                name: (*n).to_owned(),
                parent: *p,
                offset: glam::Vec3::ZERO,
                channels: Vec::new(),
                first_channel: i,
                end_site: None,
            })
            .collect();
        Bvh {
            joints,
            frame_time_secs: 1.0 / 30.0,
            frames: vec![Vec::new()],
        }
    }

    #[test]
    fn auto_map_understands_mixamo_names() {
        let c = humanoid();
        let bvh = mixamo();
        let map = JointMap::auto(&c, &bvh).unwrap();
        let got = |j: &str| {
            bvh.joints[map.bvh_joint(c.joint_index(j).unwrap()).unwrap()]
                .name
                .clone()
        };
        // Mixamo's "Shoulder" is the clavicle; the humanoid's shoulder is Mixamo's "Arm".
        assert_eq!(got("right_shoulder"), "mixamorig:RightArm");
        assert_eq!(got("left_elbow"), "mixamorig:LeftForeArm");
        assert_eq!(got("right_wrist"), "mixamorig:RightHand");
        assert_eq!(got("left_hip"), "mixamorig:LeftUpLeg");
        assert_eq!(got("left_knee"), "mixamorig:LeftLeg");
        assert_eq!(got("right_ankle"), "mixamorig:RightFoot");
        assert_eq!(got("chest"), "mixamorig:Spine2");
        assert_eq!(got("neck"), "mixamorig:Neck");
        assert_eq!(got("root"), "mixamorig:Hips");
        assert_eq!(map.pairs.len(), 15);
    }

    #[test]
    fn legs_are_read_checked_and_written_back() {
        let c = humanoid();
        let bvh = mixamo();
        let joints = "[joints]\nroot = \"mixamorig:Hips\"\nright_hip = \"mixamorig:RightUpLeg\"\nright_knee = \"mixamorig:RightLeg\"\nright_ankle = \"mixamorig:RightFoot\"\nleft_hip = \"mixamorig:LeftUpLeg\"\nleft_knee = \"mixamorig:LeftLeg\"\nleft_ankle = \"mixamorig:LeftFoot\"\n";
        let legs = "\n[legs]\nright = [\"right_hip\", \"right_knee\", \"right_ankle\"]\nleft = [\"left_hip\", \"left_knee\", \"left_ankle\"]\n";
        let map = JointMap::parse(&format!("{joints}{legs}"), "m.toml", &c, &bvh).unwrap();
        let hip = c.joint_index("right_hip").unwrap();
        assert_eq!(map.legs.map(|l| l[0][0]), Some(hip));
        assert_eq!(map.leg_joints(&c, "m.toml").unwrap()[0][0], hip);
        assert!(
            map.to_toml(&c, &bvh).ends_with(legs),
            "{}",
            map.to_toml(&c, &bvh)
        );
        // A leg naming a joint the character lacks, by its field.
        let bad = legs.replace("\"left_knee\"", "\"left_shin\"");
        let err = JointMap::parse(&format!("{joints}{bad}"), "m.toml", &c, &bvh).unwrap_err();
        assert!(
            err.to_string().contains("legs.left[1]") && err.to_string().contains("left_shin"),
            "{err}"
        );
        // A leg joint the map leaves unmapped is refused like the humanoid's.
        let unmapped = joints.replace("left_knee = \"mixamorig:LeftLeg\"\n", "");
        let err = JointMap::parse(&format!("{unmapped}{legs}"), "m.toml", &c, &bvh).unwrap_err();
        assert!(
            err.to_string().contains("'left_knee' must be mapped"),
            "{err}"
        );
    }
}
