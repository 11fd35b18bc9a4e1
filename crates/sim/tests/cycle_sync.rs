//! The reference's re-sync at a new cycle of a looping clip (DeepMimic
//! `cSceneImitate::SyncKinCharNewCycle`): the root's x and z onto the character's, and with
//! the heading sync (`--sync_char_root_rot true`) the rest of the cycle turned about the
//! vertical so that the reference's heading is the character's.
//!
//! Expected numbers are worked out from the clip alone: after a turn by
//! Δ = heading(character) − heading(clip root at the sync), every later root displacement and
//! root velocity is the clip's own rotated by Δ about +y, joint coordinates are the clip's,
//! and the root height is the clip's (the start lift dropped). Tolerance 1e-5 m / rad (f32
//! arithmetic on displacements of a few metres).
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use glam::{Quat, Vec3};
use motion::math::{heading_rad, wrap_angle};
use sim::reference::{CycleSync, Reference};

const SIM_HEADING_RAD: f32 = 0.7;

fn sim_root() -> (Vec3, Quat) {
    (
        Vec3::new(3.0, 0.9, -1.0),
        Quat::from_rotation_y(SIM_HEADING_RAD) * Quat::from_rotation_z(0.2),
    )
}

/// A reference started just before the walk clip's end with `offset_m` and advanced with
/// `sync` just past it (a new cycle) beside the character of `sim_root`: the clip, the
/// character, the reference, the time after the wrap and the character's root.
fn synced_across_wrap(
    test: &str,
    sync: CycleSync,
    offset_m: Vec3,
) -> Option<(
    motion::MotionClip,
    motion::Character,
    Reference,
    f64,
    Vec3,
    Quat,
)> {
    let clip = common::clip(test, "walk")?;
    let c = common::humanoid();
    let dur = clip.duration_secs();
    let (sim_pos, sim_rot) = sim_root();
    let mut r = Reference::new(&c);
    r.start(&c, &clip, dur - 0.01, offset_m);
    let t1 = dur + 0.02;
    r.advance(&c, &clip, t1, sync, sim_pos, sim_rot);
    Some((clip, c, r, t1, sim_pos, sim_rot))
}

#[test]
fn heading_sync_turns_the_rest_of_the_cycle() {
    let sync = CycleSync {
        root: true,
        heading: true,
    };
    // A start lift of 5 cm, dropped by the re-sync.
    let Some((clip, c, mut r, t1, sim_pos, sim_rot)) = synced_across_wrap(
        "heading_sync_turns_the_rest_of_the_cycle",
        sync,
        Vec3::new(0.4, 0.05, 0.2),
    ) else {
        return;
    };

    let raw1 = clip.sample_pose(t1);
    let at_sync = r.pose().clone();
    let turned = wrap_angle(heading_rad(at_sync.root_rot) - SIM_HEADING_RAD);
    assert!(
        turned.abs() < 1e-5,
        "heading off the character's by {turned} rad"
    );
    assert!((at_sync.root_pos_m.x - sim_pos.x).abs() < 1e-5);
    assert!((at_sync.root_pos_m.z - sim_pos.z).abs() < 1e-5);
    assert!((at_sync.root_pos_m.y - raw1.root_pos_m.y).abs() < 1e-6);

    let delta = Quat::from_rotation_y(SIM_HEADING_RAD - heading_rad(raw1.root_rot));
    assert!(
        motion::math::quat_angle(delta) > 0.1,
        "the test needs a real turn"
    );
    for dt in [0.1, 0.35, 0.6] {
        let t2 = t1 + dt;
        r.advance(&c, &clip, t2, sync, sim_pos, sim_rot);
        let raw2 = clip.sample_pose(t2);
        let want = delta * (raw2.root_pos_m - raw1.root_pos_m);
        let got = r.pose().root_pos_m - at_sync.root_pos_m;
        assert!(
            (got - want).length() < 1e-5,
            "t {t2}: displacement {got} against {want}"
        );
        let rot_err =
            motion::math::quat_angle(r.pose().root_rot * (delta * raw2.root_rot).conjugate());
        assert!(rot_err < 1e-5, "t {t2}: root rotation off by {rot_err} rad");
        let vel = clip.sample_vel(t2);
        let lin = r.vel().root_lin_m_per_s - delta * vel.root_lin_m_per_s;
        let ang = r.vel().root_ang_rad_per_s - delta * vel.root_ang_rad_per_s;
        assert!(
            lin.length() < 1e-5 && ang.length() < 1e-5,
            "t {t2}: root velocity"
        );
        assert_eq!(
            r.pose().joints,
            raw2.joints,
            "joint coordinates are the clip's"
        );
    }
}

#[test]
fn without_heading_sync_the_clip_keeps_its_heading() {
    let sync = CycleSync {
        root: true,
        heading: false,
    };
    let Some((clip, c, mut r, t1, sim_pos, sim_rot)) = synced_across_wrap(
        "without_heading_sync_the_clip_keeps_its_heading",
        sync,
        Vec3::ZERO,
    ) else {
        return;
    };
    let raw1 = clip.sample_pose(t1);
    let at_sync = r.pose().clone();
    assert!(motion::math::quat_angle(at_sync.root_rot * raw1.root_rot.conjugate()) < 1e-6);
    assert!((at_sync.root_pos_m.x - sim_pos.x).abs() < 1e-5);
    assert_eq!(r.heading_turn(), Quat::IDENTITY);
    let t2 = t1 + 0.35;
    r.advance(&c, &clip, t2, sync, sim_pos, sim_rot);
    let raw2 = clip.sample_pose(t2);
    let got = r.pose().root_pos_m - at_sync.root_pos_m;
    assert!((got - (raw2.root_pos_m - raw1.root_pos_m)).length() < 1e-5);
}
