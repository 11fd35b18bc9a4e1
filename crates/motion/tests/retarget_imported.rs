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

#[test]
fn cmu_walk_drives_the_imported_cmu_humanoid_through_its_hinge_chains() {
    let test = "cmu_walk_drives_the_imported_cmu_humanoid_through_its_hinge_chains";
    let Some(shared) = common::shared_data(test) else {
        return;
    };
    let root = common::repo_root();
    let c = motion::character_toml::load(&root.join("data/characters/humanoid_cmu.toml")).unwrap();
    let bvh = Bvh::load(&shared.join("bvh/cmu_131_01_walk.bvh")).unwrap();
    let map = JointMap::load(
        &root.join("data/characters/humanoid_cmu_bvh_map.toml"),
        &c,
        &bvh,
    )
    .unwrap();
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
