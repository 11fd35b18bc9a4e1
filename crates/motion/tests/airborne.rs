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

#[test]
fn flight_counts_only_long_spans_by_hand() {
    // At 30 Hz a flight span needs 3 samples (0.1 s) more than 3 cm up. The lowest points:
    // 2 samples up (too short), 1 down, 3 up (counts), 1 at 2.5 cm (airborne, not flight),
    // then 4 up that are still open at the end (count).
    let c = common::humanoid();
    let stand = standing_root_height_m(&c);
    let lowest = [
        0.05, 0.05, 0.0, 0.04, 0.04, 0.04, 0.025, 0.06, 0.06, 0.06, 0.06,
    ];
    let mut m = FlightMeter::new(&c, 1.0 / 30.0);
    for y in lowest {
        m.add(y, stand);
    }
    let counts = m.counts();
    assert_eq!(
        (counts.samples, counts.airborne, counts.flight),
        (11, 10, 7)
    );
    // Per 1.1 s cycle over the 11 samples (11/30 s observed): 7/30 s × 1.1 / (11/30) = 0.7 s.
    let f = m.flight(1.1);
    assert!((f.flight_secs_per_cycle - 0.7).abs() < 1e-9, "{f:?}");
    // Parts do not join: two meters of 2 samples up each add no flight.
    let mut a = FlightMeter::new(&c, 1.0 / 30.0);
    let mut b = FlightMeter::new(&c, 1.0 / 30.0);
    for _ in 0..2 {
        a.add(0.05, stand);
        b.add(0.05, stand);
    }
    a.add_counts(b.counts());
    assert_eq!(a.counts().flight, 0);
}

#[test]
fn rising_clip_flight_by_hand() {
    // Rising 0.25 m over 1 s at 30 Hz: the lowest point 0.25·i/30 is above 3 cm from i = 4
    // (3.33 cm; i = 3 gives 2.5 cm), one unbroken span of 26 samples: 26/30 s of the cycle.
    let c = common::humanoid();
    let f = clip_flight(&c, &rising_clip(0.25, 1.0)).unwrap();
    assert!(
        (f.flight_secs_per_cycle - 26.0 / 30.0).abs() < 1e-9,
        "{f:?}"
    );
}
