//! What an imported character needs and the file does not say, by fixed rules (documented in
//! docs/CHARACTERS.md, "Defaults"): PD gains from each joint's subtree inertia, torque limits
//! from the gains, spherical limits, pose weights, fall-contact bodies, end effectors and
//! left/right pairs from the names.

use glam::Vec3;

use crate::character::{Character, JointKind, Shape};

/// The PD loop's natural frequency (rad/s): Kp = ω²·I, where I is the joint's subtree inertia.
pub const PD_OMEGA_RAD_PER_S: f32 = 20.0;
/// The PD loop's damping ratio: Kd = 2ζω·I (with ω = 20 and ζ = 1, Kd = Kp / 10, DeepMimic's
/// ratio).
pub const PD_DAMPING_RATIO: f32 = 1.0;
/// Torque limit = Kp × this angle (rad), where the file gives none: the torque that holds a
/// 0.3 rad error (DeepMimic's humanoid has 0.2-0.4).
pub const TORQUE_LIMIT_ERROR_RAD: f32 = 0.3;
/// Spherical joints without a range get ±this about each axis (rad): DeepMimic's humanoid's
/// chest, neck-to-hip range.
pub const SPHERICAL_LIMIT_RAD: f32 = 1.2;

/// Moment of inertia (kg·m²) of each joint's subtree about the joint, at rest: each shape's own
/// largest principal moment plus its mass at its centre's distance from the joint. One pass
/// from the leaves up: with M = Σm, S = Σm·c and Q = Σ(I + m·|c|²) over a subtree, the sum
/// about the joint at p is Q − 2p·S + |p|²M.
pub fn subtree_inertias_kg_m2(character: &Character) -> Vec<f32> {
    let origins = rest_origins_m(character);
    let n = character.joints.len();
    let mut mass = vec![0.0_f64; n];
    // In f64: the three sums cancel for a small subtree far from the origin.
    let wide = |v: Vec3| [f64::from(v.x), f64::from(v.y), f64::from(v.z)];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let mut first = vec![[0.0_f64; 3]; n];
    let mut second = vec![0.0_f64; n];
    for i in 0..n {
        let body = &character.bodies[i];
        for s in &body.shapes {
            let m = f64::from(s.mass_kg);
            let c = wide(origins[i] + body.offset_m + s.body_from_shape.translation);
            mass[i] += m;
            for (sum, v) in first[i].iter_mut().zip(c) {
                *sum += m * v;
            }
            second[i] += f64::from(own_inertia_kg_m2(s.shape, s.mass_kg)) + m * dot(c, c);
        }
    }
    // Parents come before children: adding each joint into its parent from the last one up
    // leaves every subtree's sums at its root joint.
    for i in (0..n).rev() {
        if let Some(p) = character.joints[i].parent {
            mass[p] += mass[i];
            let add = first[i];
            for (sum, v) in first[p].iter_mut().zip(add) {
                *sum += v;
            }
            second[p] += second[i];
        }
    }
    (0..n)
        .map(|j| {
            let p = wide(origins[j]);
            (second[j] - 2.0 * dot(p, first[j]) + dot(p, p) * mass[j]).max(0.0) as f32
        })
        .collect()
}

/// Each joint's origin at rest (every frame is aligned with the root's at rest).
fn rest_origins_m(character: &Character) -> Vec<Vec3> {
    let mut out: Vec<Vec3> = Vec::with_capacity(character.joints.len());
    for joint in &character.joints {
        let base = joint
            .parent
            .and_then(|p| out.get(p).copied())
            .unwrap_or(Vec3::ZERO);
        out.push(base + joint.offset_m);
    }
    out
}

/// A shape's largest principal moment (kg·m²); a capsule counts as a cylinder of its full
/// length.
fn own_inertia_kg_m2(shape: Shape, mass_kg: f32) -> f32 {
    match shape {
        Shape::Sphere { radius_m } => 0.4 * mass_kg * radius_m * radius_m,
        Shape::Box { size_m } => {
            let s = size_m * size_m;
            mass_kg / 12.0 * (s.x + s.y).max(s.y + s.z).max(s.x + s.z)
        }
        Shape::Cylinder { radius_m, length_m } => cylinder(mass_kg, radius_m, length_m),
        Shape::Capsule { radius_m, length_m } => {
            cylinder(mass_kg, radius_m, length_m + 2.0 * radius_m)
        }
        Shape::Ellipsoid { radii_m } => {
            let s = radii_m * radii_m;
            0.2 * mass_kg * (s.x + s.y).max(s.y + s.z).max(s.x + s.z)
        }
    }
}

fn cylinder(mass_kg: f32, radius_m: f32, length_m: f32) -> f32 {
    let across = mass_kg * (3.0 * radius_m * radius_m + length_m * length_m) / 12.0;
    let along = 0.5 * mass_kg * radius_m * radius_m;
    across.max(along)
}

/// Fills the gains, torque limits and spherical limits the file left unset (`effort_nm`: the
/// file's torque limit per joint, if any).
pub fn fill_control(character: &mut Character, effort_nm: &[Option<f32>]) {
    let inertia = subtree_inertias_kg_m2(character);
    for (j, joint) in character.joints.iter_mut().enumerate() {
        if matches!(joint.kind, JointKind::Free | JointKind::Fixed) {
            continue;
        }
        let omega = PD_OMEGA_RAD_PER_S;
        joint.kp_nm_per_rad = omega * omega * inertia[j];
        joint.kd_nm_s_per_rad = 2.0 * PD_DAMPING_RATIO * omega * inertia[j];
        joint.torque_limit_nm = Some(
            effort_nm
                .get(j)
                .copied()
                .flatten()
                .unwrap_or(joint.kp_nm_per_rad * TORQUE_LIMIT_ERROR_RAD),
        );
        if joint.kind == JointKind::Spherical && joint.limits_rad.is_empty() {
            joint.limits_rad = vec![[-SPHERICAL_LIMIT_RAD, SPHERICAL_LIMIT_RAD]; 3];
        }
    }
}

/// The left/right partner names of `name`: `right_X`/`left_X`, `r_X`/`l_X`, and, where both
/// exist, `rX`/`lX` (the CMU skeleton's `rfemur`/`lfemur`).
fn partner(name: &str) -> Option<String> {
    for (r, l) in [("right_", "left_"), ("r_", "l_"), ("R_", "L_"), ("r", "l")] {
        if let Some(rest) = name.strip_prefix(r)
            && !rest.is_empty()
        {
            return Some(format!("{l}{rest}"));
        }
    }
    None
}

/// Fills the pose weights (1 for every joint that moves, 0 for fixed ones), the left/right
/// pairs from the names, the fall-contact bodies (those without a partner: the trunk and the
/// head) and the end effectors (leaves of the tree that have a partner: feet and hands).
pub fn fill_reward_roles(character: &mut Character) {
    let n = character.joints.len();
    let index: std::collections::HashMap<&str, usize> = character
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| (j.name.as_str(), i))
        .collect();
    let mut pairs = Vec::new();
    let mut paired = vec![false; n];
    for (i, joint) in character.joints.iter().enumerate() {
        if let Some(other) = partner(&joint.name)
            && let Some(&k) = index.get(other.as_str())
            && joint.kind == character.joints[k].kind
            && !paired[i]
            && !paired[k]
        {
            pairs.push((i, k));
            paired[i] = true;
            paired[k] = true;
        }
    }
    let mut has_child = vec![false; n];
    for joint in &character.joints {
        if let Some(p) = joint.parent {
            has_child[p] = true;
        }
    }
    for (i, joint) in character.joints.iter_mut().enumerate() {
        joint.pose_weight = if joint.kind == JointKind::Fixed {
            0.0
        } else {
            1.0
        };
        joint.end_effector = paired[i] && !has_child[i];
        // A massless link between hinges has no shape to touch the ground with.
        character.bodies[i].fall_contact = !paired[i] && !character.bodies[i].shapes.is_empty();
    }
    character.mirror_pairs = pairs;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partners_follow_the_three_naming_schemes() {
        assert_eq!(partner("right_knee").as_deref(), Some("left_knee"));
        assert_eq!(partner("r_hip").as_deref(), Some("l_hip"));
        assert_eq!(partner("rfemur").as_deref(), Some("lfemur"));
        // "root" has a candidate ("loot"); it only pairs when a joint of that name exists.
        assert_eq!(partner("root").as_deref(), Some("loot"));
        assert_eq!(partner("left_knee"), None);
        assert_eq!(partner("r"), None);
    }

    #[test]
    fn subtree_inertia_by_hand() {
        // A 1 kg ball of radius 0.1 at the root's origin; a knee 1 m below it carrying a 2 kg
        // ball of radius 0.5 another 1 m down. About the knee: 2/5·2·0.25 + 2·1² = 2.2.
        // About the root: its own 2/5·1·0.01 = 0.004, plus 0.2 + 2·2² = 8.2.
        let text = r#"name = "t"
[[joints]]
name = "root"
type = "free"
body = { shape = "sphere", radius_m = 0.1, mass_kg = 1.0 }
[[joints]]
name = "knee"
type = "revolute"
parent = "root"
offset_m = [0.0, -1.0, 0.0]
body = { shape = "sphere", radius_m = 0.5, offset_m = [0.0, -1.0, 0.0], mass_kg = 2.0 }
"#;
        let c = crate::character_toml::parse(text, "t.toml").unwrap();
        let inertia = subtree_inertias_kg_m2(&c);
        assert!((inertia[1] - 2.2).abs() < 1e-5, "{inertia:?}");
        assert!((inertia[0] - 8.204).abs() < 1e-5, "{inertia:?}");
    }

    #[test]
    fn closed_form_inertias() {
        // Sphere: 2/5 m r². Box 1×2×3 of 12 kg: (4 + 9) = 13. Cylinder r 1, L 3, 12 kg:
        // across (3 + 9) = 12, along 6: 12.
        assert!((own_inertia_kg_m2(Shape::Sphere { radius_m: 0.5 }, 2.0) - 0.2).abs() < 1e-6);
        let b = Shape::Box {
            size_m: Vec3::new(1.0, 2.0, 3.0),
        };
        assert!((own_inertia_kg_m2(b, 12.0) - 13.0).abs() < 1e-5);
        let c = Shape::Cylinder {
            radius_m: 1.0,
            length_m: 3.0,
        };
        assert!((own_inertia_kg_m2(c, 12.0) - 12.0).abs() < 1e-5);
        // Ellipsoid radii 1, 2, 3 of 5 kg: m/5·(b² + c²) = 4 + 9 = 13.
        let e = Shape::Ellipsoid {
            radii_m: Vec3::new(1.0, 2.0, 3.0),
        };
        assert!((own_inertia_kg_m2(e, 5.0) - 13.0).abs() < 1e-5);
    }
}
