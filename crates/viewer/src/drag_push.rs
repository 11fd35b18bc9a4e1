//! Click-and-drag pushes: the body a press picks, and the force a drag gives.
//!
//! Screen positions are egui points (y down); forces are world newtons.

use egui::Pos2;
use glam::Vec3;

/// Farthest a press may land from a body's projection and still pick it (points).
pub const PICK_RADIUS_PT: f32 = 60.0;

/// Drag length that gives the configured push force (points).
pub const DRAG_PT_PER_FORCE: f32 = 100.0;

/// Limits of the drag's force, in multiples of the configured force.
pub const DRAG_SCALE_RANGE: (f32, f32) = (0.1, 5.0);

/// The body whose projection lies nearest `press`, if one is within [`PICK_RADIUS_PT`].
/// `projected` holds each body's screen position (`None`: behind the camera).
pub fn pick_body(projected: impl IntoIterator<Item = Option<Pos2>>, press: Pos2) -> Option<usize> {
    projected
        .into_iter()
        .enumerate()
        .filter_map(|(j, p)| p.map(|q| (j, q.distance(press))))
        .filter(|&(_, d)| d < PICK_RADIUS_PT)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(j, _)| j)
}

/// The push of a drag from `start` to `now`: the screen's right is the world direction
/// `right` (horizontal, unit), the screen's up is world +y; [`DRAG_PT_PER_FORCE`] points give
/// `force_n`, scaled with the drag's length within [`DRAG_SCALE_RANGE`]. A drag of zero
/// length gives no force.
pub fn drag_force(start: Pos2, now: Pos2, right: Vec3, force_n: f32) -> Vec3 {
    let v = now - start;
    let dir = right * v.x - Vec3::Y * v.y;
    let scale = (v.length() / DRAG_PT_PER_FORCE).clamp(DRAG_SCALE_RANGE.0, DRAG_SCALE_RANGE.1);
    dir.normalize_or_zero() * force_n * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        a.distance(b) < 1e-4
    }

    #[test]
    fn drag_maps_screen_right_and_up_to_the_world() {
        let o = Pos2::new(200.0, 300.0);
        // 100 pt to the right, camera right = +x: the configured force along +x.
        assert!(close(
            drag_force(o, Pos2::new(300.0, 300.0), Vec3::X, 300.0),
            Vec3::new(300.0, 0.0, 0.0)
        ));
        // 50 pt up (screen y decreases): half the force along +y.
        assert!(close(
            drag_force(o, Pos2::new(200.0, 250.0), Vec3::X, 300.0),
            Vec3::new(0.0, 150.0, 0.0)
        ));
        // (30, −40) is 50 pt long: 0.5 × 300 N along (0.6 right, 0.8 up); right = −z.
        assert!(close(
            drag_force(o, Pos2::new(230.0, 260.0), Vec3::NEG_Z, 300.0),
            Vec3::new(0.0, 0.8 * 150.0, -0.6 * 150.0)
        ));
    }

    #[test]
    fn drag_force_is_clamped_and_zero_for_no_drag() {
        let o = Pos2::new(0.0, 0.0);
        // 1000 pt = 10x, clamped to 5x.
        assert!(close(
            drag_force(o, Pos2::new(1000.0, 0.0), Vec3::X, 100.0),
            Vec3::new(500.0, 0.0, 0.0)
        ));
        // 2 pt = 0.02x, raised to 0.1x.
        assert!(close(
            drag_force(o, Pos2::new(2.0, 0.0), Vec3::X, 100.0),
            Vec3::new(10.0, 0.0, 0.0)
        ));
        assert_eq!(drag_force(o, o, Vec3::X, 100.0), Vec3::ZERO);
    }

    #[test]
    fn press_picks_the_nearest_body_within_reach() {
        let bodies = [
            Some(Pos2::new(100.0, 100.0)),
            None,
            Some(Pos2::new(130.0, 100.0)),
        ];
        assert_eq!(pick_body(bodies, Pos2::new(120.0, 100.0)), Some(2));
        assert_eq!(pick_body(bodies, Pos2::new(105.0, 95.0)), Some(0));
        // 61 pt from the nearest body: nothing.
        assert_eq!(pick_body(bodies, Pos2::new(191.0, 100.0)), None);
    }
}
