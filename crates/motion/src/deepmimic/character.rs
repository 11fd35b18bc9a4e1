//! Reader for DeepMimic's character JSON (`Skeleton.Joints`, `BodyDefs`, `DrawShapeDefs`) plus
//! its PD-controller JSON (`PDControllers` with Kp and Kd per joint).

use std::path::Path;

use glam::Vec3;
use serde::Deserialize;

use crate::character::{Body, Character, Joint, JointKind, Shape};
use crate::error::{Error, Result, read_text};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CharFile {
    #[serde(rename = "Skeleton")]
    skeleton: Skeleton,
    #[serde(rename = "BodyDefs")]
    body_defs: Vec<BodyDef>,
    /// Visual-only shapes; not part of the simulated character.
    #[serde(rename = "DrawShapeDefs", default)]
    _draw_shape_defs: serde_json::Value,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Skeleton {
    #[serde(rename = "Joints")]
    joints: Vec<JointDef>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "PascalCase")]
struct JointDef {
    #[serde(rename = "ID")]
    id: i64,
    name: String,
    #[serde(rename = "Type")]
    kind: String,
    parent: i64,
    #[serde(default)]
    attach_x: f64,
    #[serde(default)]
    attach_y: f64,
    #[serde(default)]
    attach_z: f64,
    #[serde(default)]
    attach_theta_x: f64,
    #[serde(default)]
    attach_theta_y: f64,
    #[serde(default)]
    attach_theta_z: f64,
    #[serde(default = "lim_low")]
    lim_low0: f64,
    #[serde(default = "lim_high")]
    lim_high0: f64,
    #[serde(default = "lim_low")]
    lim_low1: f64,
    #[serde(default = "lim_high")]
    lim_high1: f64,
    #[serde(default = "lim_low")]
    lim_low2: f64,
    #[serde(default = "lim_high")]
    lim_high2: f64,
    #[serde(default)]
    torque_lim: Option<f64>,
    #[serde(default)]
    force_lim: Option<f64>,
    #[serde(default)]
    is_end_effector: i64,
    #[serde(default = "one")]
    diff_weight: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "PascalCase")]
struct BodyDef {
    #[serde(rename = "ID")]
    id: i64,
    name: String,
    shape: String,
    mass: f64,
    #[serde(default = "one_i")]
    col_group: i64,
    #[serde(default)]
    enable_fall_contact: i64,
    #[serde(default)]
    attach_x: f64,
    #[serde(default)]
    attach_y: f64,
    #[serde(default)]
    attach_z: f64,
    #[serde(default)]
    attach_theta_x: f64,
    #[serde(default)]
    attach_theta_y: f64,
    #[serde(default)]
    attach_theta_z: f64,
    #[serde(default)]
    param0: f64,
    #[serde(default)]
    param1: f64,
    #[serde(default)]
    param2: f64,
    #[serde(default = "one")]
    color_r: f64,
    #[serde(default = "one")]
    color_g: f64,
    #[serde(default = "one")]
    color_b: f64,
    #[serde(default = "one")]
    color_a: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "PascalCase")]
struct ControllerFile {
    #[serde(default)]
    _update_rate: Option<f64>,
    #[serde(default)]
    query_rate: Option<f64>,
    #[serde(default)]
    enable_phase_input: Option<bool>,
    #[serde(default)]
    record_world_root_pos: Option<bool>,
    #[serde(default)]
    record_world_root_rot: Option<bool>,
    #[serde(default)]
    right_joints: Option<Vec<usize>>,
    #[serde(default)]
    left_joints: Option<Vec<usize>>,
    #[serde(rename = "PDControllers")]
    pd_controllers: Vec<PdDef>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "PascalCase")]
struct PdDef {
    #[serde(rename = "ID")]
    id: i64,
    name: String,
    kp: f64,
    kd: f64,
    #[serde(default)]
    target_theta0: f64,
    #[serde(default)]
    use_world_coord: i64,
}

fn lim_low() -> f64 {
    1.0
}
fn lim_high() -> f64 {
    0.0
}
fn one() -> f64 {
    1.0
}
fn one_i() -> i64 {
    1
}

/// Reads a DeepMimic character file and its PD-controller file.
pub fn load_character(character_path: &Path, controller_path: &Path) -> Result<Character> {
    let char_text = read_text(character_path)?;
    let ctrl_text = read_text(controller_path)?;
    parse_character(
        &char_text,
        &character_path.display().to_string(),
        &ctrl_text,
        &controller_path.display().to_string(),
    )
}

/// Parses a DeepMimic character JSON and PD-controller JSON. The `*_source` strings name the
/// inputs in errors.
pub fn parse_character(
    char_text: &str,
    char_source: &str,
    ctrl_text: &str,
    ctrl_source: &str,
) -> Result<Character> {
    let file: CharFile =
        serde_json::from_str(char_text).map_err(|e| Error::json(char_source, &e))?;
    let ctrl: ControllerFile =
        serde_json::from_str(ctrl_text).map_err(|e| Error::json(ctrl_source, &e))?;
    let bad = |field: String, msg: String| Error::invalid(char_source, field, msg);

    let joints = file
        .skeleton
        .joints
        .iter()
        .enumerate()
        .map(|(i, jd)| parse_joint(i, jd, char_source))
        .collect::<Result<Vec<_>>>()?;

    if file.body_defs.len() != joints.len() {
        return Err(bad(
            "BodyDefs".into(),
            format!(
                "expected one body per joint ({}), found {}",
                joints.len(),
                file.body_defs.len()
            ),
        ));
    }
    let bodies = file
        .body_defs
        .iter()
        .enumerate()
        .map(|(i, bd)| parse_body(i, bd, char_source))
        .collect::<Result<Vec<_>>>()?;

    let mut joints = joints;
    let mirror_pairs = apply_controller(&ctrl, ctrl_source, &mut joints)?;

    let name = Path::new(char_source).file_stem().map_or_else(
        || "character".to_owned(),
        |s| s.to_string_lossy().into_owned(),
    );
    let character = Character {
        name,
        joints,
        bodies,
        mirror_pairs,
        contact_exclusions: Vec::new(),
    };
    character.validate(char_source)?;
    Ok(character)
}

/// Joint `i` of the skeleton (its PD gains are set from the controller file afterwards).
fn parse_joint(i: usize, jd: &JointDef, char_source: &str) -> Result<Joint> {
    let bad = |field: String, msg: String| Error::invalid(char_source, field, msg);
    let at = format!("Skeleton.Joints[{i}] ({})", jd.name);
    if jd.id != i as i64 {
        return Err(bad(
            format!("{at}.ID"),
            format!(
                "expected ID {i} (joints are listed in ID order), found {}",
                jd.id
            ),
        ));
    }
    let kind = match jd.kind.as_str() {
        "none" => JointKind::Free,
        "spherical" => JointKind::Spherical,
        "revolute" => JointKind::Revolute,
        "fixed" => JointKind::Fixed,
        "prismatic" | "planar" => {
            return Err(bad(
                format!("{at}.Type"),
                format!(
                    "joint type '{}' is not supported (only none, spherical, revolute, fixed)",
                    jd.kind
                ),
            ));
        }
        other => {
            return Err(bad(
                format!("{at}.Type"),
                format!(
                    "unknown joint type '{other}'; expected none, spherical, revolute or fixed"
                ),
            ));
        }
    };
    if [jd.attach_theta_x, jd.attach_theta_y, jd.attach_theta_z]
        .iter()
        .any(|&t| t != 0.0)
    {
        return Err(bad(
            format!("{at}.AttachTheta*"),
            "rotated joint frames are not supported (AttachTheta must be 0)".into(),
        ));
    }
    if jd
        .force_lim
        .is_some_and(|f| f.is_finite() && !matches!(kind, JointKind::Free | JointKind::Fixed))
    {
        return Err(bad(
            format!("{at}.ForceLim"),
            "ForceLim applies to prismatic/planar joints, which are not supported".into(),
        ));
    }
    let parent = match (jd.parent, i) {
        (-1, 0) => None,
        (p, _) if p >= 0 && (p as usize) < i => Some(p as usize),
        (p, _) => {
            return Err(bad(
                format!("{at}.Parent"),
                format!("parent {p} must be -1 for joint 0 and an earlier joint's ID otherwise"),
            ));
        }
    };
    let pairs = [
        [jd.lim_low0, jd.lim_high0],
        [jd.lim_low1, jd.lim_high1],
        [jd.lim_low2, jd.lim_high2],
    ];
    let limits_rad: Vec<[f32; 2]> = match kind {
        JointKind::Revolute if jd.lim_low0 <= jd.lim_high0 => {
            vec![[jd.lim_low0 as f32, jd.lim_high0 as f32]]
        }
        JointKind::Spherical => {
            let valid = pairs.iter().filter(|[l, h]| l <= h).count();
            match valid {
                3 => pairs.iter().map(|&[l, h]| [l as f32, h as f32]).collect(),
                0 => Vec::new(),
                _ => {
                    return Err(bad(
                        format!("{at}.LimLow*/LimHigh*"),
                        "a spherical joint needs limits on all three axes or on none".into(),
                    ));
                }
            }
        }
        _ => Vec::new(),
    };
    let torque_limit_nm = match kind {
        JointKind::Free | JointKind::Fixed => None,
        _ => jd.torque_lim.filter(|t| t.is_finite()).map(|t| t as f32),
    };
    let offset_m = if i == 0 {
        Vec3::ZERO
    } else {
        Vec3::new(jd.attach_x as f32, jd.attach_y as f32, jd.attach_z as f32)
    };
    Ok(Joint {
        name: jd.name.clone(),
        kind,
        parent,
        offset_m,
        axis: Vec3::Z,
        limits_rad,
        torque_limit_nm,
        pose_weight: jd.diff_weight as f32,
        end_effector: jd.is_end_effector != 0,
        kp_nm_per_rad: 0.0,
        kd_nm_s_per_rad: 0.0,
        passive_stiffness_nm_per_rad: 0.0,
        armature_kg_m2: 0.0,
    })
}

/// Body `i` of the character file.
fn parse_body(i: usize, bd: &BodyDef, char_source: &str) -> Result<Body> {
    let bad = |field: String, msg: String| Error::invalid(char_source, field, msg);
    let at = format!("BodyDefs[{i}] ({})", bd.name);
    if bd.id != i as i64 {
        return Err(bad(
            format!("{at}.ID"),
            format!("expected ID {i}, found {}", bd.id),
        ));
    }
    if [bd.attach_theta_x, bd.attach_theta_y, bd.attach_theta_z]
        .iter()
        .any(|&t| t != 0.0)
    {
        return Err(bad(
            format!("{at}.AttachTheta*"),
            "rotated bodies are not supported (AttachTheta must be 0)".into(),
        ));
    }
    if bd.col_group != 1 && bd.col_group != -1 {
        return Err(bad(
            format!("{at}.ColGroup"),
            format!(
                "only ColGroup 1 or -1 (collide with everything) is supported, found {}",
                bd.col_group
            ),
        ));
    }
    let shape = match bd.shape.as_str() {
        "sphere" => Shape::Sphere {
            radius_m: (bd.param0 / 2.0) as f32,
        },
        "capsule" => Shape::Capsule {
            radius_m: (bd.param0 / 2.0) as f32,
            length_m: bd.param1 as f32,
        },
        "cylinder" => Shape::Cylinder {
            radius_m: (bd.param0 / 2.0) as f32,
            length_m: bd.param1 as f32,
        },
        "box" => Shape::Box {
            size_m: Vec3::new(bd.param0 as f32, bd.param1 as f32, bd.param2 as f32),
        },
        other => {
            return Err(bad(
                format!("{at}.Shape"),
                format!("unknown shape '{other}'; expected sphere, capsule, cylinder or box"),
            ));
        }
    };
    let offset_m = Vec3::new(bd.attach_x as f32, bd.attach_y as f32, bd.attach_z as f32);
    Ok(Body {
        fall_contact: bd.enable_fall_contact != 0,
        color_rgba: [
            bd.color_r as f32,
            bd.color_g as f32,
            bd.color_b as f32,
            bd.color_a as f32,
        ],
        ..Body::single(shape, offset_m, bd.mass as f32)
    })
}

/// Sets each joint's PD gains from the controller file and returns its mirror pairs (from
/// RightJoints/LeftJoints, or from the joints' names when both are absent).
fn apply_controller(
    ctrl: &ControllerFile,
    ctrl_source: &str,
    joints: &mut [Joint],
) -> Result<Vec<(usize, usize)>> {
    let cbad = |field: String, msg: String| Error::invalid(ctrl_source, field, msg);
    if let Some(rate) = ctrl.query_rate.filter(|&r| r != 30.0) {
        return Err(cbad(
            "QueryRate".into(),
            format!(
                "only the default control rate of 30 Hz is read from controller files, found {rate}; set the rate in the run configuration"
            ),
        ));
    }
    let _ = (
        ctrl.enable_phase_input,
        ctrl.record_world_root_pos,
        ctrl.record_world_root_rot,
    );
    if ctrl.pd_controllers.len() != joints.len() {
        return Err(cbad(
            "PDControllers".into(),
            format!(
                "expected one entry per joint ({}), found {}",
                joints.len(),
                ctrl.pd_controllers.len()
            ),
        ));
    }
    for (i, pd) in ctrl.pd_controllers.iter().enumerate() {
        let at = format!("PDControllers[{i}] ({})", pd.name);
        let j = &mut joints[i];
        if pd.id != i as i64 || pd.name != j.name {
            return Err(cbad(
                at,
                format!(
                    "expected joint {i} ('{}'), found ID {} '{}'",
                    j.name, pd.id, pd.name
                ),
            ));
        }
        if pd.use_world_coord != 0 {
            return Err(cbad(
                format!("{at}.UseWorldCoord"),
                "world-frame PD targets are not supported".into(),
            ));
        }
        if pd.target_theta0 != 0.0 {
            return Err(cbad(
                format!("{at}.TargetTheta0"),
                "non-zero initial PD targets are not supported".into(),
            ));
        }
        j.kp_nm_per_rad = pd.kp as f32;
        j.kd_nm_s_per_rad = pd.kd as f32;
    }

    let mirror_pairs: Vec<(usize, usize)> = match (&ctrl.right_joints, &ctrl.left_joints) {
        (Some(r), Some(l)) if r.len() == l.len() => {
            r.iter().copied().zip(l.iter().copied()).collect()
        }
        (None, None) => Character::mirror_pairs_from_names(joints),
        _ => {
            return Err(cbad(
                "RightJoints/LeftJoints".into(),
                "both lists must be given, with the same length".into(),
            ));
        }
    };

    Ok(mirror_pairs)
}
