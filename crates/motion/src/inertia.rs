//! Rotational inertia of shapes and bodies, and a pose's angular momentum about its centre of
//! mass: what a clip's flight must conserve ([`crate::mocap::flight_momentum`]).
//!
//! Every shape's mass is spread evenly over its volume, as the simulation spreads it. A
//! body's inertia tensor is about its frame's origin (its centre of mass), in its frame's
//! axes; world tensors are `R · I · Rᵀ`.

use glam::{Mat3, Vec3};

use crate::character::{Body, Character, Shape};
use crate::kinematics::Kinematics;

/// Principal moments (kg·m²) of `shape` of mass `mass_kg` about its centre, along its frame's
/// x, y and z axes (capsules and cylinders lie along y).
pub fn shape_moments_kg_m2(shape: Shape, mass_kg: f32) -> Vec3 {
    match shape {
        Shape::Sphere { radius_m } => Vec3::splat(0.4 * mass_kg * radius_m * radius_m),
        Shape::Box { size_m } => {
            let s = size_m * size_m;
            Vec3::new(s.y + s.z, s.x + s.z, s.x + s.y) * (mass_kg / 12.0)
        }
        Shape::Cylinder { radius_m, length_m } => {
            let r2 = radius_m * radius_m;
            let across = mass_kg * (3.0 * r2 + length_m * length_m) / 12.0;
            Vec3::new(across, 0.5 * mass_kg * r2, across)
        }
        Shape::Capsule { radius_m, length_m } => capsule_moments(mass_kg, radius_m, length_m),
        Shape::Ellipsoid { radii_m } => {
            let s = radii_m * radii_m;
            Vec3::new(s.y + s.z, s.x + s.z, s.x + s.y) * (0.2 * mass_kg)
        }
    }
}

/// A capsule (a cylinder of length `h` capped by two hemispheres of radius `r`) as its
/// cylinder and its two caps, each cap moved from its own centre of mass (3r/8 inside its
/// flat face) to the capsule's centre by the parallel-axis rule.
fn capsule_moments(mass_kg: f32, r: f32, h: f32) -> Vec3 {
    let cyl_vol = std::f32::consts::PI * r * r * h;
    let ball_vol = 4.0 / 3.0 * std::f32::consts::PI * r * r * r;
    let m_cyl = mass_kg * cyl_vol / (cyl_vol + ball_vol);
    let m_ball = mass_kg - m_cyl;
    let along = 0.5 * m_cyl * r * r + 0.4 * m_ball * r * r;
    // Both caps about an axis across the capsule through its centre: a ball's 2/5 m r²,
    // less m d² for the caps' own centres (d = 3r/8 from the faces), plus m (h/2 + 3r/8)²
    // for where those centres sit.
    let d = 3.0 * r / 8.0;
    let caps = m_ball * (0.4 * r * r - d * d + (0.5 * h + d) * (0.5 * h + d));
    let across = m_cyl * (3.0 * r * r + h * h) / 12.0 + caps;
    Vec3::new(across, along, across)
}

/// `body`'s inertia tensor (kg·m²) about its frame's origin, in its frame's axes: each
/// shape's, rotated into the body frame and moved to the origin.
pub fn body_inertia_kg_m2(body: &Body) -> Mat3 {
    body.shapes.iter().fold(Mat3::ZERO, |acc, s| {
        let r = Mat3::from_quat(s.body_from_shape.rotation);
        let own = r * Mat3::from_diagonal(shape_moments_kg_m2(s.shape, s.mass_kg)) * r.transpose();
        acc + own + point_inertia(s.mass_kg, s.body_from_shape.translation)
    })
}

/// The inertia tensor of a point mass `mass_kg` at `p` about the origin: m (|p|² 1 − p pᵀ).
fn point_inertia(mass_kg: f32, p: Vec3) -> Mat3 {
    let outer = Mat3::from_cols(p * p.x, p * p.y, p * p.z);
    (Mat3::from_diagonal(Vec3::splat(p.length_squared())) - outer) * mass_kg
}

/// The character's bodies' inertia tensors, in body axes ([`body_inertia_kg_m2`]).
pub fn body_inertias_kg_m2(character: &Character) -> Vec<Mat3> {
    character.bodies.iter().map(body_inertia_kg_m2).collect()
}

/// Whole-body angular momentum (kg·m²/s) about the centre of mass, from the last
/// [`Kinematics::compute_with_vel`]: Σ m (x − c) × v + Σ R I Rᵀ ω over the bodies
/// (`inertias` from [`body_inertias_kg_m2`]). The centre of mass's own velocity adds nothing
/// (the bodies' mass-weighted offsets from it sum to zero).
pub fn angular_momentum_about_com(
    character: &Character,
    k: &Kinematics,
    inertias: &[Mat3],
) -> Vec3 {
    let c = k.com_m(character);
    let mut l = Vec3::ZERO;
    for (j, body) in character.bodies.iter().enumerate() {
        let t = &k.world_from_body[j];
        let r = Mat3::from_quat(t.rotation);
        let w = k.ang_vel_rad_per_s[j];
        l += (t.translation - c).cross(k.body_lin_vel_m_per_s[j]) * body.mass_kg;
        l += r * (inertias[j] * (r.transpose() * w));
    }
    l
}

/// Whole-body inertia tensor (kg·m²) about the centre of mass in world axes, the pose held
/// rigid (its "locked" inertia), from the last [`Kinematics::compute`]: turning the whole
/// pose at ω adds `locked · ω` to [`angular_momentum_about_com`].
pub fn locked_inertia_about_com(character: &Character, k: &Kinematics, inertias: &[Mat3]) -> Mat3 {
    let c = k.com_m(character);
    character
        .bodies
        .iter()
        .enumerate()
        .fold(Mat3::ZERO, |acc, (j, body)| {
            let t = &k.world_from_body[j];
            let r = Mat3::from_quat(t.rotation);
            acc + r * inertias[j] * r.transpose() + point_inertia(body.mass_kg, t.translation - c)
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Moments worked out by hand: a 2 kg box 0.1 × 0.2 × 0.3 m has m/12 (b² + c²) =
    /// 2/12 · (0.04 + 0.09) = 0.021667 about x, 2/12 · (0.01 + 0.09) = 0.016667 about y and
    /// 2/12 · (0.01 + 0.04) = 0.008333 about z; a 3 kg ball of radius 0.1 has 2/5 · 3 · 0.01 =
    /// 0.012.
    #[test]
    fn closed_form_moments() {
        let b = shape_moments_kg_m2(
            Shape::Box {
                size_m: Vec3::new(0.1, 0.2, 0.3),
            },
            2.0,
        );
        assert!(
            (b - Vec3::new(0.021_667, 0.016_667, 0.008_333))
                .abs()
                .max_element()
                < 1e-6
        );
        let s = shape_moments_kg_m2(Shape::Sphere { radius_m: 0.1 }, 3.0);
        assert!((s - Vec3::splat(0.012)).abs().max_element() < 1e-7);
    }

    /// A capsule's moments against a numerical integration over its volume (midpoint rule
    /// on a 200³ grid of its bounding box), and its limits: length 0 is a ball.
    #[test]
    fn capsule_moments_match_a_volume_integral() {
        let (r, h, m) = (0.05f64, 0.2f64, 4.0f64);
        let n = 200;
        let (half_x, half_y) = (r, 0.5 * h + r);
        let (mut count, mut ixx, mut iyy) = (0u64, 0.0f64, 0.0f64);
        for a in 0..n {
            let x = -half_x + (a as f64 + 0.5) * 2.0 * half_x / n as f64;
            for b in 0..n {
                let y = -half_y + (b as f64 + 0.5) * 2.0 * half_y / n as f64;
                for c in 0..n {
                    let z = -half_x + (c as f64 + 0.5) * 2.0 * half_x / n as f64;
                    let dy = (y.abs() - 0.5 * h).max(0.0);
                    if x * x + z * z + dy * dy <= r * r {
                        count += 1;
                        ixx += y * y + z * z;
                        iyy += x * x + z * z;
                    }
                }
            }
        }
        let (ixx, iyy) = (m * ixx / count as f64, m * iyy / count as f64);
        let got = shape_moments_kg_m2(
            Shape::Capsule {
                radius_m: r as f32,
                length_m: h as f32,
            },
            m as f32,
        );
        assert!(
            (f64::from(got.x) - ixx).abs() / ixx < 2e-3,
            "{got} vs {ixx}"
        );
        assert!(
            (f64::from(got.y) - iyy).abs() / iyy < 2e-3,
            "{got} vs {iyy}"
        );
        let ball = shape_moments_kg_m2(
            Shape::Capsule {
                radius_m: 0.1,
                length_m: 0.0,
            },
            3.0,
        );
        assert!((ball - Vec3::splat(0.012)).abs().max_element() < 1e-6);
    }
}
