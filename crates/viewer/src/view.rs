//! What a 3D view shows: the character, its ghost, shadows, contact markers and the push
//! arrow, seen through a camera; built from a [`Stage`] as plain data.

use glam::Vec3;

use crate::camera::OrbitCamera;
use crate::gpu::{SKY_RGB, SceneFrame};
use crate::scene::{self, CharacterStyle, GHOST_RGB, Item};
use crate::stage::Stage;

/// Where the reference ghost is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ghost {
    /// Not drawn.
    Off,
    /// On the character.
    Overlay,
    /// Beside it: [`GHOST_OFFSET_M`] along the camera's horizontal right.
    Offset,
}

/// Sideways distance of an offset ghost (m).
pub const GHOST_OFFSET_M: f32 = 1.0;

/// Drawing options of a view.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct ViewOptions {
    /// The reference ghost.
    pub ghost: Ghost,
    /// Blob shadows under the bodies.
    pub shadows: bool,
    /// Red markers under bodies touching the ground.
    pub contacts: bool,
}

impl Default for ViewOptions {
    fn default() -> Self {
        Self {
            ghost: Ghost::Overlay,
            shadows: true,
            contacts: true,
        }
    }
}

/// The ghost's offset for `camera`: along its horizontal right vector.
pub fn ghost_offset_m(camera: &OrbitCamera, ghost: Ghost) -> Vec3 {
    match ghost {
        Ghost::Offset => camera.right_horizontal() * GHOST_OFFSET_M,
        Ghost::Off | Ghost::Overlay => Vec3::ZERO,
    }
}

/// The items of `stage` under `options`, seen by `camera`.
pub fn stage_items(stage: &Stage, camera: &OrbitCamera, options: &ViewOptions) -> Vec<Item> {
    let c = &stage.model.character;
    let mut items = Vec::new();
    let state = stage.state();
    scene::character_items(c, state, &CharacterStyle::default(), &mut items);
    if options.shadows {
        scene::shadow_items(c, state, Vec3::ZERO, &mut items);
    }
    if options.contacts {
        scene::contact_items(c, state, &stage.contacts(), &mut items);
    }
    if options.ghost != Ghost::Off && stage.has_policy() {
        let offset = ghost_offset_m(camera, options.ghost);
        let style = CharacterStyle {
            tint_rgb: Some(GHOST_RGB),
            alpha: 0.35,
            offset_m: offset,
        };
        scene::character_items(c, stage.reference_state(), &style, &mut items);
    }
    if let Some((body, force)) = stage.active_push() {
        let at = state.body_pos_m[body];
        // 1 m of arrow per 500 N, ending at the body.
        scene::arrow_items(at - force / 500.0, at, [1.0, 0.55, 0.0, 1.0], &mut items);
    }
    items
}

/// The frame for a view of `width` × `height` pixels.
pub fn frame(
    stage: &Stage,
    camera: &OrbitCamera,
    options: &ViewOptions,
    size_px: [u32; 2],
) -> SceneFrame {
    let aspect = size_px[0] as f32 / size_px[1].max(1) as f32;
    SceneFrame {
        items: stage_items(stage, camera, options),
        view_proj: camera.view_projection(aspect),
        eye_m: camera.eye_m(),
        clear_rgb: SKY_RGB,
        ground: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::ViewPreset;

    #[test]
    fn offset_ghost_goes_to_the_camera_right() {
        // Side view (eye on +z): the image's right is +x.
        let side = OrbitCamera::preset(ViewPreset::Side, Vec3::ZERO);
        assert!(ghost_offset_m(&side, Ghost::Offset).distance(Vec3::X) < 1e-6);
        // Front view (eye on +x): the image's right is −z.
        let front = OrbitCamera::preset(ViewPreset::Front, Vec3::ZERO);
        assert!(ghost_offset_m(&front, Ghost::Offset).distance(-Vec3::Z) < 1e-6);
        assert_eq!(ghost_offset_m(&front, Ghost::Overlay), Vec3::ZERO);
        // Cross-check with the projection: the offset point lands right of the target.
        let p = side.project_px(ghost_offset_m(&side, Ghost::Offset), 800, 600);
        assert!(p.is_some_and(|(x, _)| x > 400.0));
    }
}
