//! Our TOML humanoid against DeepMimic's own character + controller JSON, field by field, and
//! the published figures (spec §1.3: 15 joints, 43 pose numbers, 34 DoF, 45 kg).
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use motion::{JointKind, character_toml, deepmimic};

#[test]
fn humanoid_toml_has_the_published_figures() {
    let c = common::humanoid();
    assert_eq!(c.num_joints(), 15);
    assert_eq!(c.pose_dim(), 43);
    assert_eq!(c.frame_len(), 44);
    assert_eq!(c.dof(), 34);
    assert!((c.total_mass_kg() - 45.0).abs() < 1e-4);
    // DiffWeights sum to 4.8 (spec §1.3), so the root's normalised weight is 1/4.8 = 0.2083.
    let w = c.pose_weights_normalized();
    assert!((w[0] - 1.0 / 4.8).abs() < 1e-6);
    assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6);
    let kinds: Vec<JointKind> = c.joints.iter().map(|j| j.kind).collect();
    assert_eq!(
        kinds.iter().filter(|k| **k == JointKind::Spherical).count(),
        8
    );
    assert_eq!(
        kinds.iter().filter(|k| **k == JointKind::Revolute).count(),
        4
    );
    assert_eq!(kinds.iter().filter(|k| **k == JointKind::Fixed).count(), 2);
    // The feet are the ankles (end effectors nearest the ground), not the wrists.
    let feet: Vec<&str> = motion::kinematics::foot_joints(&c)
        .iter()
        .map(|&j| c.joints[j].name.as_str())
        .collect();
    assert_eq!(feet, ["right_ankle", "left_ankle"]);
}

#[test]
fn humanoid_toml_equals_deepmimic_json_field_by_field() {
    let Some(shared) = common::shared_data("humanoid_toml_equals_deepmimic_json_field_by_field")
    else {
        return;
    };
    let dm = deepmimic::load_character(
        &shared.join("deepmimic/characters/humanoid3d.txt"),
        &shared.join("deepmimic/controllers/humanoid3d_phase_rot_ctrl.txt"),
    )
    .unwrap();
    let ours = common::humanoid();
    assert_eq!(ours.name, dm.name);
    assert_eq!(ours.joints.len(), dm.joints.len());
    for (a, b) in ours.joints.iter().zip(&dm.joints) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.kind, b.kind, "{}", a.name);
        assert_eq!(a.parent, b.parent, "{}", a.name);
        assert_eq!(a.offset_m, b.offset_m, "{}", a.name);
        assert_eq!(a.limits_rad, b.limits_rad, "{}", a.name);
        assert_eq!(a.torque_limit_nm, b.torque_limit_nm, "{}", a.name);
        assert_eq!(a.pose_weight, b.pose_weight, "{}", a.name);
        assert_eq!(a.end_effector, b.end_effector, "{}", a.name);
        assert_eq!(a.kp_nm_per_rad, b.kp_nm_per_rad, "{}", a.name);
        assert_eq!(a.kd_nm_s_per_rad, b.kd_nm_s_per_rad, "{}", a.name);
    }
    for ((a, b), j) in ours.bodies.iter().zip(&dm.bodies).zip(&ours.joints) {
        assert_eq!(a.shapes, b.shapes, "{}", j.name);
        assert_eq!(a.offset_m, b.offset_m, "{}", j.name);
        assert_eq!(a.mass_kg, b.mass_kg, "{}", j.name);
        assert_eq!(a.fall_contact, b.fall_contact, "{}", j.name);
        assert_eq!(a.color_rgba, b.color_rgba, "{}", j.name);
    }
    assert_eq!(ours.mirror_pairs, dm.mirror_pairs);
    assert_eq!(ours, dm);
    // The v2018 controller lists its mirror joints explicitly; they agree with the names.
    let v2018 = deepmimic::load_character(
        &shared.join("deepmimic/characters/humanoid3d.txt"),
        &shared.join("deepmimic/controllers/humanoid3d_ctrl_v2018.txt"),
    )
    .unwrap();
    assert_eq!(v2018, dm);
}

#[test]
fn toml_writer_round_trips() {
    let c = common::humanoid();
    let text = character_toml::to_toml_string(&c).unwrap();
    let back = character_toml::parse(&text, "written").unwrap();
    assert_eq!(back, c);
}

#[test]
fn toml_errors_name_the_line_and_field() {
    let text = std::fs::read_to_string(common::repo_root().join("data/characters/humanoid3d.toml"))
        .unwrap();
    let bad = text.replacen("mass_kg = 6.0", "mass = 6.0", 1);
    let err = character_toml::parse(&bad, "h.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("h.toml:") && err.contains("unknown field `mass`"),
        "{err}"
    );
    let line = text
        .lines()
        .position(|l| l.contains("mass_kg = 6.0"))
        .unwrap()
        + 1;
    assert!(err.starts_with(&format!("h.toml:{line}:")), "{err}");
    let bad = text.replacen("mass_kg = 14.0", "mass_kg = -14.0", 1);
    let err = character_toml::parse(&bad, "h.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("joints[1] (chest).body.mass_kg") && err.contains("positive mass"),
        "{err}"
    );
}
