//! Hinge chains: the angles of a few hinges in a row (an imported body's chain of revolute
//! joints through massless links) that best give a wanted local rotation.
//!
//! With the hinges' unit axes `a_1 … a_n` (in their common rest frame, every frame aligned at
//! rest) the chain turns by `P(θ) = R(a_1, θ_1) ⋯ R(a_n, θ_n)`. The angles minimise the angle
//! of the rotation left over, `|log(L · P(θ)⁻¹)|`, by Gauss–Newton: with `r` that rotation's
//! vector and `J` the chain's Jacobian, whose column `i` is hinge `i`'s axis as turned by the
//! hinges before it, `(R_1 ⋯ R_{i−1}) a_i`, each step solves `J δ = r` in the least-squares
//! sense and keeps each angle inside its joint's limits. Three independent axes reach any
//! rotation (Euler angles); fewer give the closest they can. Starting from the previous
//! frame's angles keeps a take's angles continuous (the same rotation has other Euler
//! angles); where that start ends on a limit short of the rotation, [`solve_best`] tries the
//! other starts of a grid and keeps the closest.

use glam::{Mat3, Quat, Vec3};

use crate::math::{hinge_rot, quat_to_rotvec};

/// Gauss–Newton steps at most.
const MAX_STEPS: usize = 60;
/// No Gauss–Newton step turns a hinge by more than this (rad): a trust region that keeps the
/// search in the basin it starts in.
const MAX_STEP_RAD: f32 = 0.3;
/// A step below this (rad, largest angle change) ends the search.
const STEP_TOLERANCE_RAD: f32 = 1e-6;

/// One hinge of a chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hinge {
    /// Unit axis in the chain's rest frame.
    pub axis: Vec3,
    /// `[low, high]` (rad), if limited.
    pub limits_rad: Option<[f32; 2]>,
}

/// The rotation of the chain at `angles`.
pub fn chain_rot(hinges: &[Hinge], angles: &[f32]) -> Quat {
    hinges
        .iter()
        .zip(angles)
        .fold(Quat::IDENTITY, |q, (h, &a)| q * hinge_rot(h.axis, a))
}

/// The rotation (rad) left between the chain at `angles` and `wanted`.
pub fn leftover_rad(hinges: &[Hinge], wanted: Quat, angles: &[f32]) -> f32 {
    quat_to_rotvec(wanted * chain_rot(hinges, angles).conjugate()).length()
}

/// A leftover below this (rad) is taken as reached.
pub const REACHED_RAD: f32 = 1e-3;

/// Another start's result replaces the one from the previous frame only when it is closer by
/// more than this (rad, 2°): a chain that cannot reach its rotation (two hinges for three
/// degrees of freedom) keeps its branch instead of jumping between near-equal fits.
pub const SWITCH_MARGIN_RAD: f32 = 0.035;

/// [`solve`] from `previous`; where that leaves more than [`REACHED_RAD`], also from every
/// start of the grid {−π/2, 0, π/2} per hinge, keeping the closest result; the one from
/// `previous` stays unless another is closer by [`SWITCH_MARGIN_RAD`].
pub fn solve_best(hinges: &[Hinge], wanted: Quat, previous: &[f32]) -> Vec<f32> {
    let first = solve(hinges, wanted, previous);
    let first_left = leftover_rad(hinges, wanted, &first);
    if first_left <= REACHED_RAD {
        return first;
    }
    let grid = [
        -std::f32::consts::FRAC_PI_2,
        0.0,
        std::f32::consts::FRAC_PI_2,
    ];
    let n = hinges.len();
    let mut best = (first_left - SWITCH_MARGIN_RAD, first);
    for code in 0..grid.len().pow(n as u32) {
        let start: Vec<f32> = (0..n)
            .map(|i| grid[code / grid.len().pow(i as u32) % grid.len()])
            .collect();
        let angles = solve(hinges, wanted, &start);
        let left = leftover_rad(hinges, wanted, &angles);
        if left + REACHED_RAD < best.0 {
            best = (left, angles);
        }
    }
    best.1
}

/// The angles (rad) of `hinges` whose chain rotation is closest to `wanted`, searched from
/// `start` (one angle per hinge) within the hinges' limits.
pub fn solve(hinges: &[Hinge], wanted: Quat, start: &[f32]) -> Vec<f32> {
    let n = hinges.len();
    let mut angles: Vec<f32> = start.iter().copied().take(n).collect();
    angles.resize(n, 0.0);
    for (a, h) in angles.iter_mut().zip(hinges) {
        *a = clamp(*a, h);
    }
    for _ in 0..MAX_STEPS {
        let residual = quat_to_rotvec(wanted * chain_rot(hinges, &angles).conjugate());
        // Columns: each hinge's axis turned by the hinges before it.
        let mut columns = Vec::with_capacity(n);
        let mut before = Quat::IDENTITY;
        for (h, &a) in hinges.iter().zip(&angles) {
            columns.push(before * h.axis);
            before *= hinge_rot(h.axis, a);
        }
        let Some(mut step) = least_squares(&columns, residual) else {
            break;
        };
        let longest = step.iter().fold(0.0f32, |m, d| m.max(d.abs()));
        if longest > MAX_STEP_RAD {
            for d in &mut step {
                *d *= MAX_STEP_RAD / longest;
            }
        }
        let mut largest = 0.0f32;
        for ((a, h), d) in angles.iter_mut().zip(hinges).zip(&step) {
            let next = clamp(*a + *d, h);
            largest = largest.max((next - *a).abs());
            *a = next;
        }
        if largest < STEP_TOLERANCE_RAD {
            break;
        }
    }
    angles
}

fn clamp(angle: f32, hinge: &Hinge) -> f32 {
    match hinge.limits_rad {
        Some([lo, hi]) if lo <= hi => angle.clamp(lo, hi),
        _ => angle,
    }
}

/// The least-squares solution of `J x = r` for up to three columns `J` (normal equations);
/// `None` when the columns are dependent.
fn least_squares(columns: &[Vec3], r: Vec3) -> Option<Vec<f32>> {
    let n = columns.len();
    if n == 0 || n > 3 {
        return None;
    }
    // JᵀJ padded to 3×3 with the identity for missing columns.
    let mut m = Mat3::IDENTITY;
    let mut rhs = Vec3::ZERO;
    for i in 0..n {
        rhs[i] = columns[i].dot(r);
        for k in 0..n {
            m.col_mut(k)[i] = columns[i].dot(columns[k]);
        }
    }
    if m.determinant().abs() < 1e-9 {
        return None;
    }
    let x = m.inverse() * rhs;
    Some((0..n).map(|i| x[i]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hinge(axis: Vec3) -> Hinge {
        Hinge {
            axis,
            limits_rad: None,
        }
    }

    #[test]
    fn three_independent_axes_reach_any_rotation() {
        // Tilted axes, like an imported femur's: the solve must find angles that give back a
        // rotation made from known ones (by the chain itself), to f32 precision.
        let hinges = [
            hinge(Vec3::new(0.1, 0.2, 1.0).normalize_or_zero()),
            hinge(Vec3::new(0.0, 1.0, -0.3).normalize_or_zero()),
            hinge(Vec3::new(1.0, 0.1, 0.2).normalize_or_zero()),
        ];
        let known = [0.7, -0.4, 1.1];
        let wanted = chain_rot(&hinges, &known);
        let got = solve(&hinges, wanted, &[0.0; 3]);
        let left = quat_to_rotvec(wanted * chain_rot(&hinges, &got).conjugate()).length();
        assert!(left < 1e-5, "{got:?}: {left} rad left over");
        for (g, k) in got.iter().zip(known) {
            assert!((g - k).abs() < 1e-4, "{got:?} vs {known:?}");
        }
    }

    #[test]
    fn two_axes_give_the_closest_rotation() {
        // About x then y, the wanted rotation 0.5 rad about z is out of reach: the best the
        // chain does, by symmetry, leaves both angles at 0 and the whole 0.5 rad over.
        let hinges = [hinge(Vec3::X), hinge(Vec3::Y)];
        let got = solve(&hinges, Quat::from_rotation_z(0.5), &[0.0; 2]);
        assert!(got.iter().all(|a| a.abs() < 1e-5), "{got:?}");
        // Reachable parts are found: 0.3 about x then -0.2 about y.
        let wanted = Quat::from_rotation_x(0.3) * Quat::from_rotation_y(-0.2);
        let got = solve(&hinges, wanted, &[0.0; 2]);
        assert!(
            (got[0] - 0.3).abs() < 1e-5 && (got[1] + 0.2).abs() < 1e-5,
            "{got:?}"
        );
    }

    #[test]
    fn a_limit_in_the_way_is_gone_around() {
        // z, x, z hinges within ±π/2 each, and a rotation they reach (1.2, 1.0, 1.2). From a
        // start on the other side (−1.5, 0, −1.5) the plain solve stops on a limit; the grid
        // of starts finds the angles.
        let lim = Some([-std::f32::consts::FRAC_PI_2, std::f32::consts::FRAC_PI_2]);
        let hinge = |axis| Hinge {
            axis,
            limits_rad: lim,
        };
        let hinges = [hinge(Vec3::Z), hinge(Vec3::X), hinge(Vec3::Z)];
        let wanted = chain_rot(&hinges, &[1.2, 1.0, 1.2]);
        let start = [-1.5, 0.0, -1.5];
        let plain = solve(&hinges, wanted, &start);
        assert!(
            leftover_rad(&hinges, wanted, &plain) > REACHED_RAD,
            "the plain solve reached it: {plain:?}"
        );
        let best = solve_best(&hinges, wanted, &start);
        assert!(leftover_rad(&hinges, wanted, &best) < 1e-4, "{best:?}");
    }

    #[test]
    fn limits_hold() {
        let hinges = [Hinge {
            axis: Vec3::Z,
            limits_rad: Some([-0.2, 0.2]),
        }];
        let got = solve(&hinges, Quat::from_rotation_z(0.9), &[0.0]);
        assert_eq!(got, vec![0.2]);
    }
}
