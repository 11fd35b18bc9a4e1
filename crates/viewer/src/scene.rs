//! The scene as plain data: instances of three unit meshes (sphere, cylinder, cube) built from
//! a character's state, with no GPU involved, so it is unit-tested.
//!
//! Unit meshes: a sphere of radius 1, a cylinder of radius 1 from y = −1 to 1, a cube from −1
//! to 1. An instance's `model` matrix scales and places one of them. A capsule becomes a
//! cylinder and two spheres.

use glam::{Mat4, Quat, Vec3};
use motion::{Character, Shape};
use sim::CharState;

/// Which unit mesh an instance draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Mesh {
    /// Radius 1.
    Sphere,
    /// Radius 1, y from −1 to 1.
    Cylinder,
    /// −1..1 on every axis.
    Cube,
}

/// Drawing order and blending: opaque first, then translucent without depth writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Layer {
    /// Depth-tested and written.
    Opaque,
    /// Alpha-blended after the opaque layer (ghost, shadows, markers).
    Translucent,
}

/// One instance as the GPU reads it: a column-major model matrix and a linear RGBA colour.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Instance {
    /// Unit mesh → world.
    pub model: [[f32; 4]; 4],
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// A mesh instance in a layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Item {
    /// The unit mesh.
    pub mesh: Mesh,
    /// Opaque or translucent.
    pub layer: Layer,
    /// Placement and colour.
    pub instance: Instance,
}

impl Item {
    fn new(mesh: Mesh, model: Mat4, color: [f32; 4]) -> Self {
        let layer = if color[3] < 0.999 {
            Layer::Translucent
        } else {
            Layer::Opaque
        };
        Self {
            mesh,
            layer,
            instance: Instance {
                model: model.to_cols_array_2d(),
                color,
            },
        }
    }

    /// The instance's translation (m).
    pub fn center_m(&self) -> Vec3 {
        Mat4::from_cols_array_2d(&self.instance.model)
            .w_axis
            .truncate()
    }
}

/// How a character is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CharacterStyle {
    /// Replaces every body's own colour when set (RGB; the alpha below still applies).
    pub tint_rgb: Option<[f32; 3]>,
    /// Opacity: 1 for the simulated character, about 0.35 for the reference ghost.
    pub alpha: f32,
    /// Added to every position (m): the ghost's sideways offset.
    pub offset_m: Vec3,
}

impl Default for CharacterStyle {
    fn default() -> Self {
        Self {
            tint_rgb: None,
            alpha: 1.0,
            offset_m: Vec3::ZERO,
        }
    }
}

/// The ghost's look: light blue, translucent.
pub const GHOST_RGB: [f32; 3] = [0.35, 0.6, 1.0];

/// Appends the bodies of `character` in `state`.
pub fn character_items(
    character: &Character,
    state: &CharState,
    style: &CharacterStyle,
    out: &mut Vec<Item>,
) {
    for (j, body) in character.bodies.iter().enumerate() {
        let pos = state.body_pos_m[j] + style.offset_m;
        let rot = state.body_rot[j];
        let rgb =
            style
                .tint_rgb
                .unwrap_or([body.color_rgba[0], body.color_rgba[1], body.color_rgba[2]]);
        let color = [rgb[0], rgb[1], rgb[2], body.color_rgba[3] * style.alpha];
        for s in &body.shapes {
            let t = s.body_from_shape;
            shape_items(
                &s.shape,
                pos + rot * t.translation,
                rot * t.rotation,
                color,
                out,
            );
        }
    }
}

fn shape_items(shape: &Shape, pos: Vec3, rot: Quat, color: [f32; 4], out: &mut Vec<Item>) {
    let place = |scale: Vec3, local: Vec3| {
        Mat4::from_scale_rotation_translation(scale, rot, pos + rot * local)
    };
    match *shape {
        Shape::Sphere { radius_m } => {
            out.push(Item::new(
                Mesh::Sphere,
                place(Vec3::splat(radius_m), Vec3::ZERO),
                color,
            ));
        }
        Shape::Capsule { radius_m, length_m } => {
            let h = 0.5 * length_m;
            out.push(Item::new(
                Mesh::Cylinder,
                place(Vec3::new(radius_m, h, radius_m), Vec3::ZERO),
                color,
            ));
            for y in [-h, h] {
                out.push(Item::new(
                    Mesh::Sphere,
                    place(Vec3::splat(radius_m), Vec3::new(0.0, y, 0.0)),
                    color,
                ));
            }
        }
        Shape::Cylinder { radius_m, length_m } => {
            out.push(Item::new(
                Mesh::Cylinder,
                place(Vec3::new(radius_m, 0.5 * length_m, radius_m), Vec3::ZERO),
                color,
            ));
        }
        Shape::Box { size_m } => {
            out.push(Item::new(
                Mesh::Cube,
                place(0.5 * size_m, Vec3::ZERO),
                color,
            ));
        }
        Shape::Ellipsoid { radii_m } => {
            out.push(Item::new(Mesh::Sphere, place(radii_m, Vec3::ZERO), color));
        }
    }
}

/// A rough horizontal size of a shape (m), for its shadow.
fn footprint_radius_m(shape: &Shape) -> f32 {
    match *shape {
        Shape::Sphere { radius_m } => radius_m,
        Shape::Capsule { radius_m, length_m } => radius_m + 0.25 * length_m,
        Shape::Cylinder { radius_m, length_m } => radius_m + 0.25 * length_m,
        Shape::Box { size_m } => 0.5 * size_m.x.max(size_m.z),
        Shape::Ellipsoid { radii_m } => radii_m.x.max(radii_m.z),
    }
}

/// A rough horizontal size of a body (m), for its shadow: its largest shape's, and the
/// offset of that shape from the body's centre (0 for a massless link, which casts none).
fn body_footprint_radius_m(body: &motion::Body) -> f32 {
    body.shapes
        .iter()
        .map(|s| footprint_radius_m(&s.shape) + s.body_from_shape.translation.length())
        .fold(0.0, f32::max)
}

/// Height of shadows and markers above the ground (m), enough to win the depth test.
pub const DECAL_HEIGHT_M: f32 = 0.002;

/// Appends a blob shadow under every body: a dark disc on the ground, fainter and wider the
/// higher the body is (fading out at 2 m).
pub fn shadow_items(character: &Character, state: &CharState, offset_m: Vec3, out: &mut Vec<Item>) {
    for (j, body) in character.bodies.iter().enumerate() {
        let p = state.body_pos_m[j] + offset_m;
        let height = p.y.max(0.0);
        let strength = (1.0 - height / 2.0).clamp(0.0, 1.0);
        if strength <= 0.0 {
            continue;
        }
        let r = body_footprint_radius_m(body) * (1.0 + 0.3 * height);
        if r <= 0.0 {
            continue;
        }
        out.push(Item::new(
            Mesh::Cylinder,
            Mat4::from_scale_rotation_translation(
                Vec3::new(r, 0.0005, r),
                Quat::IDENTITY,
                Vec3::new(p.x, DECAL_HEIGHT_M, p.z),
            ),
            [0.0, 0.0, 0.0, 0.35 * strength],
        ));
    }
}

/// Appends a red ring marker under every body that touches the ground.
pub fn contact_items(
    character: &Character,
    state: &CharState,
    contacts: &[bool],
    out: &mut Vec<Item>,
) {
    for (j, touching) in contacts.iter().enumerate().take(character.bodies.len()) {
        if !touching {
            continue;
        }
        let p = state.body_pos_m[j];
        out.push(Item::new(
            Mesh::Cylinder,
            Mat4::from_scale_rotation_translation(
                Vec3::new(0.08, 0.001, 0.08),
                Quat::IDENTITY,
                Vec3::new(p.x, 2.0 * DECAL_HEIGHT_M, p.z),
            ),
            [0.9, 0.1, 0.1, 0.8],
        ));
    }
}

/// Appends an arrow from `from_m` to `to_m` (a shaft and a ball at the head), for pushes.
pub fn arrow_items(from_m: Vec3, to_m: Vec3, color: [f32; 4], out: &mut Vec<Item>) {
    let d = to_m - from_m;
    let len = d.length();
    if len < 1e-4 {
        return;
    }
    let rot = Quat::from_rotation_arc(Vec3::Y, d / len);
    out.push(Item::new(
        Mesh::Cylinder,
        Mat4::from_scale_rotation_translation(
            Vec3::new(0.015, 0.5 * len, 0.015),
            rot,
            from_m + 0.5 * d,
        ),
        color,
    ));
    out.push(Item::new(
        Mesh::Sphere,
        Mat4::from_scale_rotation_translation(Vec3::splat(0.04), Quat::IDENTITY, to_m),
        color,
    ));
}

/// Sorts items by layer then mesh, so the renderer draws each run with one call.
pub fn sort_for_drawing(items: &mut [Item]) {
    items.sort_by_key(|i| (i.layer, i.mesh));
}

#[cfg(test)]
mod tests {
    use super::*;
    use motion::{Kinematics, Pose};

    fn humanoid() -> Character {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/characters/humanoid3d.toml"
        );
        motion::character_toml::load(std::path::Path::new(path)).unwrap_or_else(|e| panic!("{e}"))
    }

    fn rest_state(c: &Character) -> CharState {
        let mut kin = Kinematics::new(c);
        kin.compute(c, &Pose::rest(c));
        let mut s = CharState::new(c);
        s.copy_from_kinematics(&kin);
        s
    }

    #[test]
    fn one_item_per_shape_part_at_the_body_centres() {
        let c = humanoid();
        let s = rest_state(&c);
        let mut items = Vec::new();
        character_items(&c, &s, &CharacterStyle::default(), &mut items);
        let expected: usize = c
            .bodies
            .iter()
            .flat_map(|b| &b.shapes)
            .map(|s| match s.shape {
                Shape::Capsule { .. } => 3,
                _ => 1,
            })
            .sum();
        assert_eq!(items.len(), expected);
        assert!(items.iter().all(|i| i.layer == Layer::Opaque));
        // The first item is the root body's shape, centred at the root body's position.
        assert!(items[0].center_m().distance(s.body_pos_m[0]) < 1e-5);
    }

    #[test]
    fn a_capsule_is_a_cylinder_and_two_end_spheres() {
        let mut items = Vec::new();
        let rot = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        shape_items(
            &Shape::Capsule {
                radius_m: 0.05,
                length_m: 0.4,
            },
            Vec3::new(1.0, 2.0, 3.0),
            rot,
            [1.0; 4],
            &mut items,
        );
        assert_eq!(items.len(), 3);
        assert_eq!(items[0].mesh, Mesh::Cylinder);
        // Rotating local +y by 90° about z gives −x: the end spheres sit at x = 1 ∓ 0.2.
        let ends: Vec<Vec3> = items[1..].iter().map(Item::center_m).collect();
        assert!(
            ends[0].distance(Vec3::new(1.2, 2.0, 3.0)) < 1e-5,
            "{ends:?}"
        );
        assert!(
            ends[1].distance(Vec3::new(0.8, 2.0, 3.0)) < 1e-5,
            "{ends:?}"
        );
        // The cylinder's unit y half-height (1) becomes 0.2 m: its model's y column has
        // length 0.2.
        let m = Mat4::from_cols_array_2d(&items[0].instance.model);
        assert!((m.y_axis.truncate().length() - 0.2).abs() < 1e-6);
    }

    #[test]
    fn ghost_is_translucent_tinted_and_offset() {
        let c = humanoid();
        let s = rest_state(&c);
        let mut items = Vec::new();
        let style = CharacterStyle {
            tint_rgb: Some(GHOST_RGB),
            alpha: 0.35,
            offset_m: Vec3::new(0.0, 0.0, 1.0),
        };
        character_items(&c, &s, &style, &mut items);
        assert!(items.iter().all(|i| i.layer == Layer::Translucent));
        assert!((items[0].instance.color[3] - 0.35).abs() < 1e-6);
        assert_eq!(&items[0].instance.color[..3], &GHOST_RGB);
        assert!(items[0].center_m().distance(s.body_pos_m[0] + Vec3::Z) < 1e-5);
    }

    #[test]
    fn shadows_sit_on_the_ground_and_fade_with_height() {
        let c = humanoid();
        let mut s = rest_state(&c);
        let mut items = Vec::new();
        shadow_items(&c, &s, Vec3::ZERO, &mut items);
        assert!(!items.is_empty());
        assert!(
            items
                .iter()
                .all(|i| (i.center_m().y - DECAL_HEIGHT_M).abs() < 1e-6)
        );
        // Lift everything 5 m: beyond the 2 m fade, no shadows.
        for p in &mut s.body_pos_m {
            p.y += 5.0;
        }
        items.clear();
        shadow_items(&c, &s, Vec3::ZERO, &mut items);
        assert!(items.is_empty());
    }

    #[test]
    fn arrow_runs_from_tail_to_head() {
        let mut items = Vec::new();
        arrow_items(Vec3::ZERO, Vec3::new(0.0, 0.0, 2.0), [1.0; 4], &mut items);
        assert_eq!(items.len(), 2);
        assert!(items[0].center_m().distance(Vec3::new(0.0, 0.0, 1.0)) < 1e-6);
        assert!(items[1].center_m().distance(Vec3::new(0.0, 0.0, 2.0)) < 1e-6);
        let mut sorted = vec![items[1], items[0]];
        sort_for_drawing(&mut sorted);
        assert_eq!(sorted[0].mesh, Mesh::Sphere);
    }
}
