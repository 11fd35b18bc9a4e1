//! Retargeting keeps the feet flat on a skeleton whose foot ends in an End Site with no toe
//! joint, pointing down along the shin (the bone direction says nothing about which way the
//! foot lies). The take is built here: a squat whose feet stay flat and still on the ground
//! by construction (the ankle undoes the hip's and knee's rotation exactly), so the
//! retargeted character's feet must be flat (pitch in contact near 0) and on the ground
//! (lowest point in contact within 3 cm). Three files of the same motion: 3 rotation channels
//! per joint in centimetres (Z Y X), 6 channels per joint, and X Y Z order in millimetres.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

use std::fmt::Write as _;

use glam::{EulerRot, Quat, Vec3};
use motion::mocap::bvh::Bvh;
use motion::mocap::retarget::{JointMap, RetargetOptions, Transfer, retarget};

/// One joint of the synthetic skeleton: name, parent, offset (m, BVH axes: y up, facing +z,
/// +x the skeleton's left), and an End Site offset for leaves.
struct J {
    name: &'static str,
    parent: Option<usize>,
    offset_m: Vec3,
    end_m: Option<Vec3>,
}

const THIGH_M: f32 = 0.42;

fn skeleton() -> Vec<J> {
    let j = |name, parent, offset_m: Vec3, end_m| J {
        name,
        parent,
        offset_m,
        end_m,
    };
    let down = |m: f32| Vec3::new(0.0, -m, 0.0);
    vec![
        j("Hips", None, Vec3::ZERO, None),
        j("LeftUpLeg", Some(0), Vec3::new(0.1, -0.05, 0.0), None),
        j("LeftLeg", Some(1), down(THIGH_M), None),
        // The foot: no toe joint, its End Site straight down.
        j("LeftFoot", Some(2), down(THIGH_M), Some(down(0.08))),
        j("RightUpLeg", Some(0), Vec3::new(-0.1, -0.05, 0.0), None),
        j("RightLeg", Some(4), down(THIGH_M), None),
        j("RightFoot", Some(5), down(THIGH_M), Some(down(0.08))),
        j("Spine", Some(0), Vec3::new(0.0, 0.1, 0.0), None),
        j("Spine1", Some(7), Vec3::new(0.0, 0.12, 0.0), None),
        j("Spine2", Some(8), Vec3::new(0.0, 0.12, 0.0), None),
        j("Neck", Some(9), Vec3::new(0.0, 0.1, 0.0), None),
        j(
            "Head",
            Some(10),
            Vec3::new(0.0, 0.1, 0.0),
            Some(Vec3::new(0.0, 0.15, 0.0)),
        ),
        j("LeftArm", Some(9), Vec3::new(0.18, 0.05, 0.0), None),
        j("LeftForeArm", Some(12), down(0.28), None),
        j("LeftHand", Some(13), down(0.25), Some(down(0.1))),
        j("RightArm", Some(9), Vec3::new(-0.18, 0.05, 0.0), None),
        j("RightForeArm", Some(15), down(0.28), None),
        j("RightHand", Some(16), down(0.25), Some(down(0.1))),
    ]
}

/// Local rotations of frame `t` (s): a squat of depth `theta` with the legs spread by a
/// little abduction and the spine twisting, so that the rotation order matters; each ankle
/// undoes its leg's rotation so the foot stays flat. Also the root height (m).
fn pose(t: f32, skel: &[J]) -> (f32, Vec<Quat>) {
    let theta = 0.5 * (1.0 - (std::f32::consts::TAU * t / 2.0).cos()) * 0.5;
    let mut local = vec![Quat::IDENTITY; skel.len()];
    for (hip, side) in [(1usize, 1.0f32), (4, -1.0)] {
        // Thigh forward (about x; +z is forward, so a negative angle), a little outwards.
        local[hip] = Quat::from_rotation_z(side * 0.08) * Quat::from_rotation_x(-theta);
        local[hip + 1] = Quat::from_rotation_x(2.0 * theta);
        local[hip + 2] = (local[hip] * local[hip + 1]).inverse();
    }
    local[8] = Quat::from_rotation_y(0.3 * (std::f32::consts::TAU * t / 2.0).sin())
        * Quat::from_rotation_x(0.1);
    // Thigh and shin of equal length keep the feet under the hips: the root drops by
    // 2 L (1 - cos theta) (the abduction's small drop aside).
    let root_y = 0.05 + 2.0 * THIGH_M + 0.08 - 2.0 * THIGH_M * (1.0 - theta.cos());
    (root_y, local)
}

/// The take as BVH text: `per_m` file units per metre, `order` the rotation channel order
/// (e.g. "ZYX"), `six` for 6 channels on every joint.
fn bvh_text(per_m: f32, order: &str, six: bool) -> String {
    let skel = skeleton();
    let rot_channels: Vec<String> = order.chars().map(|c| format!("{c}rotation")).collect();
    let euler = match order {
        "ZYX" => EulerRot::ZYX,
        "XYZ" => EulerRot::XYZ,
        other => panic!("order {other}"),
    };
    let mut s = String::from("HIERARCHY\n");
    fn write(
        s: &mut String,
        skel: &[J],
        i: usize,
        depth: usize,
        per_m: f32,
        rot: &[String],
        six: bool,
    ) {
        let pad = "\t".repeat(depth);
        let j = &skel[i];
        let kind = if j.parent.is_none() { "ROOT" } else { "JOINT" };
        let o = j.offset_m * per_m;
        let _ = writeln!(
            s,
            "{pad}{kind} {}\n{pad}{{\n{pad}\tOFFSET {} {} {}",
            j.name, o.x, o.y, o.z
        );
        let n = if six || j.parent.is_none() { 6 } else { 3 };
        let pos = if n == 6 {
            "Xposition Yposition Zposition "
        } else {
            ""
        };
        let _ = writeln!(s, "{pad}\tCHANNELS {n} {pos}{}", rot.join(" "));
        for (c, child) in skel.iter().enumerate() {
            if child.parent == Some(i) {
                write(s, skel, c, depth + 1, per_m, rot, six);
            }
        }
        if let Some(e) = j.end_m {
            let e = e * per_m;
            let _ = writeln!(
                s,
                "{pad}\tEnd Site\n{pad}\t{{\n{pad}\t\tOFFSET {} {} {}\n{pad}\t}}",
                e.x, e.y, e.z
            );
        }
        let _ = writeln!(s, "{pad}}}");
    }
    write(&mut s, &skel, 0, 0, per_m, &rot_channels, six);
    let fps = 60;
    let frames = 2 * fps + 1;
    let _ = writeln!(
        s,
        "MOTION\nFrames: {frames}\nFrame Time: {}",
        1.0 / f64::from(fps)
    );
    // The hierarchy lists joints depth first; the skeleton's order is already that.
    for f in 0..frames {
        let (root_y, local) = pose(f as f32 / fps as f32, &skel);
        let mut line = Vec::new();
        for (i, q) in local.iter().enumerate() {
            if i == 0 {
                line.extend([0.0, root_y * per_m, 0.0]);
            } else if six {
                // Position channels add to the offset: zero keeps the skeleton's shape.
                line.extend([0.0, 0.0, 0.0]);
            }
            let (a, b, c) = q.to_euler(euler);
            line.extend([a, b, c].map(f32::to_degrees));
        }
        let text: Vec<String> = line.iter().map(|v| format!("{v:.5}")).collect();
        let _ = writeln!(s, "{}", text.join(" "));
    }
    s
}

fn humanoid() -> motion::Character {
    motion::character_toml::load(&test_data::repo_root().join("data/characters/humanoid3d.toml"))
        .unwrap()
}

#[test]
fn feet_stay_flat_when_the_foot_bone_points_down_the_shin() {
    let c = humanoid();
    for (what, per_m, order, six) in [
        ("3 channels, cm, Z Y X", 100.0, "ZYX", false),
        ("6 channels per joint, cm, Z Y X", 100.0, "ZYX", true),
        ("3 channels, mm, X Y Z", 1000.0, "XYZ", false),
    ] {
        let text = bvh_text(per_m, order, six);
        let bvh = Bvh::parse(&text, what).unwrap();
        // Our reader's own kinematics see the feet flat: the ankle undoes the leg.
        let mut world = Vec::new();
        bvh.world_transforms(30, &mut world);
        let foot = bvh.joint_index("LeftFoot").unwrap();
        assert!(
            world[foot].rotation.angle_between(Quat::IDENTITY) < 1e-3,
            "{what}"
        );
        let map = JointMap::auto(&c, &bvh).unwrap();
        let out = retarget(&c, &bvh, &map, &RetargetOptions::default()).unwrap();
        for e in &out.report.joint_errors {
            if e.joint.ends_with("ankle") {
                assert_eq!(e.transfer, Transfer::RestRelative, "{what}: {}", e.joint);
            }
            // Fixed joints (the wrists) have no figure.
            assert!(!e.joint.ends_with("wrist"), "{what}: {}", e.joint);
        }
        for f in &out.report.feet {
            // Always on the ground (a squat), flat, and at the ground.
            assert!(
                f.contact_fraction > 0.9,
                "{what}: {} in contact {}",
                f.joint,
                f.contact_fraction
            );
            let pitch = f.contact_pitch_mean_deg.unwrap();
            assert!(
                pitch < 2.0,
                "{what}: {} pitch {pitch} deg in contact",
                f.joint
            );
            assert!(
                f.contact_pitch_max_deg.unwrap() < 20.0,
                "{what}: {}",
                f.joint
            );
            let h = f.contact_height_mean_m.unwrap();
            assert!(
                h.abs() < 0.03 && f.lowest_m.abs() < 0.03,
                "{what}: {} at {h} m",
                f.joint
            );
        }
        let report = out.report.to_string();
        println!("{what}:\n{report}");
        assert!(!report.contains("WARNING"), "{what}:\n{report}");
        assert!(report.contains("pitch in contact"), "{report}");
    }
}
