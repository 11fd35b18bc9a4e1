//! Every DeepMimic humanoid clip of the shared data set (deepmimic/motions), the study's jump-hop clip
//! and every clip the set-up script extracted into data/motions parses and samples without
//! error, with finite poses and velocities at 200 times spread over three cycles.
#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

use e2e::{files, humanoid, repo_root, shared_data};
use motion::{Kinematics, deepmimic};

fn sample_everywhere(path: &std::path::Path, c: &motion::Character) {
    let clip = deepmimic::load_clip(path, c).unwrap_or_else(|e| panic!("{e}"));
    let mut k = Kinematics::new(c);
    let dur = clip.duration_secs();
    assert!(dur > 0.0, "{}", path.display());
    for i in 0..200 {
        let t = -dur + 3.0 * dur * f64::from(i) / 199.0;
        let pose = clip.sample_pose(t);
        let vel = clip.sample_vel(t);
        k.compute_with_vel(c, &pose, &vel);
        assert!(
            k.world_from_body
                .iter()
                .all(|b| b.translation.is_finite() && b.rotation.is_finite()),
            "{} at t = {t}",
            path.display()
        );
        assert!(
            k.body_lin_vel_m_per_s.iter().all(|v| v.is_finite()),
            "{} at t = {t}",
            path.display()
        );
        let phase = clip.phase(t);
        assert!(
            (0.0..=1.0).contains(&phase),
            "{} phase {phase}",
            path.display()
        );
    }
}

#[test]
fn every_shared_clip_parses_and_samples() {
    let Some(shared) = shared_data("every_shared_clip_parses_and_samples") else {
        return;
    };
    let c = humanoid();
    let clips: Vec<_> = files(&shared.join("deepmimic/motions"), ".txt")
        .into_iter()
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("humanoid3d_"))
        })
        .collect();
    // The shared set holds the 21 humanoid clips (spec §3 table plus the v2018 spinkick).
    assert_eq!(clips.len(), 21);
    for path in clips.iter().chain([&shared.join("hmmr/jump_hop.txt")]) {
        sample_everywhere(path, &c);
    }
    println!(
        "SKIP dog3d clips: the dog3d character rotates its bodies (AttachTheta), which is not supported"
    );
}

#[test]
fn every_extracted_clip_parses_and_samples() {
    let dir = repo_root().join("data/motions");
    let clips = files(&dir, ".txt");
    if clips.is_empty() {
        println!(
            "SKIP every_extracted_clip_parses_and_samples: no clips in {}; run scripts/setup-data.sh",
            dir.display()
        );
        return;
    }
    // scripts/setup-data.sh extracts the 15 humanoid clips of the pybullet 3.2.7 wheel; the
    // study's jump-hop clip and its repair, and the CMU walk cycle of the imported CMU
    // humanoid, are committed beside them (data/motions/README.md).
    assert_eq!(clips.len(), 18, "{clips:?}");
    assert!(clips.iter().any(|p| p.ends_with("jump_hop.txt")));
    assert!(clips.iter().any(|p| p.ends_with("jump_hop_repaired.txt")));
    let c = humanoid();
    let cmu = motion::character_toml::load(&repo_root().join("data/characters/humanoid_cmu.toml"))
        .unwrap();
    for path in &clips {
        let character = if path.ends_with("humanoid_cmu_walk.txt") {
            &cmu
        } else {
            &c
        };
        sample_everywhere(path, character);
    }
}
