//! The orbit camera: a target point, yaw, pitch and distance; fixed side and front views; the
//! view and projection matrices (right-handed, y up, wgpu's depth range 0..1) and the
//! projection of world points to pixels.

use glam::{Mat4, Vec3, Vec4};

/// Preset views. The character faces +x and y is up, so the side view looks along −z (the
/// character walks left to right) and the front view looks along −x (at its face).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ViewPreset {
    /// From +z, the character walking to the right.
    Side,
    /// From +x, facing the character.
    Front,
}

/// An orbit camera around `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// The point looked at (m).
    pub target_m: Vec3,
    /// Rotation about +y (rad); 0 puts the eye on +z.
    pub yaw_rad: f32,
    /// Elevation (rad); positive looks down from above. Clamped to ±1.5.
    pub pitch_rad: f32,
    /// Eye distance from the target (m).
    pub distance_m: f32,
    /// Vertical field of view (rad).
    pub fov_y_rad: f32,
    /// Whether the target follows the character's root (in x and z).
    pub follow: bool,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        Self::preset(ViewPreset::Side, Vec3::new(0.0, 0.9, 0.0))
    }
}

impl OrbitCamera {
    /// Closest and farthest eye distances (m).
    pub const DISTANCE_RANGE_M: (f32, f32) = (0.5, 40.0);
    /// Near and far clip planes (m).
    pub const CLIP_M: (f32, f32) = (0.05, 200.0);

    /// A fixed view of `target_m` from 4 m, slightly from above.
    pub fn preset(view: ViewPreset, target_m: Vec3) -> Self {
        let yaw_rad = match view {
            ViewPreset::Side => 0.0,
            ViewPreset::Front => std::f32::consts::FRAC_PI_2,
        };
        Self {
            target_m,
            yaw_rad,
            pitch_rad: 0.12,
            distance_m: 4.0,
            fov_y_rad: 45_f32.to_radians(),
            follow: true,
        }
    }

    /// The eye position (m).
    pub fn eye_m(&self) -> Vec3 {
        let (sy, cy) = self.yaw_rad.sin_cos();
        let (sp, cp) = self.pitch_rad.sin_cos();
        self.target_m + self.distance_m * Vec3::new(sy * cp, sp, cy * cp)
    }

    /// The image's right direction projected on the ground (unit): forward × up with
    /// forward = −(eye direction).
    pub fn right_horizontal(&self) -> Vec3 {
        let (s, c) = self.yaw_rad.sin_cos();
        Vec3::new(c, 0.0, -s)
    }

    /// The horizontal direction from the target towards the eye (unit).
    pub fn toward_eye_horizontal(&self) -> Vec3 {
        let (s, c) = self.yaw_rad.sin_cos();
        Vec3::new(s, 0.0, c)
    }

    /// World → camera.
    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye_m(), self.target_m, Vec3::Y)
    }

    /// Camera → clip space for an image `aspect` = width / height.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        // wgpu's clip space is DirectX's: y up, depth 0..1.
        glam::camera::rh::proj::directx::perspective(
            self.fov_y_rad,
            aspect.max(1e-3),
            Self::CLIP_M.0,
            Self::CLIP_M.1,
        )
    }

    /// World → clip space.
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// Orbits by a mouse drag of (dx, dy) pixels (0.01 rad per pixel).
    pub fn orbit(&mut self, dx_px: f32, dy_px: f32) {
        self.yaw_rad -= 0.01 * dx_px;
        self.pitch_rad = (self.pitch_rad + 0.01 * dy_px).clamp(-1.5, 1.5);
    }

    /// Zooms by `steps` scroll steps (each 10% closer; negative moves away).
    pub fn zoom(&mut self, steps: f32) {
        let (lo, hi) = Self::DISTANCE_RANGE_M;
        self.distance_m = (self.distance_m * 0.9_f32.powf(steps)).clamp(lo, hi);
    }

    /// Follow mode: keeps the target over the character's root (x and z), at the height it
    /// had.
    pub fn follow_root(&mut self, root_m: Vec3) {
        if self.follow {
            self.target_m.x = root_m.x;
            self.target_m.z = root_m.z;
        }
    }

    /// The pixel (x right, y down, origin at the top-left corner) where `world_m` appears in
    /// a `width` × `height` image, or `None` behind the eye.
    pub fn project_px(&self, world_m: Vec3, width: u32, height: u32) -> Option<(f32, f32)> {
        let clip = self.view_projection(width as f32 / height.max(1) as f32)
            * Vec4::new(world_m.x, world_m.y, world_m.z, 1.0);
        if clip.w <= 1e-6 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some((
            (ndc.x * 0.5 + 0.5) * width as f32,
            (0.5 - ndc.y * 0.5) * height as f32,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_view_puts_the_eye_on_plus_z_and_x_to_the_right() {
        let mut c = OrbitCamera::preset(ViewPreset::Side, Vec3::new(0.0, 1.0, 0.0));
        c.pitch_rad = 0.0;
        // Hand-worked: yaw 0, pitch 0, 4 m → eye (0, 1, 4).
        assert!(c.eye_m().distance(Vec3::new(0.0, 1.0, 4.0)) < 1e-6);
        // The target projects to the image centre.
        let (x, y) = c.project_px(Vec3::new(0.0, 1.0, 0.0), 800, 600).unwrap();
        assert!((x - 400.0).abs() < 1e-3 && (y - 300.0).abs() < 1e-3);
        // A point 1 m along +x at the target's depth (4 m): ndc.x = 1 / (4 · tan(22.5°) · aspect).
        let (x, _) = c.project_px(Vec3::new(1.0, 1.0, 0.0), 800, 600).unwrap();
        let ndc_x = 1.0 / (4.0 * 22.5_f32.to_radians().tan() * (800.0 / 600.0));
        assert!((x - (400.0 + ndc_x * 400.0)).abs() < 1e-2, "{x}");
        // 1 m up moves up the image (smaller y).
        let (_, y) = c.project_px(Vec3::new(0.0, 2.0, 0.0), 800, 600).unwrap();
        assert!(y < 300.0);
    }

    #[test]
    fn front_view_looks_along_minus_x() {
        let mut c = OrbitCamera::preset(ViewPreset::Front, Vec3::ZERO);
        c.pitch_rad = 0.0;
        assert!(c.eye_m().distance(Vec3::new(4.0, 0.0, 0.0)) < 1e-5);
        // Eye on +x looking along −x with y up: the image's right is forward × up =
        // (−1, 0, 0) × (0, 1, 0) = (0, 0, −1), so a point at −z lies right of the centre.
        let (x, _) = c.project_px(Vec3::new(0.0, 0.0, -1.0), 800, 600).unwrap();
        assert!(x > 400.0);
        // Points behind the eye do not project.
        assert!(c.project_px(Vec3::new(10.0, 0.0, 0.0), 800, 600).is_none());
    }

    #[test]
    fn zoom_and_orbit_stay_in_range() {
        let mut c = OrbitCamera::default();
        c.zoom(1.0);
        assert!((c.distance_m - 3.6).abs() < 1e-5);
        c.zoom(-1000.0);
        assert_eq!(c.distance_m, OrbitCamera::DISTANCE_RANGE_M.1);
        c.orbit(0.0, 1e6);
        assert_eq!(c.pitch_rad, 1.5);
        c.follow_root(Vec3::new(3.0, 0.2, -1.0));
        assert_eq!(c.target_m, Vec3::new(3.0, 0.9, -1.0));
    }
}
