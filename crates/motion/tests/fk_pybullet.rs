//! Forward kinematics of walk frame 0 against PyBullet 3.2.7 on its humanoid.urdf (the
//! DeepMimic port), generated once by scripts/gen_pybullet_fk.py into
//! tests/fixtures/pybullet_fk_walk.json. Tolerance 1e-4 m (PyBullet's own float32 noise is
//! about 5e-8).
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use glam::Vec3;
use motion::{Kinematics, deepmimic};

#[test]
fn fk_of_walk_frame_0_matches_pybullet() {
    let reference = common::fixture("pybullet_fk_walk.json");
    let c = common::humanoid();
    // The fixture carries the frame's 44 numbers, so the test does not need the shared data set.
    let values: Vec<String> = reference["frame_values"]
        .as_array()
        .unwrap()
        .iter()
        .map(ToString::to_string)
        .collect();
    let text = format!(
        "{{\"Loop\": \"wrap\", \"Frames\": [[{0}], [{0}]]}}",
        values.join(",")
    );
    let clip = deepmimic::parse_clip(&text, "frame 0", &c).unwrap();
    let pose = clip.frames()[0].clone();

    // The velocity input: DeepMimic's 43-slot layout (root lin 3, root ang 3 + pad,
    // spherical 3 + pad, revolute 1).
    let v43: Vec<f32> = reference["velocity_input_43"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap() as f32)
        .collect();
    let mut vel = motion::PoseVel::zero(&c);
    vel.root_lin_m_per_s = Vec3::new(v43[0], v43[1], v43[2]);
    vel.root_ang_rad_per_s = Vec3::new(v43[3], v43[4], v43[5]);
    let mut k = 7;
    for r in vel.joints.iter_mut().skip(1) {
        match r {
            motion::JointRate::Angular(w) => {
                *w = Vec3::new(v43[k], v43[k + 1], v43[k + 2]);
                k += 4;
            }
            motion::JointRate::Angle(a) => {
                *a = v43[k];
                k += 1;
            }
            motion::JointRate::None => {}
        }
    }
    assert_eq!(k, 43);

    let mut fk = Kinematics::new(&c);
    fk.compute_with_vel(&c, &pose, &vel);
    for (j, r) in reference["joints"].as_array().unwrap().iter().enumerate() {
        let name = r["name"].as_str().unwrap();
        assert_eq!(name, c.joints[j].name);
        let d = (fk.world_from_joint[j].translation - common::v3(&r["joint_pos_m"])).length();
        assert!(d < 1e-4, "{name} joint position off by {d} m");
        let d = common::rot_dist(
            fk.world_from_joint[j].rotation,
            common::quat_wxyz(&r["joint_rot_wxyz"]),
        );
        assert!(d < 1e-4, "{name} joint rotation off by {d} rad");
        let d = (fk.world_from_body[j].translation - common::v3(&r["body_com_m"])).length();
        assert!(d < 1e-4, "{name} body position off by {d} m");
        let d = (fk.body_lin_vel_m_per_s[j] - common::v3(&r["body_lin_vel_m_per_s"])).length();
        assert!(d < 1e-4, "{name} body linear velocity off by {d} m/s");
        let d = (fk.ang_vel_rad_per_s[j] - common::v3(&r["body_ang_vel_rad_per_s"])).length();
        assert!(d < 1e-4, "{name} body angular velocity off by {d} rad/s");
    }
    assert!((c.total_mass_kg() - reference["total_mass_kg"].as_f64().unwrap() as f32).abs() < 1e-4);
    assert!((fk.com_m(&c) - common::v3(&reference["com_m"])).length() < 1e-4);
    assert!((fk.com_vel_m_per_s(&c) - common::v3(&reference["com_vel_m_per_s"])).length() < 1e-4);
}
