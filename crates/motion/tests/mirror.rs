//! Mirroring a clip left/right.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use motion::{Kinematics, deepmimic, mirror};

#[test]
fn mirrored_walk_swaps_the_sides() {
    let Some(path) = common::deepmimic_clip("mirrored_walk_swaps_the_sides", "humanoid3d_walk.txt")
    else {
        return;
    };
    let c = common::humanoid();
    let clip = deepmimic::load_clip(&path, &c).unwrap();
    let m = mirror::mirror_clip(&c, &clip).unwrap();
    let (mut a, mut b) = (Kinematics::new(&c), Kinematics::new(&c));
    let flip = |v: glam::Vec3| glam::Vec3::new(v.x, v.y, -v.z);
    for i in [0, 10, 25] {
        a.compute(&c, &clip.frames()[i]);
        b.compute(&c, &m.frames()[i]);
        for &(r, l) in &c.mirror_pairs {
            // The mirrored left foot is where the right foot was, reflected in z.
            let d = (b.world_from_body[l].translation - flip(a.world_from_body[r].translation))
                .length();
            assert!(d < 1e-5, "frame {i}: {} off by {d}", c.joints[l].name);
        }
        let d =
            (b.world_from_body[0].translation - flip(a.world_from_body[0].translation)).length();
        assert!(d < 1e-5);
    }
    // Mirroring twice gives the clip back.
    let mm = mirror::mirror_clip(&c, &m).unwrap();
    for (x, y) in mm.frames().iter().zip(clip.frames()) {
        assert_eq!(x, y);
    }
}
