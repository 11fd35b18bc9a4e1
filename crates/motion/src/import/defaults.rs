//! What an imported character needs and the file does not say, by fixed rules (documented in
//! docs/CHARACTERS.md, "Defaults"): PD gains from each joint's subtree inertia and, on a
//! leg, from the body it carries in single stance, torque limits from the gains, spherical limits, pose weights, fall-contact bodies, end effectors and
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
/// Gravity (m/s²) of the carried-load rule.
pub const GRAVITY_M_PER_S2: f32 = 9.81;
/// Feet, for the carried-load rule: the leaves of the tree whose centre of mass at rest is
/// within this height (m) of the lowest leaf's.
pub const FOOT_HEIGHT_TOLERANCE_M: f32 = 0.05;
/// Spherical joints without a range get ±this about each axis (rad): DeepMimic's humanoid's
/// chest, neck-to-hip range.
pub const SPHERICAL_LIMIT_RAD: f32 = 1.2;

/// Mass, first moment (Σm·c) and second moment (Σ(I + m·|c|²)) of each joint's subtree at
/// rest, in f64: the sums cancel for a small subtree far from the origin.
struct SubtreeSums {
    mass_kg: Vec<f64>,
    first_kg_m: Vec<[f64; 3]>,
    second_kg_m2: Vec<f64>,
}

fn wide(v: Vec3) -> [f64; 3] {
    [f64::from(v.x), f64::from(v.y), f64::from(v.z)]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn subtree_sums(character: &Character, origins: &[Vec3]) -> SubtreeSums {
    let n = character.joints.len();
    let mut mass = vec![0.0_f64; n];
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
    SubtreeSums {
        mass_kg: mass,
        first_kg_m: first,
        second_kg_m2: second,
    }
}

/// Moment of inertia (kg·m²) of each joint's subtree about the joint, at rest: each shape's own
/// largest principal moment plus its mass at its centre's distance from the joint. One pass
/// from the leaves up: with M = Σm, S = Σm·c and Q = Σ(I + m·|c|²) over a subtree, the sum
/// about the joint at p is Q − 2p·S + |p|²M.
pub fn subtree_inertias_kg_m2(character: &Character) -> Vec<f32> {
    let origins = rest_origins_m(character);
    subtree_inertias(character, &origins, &subtree_sums(character, &origins))
}

fn subtree_inertias(character: &Character, origins: &[Vec3], sums: &SubtreeSums) -> Vec<f32> {
    (0..character.joints.len())
        .map(|j| {
            let p = wide(origins[j]);
            (sums.second_kg_m2[j] - 2.0 * dot(p, sums.first_kg_m[j]) + dot(p, p) * sums.mass_kg[j])
                .max(0.0) as f32
        })
        .collect()
}

/// The gravitational stiffness (N·m/rad) of the load each leg joint carries in single stance:
/// m·g·L, with m the mass outside the joint's subtree and L the distance from the joint to that
/// mass's centre at rest (the stiffness at which an inverted pendulum of that load starts to
/// tip). Leg joints are those between the root and a foot: a leaf of the tree (a body with
/// mass and none below it) whose centre of mass at rest is within [`FOOT_HEIGHT_TOLERANCE_M`]
/// of the lowest leaf's. Other joints get 0.
pub fn carried_stiffness_nm_per_rad(character: &Character) -> Vec<f32> {
    let origins = rest_origins_m(character);
    carried_stiffness(character, &origins, &subtree_sums(character, &origins))
}

fn carried_stiffness(character: &Character, origins: &[Vec3], sums: &SubtreeSums) -> Vec<f32> {
    let n = character.joints.len();
    // A leaf is a body with mass below which there is none (a massless end link below a
    // foot leaves the foot a leaf); its centre-of-mass height at rest (y is up).
    let leaf_height: Vec<Option<f64>> = (0..n)
        .map(|i| {
            let own: f64 = character.bodies[i]
                .shapes
                .iter()
                .map(|s| f64::from(s.mass_kg))
                .sum();
            let below = sums.mass_kg[i] - own;
            (own > 0.0 && below <= 1e-9 * own).then(|| sums.first_kg_m[i][1] / sums.mass_kg[i])
        })
        .collect();
    let Some(lowest) = leaf_height.iter().flatten().copied().reduce(f64::min) else {
        return vec![0.0; n];
    };
    let tolerance = f64::from(FOOT_HEIGHT_TOLERANCE_M);
    let mut on_leg = vec![false; n];
    for (leaf, height) in leaf_height.iter().enumerate() {
        if height.is_some_and(|h| h <= lowest + tolerance) {
            let mut j = Some(leaf);
            while let Some(i) = j {
                on_leg[i] = true;
                j = character.joints[i].parent;
            }
        }
    }
    let root = (0..n).find(|&i| character.joints[i].parent.is_none());
    let (total_mass, total_first) =
        root.map_or((0.0, [0.0; 3]), |r| (sums.mass_kg[r], sums.first_kg_m[r]));
    (0..n)
        .map(|j| {
            let carried = total_mass - sums.mass_kg[j];
            if !on_leg[j] || carried <= 0.0 {
                return 0.0;
            }
            let centre = [0, 1, 2].map(|k| (total_first[k] - sums.first_kg_m[j][k]) / carried);
            let p = wide(origins[j]);
            let arm = [0, 1, 2].map(|k| centre[k] - p[k]);
            (carried * f64::from(GRAVITY_M_PER_S2) * dot(arm, arm).sqrt()) as f32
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
/// file's torque limit per joint, if any). Kp = ω²·I with I the subtree inertia, raised on a
/// leg to the carried load's stiffness ([`carried_stiffness_nm_per_rad`]); Kd = 2ζω·I with the
/// same I.
pub fn fill_control(character: &mut Character, effort_nm: &[Option<f32>]) {
    // Both rules read the same rest frames and subtree sums.
    let origins = rest_origins_m(character);
    let sums = subtree_sums(character, &origins);
    let inertia = subtree_inertias(character, &origins, &sums);
    let carried = carried_stiffness(character, &origins, &sums);
    for (j, joint) in character.joints.iter_mut().enumerate() {
        if matches!(joint.kind, JointKind::Free | JointKind::Fixed) {
            continue;
        }
        let omega = PD_OMEGA_RAD_PER_S;
        // The inertia whose ω²·I is the larger of the swing rule and the carried load.
        let effective = inertia[j].max(carried[j] / (omega * omega));
        joint.kp_nm_per_rad = omega * omega * effective;
        joint.kd_nm_s_per_rad = 2.0 * PD_DAMPING_RATIO * omega * effective;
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
    fn carried_load_by_hand() {
        // A 10 kg trunk at the root's origin; a knee 0.5 m below it with a 2 kg shin 0.25 m
        // further down; an ankle 0.5 m below the knee with a 1 kg foot 0.05 m down; an arm
        // 0.2 m above the root with 1 kg 0.2 m up. The leaves are the foot (centre at
        // y = -1.05) and the arm (0.4): the foot is the only foot, so the leg is root, knee,
        // ankle.
        // Ankle (y = -1): it carries 13 kg centred at (2·-0.75 + 1·0.4) / 13 = -0.0846 m,
        // 0.9154 m above it: 13 · 9.81 · 0.9154 = 116.74 N·m/rad.
        // Knee (y = -0.5): 11 kg centred at 0.4 / 11 = 0.0364 m, 0.5364 m above it:
        // 11 · 9.81 · 0.5364 = 57.88. The root carries nothing; the arm is not on a leg.
        let text = r#"name = "t"
[[joints]]
name = "root"
type = "free"
body = { shape = "sphere", radius_m = 0.05, mass_kg = 10.0 }
[[joints]]
name = "knee"
type = "revolute"
parent = "root"
offset_m = [0.0, -0.5, 0.0]
body = { shape = "sphere", radius_m = 0.05, offset_m = [0.0, -0.25, 0.0], mass_kg = 2.0 }
[[joints]]
name = "ankle"
type = "revolute"
parent = "knee"
offset_m = [0.0, -0.5, 0.0]
body = { shape = "sphere", radius_m = 0.05, offset_m = [0.0, -0.05, 0.0], mass_kg = 1.0 }
[[joints]]
name = "arm"
type = "revolute"
parent = "root"
offset_m = [0.0, 0.2, 0.0]
body = { shape = "sphere", radius_m = 0.05, offset_m = [0.0, 0.2, 0.0], mass_kg = 1.0 }
"#;
        let mut c = crate::character_toml::parse(text, "t.toml").unwrap();
        let k = carried_stiffness_nm_per_rad(&c);
        let ankle = 13.0 * 9.81 * (1.0 - 1.1 / 13.0);
        let knee = 11.0 * 9.81 * (0.5 + 0.4 / 11.0);
        assert!((k[2] - ankle).abs() < 1e-3, "{k:?} against {ankle}");
        assert!((k[1] - knee).abs() < 1e-3, "{k:?} against {knee}");
        assert_eq!((k[0], k[3]), (0.0, 0.0), "{k:?}");
        // The gains: the ankle's subtree inertia (0.001 + 1·0.05² = 0.0035 kg·m², so
        // ω²·I = 1.4) is below its carried load, which sets Kp; the knee's subtree rule
        // (0.002 + 2·0.25² + 0.001 + 1·0.55² = 0.4305 kg·m², 172.2) is above its load and stays.
        fill_control(&mut c, &[None, None, None, None]);
        assert!((c.joints[2].kp_nm_per_rad - ankle).abs() < 1e-3);
        assert!((c.joints[2].kd_nm_s_per_rad - ankle / 10.0).abs() < 1e-4);
        assert!((c.joints[1].kp_nm_per_rad - 400.0 * 0.4305).abs() < 1e-3);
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
