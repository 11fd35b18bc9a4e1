//! The 3D views: one per pane side by side, each with its camera input, its drawn frame and
//! its caption.

use std::sync::Arc;

use egui::{Color32, PointerButton, Pos2, Vec2};
use glam::Vec3;

use super::ViewerApp;
use crate::camera::OrbitCamera;
use crate::gpu::SceneCallback;
use crate::view;

/// Mouse-wheel points per unit of [`OrbitCamera::zoom`].
const WHEEL_POINTS_PER_ZOOM: f32 = 50.0;

/// Where a view's caption starts, from its top-left corner (points).
const CAPTION_OFFSET: Vec2 = Vec2::new(10.0, 8.0);

/// The caption's font size (points).
const CAPTION_FONT_SIZE: f32 = 15.0;

impl ViewerApp {
    /// Where body `body` of pane `k` appeared in the last frame (points), for scripted input.
    pub fn body_screen_pos(&self, k: usize, body: usize, pixels_per_point: f32) -> Option<Pos2> {
        let pane = self.panes.get(k)?;
        let at = *pane.stage.state().body_pos_m.get(body)?;
        project_to_rect(&pane.camera, at, pane.view_rect?, pixels_per_point)
    }

    /// The panes side by side in the central panel.
    pub(super) fn views_ui(&mut self, ui: &mut egui::Ui) {
        let full = ui.available_rect_before_wrap();
        let n = self.panes.len().max(1);
        let w = full.width() / n as f32;
        for k in 0..self.panes.len() {
            let rect = egui::Rect::from_min_size(
                full.min + Vec2::new(w * k as f32, 0.0),
                Vec2::new(w, full.height()),
            );
            self.view_ui(ui, k, rect);
        }
    }

    /// Pane `k` in `rect`: orbit, zoom, follow, drag pushes, the scene and its caption.
    fn view_ui(&mut self, ui: &mut egui::Ui, k: usize, rect: egui::Rect) {
        let id = ui.make_persistent_id(("view", k));
        let response = ui.interact(rect, id, egui::Sense::click_and_drag());
        let size_px = rect_size_px(rect, ui.ctx().pixels_per_point());
        let pane = &mut self.panes[k];
        if response.dragged_by(PointerButton::Primary) {
            let d = response.drag_delta();
            pane.camera.orbit(d.x, d.y);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                pane.camera.zoom(scroll / WHEEL_POINTS_PER_ZOOM);
            }
        }
        let root = pane.stage.root_m();
        pane.camera.follow_root(root);
        pane.view_rect = Some(rect);
        let arrow = self.drag_push(ui, &response, k, rect);
        let pane = &self.panes[k];
        let mut frame = view::frame(&pane.stage, &pane.camera, &self.options, size_px);
        frame.items.extend(arrow);
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            SceneCallback {
                view_id: pane.view_id,
                size_px,
                frame: Arc::new(frame),
            },
        ));
        let s = &pane.stage;
        let status = if s.last_done == sim::Done::Running {
            ""
        } else {
            "  -  fell"
        };
        ui.painter().text(
            rect.min + CAPTION_OFFSET,
            egui::Align2::LEFT_TOP,
            format!("{}  t = {:.1} s{status}", s.source.label(), s.time_secs),
            egui::FontId::proportional(CAPTION_FONT_SIZE),
            Color32::from_gray(20),
        );
    }
}

/// The pixel size of a view drawn in `rect` (points): what its render target and its
/// projection both use.
fn rect_size_px(rect: egui::Rect, ppp: f32) -> [u32; 2] {
    [
        (rect.width() * ppp).round().max(1.0) as u32,
        (rect.height() * ppp).round().max(1.0) as u32,
    ]
}

/// Where `world_m` appears in a view drawn in `rect` (points) by `camera`.
pub(super) fn project_to_rect(
    camera: &OrbitCamera,
    world_m: Vec3,
    rect: egui::Rect,
    ppp: f32,
) -> Option<Pos2> {
    let [w_px, h_px] = rect_size_px(rect, ppp);
    camera
        .project_px(world_m, w_px, h_px)
        .map(|(x, y)| rect.min + Vec2::new(x / ppp, y / ppp))
}
