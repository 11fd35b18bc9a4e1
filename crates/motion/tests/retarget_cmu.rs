//! Retargeting the shared data set's bvh/cmu_131_01_walk.bvh (CMU subject 131, a walk; y up, CMU
//! length units) onto the humanoid with the guessed joint map, checked by measurable
//! properties: feet within 3 cm of the ground at their lowest, the root advancing in the
//! direction the character faces, small bone-direction errors on the spherical joints, and the
//! metre-scaled copy of the take giving the same clip.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use motion::mocap::bvh::Bvh;
use motion::mocap::retarget::{JointMap, RetargetOptions, retarget};
use motion::{JointKind, Kinematics};

#[test]
fn cmu_walk_retargets_onto_the_humanoid() {
    let Some(shared) = common::shared_data("cmu_walk_retargets_onto_the_humanoid") else {
        return;
    };
    let c = common::humanoid();
    let bvh = Bvh::load(&shared.join("bvh/cmu_131_01_walk.bvh")).unwrap();
    assert_eq!(bvh.frames.len(), 994);
    assert!((bvh.frame_time_secs - 0.0083333).abs() < 1e-9);
    let map = JointMap::auto(&c, &bvh).unwrap();
    // The plain CMU names of this take: every humanoid joint finds its counterpart.
    assert_eq!(map.pairs.len(), 15);
    let name = |j: &str| {
        bvh.joints[map.bvh_joint(c.joint_index(j).unwrap()).unwrap()]
            .name
            .as_str()
    };
    assert_eq!(name("root"), "Hips");
    assert_eq!(name("right_knee"), "RightKnee");
    assert_eq!(name("left_shoulder"), "LeftShoulder");

    let out = retarget(&c, &bvh, &map, &RetargetOptions::default()).unwrap();
    let clip = &out.clip;
    // 994 frames at 1/120 s = 8.2667 s, resampled at 30 Hz → 249 frames.
    assert_eq!(clip.num_frames(), 249);

    // Feet: each foot's lowest point over the take within 3 cm of the ground.
    for foot in &out.report.feet {
        assert!(
            foot.lowest_m.abs() <= 0.03,
            "{} lowest at {} m",
            foot.joint,
            foot.lowest_m
        );
        assert!(
            foot.contact_fraction > 0.2,
            "{} is in contact only {:.0}% of the time",
            foot.joint,
            foot.contact_fraction * 100.0
        );
    }
    assert!(
        out.report.penetration_m < 0.03,
        "penetration {}",
        out.report.penetration_m
    );

    // The root advances along the direction the character faces at the start (+x after
    // alignment), at a walking pace.
    let first = clip.frames()[0].root_pos_m;
    let last = clip.frames().last().unwrap().root_pos_m;
    let facing = clip.frames()[0].root_rot * glam::Vec3::X;
    let advance = (last - first).dot(glam::Vec3::new(facing.x, 0.0, facing.z).normalize_or_zero());
    assert!(
        advance > 1.5,
        "the root advanced only {advance} m along its facing"
    );
    assert!(first.x.abs() < 1e-5 && first.z.abs() < 1e-5);
    // Standing height: the root is about a leg length above the ground (0.83 m leg + foot).
    assert!((0.75..1.0).contains(&first.y), "root height {}", first.y);

    // Bone directions: exact up to rounding for spherical joints, the knees and elbows lose
    // only the part of their rotation that is not about the hinge.
    for e in &out.report.joint_errors {
        let kind = c.joints[c.joint_index(&e.joint).unwrap()].kind;
        let limit = if kind == JointKind::Revolute {
            35.0
        } else {
            1.0
        };
        assert!(
            e.mean_deg < limit && e.mean_deg.is_finite(),
            "{} mean error {} deg",
            e.joint,
            e.mean_deg
        );
    }

    // The same take stored in metres gives the same clip (scale is found from the legs).
    let scaled = Bvh::load(&shared.join("bvh/cmu_131_01_walk_scaled.bvh")).unwrap();
    let map2 = JointMap::auto(&c, &scaled).unwrap();
    let out2 = retarget(&c, &scaled, &map2, &RetargetOptions::default()).unwrap();
    let mut k = (Kinematics::new(&c), Kinematics::new(&c));
    for (a, b) in clip.frames().iter().zip(out2.clip.frames()).step_by(20) {
        k.0.compute(&c, a);
        k.1.compute(&c, b);
        for (x, y) in k.0.world_from_body.iter().zip(&k.1.world_from_body) {
            assert!((x.translation - y.translation).length() < 2e-3);
        }
    }
}
