//! The front view's marks, drawn over a snapshot: the whole-body centre of mass (a disc,
//! with a dashed line down to its point on the ground) and the gait width (a bracket on the
//! ground between the two feet, labelled in metres). The gait width is the feet's distance
//! along the camera's horizontal right, which in the front view is the character's
//! sideways axis.

use glam::Vec3;

use crate::camera::OrbitCamera;
use crate::stage::Stage;

/// The centre-of-mass disc's colour.
pub const COM_RGB: [u8; 3] = [200, 0, 200];
/// The gait-width bracket's colour.
pub const GAIT_RGB: [u8; 3] = [0, 120, 210];

/// The marks of one snapshot, in pixels of the snapshot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontMarks {
    /// The centre of mass.
    pub com_px: egui::Pos2,
    /// Its point on the ground, straight below it.
    pub com_ground_px: egui::Pos2,
    /// The feet's points on the ground.
    pub feet_ground_px: [egui::Pos2; 2],
    /// The feet's sideways distance (m).
    pub gait_width_m: f32,
}

/// The feet's distance along `right` (a horizontal unit vector), heights ignored.
pub fn gait_width_m(feet_m: [Vec3; 2], right: Vec3) -> f32 {
    let d = feet_m[0] - feet_m[1];
    (d.x * right.x + d.z * right.z).abs()
}

/// The marks of `stage` as `camera` sees it in a snapshot of `size_px`; `None` when the
/// character has not two feet or a point falls behind the camera.
pub fn front_marks(stage: &Stage, camera: &OrbitCamera, size_px: [u32; 2]) -> Option<FrontMarks> {
    let character = &stage.model.character;
    let state = stage.state();
    let feet = motion::kinematics::foot_joints(character);
    let [a, b] = feet.as_slice() else {
        return None;
    };
    let feet_m = [state.body_pos_m[*a], state.body_pos_m[*b]];
    let com = state.com_m(character);
    let px = |p: Vec3| {
        camera
            .project_px(p, size_px[0], size_px[1])
            .map(|(x, y)| egui::pos2(x, y))
    };
    let ground = |p: Vec3| Vec3::new(p.x, 0.0, p.z);
    Some(FrontMarks {
        com_px: px(com)?,
        com_ground_px: px(ground(com))?,
        feet_ground_px: [px(ground(feet_m[0]))?, px(ground(feet_m[1]))?],
        gait_width_m: gait_width_m(feet_m, camera.right_horizontal()),
    })
}

fn color([r, g, b]: [u8; 3]) -> egui::Color32 {
    egui::Color32::from_rgb(r, g, b)
}

/// Draws `marks` with the snapshot's top-left corner at `origin`.
pub fn draw(painter: &egui::Painter, origin: egui::Pos2, marks: &FrontMarks) {
    let at = |p: egui::Pos2| origin + p.to_vec2();
    let com = color(COM_RGB);
    let gait = color(GAIT_RGB);
    painter.extend(egui::Shape::dashed_line(
        &[at(marks.com_px), at(marks.com_ground_px)],
        egui::Stroke::new(1.5, com),
        5.0,
        4.0,
    ));
    painter.circle_filled(at(marks.com_ground_px), 3.0, com);
    painter.circle(
        at(marks.com_px),
        6.0,
        com,
        egui::Stroke::new(1.5, egui::Color32::WHITE),
    );
    // The bracket sits a little below the feet so that it shows under their shadows.
    let [l, r] = marks.feet_ground_px.map(|p| at(p) + egui::vec2(0.0, 10.0));
    let y = 0.5 * (l.y + r.y);
    let (l, r) = (egui::pos2(l.x, y), egui::pos2(r.x, y));
    let stroke = egui::Stroke::new(2.0, gait);
    painter.line_segment([l, r], stroke);
    for end in [l, r] {
        painter.line_segment(
            [end - egui::vec2(0.0, 5.0), end + egui::vec2(0.0, 5.0)],
            stroke,
        );
    }
    painter.text(
        egui::pos2(0.5 * (l.x + r.x), y + 6.0),
        egui::Align2::CENTER_TOP,
        format!("gait width {:.2} m", marks.gait_width_m),
        egui::FontId::proportional(12.0),
        gait,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gait_width_is_the_sideways_distance_of_the_feet() {
        // Front view: the camera's right is -z. Feet 0.10 m and -0.12 m off the centre line
        // sideways, 0.3 m apart along the heading, at different heights: 0.22 m wide.
        let feet = [Vec3::new(0.3, 0.05, 0.10), Vec3::new(0.0, 0.2, -0.12)];
        assert!((gait_width_m(feet, -Vec3::Z) - 0.22).abs() < 1e-6);
        // Seen from the side (right = +x) the same feet are 0.3 m apart.
        assert!((gait_width_m(feet, Vec3::X) - 0.3).abs() < 1e-6);
    }
}
