//! Repairing a hop clip whose cycle is incomplete and whose flight is not ballistic: the
//! study's jump hop, estimated from video, rises and falls about 3.5 times slower than gravity
//! allows and ends in the air, before the landing (`trainer inspect-motion --frames` shows it).
//! A simulated character cannot follow such a flight, and the study's never left the ground.
//!
//! The repair, in three steps (docs/STUDY.md, "Point 8"):
//! 1. **Playback speed from gravity.** From the take-off (the last frame on the ground before
//!    the clip's longest flight) to the apex (the flight's highest centre of mass) the centre
//!    of mass rises Δh in T seconds of clip time; a ballistic rise of Δh takes √(2Δh/g). The
//!    clip plays `speed = T / √(2Δh/g)` times too slowly, and every frame duration is divided
//!    by it (the reference-velocity filter's cutoff is multiplied by it, so the velocities are
//!    those of the original, time-scaled).
//! 2. **A flight that keeps its angular momentum, on a ballistic path.** In the air the
//!    whole-body angular momentum about the centre of mass cannot change; the clip's does
//!    (the study's jump hop rolls its root sideways and back while its limbs swing). From the
//!    take-off on, each frame's root is turned so that every frame has the clip's mean
//!    momentum over its airborne frames, its joint angles kept ([`conserve_flight_momentum`]).
//!    Then each frame's root is moved so that the centre of mass follows a parabola under g:
//!    vertically through the take-off height with the speed that reaches the clip's apex
//!    height, horizontally on a straight line at the flight's mean speed. The pose about the
//!    centre of mass is the clip's. The flight ends when the lowest point reaches the ground;
//!    if the clip ends first, its last pose falls on along the parabola until it lands. Clip
//!    frames after the landing are dropped.
//! 3. **A stance that carries the flight's momentum.** The repaired cycle starts at the
//!    take-off; from the landing pose it blends into the take-off frame over
//!    `transition_secs`: every coordinate follows a cubic Hermite curve from the landing's
//!    value and velocity to the take-off's (rotations in rotation-vector form), so that
//!    velocities are continuous at both seams. The root height too: from the landing's
//!    downward speed to the take-off's upward one, which dips the root below both ends (by
//!    about (v_down + v_up)·T/4) at a vertical acceleration that averages (v_down + v_up)/T
//!    (linear in time, as a cubic's is: largest at the landing): the landing is absorbed
//!    and the next take-off pushed off over the whole stance, not in a frame. Each foot
//!    keeps the place and orientation it has in the blend with the lowest point on the
//!    ground ([`leg_ik`] bends hip, knee and ankle to it). The last frame is the take-off
//!    frame moved forward, so the clip closes into a complete cycle.
//!
//! Without the dip (a stance whose root only keeps the lowest point on the ground, resting
//! vertically at both seams; the flight's root not yet turned by step 2, so landing at
//! -2.46 m/s), the study's jump hop stops its landing within one of its 210 frames a
//! second (359 m/s²), and launches the next flight
//! from rest, its centre of mass going from -0.4 to +2.0 m/s in 0.05 s: 5-9 g over a 1/30 s
//! control step, on one leg, beyond the humanoid's knee and hip torque limits; every policy
//! trained on that clip falls at its first landing (docs/STUDY.md).
//!
//! [`leg_ik`]: crate::mocap::leg_ik
//! [`conserve_flight_momentum`]: crate::mocap::flight_momentum::conserve_flight_momentum

use glam::{Quat, Vec3};

use crate::airborne::{AIRBORNE_CLEARANCE_M, GRAVITY_M_PER_S2};
use crate::character::Character;
use crate::clip::{LoopMode, MotionClip};
use crate::error::{Error, Result};
use crate::kinematics::Kinematics;
use crate::math::{quat_to_rotvec, rotvec_to_quat};
use crate::mocap::flight_momentum::{FlightMomentum, conserve_flight_momentum};
use crate::mocap::leg_ik::{Leg, legs, place_foot};
use crate::pose::{JointCoord, JointRate, Pose, PoseVel};

/// Default duration of the stance blend (s, in the repaired clip's time): about the ground
/// contact of a running hop.
pub const DEFAULT_TRANSITION_SECS: f64 = 0.3;

/// The smallest centre-of-mass rise (m) that counts as a flight to repair.
pub const MIN_RISE_M: f32 = 0.01;

/// Options of [`repair_hop`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopRepairOptions {
    /// Playback speed-up; `None`: the one gravity implies (step 1).
    pub speed: Option<f64>,
    /// Duration of the stance blend (s, in the repaired clip's time).
    pub transition_secs: f64,
}

impl Default for HopRepairOptions {
    fn default() -> Self {
        Self {
            speed: None,
            transition_secs: DEFAULT_TRANSITION_SECS,
        }
    }
}

/// A repaired clip and what the repair found and did.
#[derive(Clone, Debug)]
pub struct HopRepair {
    /// The repaired clip (loop `wrap`).
    pub clip: MotionClip,
    /// The take-off frame of the original clip: the repaired clip's first frame (the frames
    /// before it are dropped; the stance leads into it).
    pub take_off_frame: usize,
    /// The apex frame of the original clip.
    pub apex_frame: usize,
    /// Centre-of-mass rise from take-off to apex (m).
    pub rise_m: f32,
    /// Clip time from take-off to apex (s, original clip).
    pub rise_clip_secs: f64,
    /// The speed-up gravity implies (step 1).
    pub gravity_speed: f64,
    /// The speed-up used.
    pub speed: f64,
    /// Time from take-off to landing in the repaired clip (s).
    pub flight_secs: f64,
    /// How long the last pose fell on after the clip's end (s; 0 when the clip lands).
    pub fall_after_end_secs: f64,
    /// Frames of the original clip after the landing, dropped.
    pub dropped_frames: usize,
    /// The angular momentum (kg·m²/s, about the centre of mass, world axes) the repaired
    /// flight keeps in every frame: the clip's mean over its airborne frames (step 2a).
    pub flight_momentum: Vec3,
    /// The clip's own momentum in each of its airborne frames from the take-off on, before
    /// step 2a.
    pub clip_momentum: Vec<Vec3>,
    /// How far step 2a turned the root at the landing frame (degrees).
    pub landing_turn_deg: f32,
}

/// Repairs `clip` (see the module documentation). `source` names the clip in errors.
pub fn repair_hop(
    character: &Character,
    clip: &MotionClip,
    opts: &HopRepairOptions,
    source: &str,
) -> Result<HopRepair> {
    clip.check_layout(character)?;
    opts.validate(source)?;
    let frames = clip.frames();
    let n = frames.len();
    let starts = clip.frame_start_secs();
    let (com, lowest) = com_and_lowest(character, frames);
    let legs = legs(character, source)?;

    // Step 1: the flight, its take-off and apex, and the speed gravity implies.
    let Flight {
        take_off,
        run_end,
        apex,
        rise_m,
    } = find_flight(&com, &lowest, source)?;
    let g = f64::from(GRAVITY_M_PER_S2);
    let rise_clip_secs = starts[apex] - starts[take_off];
    let gravity_speed = rise_clip_secs / (2.0 * f64::from(rise_m) / g).sqrt();
    let speed = opts.speed.unwrap_or(gravity_speed);
    // Repaired clip time: 0 at the take-off.
    let time = |i: usize| (starts[i] - starts[take_off]) / speed;
    let step_secs = clip.duration_secs() / (n - 1) as f64 / speed;

    // Step 2a: a flight that keeps its angular momentum; the centres of mass and lowest
    // points follow the turned roots.
    let turned = turn_flight(character, clip, take_off..run_end + 1, speed, &time);
    let frames = &turned.frames;
    let (com, lowest) = com_and_lowest(character, frames);

    // Step 2: the ballistic flight, in the repaired clip's time τ since take-off.
    let v_up = (2.0 * g * f64::from(rise_m)).sqrt();
    let height = |tau: f64| f64::from(com[take_off].y) + v_up * tau - 0.5 * g * tau * tau;
    let flight_end = run_end.max(take_off + 1);
    let horizontal_m_per_s =
        (com[flight_end] - com[take_off]) / (time(flight_end) - time(take_off)) as f32;
    let com_at = |tau: f64| {
        let h = com[take_off] + horizontal_m_per_s * tau as f32;
        Vec3::new(h.x, height(tau) as f32, h.z)
    };
    let mut out: Vec<Pose> = vec![frames[take_off].clone()];
    let mut times: Vec<f64> = vec![0.0];
    let mut landed_at = None;
    for i in take_off + 1..n {
        let tau = time(i) - time(take_off);
        let mut shift = com_at(tau) - com[i];
        let low = lowest[i] + shift.y;
        let mut pose = frames[i].clone();
        if low <= 0.0 {
            let above_ground_m = f64::from(com[i].y - lowest[i]) - f64::from(com[take_off].y);
            let tau_land = landing_tau(v_up, above_ground_m, time(i - 1), tau);
            shift = com_at(tau_land) - com[i];
            // Exactly on the ground, whatever the rounding.
            shift.y = -lowest[i];
            pose.root_pos_m += shift;
            out.push(pose);
            times.push(tau_land);
            landed_at = Some(i);
            break;
        }
        pose.root_pos_m += shift;
        out.push(pose);
        times.push(time(i));
    }
    let (dropped_frames, fall_after_end_secs) = match landed_at {
        Some(i) => (n - 1 - i, 0.0),
        None => {
            // The clip ends in the air: its last pose falls on until its lowest point lands
            // (its centre of mass at most the apex high above it).
            let last = n - 1;
            let above_m = f64::from(com[last].y - lowest[last] - com[take_off].y)
                .min(v_up * v_up / (2.0 * g));
            let tau_end = time(last);
            let tau_land = landing_tau(v_up, above_m, f64::NEG_INFINITY, f64::INFINITY);
            let fall = Fall {
                pose: &frames[last],
                com_m: com[last],
                lowest_m: lowest[last],
                tau_end,
                tau_land,
            };
            (0, fall.fall_on(&com_at, step_secs, &mut out, &mut times))
        }
    };
    // The take-off is at time 0, so the landing's time is the flight's duration.
    let flight_secs = times[times.len() - 1];

    // Step 3: the stance, from the landing pose into the take-off frame moved forward, every
    // coordinate on a cubic Hermite curve so that velocities are continuous at both seams.
    let landing = out[out.len() - 1].clone();
    let (landing_root_vel, take_off_root_vel) = seam_root_vels(&out, &times, horizontal_m_per_s);
    // After a rigid fall (no frame landed) only the root moves.
    let mut landing_vel = landed_at.map_or_else(|| PoseVel::zero(character), |i| turned.vel(i));
    landing_vel.root_lin_m_per_s = landing_root_vel;
    let mut first_vel = turned.vel(take_off);
    first_vel.root_lin_m_per_s = take_off_root_vel;
    let landing_turn_deg = turned.turn_deg(landed_at.unwrap_or(n - 1));
    let stance_poses = stance(
        character,
        &legs,
        (&landing, &landing_vel),
        (&frames[take_off], &first_vel),
        lowest[take_off],
        opts.transition_secs,
        step_secs,
    );
    for (pose, after_secs) in stance_poses {
        out.push(pose);
        times.push(flight_secs + after_secs);
    }

    let mut dts: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    dts.push(dts.last().copied().unwrap_or(step_secs));
    let repaired = MotionClip::new(
        source,
        LoopMode::Wrap,
        out,
        dts,
        clip.vel_filter_cutoff_hz() * speed,
    )?
    .with_joint_lists(clip.joint_lists().cloned())
    .with_cycle_sync(clip.cycle_sync());
    Ok(HopRepair {
        clip: repaired,
        take_off_frame: take_off,
        apex_frame: apex,
        rise_m,
        rise_clip_secs,
        gravity_speed,
        speed,
        flight_secs,
        fall_after_end_secs,
        dropped_frames,
        flight_momentum: turned.spin.l0,
        clip_momentum: turned.spin.before[..run_end + 1 - take_off].to_vec(),
        landing_turn_deg,
    })
}

impl HopRepairOptions {
    /// A positive stance duration and, when given, a positive speed-up.
    fn validate(&self, source: &str) -> Result<()> {
        let opts = self;
        if !(opts.transition_secs.is_finite() && opts.transition_secs > 0.0) {
            return Err(Error::invalid(
                source,
                "transition",
                format!(
                    "expected a positive stance duration (s), found {}",
                    opts.transition_secs
                ),
            ));
        }
        if let Some(s) = opts.speed
            && !(s.is_finite() && s > 0.0)
        {
            return Err(Error::invalid(
                source,
                "speed",
                format!("expected a positive playback speed-up, found {s}"),
            ));
        }
        Ok(())
    }
}

/// A clip's last pose, still in the air at `tau_end`, falling on rigidly along the flight's
/// parabola until it lands at `tau_land` (s since take-off).
struct Fall<'a> {
    pose: &'a Pose,
    com_m: Vec3,
    lowest_m: f32,
    tau_end: f64,
    tau_land: f64,
}

impl Fall<'_> {
    /// Appends the fall's frames (in steps of at most `step_secs`, the last exactly on the
    /// ground) to `out` and their times to `times`; `com_at` is the parabola. Returns the
    /// fall's duration (s; 0 when the pose is already down).
    fn fall_on(
        &self,
        com_at: &impl Fn(f64) -> Vec3,
        step_secs: f64,
        out: &mut Vec<Pose>,
        times: &mut Vec<f64>,
    ) -> f64 {
        let fall_secs = self.tau_land - self.tau_end;
        if fall_secs <= 0.0 {
            return 0.0;
        }
        let steps = (fall_secs / step_secs).ceil().max(1.0) as usize;
        for s in 1..=steps {
            let tau = self.tau_end + fall_secs * s as f64 / steps as f64;
            let mut shift = com_at(tau) - self.com_m;
            if s == steps {
                // Exactly on the ground, whatever the rounding.
                shift.y = -self.lowest_m;
            }
            let mut pose = self.pose.clone();
            pose.root_pos_m += shift;
            out.push(pose);
            times.push(tau);
        }
        fall_secs
    }
}

/// The clip from its take-off on, with its roots turned so that the flight keeps its angular
/// momentum (step 2a).
struct TurnedFlight {
    /// Every frame of the clip; those from the take-off on turned.
    frames: Vec<Pose>,
    /// The time-scaled velocities of the frames from the take-off on (the clip's own).
    vels: Vec<PoseVel>,
    /// The momentum kept, and the turned roots' rates.
    spin: FlightMomentum,
    /// The clip's own root rotations, every frame.
    clip_root_rots: Vec<Quat>,
    /// The take-off frame.
    take_off: usize,
}

impl TurnedFlight {
    /// The turned velocity of clip frame `i` (at or after the take-off).
    fn vel(&self, i: usize) -> PoseVel {
        PoseVel {
            root_ang_rad_per_s: self.spin.root_ang_rad_per_s[i - self.take_off],
            ..self.vels[i - self.take_off].clone()
        }
    }

    /// How far clip frame `i`'s root was turned (degrees).
    fn turn_deg(&self, i: usize) -> f32 {
        self.frames[i]
            .root_rot
            .angle_between(self.clip_root_rots[i])
            .to_degrees()
    }
}

/// Step 2a: from the take-off on (`airborne.start`), every frame's root turned so that the
/// momentum about the centre of mass is the clip's mean over its airborne frames `airborne`,
/// joint angles kept; the clip plays `speed` times faster, and `time` maps a clip frame to
/// the repaired clip's time.
fn turn_flight(
    character: &Character,
    clip: &MotionClip,
    airborne: std::ops::Range<usize>,
    speed: f64,
    time: &dyn Fn(usize) -> f64,
) -> TurnedFlight {
    let take_off = airborne.start;
    let n = clip.frames().len();
    let mut frames: Vec<Pose> = clip.frames().to_vec();
    let vels: Vec<PoseVel> = clip.frame_vels()[take_off..]
        .iter()
        .map(|v| scaled_vel(v, speed))
        .collect();
    let flight_times: Vec<f64> = (take_off..n).map(time).collect();
    let clip_root_rots: Vec<Quat> = frames.iter().map(|p| p.root_rot).collect();
    let spin = conserve_flight_momentum(
        character,
        &mut frames[take_off..],
        &vels,
        &flight_times,
        0..airborne.end - take_off,
    );
    TurnedFlight {
        frames,
        vels,
        spin,
        clip_root_rots,
        take_off,
    }
}

/// The flight time τ (s since take-off) at which a pose whose centre of mass is
/// `above_ground_m` above the take-off height while its lowest point touches the ground lands:
/// the descending root of the parabola at `v_up`, within `[tau_prev, tau]` (the frames around
/// the crossing), so that the flight keeps its speed to the ground; `tau` when the parabola
/// never comes that low.
fn landing_tau(v_up: f64, above_ground_m: f64, tau_prev: f64, tau: f64) -> f64 {
    let g = f64::from(GRAVITY_M_PER_S2);
    let disc = v_up * v_up - 2.0 * g * above_ground_m;
    if disc >= 0.0 {
        ((v_up + disc.sqrt()) / g).clamp(tau_prev, tau)
    } else {
        tau
    }
}

/// The root's velocity (m/s) at both seams of the stance, as the flight frames beside them
/// move: from the last two frames (the landing) and from the first two (the take-off); `fallback`
/// for a flight of one frame.
fn seam_root_vels(out: &[Pose], times: &[f64], fallback: Vec3) -> (Vec3, Vec3) {
    let root_vel =
        |a: usize, b: usize| (out[b].root_pos_m - out[a].root_pos_m) / (times[b] - times[a]) as f32;
    match out.len() {
        0 | 1 => (fallback, fallback),
        n => (root_vel(n - 2, n - 1), root_vel(0, 1)),
    }
}

/// The clip's flight: its frames (take-off: the last on the ground before it), its apex and
/// the centre of mass's rise.
struct Flight {
    take_off: usize,
    /// The flight's last airborne frame.
    run_end: usize,
    apex: usize,
    rise_m: f32,
}

/// The longest airborne run of frames (`lowest`: each frame's lowest point, `com`: its
/// centre of mass), refused when there is none, when it starts the clip, or when the centre
/// of mass rises less than [`MIN_RISE_M`].
fn find_flight(com: &[Vec3], lowest: &[f32], source: &str) -> Result<Flight> {
    let (run_start, run_end) = longest_run(lowest, |y| y > AIRBORNE_CLEARANCE_M).ok_or_else(|| {
        Error::invalid(
            source,
            "Frames",
            format!(
                "no frame is airborne (every frame has a body within {AIRBORNE_CLEARANCE_M} m of the ground): there is no flight to repair"
            ),
        )
    })?;
    let take_off = run_start.checked_sub(1).ok_or_else(|| {
        Error::invalid(
            source,
            "Frames",
            "the clip starts in the air: the repair needs the take-off, a frame on the ground before the flight",
        )
    })?;
    let apex = (run_start..=run_end)
        .max_by(|&a, &b| com[a].y.total_cmp(&com[b].y))
        .unwrap_or(run_start);
    let rise_m = com[apex].y - com[take_off].y;
    if rise_m < MIN_RISE_M {
        return Err(Error::invalid(
            source,
            "Frames",
            format!(
                "the centre of mass rises {rise_m:.3} m in the flight (frames {run_start}-{run_end}), less than {MIN_RISE_M} m: not a hop"
            ),
        ));
    }
    Ok(Flight {
        take_off,
        run_end,
        apex,
        rise_m,
    })
}

/// A pose and its velocity at one end of the stance.
type Seam<'a> = (&'a Pose, &'a PoseVel);

/// Per frame: the centre of mass (m) and the lowest point of any body (m).
fn com_and_lowest(character: &Character, frames: &[Pose]) -> (Vec<Vec3>, Vec<f32>) {
    let mut k = Kinematics::new(character);
    frames
        .iter()
        .map(|f| {
            k.compute(character, f);
            (
                k.com_m(character),
                k.lowest_y(character, 0..character.num_joints()),
            )
        })
        .unzip()
}

/// The stance's poses from the landing into the first frame (moved forward by the stance's
/// travel), over `transition_secs` in steps of at most `step_secs`, each with its time after
/// the landing (s): every coordinate on a cubic Hermite curve, the root height too; each foot
/// of `legs` where the blend puts it with the lowest point on the ground, easing into the
/// first frame's own clearance `first_clearance_m`.
fn stance(
    character: &Character,
    legs: &[Leg],
    (landing, landing_vel): Seam<'_>,
    (first, first_vel): Seam<'_>,
    first_clearance_m: f32,
    transition_secs: f64,
    step_secs: f64,
) -> Vec<(Pose, f64)> {
    let mut k = Kinematics::new(character);
    let t_secs = transition_secs as f32;
    let mut end = first.clone();
    let end_xz = landing.root_pos_m
        + (landing_vel.root_lin_m_per_s + first_vel.root_lin_m_per_s) * (0.5 * t_secs);
    end.root_pos_m = Vec3::new(end_xz.x, first.root_pos_m.y, end_xz.z);
    let steps = (transition_secs / step_secs).ceil().max(2.0) as usize;
    (1..=steps)
        .map(|s| {
            let u = s as f32 / steps as f32;
            let pose = if s == steps {
                end.clone()
            } else {
                let mut pose = hermite_pose(landing, landing_vel, &end, first_vel, t_secs, u);
                // The feet where the blend, its lowest point on the ground, puts them.
                let mut grounded = pose.clone();
                k.compute(character, &grounded);
                let low = k.lowest_y(character, 0..character.num_joints());
                let w = u * u * (3.0 - 2.0 * u);
                grounded.root_pos_m.y += -low + w * first_clearance_m;
                k.compute(character, &grounded);
                let feet: Vec<_> = legs.iter().map(|l| k.world_from_joint[l.foot]).collect();
                for (leg, foot) in legs.iter().zip(&feet) {
                    place_foot(character, &mut k, &mut pose, *leg, foot);
                }
                pose
            };
            (pose, transition_secs * f64::from(u))
        })
        .collect()
}

/// The longest run of consecutive indices whose value satisfies `pred` (first and last
/// index); the earliest of equally long runs.
fn longest_run(values: &[f32], pred: impl Fn(f32) -> bool) -> Option<(usize, usize)> {
    let mut best: Option<(usize, usize)> = None;
    let mut start = None;
    for (i, &v) in values.iter().enumerate() {
        match (pred(v), start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                best = longer(best, (s, i - 1));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        best = longer(best, (s, values.len() - 1));
    }
    best
}

fn longer(best: Option<(usize, usize)>, run: (usize, usize)) -> Option<(usize, usize)> {
    match best {
        Some(b) if b.1 - b.0 >= run.1 - run.0 => Some(b),
        _ => Some(run),
    }
}

/// A clip velocity in the repaired clip's time (`speed` times faster).
fn scaled_vel(vel: &PoseVel, speed: f64) -> PoseVel {
    let s = speed as f32;
    PoseVel {
        root_lin_m_per_s: vel.root_lin_m_per_s * s,
        root_ang_rad_per_s: vel.root_ang_rad_per_s * s,
        joints: vel
            .joints
            .iter()
            .map(|r| match *r {
                JointRate::Angular(w) => JointRate::Angular(w * s),
                JointRate::Angle(a) => JointRate::Angle(a * s),
                JointRate::None => JointRate::None,
            })
            .collect(),
    }
}

/// The pose at `u` ∈ [0, 1] on the Hermite curve from `a` (moving with `va`) to `b` (moving
/// with `vb`) over `t_secs`: positions and angles directly, rotations in the rotation vector
/// of `a⁻¹·q`, with each end's angular velocity (in the joint's own frame; the root's world
/// velocity turned into its own) as that end's tangent.
fn hermite_pose(a: &Pose, va: &PoseVel, b: &Pose, vb: &PoseVel, t_secs: f32, u: f32) -> Pose {
    let rot = |qa: Quat, wa: Vec3, qb: Quat, wb: Vec3| {
        let delta = quat_to_rotvec(qa.conjugate() * qb);
        qa * rotvec_to_quat(hermite(Vec3::ZERO, wa * t_secs, delta, wb * t_secs, u))
    };
    let root_rot = rot(
        a.root_rot,
        a.root_rot.conjugate() * va.root_ang_rad_per_s,
        b.root_rot,
        b.root_rot.conjugate() * vb.root_ang_rad_per_s,
    );
    let joints = a
        .joints
        .iter()
        .zip(&b.joints)
        .zip(va.joints.iter().zip(&vb.joints))
        .map(|((ca, cb), (ra, rb))| match (*ca, *cb) {
            // A spherical joint's rate is its angular velocity: no hinge axis is involved.
            (JointCoord::Rotation(qa), JointCoord::Rotation(qb)) => JointCoord::Rotation(rot(
                qa,
                ra.local_ang_vel(Vec3::Z),
                qb,
                rb.local_ang_vel(Vec3::Z),
            )),
            (JointCoord::Angle(x), JointCoord::Angle(y)) => {
                let rate = |r: &JointRate| match *r {
                    JointRate::Angle(v) => v,
                    _ => 0.0,
                };
                JointCoord::Angle(hermite(x, rate(ra) * t_secs, y, rate(rb) * t_secs, u))
            }
            (c, _) => c,
        })
        .collect();
    Pose {
        root_pos_m: hermite(
            a.root_pos_m,
            va.root_lin_m_per_s * t_secs,
            b.root_pos_m,
            vb.root_lin_m_per_s * t_secs,
            u,
        ),
        root_rot,
        joints,
    }
}

/// Cubic Hermite interpolation from `p0` (tangent `m0`) to `p1` (tangent `m1`) at `u` ∈ [0, 1].
fn hermite<T>(p0: T, m0: T, p1: T, m1: T, u: f32) -> T
where
    T: std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    let (u2, u3) = (u * u, u * u * u);
    p0 * (2.0 * u3 - 3.0 * u2 + 1.0)
        + m0 * (u3 - 2.0 * u2 + u)
        + p1 * (-2.0 * u3 + 3.0 * u2)
        + m1 * (u3 - u2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn longest_run_finds_the_longest_stretch() {
        let v = [0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 0.0];
        assert_eq!(longest_run(&v, |x| x > 0.5), Some((4, 6)));
        assert_eq!(longest_run(&v[..3], |x| x > 0.5), Some((1, 2)));
        assert_eq!(longest_run(&[0.0, 0.0], |x| x > 0.5), None);
        assert_eq!(longest_run(&[1.0, 0.0, 1.0], |x| x > 0.5), Some((0, 0)));
    }

    #[test]
    fn hermite_meets_its_ends_and_tangents() {
        let (p0, p1) = (Vec3::ZERO, Vec3::X);
        let (m0, m1) = (Vec3::X * 2.0, Vec3::ZERO);
        assert!(hermite(p0, m0, p1, m1, 0.0).abs_diff_eq(p0, 1e-6));
        assert!(hermite(p0, m0, p1, m1, 1.0).abs_diff_eq(p1, 1e-6));
        // Finite-difference tangent at 0: (h(ε) − h(0)) / ε ≈ m0.
        let eps = 1e-3;
        let d = (hermite(p0, m0, p1, m1, eps) - p0) / eps;
        assert!(d.abs_diff_eq(m0, 1e-2), "{d}");
    }
}
