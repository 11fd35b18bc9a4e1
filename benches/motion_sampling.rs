//! Clip sampling plus forward kinematics per frame: what the imitation environment does for
//! its reference character at every control step.
//!
//! `cargo bench -p benches --bench motion_sampling`. Needs the walk clip (run
//! scripts/setup-data.sh first).
#![allow(clippy::unwrap_used, clippy::expect_used, reason = "benchmark set-up")]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use motion::{Kinematics, deepmimic};

fn bench(c: &mut Criterion) {
    let Some(path) = benches::find_clip("humanoid3d_walk.txt") else {
        eprintln!("motion_sampling: humanoid3d_walk.txt not found; run scripts/setup-data.sh");
        return;
    };
    let character =
        motion::character_toml::load(&benches::repo_root().join("data/characters/humanoid3d.toml"))
            .unwrap();
    let clip = deepmimic::load_clip(&path, &character).unwrap();
    let mut pose = clip.sample_pose(0.0);
    let mut vel = clip.sample_vel(0.0);
    let mut fk = Kinematics::new(&character);
    // Times spread over several cycles, as an episode sees them (1/30 s apart).
    let times: Vec<f64> = (0..600).map(|i| f64::from(i) / 30.0 + 0.0123).collect();

    let mut group = c.benchmark_group("motion");
    group.bench_function("sample_pose+vel per frame", |b| {
        let mut i = 0;
        b.iter(|| {
            let t = times[i % times.len()];
            i += 1;
            clip.sample_pose_into(black_box(t), &mut pose);
            clip.sample_vel_into(black_box(t), &mut vel);
        });
    });
    group.bench_function("fk with velocities per frame", |b| {
        b.iter(|| fk.compute_with_vel(&character, black_box(&pose), black_box(&vel)));
    });
    group.bench_function("sample + fk per frame", |b| {
        let mut i = 0;
        b.iter(|| {
            let t = times[i % times.len()];
            i += 1;
            clip.sample_pose_into(black_box(t), &mut pose);
            clip.sample_vel_into(black_box(t), &mut vel);
            fk.compute_with_vel(&character, &pose, &vel);
            black_box(&fk.world_from_body);
        });
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
