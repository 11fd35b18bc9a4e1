//! Retargeting a BVH take onto a character.
//!
//! 1. Axes and units: the BVH's up axis (y by default) and its rest-pose hips (left minus
//!    right = the character's left) define the one rotation `C` from BVH axes to ours (x
//!    forward, y up, z right). Lengths are scaled by character leg length / BVH leg length
//!    (hip → knee → ankle), which also converts the file's units to metres.
//! 2. Rest-pose alignment: for each mapped joint a constant rotation `R_j` takes the
//!    character's rest bone direction(s) onto the BVH's rest bone direction(s) (so a T-pose
//!    take drives a character whose arms hang down). Per frame the character joint's world
//!    rotation is `C · W_b(t) · C⁻¹ · R_j`, and local rotations follow from the achieved parent
//!    rotations; revolute joints keep only the twist about their hinge axis, and a chain of
//!    hinges through massless links (an imported body of several hinges) takes the angles
//!    that come closest to the body's rotation together ([`chain`]). Where a bone's
//!    direction says nothing about the segment's orientation, `R_j` is the identity instead
//!    (rest-pose-relative transfer: the segment turns from its rest orientation as the BVH's
//!    does from its own): for the feet, whose orientation (flat on the ground at rest in
//!    both skeletons) matters more than where a foot bone or End Site happens to point, and
//!    for leaves with no child and no End Site to give a direction.
//! 3. Grounding: (by default) the whole take is shifted vertically so the feet's lowest point
//!    touches the ground, and turned and moved so that it starts at x = z = 0 facing +x.
//! 4. The frames are resampled to the requested frame rate and written as a DeepMimic clip.

pub mod chain;
mod map;
mod quality;

pub use map::{HUMANOID_LEGS, JointMap};
pub use quality::{JointError, RetargetReport};

use glam::{Quat, Vec3};

use crate::character::{Character, JointKind};
use crate::clip::{LoopMode, MotionClip};
use crate::error::{Error, Result};
use crate::kinematics::Kinematics;
use crate::math::{heading_rad, rotation_between, rotation_between_frames, twist_angle};
use crate::mocap::bvh::Bvh;
use crate::pose::{JointCoord, Pose};

/// The BVH's up axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UpAxis {
    /// +y up (most BVH files, including CMU and Mixamo exports).
    Y,
    /// +z up.
    Z,
}

/// Settings of a retarget.
#[derive(Clone, Debug, PartialEq)]
pub struct RetargetOptions {
    /// Start of the BVH excerpt (s).
    pub start_secs: f64,
    /// End of the excerpt (s); `None` = the end of the take.
    pub end_secs: Option<f64>,
    /// Output frame rate (Hz).
    pub fps: f64,
    /// The BVH's up axis.
    pub up: UpAxis,
    /// Turn and move the take so it starts at x = z = 0 facing +x (as DeepMimic's clips).
    pub align_start: bool,
    /// Shift the take vertically so that the feet's lowest point over it touches the
    /// ground. Off for a take that is grounded already (an exported simulation).
    pub ground: bool,
    /// Loop mode written to the clip.
    pub loop_mode: LoopMode,
}

impl Default for RetargetOptions {
    fn default() -> Self {
        Self {
            start_secs: 0.0,
            end_secs: None,
            fps: 30.0,
            up: UpAxis::Y,
            align_start: true,
            ground: true,
            loop_mode: LoopMode::Clamp,
        }
    }
}

/// The retargeted clip and its quality report.
#[derive(Clone, Debug)]
pub struct Retargeted {
    /// The clip at the requested frame rate.
    pub clip: MotionClip,
    /// Measured quality.
    pub report: RetargetReport,
}

/// How a mapped joint's rotation is carried over from the BVH.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transfer {
    /// The character's rest bone direction(s) aligned with the BVH's: `R_j` from the bones.
    BoneDirection,
    /// The rotation relative to the rest pose: `R_j` = identity.
    RestRelative,
}

impl Transfer {
    /// A short name for the report.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::BoneDirection => "bone direction",
            Self::RestRelative => "rest-relative",
        }
    }
}

/// One mapped joint's rest alignment and the bone used to measure its error.
struct Bone {
    joint: usize,
    bvh: usize,
    /// How its rotation is carried over.
    transfer: Transfer,
    /// R_j: character rest bone frame → BVH rest bone frame (our axes); the identity for
    /// [`Transfer::RestRelative`].
    rest_align: Quat,
    /// Bone direction in the character joint's frame (rest), and the BVH bone direction in the
    /// BVH joint's frame (our axes) — compared per frame for the quality report.
    char_dir: Vec3,
    bvh_dir: Vec3,
}

/// A massless link between two hinges of an imported body that the map leaves to the chain
/// solve: no shapes, revolute, unmapped.
fn is_chain_link(character: &Character, map: &JointMap, j: usize) -> bool {
    character.bodies[j].shapes.is_empty()
        && character.joints[j].kind == JointKind::Revolute
        && map.bvh_joint(j).is_none()
}

/// Each joint's children, with chain links passed through: a child that is a chain link is
/// replaced by its own children (so a body's bone points at the next body, not at a link).
fn children_through_links(character: &Character, map: &JointMap) -> Vec<Vec<usize>> {
    let direct = character.children();
    let mut out = vec![Vec::new(); character.num_joints()];
    for (j, list) in out.iter_mut().enumerate() {
        let mut stack: Vec<usize> = direct[j].iter().rev().copied().collect();
        while let Some(c) = stack.pop() {
            if is_chain_link(character, map, c) {
                stack.extend(direct[c].iter().rev().copied());
            } else {
                list.push(c);
            }
        }
    }
    out
}

/// Joint `c`'s origin relative to its ancestor `j`'s at rest: the sum of the offsets between
/// them (frames are aligned at rest), exactly `c`'s offset for a child.
fn offset_from(character: &Character, j: usize, c: usize) -> Vec3 {
    let mut v = character.joints[c].offset_m;
    let mut at = character.joints[c].parent;
    while let Some(p) = at
        && p != j
    {
        v += character.joints[p].offset_m;
        at = character.joints[p].parent;
    }
    v
}

/// The character-side bone directions of joint `j`: (primary, secondary) in the rest pose.
fn char_bone(
    character: &Character,
    map: &JointMap,
    children: &[Vec<usize>],
    j: usize,
) -> (Vec3, Option<Vec3>) {
    let mapped: Vec<usize> = children[j]
        .iter()
        .copied()
        .filter(|&c| map.bvh_joint(c).is_some())
        .collect();
    let off = |c: usize| offset_from(character, j, c);
    match mapped.as_slice() {
        [] => (character.bodies[j].offset_m, None),
        [c] => (off(*c), None),
        [c, d] => (off(*c), Some(off(*d))),
        [c, d, e, ..] => (off(*c), Some(off(*d) - off(*e))),
    }
}

/// The BVH-side counterpart of [`char_bone`], in our axes (`conv` = C).
fn bvh_bone(
    bvh: &Bvh,
    map: &JointMap,
    children: &[Vec<usize>],
    rest: &[Vec3],
    conv: Quat,
    j: usize,
) -> (Vec3, Option<Vec3>) {
    let b = map.bvh_joint(j).unwrap_or(0);
    let mapped: Vec<usize> = children[j]
        .iter()
        .filter_map(|&c| map.bvh_joint(c))
        .collect();
    let to = |target: usize| conv * (rest[target] - rest[b]);
    match mapped.as_slice() {
        [] => {
            // A leaf of the character: its first BVH child joint, else its End Site.
            let child = bvh.joints.iter().position(|x| x.parent == Some(b));
            let dir = match (child, bvh.joints[b].end_site) {
                (Some(c), _) => to(c),
                (None, Some(e)) => conv * e,
                // No direction at all: the caller transfers this joint rest-relative.
                (None, None) => Vec3::ZERO,
            };
            (dir, None)
        }
        [c] => (to(*c), None),
        [c, d] => (to(*c), Some(to(*d))),
        [c, d, e, ..] => (to(*c), Some(to(*d) - to(*e))),
    }
}

fn leg_length(chain: [Vec3; 3]) -> f32 {
    (chain[1] - chain[0]).length() + (chain[2] - chain[1]).length()
}

/// Per mapped joint, how its rotation is carried over and its rest alignment `R_j`.
fn rest_alignment(
    character: &Character,
    bvh: &Bvh,
    map: &JointMap,
    rest: &[Vec3],
    conv: Quat,
) -> Vec<Bone> {
    let children = children_through_links(character, map);
    let feet = crate::kinematics::foot_joints(character);
    map.pairs
        .iter()
        .map(|&(j, b)| {
            let (cp, cs) = char_bone(character, map, &children, j);
            let (bp, bs) = bvh_bone(bvh, map, &children, rest, conv, j);
            let degenerate = bp.length_squared() < 1e-12 || cp.length_squared() < 1e-12;
            let transfer = if feet.contains(&j) || degenerate {
                Transfer::RestRelative
            } else {
                Transfer::BoneDirection
            };
            let rest_align = match (transfer, cs, bs) {
                (Transfer::RestRelative, _, _) => Quat::IDENTITY,
                (_, Some(cs), Some(bs)) => rotation_between_frames(cp, cs, bp, bs),
                _ => rotation_between(cp, bp),
            };
            Bone {
                joint: j,
                bvh: b,
                transfer,
                rest_align,
                char_dir: cp,
                bvh_dir: bp,
            }
        })
        .collect()
}

/// Retargets `bvh` onto `character` with `map`.
pub fn retarget(
    character: &Character,
    bvh: &Bvh,
    map: &JointMap,
    opts: &RetargetOptions,
) -> Result<Retargeted> {
    let src = "retarget";
    if !(opts.fps > 0.0 && opts.fps.is_finite()) {
        return Err(Error::invalid(
            src,
            "fps",
            format!("expected a positive frame rate, found {}", opts.fps),
        ));
    }
    let [right, left] = map.leg_joints(character, src)?;
    let chains = Chains::new(character, map);
    let bj = |j: usize| map.bvh_joint(j).unwrap_or(0);

    let rest = bvh.rest_positions();
    let (conv, scale) = axes_and_scale(character, &rest, map, opts.up, [right, left])?;

    let bones = rest_alignment(character, bvh, map, &rest, conv);

    let (first, last) = frame_range(bvh, opts)?;

    // Per-frame conversion.
    let mut world = Vec::new();
    let mut poses = Vec::with_capacity(last - first + 1);
    let mut achieved = vec![Quat::IDENTITY; character.num_joints()];
    // Each chain's angles of the previous frame: where its next solve starts.
    let mut chain_angles: Vec<Vec<f32>> = chains.list.iter().map(|c| vec![0.0; c.len()]).collect();
    let mut bone_err: Vec<Vec<f32>> = vec![Vec::new(); bones.len()];
    // The bone (if any) driving each character joint, looked up once.
    let mut bone_of: Vec<Option<&Bone>> = vec![None; character.num_joints()];
    for b in &bones {
        bone_of[b.joint] = Some(b);
    }
    for f in first..=last {
        bvh.world_transforms(f, &mut world);
        let mut pose = Pose::rest(character);
        let root_world = world[bj(0)];
        pose.root_pos_m = conv * root_world.translation * scale;
        // A mapped joint's wanted world rotation: the BVH joint's in our axes, rest-aligned.
        let desired_of = |j: usize| {
            bone_of[j].map(|b| conv * world[b.bvh].rotation * conv.conjugate() * b.rest_align)
        };
        for (j, joint) in character.joints.iter().enumerate() {
            let desired = desired_of(j);
            match joint.parent {
                None => {
                    let q = desired.unwrap_or(Quat::IDENTITY);
                    pose.root_rot = q;
                    achieved[j] = q;
                }
                // Solved with the chain it belongs to.
                Some(_) if chains.solved_by[j].is_some() => {}
                Some(p) if let Some(k) = chains.starting_at[j] => {
                    let chain = &chains.list[k];
                    let last = chain[chain.len() - 1];
                    let wanted =
                        desired_of(last).map_or(Quat::IDENTITY, |d| achieved[p].conjugate() * d);
                    let angles = chain::solve_best(&chains.hinges[k], wanted, &chain_angles[k]);
                    let mut turned = achieved[p];
                    for (&c, &a) in chain.iter().zip(&angles) {
                        pose.joints[c] = JointCoord::Angle(a);
                        turned *= crate::math::hinge_rot(character.joints[c].axis, a);
                        achieved[c] = turned;
                    }
                    chain_angles[k] = angles;
                }
                Some(p) => {
                    let parent = achieved[p];
                    let local = desired.map_or(Quat::IDENTITY, |d| parent.conjugate() * d);
                    let coord = match joint.kind {
                        JointKind::Spherical => JointCoord::Rotation(local),
                        JointKind::Revolute => JointCoord::Angle(twist_angle(local, joint.axis)),
                        JointKind::Fixed | JointKind::Free => JointCoord::None,
                    };
                    achieved[j] = parent * coord.local_rot(joint.axis);
                    pose.joints[j] = coord;
                }
            }
        }
        for (b, errs) in bones.iter().zip(&mut bone_err) {
            let bvh_world = conv * world[b.bvh].rotation * conv.conjugate();
            let err = match b.transfer {
                Transfer::BoneDirection => crate::math::angle_between(
                    achieved[b.joint] * b.char_dir,
                    bvh_world * b.bvh_dir,
                ),
                // The segment's orientation against the BVH's, both from their rest poses.
                Transfer::RestRelative => {
                    crate::math::quat_angle(achieved[b.joint].conjugate() * bvh_world)
                }
            };
            errs.push(err.to_degrees());
        }
        poses.push(pose);
    }

    align_and_ground(character, &mut poses, opts.align_start, opts.ground);

    let clip = resample(bvh, poses, opts)?;
    // A fixed joint (the wrists) only follows its parent: no figure of its own.
    let joint_errors = bones
        .iter()
        .zip(&bone_err)
        .filter(|(b, _)| character.joints[b.joint].kind != JointKind::Fixed)
        .map(|(b, e)| JointError {
            joint: character.joints[b.joint].name.clone(),
            bvh_joint: bvh.joints[b.bvh].name.clone(),
            transfer: b.transfer,
            mean_deg: e.iter().sum::<f32>() / e.len().max(1) as f32,
            max_deg: e.iter().copied().fold(0.0, f32::max),
        })
        .collect();
    let report = RetargetReport::measure(character, &clip, joint_errors, scale, first, last)?;
    Ok(Retargeted { clip, report })
}

/// The hinge chains of a character under a map: a mapped revolute joint and the chain links
/// before it (at least one), each solved in one go ([`chain::solve`]).
struct Chains {
    /// Each chain's joints, from the one next to the chain's parent to the mapped one.
    list: Vec<Vec<usize>>,
    /// Each chain's hinges (axes and limits), in the same order.
    hinges: Vec<Vec<chain::Hinge>>,
    /// Per joint: the chain it starts.
    starting_at: Vec<Option<usize>>,
    /// Per joint: the chain that solves it, for every joint of a chain but the first.
    solved_by: Vec<Option<usize>>,
}

impl Chains {
    fn new(character: &Character, map: &JointMap) -> Self {
        let n = character.num_joints();
        let mut out = Self {
            list: Vec::new(),
            hinges: Vec::new(),
            starting_at: vec![None; n],
            solved_by: vec![None; n],
        };
        for (j, joint) in character.joints.iter().enumerate() {
            if joint.kind != JointKind::Revolute || map.bvh_joint(j).is_none() {
                continue;
            }
            let mut chain = vec![j];
            let mut at = joint.parent;
            while let Some(p) = at
                && is_chain_link(character, map, p)
            {
                chain.push(p);
                at = character.joints[p].parent;
            }
            if chain.len() < 2 {
                continue;
            }
            chain.reverse();
            let k = out.list.len();
            out.starting_at[chain[0]] = Some(k);
            for &c in &chain[1..] {
                out.solved_by[c] = Some(k);
            }
            out.hinges.push(
                chain
                    .iter()
                    .map(|&c| chain::Hinge {
                        axis: character.joints[c].axis,
                        limits_rad: character.joints[c].limits_rad.first().copied(),
                    })
                    .collect(),
            );
            out.list.push(chain);
        }
        out
    }
}

/// The BVH frames `opts` selects (`--start`/`--end`), first and last inclusive.
fn frame_range(bvh: &Bvh, opts: &RetargetOptions) -> Result<(usize, usize)> {
    let src = "retarget";
    let n_bvh = bvh.frames.len();
    let first = ((opts.start_secs / bvh.frame_time_secs).round().max(0.0) as usize).min(n_bvh - 1);
    let last = opts.end_secs.map_or(n_bvh - 1, |e| {
        ((e / bvh.frame_time_secs).round().max(0.0) as usize).min(n_bvh - 1)
    });
    if last <= first {
        return Err(Error::invalid(
            src,
            "--start/--end",
            format!("the excerpt has fewer than 2 frames (frames {first}..={last} of {n_bvh})"),
        ));
    }

    Ok((first, last))
}

/// With `align_start`, turns and moves the take so that its first frame faces +x at x = z
/// = 0; then, with `ground`, lifts or lowers it so that its lowest foot point over the take
/// is at y = 0.
fn align_and_ground(character: &Character, poses: &mut [Pose], align_start: bool, ground: bool) {
    if align_start {
        let heading = heading_rad(poses[0].root_rot);
        let turn = Quat::from_rotation_y(-heading);
        let origin = Vec3::new(poses[0].root_pos_m.x, 0.0, poses[0].root_pos_m.z);
        for p in poses.iter_mut() {
            p.root_pos_m = turn * (p.root_pos_m - origin);
            p.root_rot = turn * p.root_rot;
        }
    }
    if !ground {
        return;
    }
    let feet = crate::kinematics::foot_joints(character);
    let mut k = Kinematics::new(character);
    let lowest = poses
        .iter()
        .map(|p| {
            k.compute(character, p);
            k.lowest_y(character, feet.iter().copied())
        })
        .fold(f32::INFINITY, f32::min);
    for p in poses.iter_mut() {
        p.root_pos_m.y -= lowest;
    }
}

/// The converted poses (one per BVH frame) resampled at `opts.fps` into the output clip.
fn resample(bvh: &Bvh, poses: Vec<Pose>, opts: &RetargetOptions) -> Result<MotionClip> {
    let src = "retarget";
    let dt_bvh = vec![bvh.frame_time_secs; poses.len()];
    let dense = MotionClip::new(src, LoopMode::Clamp, poses, dt_bvh, 0.0)?;
    let dur = dense.duration_secs();
    let dt_out = 1.0 / opts.fps;
    // BVH frame times are often rounded (0.0083333 for 1/120 s): allow 1% of a frame of slack
    // so that a 2 s excerpt gives 2 s of output frames.
    let n_out = ((dur / dt_out + 0.01).floor() as usize + 1).max(2);
    let frames: Vec<Pose> = (0..n_out)
        .map(|i| dense.sample_pose((i as f64 * dt_out).min(dur)))
        .collect();
    let mut dts = vec![dt_out; n_out];
    if let Some(d) = dts.last_mut() {
        *d = 0.0;
    }
    MotionClip::new(
        src,
        opts.loop_mode,
        frames,
        dts,
        crate::clip::DEFAULT_VEL_FILTER_CUTOFF_HZ,
    )
}

/// From the take's rest pose (`rest`, file units): the rotation from its axes to the
/// character's (up from `up`, left from the right to the left hip, forward = left × up) and
/// the length scale that gives the take the character's mean leg length (hip-knee-ankle
/// chains `legs`, right then left).
fn axes_and_scale(
    character: &Character,
    rest: &[Vec3],
    map: &JointMap,
    up: UpAxis,
    legs: [[usize; 3]; 2],
) -> Result<(Quat, f32)> {
    let src = "retarget";
    let [right, left] = legs;
    let bj = |j: usize| map.bvh_joint(j).unwrap_or(0);
    let up = match up {
        UpAxis::Y => Vec3::Y,
        UpAxis::Z => Vec3::Z,
    };
    let left_dir = rest[bj(left[0])] - rest[bj(right[0])];
    let left_dir = (left_dir - up * left_dir.dot(up))
        .try_normalize()
        .ok_or_else(|| {
            Error::invalid(
                src,
                "BVH rest pose",
                "the left and right hips coincide; cannot tell the facing direction",
            )
        })?;
    let forward = left_dir.cross(up);
    let conv = rotation_between_frames(up, forward, Vec3::Y, Vec3::X);

    // Units: leg length ratio.
    let chain = |ids: [usize; 3]| ids.map(|j| rest[bj(j)]);
    let bvh_leg = 0.5 * (leg_length(chain(right)) + leg_length(chain(left)));
    let mut rest_fk = Kinematics::new(character);
    rest_fk.compute(character, &Pose::rest(character));
    let char_chain = |ids: [usize; 3]| ids.map(|j| rest_fk.world_from_joint[j].translation);
    let char_leg = 0.5 * (leg_length(char_chain(right)) + leg_length(char_chain(left)));
    if bvh_leg.is_nan() || bvh_leg <= 0.0 {
        return Err(Error::invalid(
            src,
            "BVH rest pose",
            "the BVH legs have zero length",
        ));
    }
    let scale = char_leg / bvh_leg;

    Ok((conv, scale))
}
