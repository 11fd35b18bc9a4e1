//! Flight statistics (`motion::airborne`) against numbers worked out by hand.
#![allow(clippy::unwrap_used, reason = "test code")]

mod common;

use motion::airborne::{FlightMeter, clip_flight, standing_root_height_m};
use motion::{LoopMode, MotionClip, Pose};

/// A two-frame, non-looping clip whose standing pose rises by `rise_m` over `secs`.
fn rising_clip(rise_m: f32, secs: f64) -> MotionClip {
    let c = common::humanoid();
    let mut low = Pose::rest(&c);
    low.root_pos_m.y = standing_root_height_m(&c);
    let mut high = low.clone();
    high.root_pos_m.y += rise_m;
    MotionClip::new(
        "rising",
        LoopMode::Clamp,
        vec![low, high],
        vec![secs, secs],
        6.0,
    )
    .unwrap()
}

#[test]
fn meter_by_hand() {
    let c = common::humanoid();
    let stand = standing_root_height_m(&c);
    let mut m = FlightMeter::new(&c, 0.1);
    // 10 samples of 0.1 s: 3 airborne (lowest point 5 cm up), 7 on the ground.
    for i in 0..10 {
        let lowest = if i < 3 { 0.05 } else { 0.0 };
        m.add(lowest, stand + 0.01 * i as f32);
    }
    // Observed 1 s, airborne 0.3 s; per 2 s cycle: 0.6 s. Peak root: 9 × 0.01 m up.
    let f = m.flight(2.0);
    assert!((f.airborne_secs_per_cycle - 0.6).abs() < 1e-9, "{f:?}");
    assert!((f.airborne_fraction - 0.3).abs() < 1e-12, "{f:?}");
    assert!((f.peak_root_height_m - 0.09).abs() < 1e-5, "{f:?}");
    // Exactly at the clearance is not airborne.
    let mut edge = FlightMeter::new(&c, 0.1);
    edge.add(motion::airborne::AIRBORNE_CLEARANCE_M, stand);
    assert_eq!(edge.flight(1.0).airborne_fraction, 0.0);
}

#[test]
fn standing_clip_never_leaves_the_ground() {
    let c = common::humanoid();
    let f = clip_flight(&c, &rising_clip(0.0, 1.0)).unwrap();
    assert_eq!(f.airborne_secs_per_cycle, 0.0);
    assert!(f.peak_root_height_m.abs() < 1e-6, "{f:?}");
}

#[test]
fn rising_clip_by_hand() {
    // Rising 0.25 m over 1 s, sampled at 30 Hz (t = i/30, i = 0..29): the lowest point is
    // 0.25·t, above 2 cm from i = 3 (2.5 cm) on; i = 2 gives 1.67 cm. So 27 of 30 samples
    // are airborne: 0.9 s of the 1 s cycle, and the root peaks at 0.25 · 29/30 m.
    let c = common::humanoid();
    let f = clip_flight(&c, &rising_clip(0.25, 1.0)).unwrap();
    assert!((f.airborne_fraction - 0.9).abs() < 1e-12, "{f:?}");
    assert!((f.airborne_secs_per_cycle - 0.9).abs() < 1e-9, "{f:?}");
    assert!(
        (f.peak_root_height_m - 0.25 * 29.0 / 30.0).abs() < 1e-5,
        "{f:?}"
    );
}
