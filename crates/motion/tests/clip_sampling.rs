//! Clip sampling and reference velocities against an independent Python implementation of the
//! spec (scripts/gen_clip_reference.py → tests/fixtures/walk_sampling_reference.json), plus
//! the reader/writer round trip and validation errors.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod common;

use motion::deepmimic::{self, ClipFormat};
use motion::{JointCoord, JointRate, MotionClip};

fn walk(test: &str) -> Option<(motion::Character, MotionClip)> {
    let path = common::deepmimic_clip(test, "humanoid3d_walk.txt")?;
    let c = common::humanoid();
    let clip = deepmimic::load_clip(&path, &c).unwrap();
    Some((c, clip))
}

fn check_vel(c: &motion::Character, v: &motion::PoseVel, r: &serde_json::Value, what: &str) {
    let tol = 2e-3; // rad/s or m/s: f32 frames vs the double-precision reference.
    assert!(
        (v.root_lin_m_per_s - common::v3(&r["root_lin_vel_m_per_s"])).length() < tol,
        "{what} root lin"
    );
    assert!(
        (v.root_ang_rad_per_s - common::v3(&r["root_ang_vel_rad_per_s"])).length() < tol,
        "{what} root ang"
    );
    for (j, joint) in c.joints.iter().enumerate() {
        match v.joints[j] {
            JointRate::Angular(w) => {
                let e = common::v3(&r["joint_ang_vel_rad_per_s"][&joint.name]);
                assert!((w - e).length() < tol, "{what} {}: {w} vs {e}", joint.name);
            }
            JointRate::Angle(a) => {
                let e = r["joint_angle_rate_rad_per_s"][&joint.name]
                    .as_f64()
                    .unwrap() as f32;
                assert!((a - e).abs() < tol, "{what} {}: {a} vs {e}", joint.name);
            }
            JointRate::None => {}
        }
    }
}

#[test]
fn sampling_matches_the_independent_reference() {
    let Some((c, clip)) = walk("sampling_matches_the_independent_reference") else {
        return;
    };
    let reference = common::fixture("walk_sampling_reference.json");
    // Spec §3: 39 frames of 0.033332 s, duration = 38 · 0.033332 = 1.266616 s.
    assert_eq!(clip.num_frames(), 39);
    assert!((clip.duration_secs() - 1.266616).abs() < 1e-9);
    assert!((clip.duration_secs() - reference["duration_secs"].as_f64().unwrap()).abs() < 1e-9);
    assert!((clip.cycle_delta_m() - common::v3(&reference["cycle_delta_m"])).length() < 1e-6);
    for s in reference["samples"].as_array().unwrap() {
        let t = s["t_secs"].as_f64().unwrap();
        let what = format!("t = {t}");
        assert!(
            (clip.phase(t) - s["phase"].as_f64().unwrap()).abs() < 1e-9,
            "{what}"
        );
        let pose = clip.sample_pose(t);
        assert!(
            (pose.root_pos_m - common::v3(&s["root_pos_m"])).length() < 2e-5,
            "{what}"
        );
        assert!(
            common::rot_dist(pose.root_rot, common::quat_xyzw(&s["root_rot_xyzw"])) < 1e-5,
            "{what}"
        );
        for (j, joint) in c.joints.iter().enumerate() {
            match pose.joints[j] {
                JointCoord::Rotation(q) => {
                    let e = common::quat_xyzw(&s["joint_rot_xyzw"][&joint.name]);
                    assert!(common::rot_dist(q, e) < 1e-5, "{what} {}", joint.name);
                }
                JointCoord::Angle(a) => {
                    let e = s["joint_angle_rad"][&joint.name].as_f64().unwrap() as f32;
                    assert!((a - e).abs() < 1e-5, "{what} {}", joint.name);
                }
                JointCoord::None => {}
            }
        }
        check_vel(&c, &clip.sample_vel(t), s, &what);
    }
    for f in reference["filtered_frame_vels"].as_array().unwrap() {
        let k = f["frame"].as_u64().unwrap() as usize;
        check_vel(&c, &clip.frame_vels()[k], f, &format!("frame {k}"));
    }
    // Unfiltered forward difference of frames 0 → 1.
    let mut raw = clip.frame_vels()[0].clone();
    motion::velocity::finite_difference(
        &clip.frames()[0],
        &clip.frames()[1],
        clip.frame_dt_secs()[0] as f32,
        &mut raw,
    );
    check_vel(&c, &raw, &reference["raw_frame_vel_0"], "raw frame 0");
}

#[test]
fn sampling_at_frame_times_returns_the_frames() {
    let Some((_, clip)) = walk("sampling_at_frame_times_returns_the_frames") else {
        return;
    };
    for (i, t) in clip
        .frame_start_secs()
        .iter()
        .enumerate()
        .take(clip.num_frames() - 1)
    {
        assert_eq!(clip.sample_pose(*t), clip.frames()[i], "frame {i}");
    }
    // One cycle later the pose is the same but the root has moved by the cycle delta.
    let t = 0.3;
    let (a, b) = (
        clip.sample_pose(t),
        clip.sample_pose(t + clip.duration_secs()),
    );
    assert!((b.root_pos_m - a.root_pos_m - clip.cycle_delta_m()).length() < 1e-5);
    assert_eq!(a.joints, b.joints);
}

#[test]
fn non_looping_clips_clamp() {
    let Some(path) = common::deepmimic_clip("non_looping_clips_clamp", "humanoid3d_kick.txt")
    else {
        return;
    };
    let c = common::humanoid();
    let clip = deepmimic::load_clip(&path, &c).unwrap();
    let end = clip.duration_secs();
    assert_eq!(clip.sample_pose(end + 5.0), *clip.frames().last().unwrap());
    assert_eq!(clip.sample_pose(-1.0), clip.frames()[0]);
    assert_eq!(clip.phase(end + 5.0), 1.0);
    let v = clip.sample_vel(end + 0.1);
    assert_eq!(v.root_lin_m_per_s, glam::Vec3::ZERO);
    assert!(
        v.joints
            .iter()
            .all(|r| r.local_ang_vel(glam::Vec3::Z) == glam::Vec3::ZERO)
    );
}

#[test]
fn writer_then_reader_gives_the_identical_clip() {
    let c = common::humanoid();
    for name in [
        "humanoid3d_walk.txt",
        "humanoid3d_run.txt",
        "humanoid3d_kick.txt",
    ] {
        let Some(path) =
            common::deepmimic_clip("writer_then_reader_gives_the_identical_clip", name)
        else {
            return;
        };
        let clip = deepmimic::load_clip(&path, &c).unwrap();
        for format in [ClipFormat::Pretty, ClipFormat::Minified] {
            let text = deepmimic::clip_to_json_string(&clip, format);
            let back = deepmimic::parse_clip(&text, "written", &c).unwrap();
            assert_eq!(back, clip, "{name} {format:?}");
            if format == ClipFormat::Minified {
                assert_eq!(text.trim_end().lines().count(), 1);
            }
        }
    }
}

#[test]
fn validation_errors_name_the_frame_and_field() {
    let c = common::humanoid();
    let frame = |dt: f64, w: f64| {
        let mut v = vec![dt, 0.0, 0.85, 0.0, w, 0.0, 0.0, 0.0];
        for j in &c.joints[1..] {
            match j.kind {
                motion::JointKind::Spherical => v.extend([1.0, 0.0, 0.0, 0.0]),
                motion::JointKind::Revolute => v.push(0.0),
                _ => {}
            }
        }
        serde_json::to_string(&v).unwrap()
    };
    let clip =
        |frames: &[String]| format!("{{\"Loop\": \"wrap\", \"Frames\": [{}]}}", frames.join(","));
    let err = |text: String| {
        deepmimic::parse_clip(&text, "c.txt", &c)
            .unwrap_err()
            .to_string()
    };

    let e = err(clip(&[frame(0.1, 1.0), frame(0.0, 0.0)]));
    assert!(
        e.contains("c.txt: frame 1, values 4..8 (root rotation)")
            && e.contains("cannot be normalised"),
        "{e}"
    );
    let e = err(clip(&[frame(0.0, 1.0), frame(0.1, 1.0)]));
    assert!(
        e.contains("frame 0, value 0 (dt)") && e.contains("positive"),
        "{e}"
    );
    let mut short = frame(0.1, 1.0);
    short = short.replacen("[0.1,", "[", 1);
    let e = err(clip(&[frame(0.1, 1.0), short]));
    assert!(
        e.contains("frame 1: expected 44 numbers") && e.contains("found 43"),
        "{e}"
    );
    let e = err(clip(&[frame(1e-9, 1.0), frame(0.1, 1.0)]));
    assert!(
        e.contains("frame 0, value 0 (dt)") && e.contains("at least"),
        "{e}"
    );
    let e = err(clip(&[frame(0.1, 1.0)]));
    assert!(e.contains("at least 2 frames"), "{e}");
    let e = err("{\"Loop\": \"wrap\", \"Frames\": []}".into());
    assert!(e.contains("no frames"), "{e}");
    let e = err(clip(&[
        frame(0.1, 1.0),
        frame(0.1, 1.0).replacen("0.85", "1e999", 1),
    ]));
    assert!(e.starts_with("c.txt:1:"), "{e}");
    let e = err("{\"Loop\": \"wrap\",\n \"Frames\": [[0.1, 2,]]}".into());
    assert!(
        e.starts_with("c.txt:2:") && e.contains("malformed JSON"),
        "{e}"
    );
}

#[test]
fn a_clip_measured_against_another_character_is_an_error() {
    let Some((c, clip)) = walk("a_clip_measured_against_another_character_is_an_error") else {
        return;
    };
    let small = motion::character_toml::load(
        &common::repo_root().join("tests/corpus/character/small_valid.toml"),
    )
    .unwrap();
    assert!(motion::mocap::inspect::inspect(&c, &clip).is_ok());
    let e = motion::mocap::inspect::inspect(&small, &clip)
        .unwrap_err()
        .to_string();
    assert!(e.contains("do not have this character's"), "{e}");
    assert!(motion::mirror::mirror_clip(&small, &clip).is_err());
    // A time that is not finite samples as t = 0.
    assert_eq!(clip.sample_pose(f64::NAN), clip.frames()[0]);
}
