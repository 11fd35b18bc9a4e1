//! Retargeting the shared data set's bvh/cmu_131_01_walk.bvh (CMU subject 131, a walk) onto
//! the imported CMU humanoid (data/characters/humanoid_cmu.toml) with its committed joint map
//! (data/characters/humanoid_cmu_bvh_map.toml), whose legs the map names. Each body of three
//! hinges (femurs, the spine's three bodies, the neck's two, the head) is a chain of revolute
//! joints with massless links, solved together: three independent axes reach any rotation,
//! so its bone follows the take's to within a degree (by the retarget's own report), inside
//! the joints' limits, with no jump between frames (no Euler flip); the feet reach the
//! ground and the walk moves forward (+x).
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use motion::mocap::bvh::Bvh;
use motion::mocap::retarget::{JointMap, RetargetOptions, retarget};
use motion::{JointCoord, JointKind};

/// The shipped CMU humanoid, the shared data set's take and the shipped joint map.
fn cmu_character_take_and_map(shared: &std::path::Path) -> (motion::Character, Bvh, JointMap) {
    let root = common::repo_root();
    let c = motion::character_toml::load(&root.join("data/characters/humanoid_cmu.toml")).unwrap();
    let bvh = Bvh::load(&shared.join("bvh/cmu_131_01_walk.bvh")).unwrap();
    let map = JointMap::load(
        &root.join("data/characters/humanoid_cmu_bvh_map.toml"),
        &c,
        &bvh,
    )
    .unwrap();
    (c, bvh, map)
}

#[test]
fn cmu_walk_drives_the_imported_cmu_humanoid_through_its_hinge_chains() {
    let test = "cmu_walk_drives_the_imported_cmu_humanoid_through_its_hinge_chains";
    let Some(shared) = common::shared_data(test) else {
        return;
    };
    let (c, bvh, map) = cmu_character_take_and_map(&shared);
    let out = retarget(&c, &bvh, &map, &RetargetOptions::default()).unwrap();
    let error = |name: &str| {
        out.report
            .joint_errors
            .iter()
            .find(|e| e.joint == name)
            .unwrap_or_else(|| panic!("no figure for {name}"))
    };
    for name in [
        "lfemur",
        "rfemur",
        "lowerback",
        "upperback",
        "lowerneck",
        "upperneck",
        "head",
    ] {
        let e = error(name);
        assert!(
            e.mean_deg < 0.5 && e.max_deg < 1.0,
            "{name}: mean {} max {} deg",
            e.mean_deg,
            e.max_deg
        );
    }
    // The knees, one hinge each, keep the take's bend.
    for name in ["ltibia", "rtibia"] {
        assert!(error(name).mean_deg < 0.5, "{name}: {:?}", error(name));
    }
    // The chains of three hinges and the feet's of two: every angle inside its limits and
    // never jumping a radian between frames (an Euler flip jumps about π; the take's fastest
    // joint, the right knee, turns 0.52 rad in one 1/30 s frame, as on DeepMimic's humanoid).
    // The hands' and thumbs' chains of two hinges give the closest rotation they can to a
    // three-degree turn, and the best fit changes branch now and then (their report errors
    // are 4-50 degrees); they are left out here.
    let frames = out.clip.frames();
    let chained = [
        "lfemur",
        "rfemur",
        "lfoot",
        "rfoot",
        "lowerback",
        "upperback",
        "thorax",
        "lowerneck",
        "upperneck",
        "head",
        "lhumerus",
        "rhumerus",
    ];
    for name in chained {
        let mut j = c.joint_index(name).unwrap();
        loop {
            let joint = &c.joints[j];
            assert_eq!(joint.kind, JointKind::Revolute, "{}", joint.name);
            let angle = |f: usize| match frames[f].joints[j] {
                JointCoord::Angle(a) => a,
                other => panic!("{}: {other:?}", joint.name),
            };
            for f in 0..frames.len() {
                if let Some([lo, hi]) = joint.limits_rad.first().copied() {
                    let a = angle(f);
                    assert!(
                        a >= lo - 1e-6 && a <= hi + 1e-6,
                        "{} frame {f}: {a} outside [{lo}, {hi}]",
                        joint.name
                    );
                }
                if f > 0 {
                    let step = (angle(f) - angle(f - 1)).abs();
                    assert!(step < 1.0, "{} frame {f}: jumps {step} rad", joint.name);
                }
            }
            match joint.parent {
                Some(p) if c.bodies[p].shapes.is_empty() => j = p,
                _ => break,
            }
        }
    }
    for foot in &out.report.feet {
        assert!(foot.lowest_m.abs() <= 0.03, "{foot:?}");
    }
    // Forward is +x: the take walks slowly, 2.6 m over its 8.3 s on DeepMimic's humanoid
    // too (retarget_cmu.rs asks for 1.5 m there).
    let last = &frames[frames.len() - 1];
    let walked = last.root_pos_m.x - frames[0].root_pos_m.x;
    assert!(walked > 1.5, "walked {walked} m");
}

/// data/motions/humanoid_cmu_walk.txt is the take's cycle as the command in
/// data/motions/README.md makes it (the retarget of 4.567-5.767 s, wrapped, its loop closed),
/// and the closed cycle's last frame is its first but for where it stands and the root's tilt.
#[test]
fn the_shipped_cmu_walk_cycle_is_the_retarget_with_its_loop_closed() {
    let test = "the_shipped_cmu_walk_cycle_is_the_retarget_with_its_loop_closed";
    let Some(shared) = common::shared_data(test) else {
        return;
    };
    let root = common::repo_root();
    let (c, bvh, map) = cmu_character_take_and_map(&shared);
    let opts = RetargetOptions {
        start_secs: 4.567,
        end_secs: Some(5.767),
        loop_mode: motion::LoopMode::Wrap,
        ..RetargetOptions::default()
    };
    let out = retarget(&c, &bvh, &map, &opts).unwrap();
    let (closed, seam) = motion::mocap::loop_close::close_loop(&out.clip).unwrap();
    assert!(seam.heading_rad.abs() > 0.05, "{seam:?}");
    let shipped =
        motion::deepmimic::load_clip(&root.join("data/motions/humanoid_cmu_walk.txt"), &c).unwrap();
    assert_eq!(shipped.num_frames(), closed.num_frames());
    let mut k = motion::Kinematics::new(&c);
    let mut want = motion::Kinematics::new(&c);
    for (a, b) in shipped.frames().iter().zip(closed.frames()) {
        k.compute(&c, a);
        want.compute(&c, b);
        for (p, q) in k.world_from_joint.iter().zip(&want.world_from_joint) {
            assert!((p.translation - q.translation).length() < 1e-4);
        }
    }
    // Closed: the last frame's joints and heading are the first's.
    let (first, last) = (
        &shipped.frames()[0],
        &shipped.frames()[shipped.num_frames() - 1],
    );
    for (a, b) in first.joints.iter().zip(&last.joints) {
        if let (JointCoord::Angle(x), JointCoord::Angle(y)) = (a, b) {
            assert!((x - y).abs() < 1e-4, "{x} vs {y}");
        }
    }
    let heading = motion::math::wrap_angle(
        motion::math::heading_rad(last.root_rot) - motion::math::heading_rad(first.root_rot),
    );
    assert!(heading.abs() < 1e-4, "{heading}");
}
