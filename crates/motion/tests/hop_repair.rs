//! The hop repair (`motion::mocap::hop_repair`) against numbers worked out by hand: a synthetic hop
//! under g / 1.5², whose speed-up is 1.5 by construction, and the study's jump hop, whose
//! ballistic flight time follows from the heights `trainer inspect-motion --frames` prints.
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use motion::airborne::{GRAVITY_M_PER_S2, clip_flight_track, standing_root_height_m};
use motion::mocap::flight_momentum::momentum_spread;
use motion::mocap::hop_repair::{HopRepairOptions, repair_hop};
use motion::mocap::inspect::loop_closure;
use motion::{Character, Kinematics, LoopMode, MotionClip, Pose, deepmimic};

const FPS: f64 = 60.0;
/// The synthetic hop plays this many times too slowly: its gravity is g / SLOW².
const SLOW: f64 = 1.5;

/// The rest pose standing at x = 1 m/s · t: on the ground for frames 0-5, then a parabola under
/// g / SLOW² whose apex comes 0.5 s after the take-off (frame 5) and which is back at the
/// take-off height 1 s after it (frame 65), then on the ground again up to frame 70.
fn slow_hop(c: &Character) -> MotionClip {
    let stand = standing_root_height_m(c);
    let g_clip = f64::from(GRAVITY_M_PER_S2) / (SLOW * SLOW);
    let v_up = g_clip * 0.5;
    let frames = (0..=70)
        .map(|i| {
            let t = i as f64 / FPS;
            let tau = t - 5.0 / FPS;
            let y = if (0.0..=1.0).contains(&tau) {
                v_up * tau - 0.5 * g_clip * tau * tau
            } else {
                0.0
            };
            let mut p = Pose::rest(c);
            p.root_pos_m = glam::Vec3::new(t as f32, stand + y as f32, 0.0);
            p
        })
        .collect();
    MotionClip::new("slow hop", LoopMode::Wrap, frames, vec![1.0 / FPS; 71], 6.0).unwrap()
}

fn com_and_lowest(c: &Character, clip: &MotionClip) -> Vec<(glam::Vec3, f32)> {
    let mut k = Kinematics::new(c);
    clip.frames()
        .iter()
        .map(|f| {
            k.compute(c, f);
            (k.com_m(c), k.lowest_y(c, 0..c.num_joints()))
        })
        .collect()
}

/// Second differences of the centre-of-mass height over frames `range` of a uniformly timed
/// stretch: the vertical acceleration (m/s²).
fn vertical_accels(
    samples: &[(glam::Vec3, f32)],
    dt_secs: f64,
    range: std::ops::Range<usize>,
) -> Vec<f64> {
    range
        .map(|i| {
            let y = |j: usize| f64::from(samples[j].0.y);
            (y(i + 1) - 2.0 * y(i) + y(i - 1)) / (dt_secs * dt_secs)
        })
        .collect()
}

#[test]
fn slow_hop_plays_at_the_speed_gravity_implies() {
    let c = common::humanoid();
    let r = repair_hop(&c, &slow_hop(&c), &HopRepairOptions::default(), "slow hop").unwrap();
    // By construction: gravity g / 1.5² means 1.5 times too slow, whichever frame counts
    // as the take-off (the rise from any point of a parabola to its apex gives the same g).
    assert!((r.gravity_speed - SLOW).abs() < 1e-3, "{r:?}");
    assert_eq!(r.speed, r.gravity_speed);
    assert_eq!(r.apex_frame, 35);
    // The 1 s flight of the clip lasts 1/1.5 s repaired, within one repaired frame (1/90 s).
    assert!(
        (r.flight_secs - 1.0 / SLOW).abs() <= 1.0 / (FPS * SLOW) + 1e-6,
        "{r:?}"
    );
    let repaired = &r.clip;
    let dt = 1.0 / (FPS * SLOW);
    // Uniform through the flight; the landing frame lands where the parabola meets the
    // ground, for this hop its own time to within the f32 rounding of the heights.
    assert!(
        repaired.frame_dt_secs()[..60]
            .iter()
            .all(|d| (d - dt).abs() < 1e-6),
        "{:?}",
        &repaired.frame_dt_secs()[55..64]
    );
    let s = com_and_lowest(&c, repaired);
    // The repaired clip starts at the take-off (frame 5 of the slow hop).
    assert_eq!(r.take_off_frame, 5);
    // In the flight the centre of mass falls at g (m/s²).
    let flight_end = (r.flight_secs / dt).round() as usize;
    for a in vertical_accels(&s, dt, 2..flight_end - 1) {
        assert!((a + f64::from(GRAVITY_M_PER_S2)).abs() < 0.05, "{a}");
    }
    // ... and moves forward at 1 m/s × 1.5, on a straight line.
    for i in 1..flight_end {
        let vx = f64::from(s[i + 1].0.x - s[i].0.x) / dt;
        assert!((vx - SLOW).abs() < 1e-3, "frame {i}: {vx}");
    }
    // The stance keeps the lowest point on the ground.
    for (i, (_, low)) in s.iter().enumerate().skip(flight_end) {
        assert!(low.abs() < 1e-3, "frame {i}: lowest point {low}");
    }
    // The cycle closes: the last frame is the first one moved forward.
    let (first, last) = (
        &repaired.frames()[0],
        &repaired.frames()[repaired.num_frames() - 1],
    );
    assert_eq!(first.joints, last.joints);
    assert_eq!(first.root_rot, last.root_rot);
    assert_eq!(first.root_pos_m.y, last.root_pos_m.y);
    let closure = loop_closure(&c, repaired).unwrap();
    assert!(closure.is_complete_cycle(), "{closure:?}");
}

#[test]
fn jump_hop_repair_is_ballistic_closes_and_matches_the_shipped_file() {
    let c = common::humanoid();
    let dir = common::repo_root().join("data/motions");
    let clip = deepmimic::load_clip(&dir.join("jump_hop.txt"), &c).unwrap();
    assert!(!loop_closure(&c, &clip).unwrap().is_complete_cycle());
    let r = repair_hop(&c, &clip, &HopRepairOptions::default(), "jump_hop").unwrap();
    // By hand from `trainer inspect-motion data/motions/jump_hop.txt --frames`: the centre of
    // mass is 0.958 m high at take-off (0.167 s, the last sample on the ground), 1.215 m at the
    // apex (0.967 s), and the last pose, 0.930 m high with its lowest point 0.108 m up, lands
    // with its centre of mass at 0.822 m. Ballistic rise 0.257 m: √(2·0.257/9.8) = 0.229 s,
    // so x3.49; the flight is (√(2·9.8·0.257) + √(2·9.8·(1.215 − 0.822))) / 9.8 = 0.512 s.
    assert!((r.gravity_speed - 3.49).abs() < 0.05, "{r:?}");
    assert!((r.flight_secs - 0.512).abs() < 0.01, "{r:?}");
    let closure = loop_closure(&c, &r.clip).unwrap();
    assert!(closure.is_complete_cycle(), "{closure:?}");
    // In the flight the centre of mass falls at g.
    let s = com_and_lowest(&c, &r.clip);
    let dt = r.clip.frame_dt_secs()[1];
    let flight_frames = (r.flight_secs / dt).floor() as usize;
    let accels = vertical_accels(&s, dt, 2..flight_frames - 1);
    assert!(accels.len() > 80);
    for a in accels {
        assert!((a + f64::from(GRAVITY_M_PER_S2)).abs() < 0.5, "{a}");
    }
    // Airborne most of the flight (the feet clear 2 cm a little after take-off and before
    // landing), never in the stance.
    let track = clip_flight_track(&c, &r.clip).unwrap();
    let airborne_secs = track.iter().filter(|s| s.airborne).count() as f64 / 30.0;
    assert!(airborne_secs > 0.8 * r.flight_secs && airborne_secs <= r.flight_secs + 1.0 / 30.0);
    // The shipped repaired clip is this one: `trainer repair-motion data/motions/jump_hop.txt
    // --out data/motions/jump_hop_repaired.txt`.
    let shipped = std::fs::read_to_string(dir.join("jump_hop_repaired.txt")).unwrap();
    assert_eq!(
        shipped,
        deepmimic::clip_to_json_string(&r.clip, deepmimic::ClipFormat::Pretty),
        "data/motions/jump_hop_repaired.txt is stale: regenerate it with trainer repair-motion"
    );
}

#[test]
fn jump_hop_stance_carries_the_flight_momentum() {
    let c = common::humanoid();
    let dir = common::repo_root().join("data/motions");
    let clip = deepmimic::load_clip(&dir.join("jump_hop.txt"), &c).unwrap();
    let r = repair_hop(&c, &clip, &HopRepairOptions::default(), "jump_hop").unwrap();
    let (frames, starts) = (r.clip.frames(), r.clip.frame_start_secs());
    let n = frames.len();
    let y = |i: usize| f64::from(frames[i].root_pos_m.y);
    let landing = starts
        .iter()
        .position(|t| (t - r.flight_secs).abs() < 1e-9)
        .unwrap();
    // The seams, as the flight frames beside them move: the root lands at v0 (m/s, about
    // -2.76) and takes off at v1 (about +1.39); the stance lasts T = 0.3 s.
    let v0 = (y(landing) - y(landing - 1)) / (starts[landing] - starts[landing - 1]);
    let v1 = (y(1) - y(0)) / (starts[1] - starts[0]);
    let t = starts[n - 1] - starts[landing];
    assert!((t - 0.3).abs() < 1e-6, "{t}");
    assert!(v0 < -2.0 && v1 > 1.0, "{v0} {v1}");
    // A cubic from (y0, v0) to (y1, v1) over T has the second derivative
    // (6Δy − 4·v0·T − 2·v1·T)/T² at the landing and (−6Δy + 2·v0·T + 4·v1·T)/T² at the
    // take-off, linear between: by hand, Δy = 0.890 − 0.774 m gives +35.3 and −7.6 m/s².
    let dy = y(n - 1) - y(landing);
    let a0 = (6.0 * dy - 4.0 * v0 * t - 2.0 * v1 * t) / (t * t);
    let a1 = (-6.0 * dy + 2.0 * v0 * t + 4.0 * v1 * t) / (t * t);
    assert!(
        (a0 - 35.3).abs() < 0.5 && (a1 + 7.6).abs() < 0.5,
        "{a0} {a1}"
    );
    // The stance's root follows it: a central second difference is exact on a cubic, so
    // what is left is f32 rounding of the heights (1e-7 m over steps of 4.8 ms: 0.01 m/s²).
    let h = starts[landing + 1] - starts[landing];
    for i in landing + 1..n - 1 {
        let u = (starts[i] - starts[landing]) / t;
        let want = a0 * (1.0 - u) + a1 * u;
        let got = (y(i + 1) - 2.0 * y(i) + y(i - 1)) / (h * h);
        assert!(
            (got - want).abs() < 0.1,
            "frame {i}: {got} m/s², the cubic's {want}"
        );
    }
    // No body goes through the ground while the legs bend (bent by the leg solve, each foot
    // where the blend put it on the ground).
    let s = com_and_lowest(&c, &r.clip);
    for (i, (_, low)) in s.iter().enumerate().skip(landing) {
        assert!(*low > -1e-4, "frame {i}: lowest point {low}");
    }
}

/// In the air the whole-body angular momentum about the centre of mass stays what it was; the
/// jump hop from video changes it by up to 15 kg·m²/s within the flight (`trainer
/// repair-motion` prints it). The repaired clip's flight, read back as the environment reads
/// it (its frames with its filtered reference velocities), keeps it: measured, within 2.0
/// kg·m²/s of its mean in every frame from the take-off to 3 frames (14 ms) before the
/// landing, against the clip's 15.0. What is left is the velocity filter's: it smooths the
/// clip's fastest joints (frames 7-10), and near the landing it mixes in the stance's
/// velocities, with the ground pushing (2.2 and 4.1 in the last two frames before it).
#[test]
fn jump_hop_flight_keeps_its_angular_momentum() {
    let c = common::humanoid();
    let dir = common::repo_root().join("data/motions");
    let clip = deepmimic::load_clip(&dir.join("jump_hop.txt"), &c).unwrap();
    let r = repair_hop(&c, &clip, &HopRepairOptions::default(), "jump_hop").unwrap();
    let spread = |ls: &[glam::Vec3], mean: glam::Vec3| {
        ls.iter()
            .map(|l| (*l - mean).length())
            .fold(0.0f32, f32::max)
    };
    let before = spread(&r.clip_momentum, r.flight_momentum);
    let inertias = motion::inertia::body_inertias_kg_m2(&c);
    let mut k = Kinematics::new(&c);
    let starts = r.clip.frame_start_secs();
    let landing = starts
        .iter()
        .position(|t| *t >= r.flight_secs - 1e-9)
        .unwrap();
    let after: Vec<glam::Vec3> = (1..landing - 2)
        .map(|i| {
            k.compute_with_vel(&c, &r.clip.frames()[i], &r.clip.frame_vels()[i]);
            motion::inertia::angular_momentum_about_com(&c, &k, &inertias)
        })
        .collect();
    let mean = after.iter().copied().sum::<glam::Vec3>() / after.len() as f32;
    let after_spread = momentum_spread(&after, mean);
    println!(
        "momentum over the flight: the clip's within {before:.2} of its mean {:.2}, the repaired one's within {after_spread:.2} of {:.2} kg·m²/s",
        r.flight_momentum.length(),
        mean.length()
    );
    assert!(before > 10.0, "{before}");
    assert!(after_spread < 2.5, "{after_spread} against {before}");
    let off = (mean - r.flight_momentum).length();
    assert!(
        off < 0.3,
        "the flight's mean {mean} against the repair's {}",
        r.flight_momentum
    );
}

#[test]
fn clips_without_a_hop_are_refused_with_the_reason() {
    let c = common::humanoid();
    let stand = standing_root_height_m(&c);
    let mut p = Pose::rest(&c);
    p.root_pos_m.y = stand;
    let standing = MotionClip::new(
        "standing",
        LoopMode::Wrap,
        vec![p.clone(); 3],
        vec![0.1; 3],
        6.0,
    )
    .unwrap();
    let err = repair_hop(&c, &standing, &HopRepairOptions::default(), "standing.txt")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("standing.txt") && err.contains("no frame is airborne"),
        "{err}"
    );
    let mut up = p.clone();
    up.root_pos_m.y += 0.5;
    let in_air = MotionClip::new(
        "in air",
        LoopMode::Wrap,
        vec![up, p.clone()],
        vec![0.1; 2],
        6.0,
    )
    .unwrap();
    let err = repair_hop(&c, &in_air, &HopRepairOptions::default(), "in_air.txt")
        .unwrap_err()
        .to_string();
    assert!(err.contains("starts in the air"), "{err}");
    let bad = HopRepairOptions {
        transition_secs: 0.0,
        ..HopRepairOptions::default()
    };
    let err = repair_hop(&c, &slow_hop(&c), &bad, "slow.txt")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("transition") && err.contains("positive"),
        "{err}"
    );
}
