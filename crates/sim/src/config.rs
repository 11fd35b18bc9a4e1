//! Configuration of the simulation, the episode and the reward: the `[sim]`, `[episode]` and
//! `[reward]` sections of a run.toml. Every field has a default (listed in its doc line) and
//! unknown keys are rejected.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// How PD targets become joint torques. All three are stable PD in rapier's reduced
/// coordinates; they differ in how the character's torque limits are honoured. The measured
/// cost and accuracy of each are in docs/PERFORMANCE.md.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PdMethod {
    /// Implicit joint springs (kp) and damping (kd); torque limits ignored.
    Spring,
    /// Implicit springs and damping with both gains of a joint scaled down, for that physics
    /// step, when the predicted PD torque exceeds the joint's limit (norm for spherical joints).
    SpringLimited,
    /// Explicit P torque clamped to the limit (by norm for spherical joints) plus implicit D.
    ExplicitPImplicitD,
}

/// Encoding of a spherical joint's target in the action vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionEncoding {
    /// DeepMimic v2018: angle then axis (4 numbers per spherical joint; 36-D for humanoid3d).
    AxisAngle,
    /// DeepMimic v2021: exponential map (3 numbers per spherical joint; 28-D for humanoid3d).
    ExpMap,
}

/// What the action's PD targets are relative to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// DeepMimic: the targets themselves; the zero normalised action puts every revolute
    /// joint at the centre of its range (the knees at −1.57 rad).
    #[default]
    Absolute,
    /// Residual (PHC's `res_action`): the targets are the reference pose of the step's end
    /// time composed with the action (spherical: `q_ref · q_action`; revolute: `θ_ref + a`),
    /// so the zero action tracks the clip open loop. Offsets of revolute joints are 0.
    Residual,
}

/// A per-body change to the character (for example the study's 10x heavier left thigh).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyOverride {
    /// The joint whose body is changed (joint and body share an index), e.g. `"left_hip"`.
    pub body: String,
    /// Factor on the body's mass (its inertia scales with it). Default 1.
    #[serde(default = "one")]
    pub mass_scale: f32,
    /// Factor on the joint's kp and kd. Default 1.
    #[serde(default = "one")]
    pub gain_scale: f32,
}

fn one() -> f32 {
    1.0
}

/// rapier settings that trade accuracy for speed; the measured effect of each is in
/// docs/PERFORMANCE.md.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsTuning {
    /// rapier's position-stabilization iterations per substep. Default 1 (rapier's).
    pub stabilization_iterations: usize,
    /// Distance (m) within which rapier creates (speculative) contacts; at least
    /// `world::CONTACT_DIST_M` so that ground contacts are seen. Default 0.005: contacts are
    /// still predicted for bodies approaching at 3 m/s at 600 Hz, and it is 4% faster than
    /// rapier's 0.02 (docs/PERFORMANCE.md).
    pub prediction_distance_m: f32,
    /// rapier's contact clustering (merges nearby manifolds). Default true (rapier's).
    pub contact_clustering: bool,
    /// Collisions between the character's own non-adjacent bodies. Default true (as
    /// DeepMimic; parent–child pairs never collide).
    pub self_collisions: bool,
}

impl Default for PhysicsTuning {
    fn default() -> Self {
        Self {
            stabilization_iterations: 1,
            prediction_distance_m: 0.005,
            contact_clustering: true,
            self_collisions: true,
        }
    }
}

/// The physics and control section, `[sim]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Physics rate (Hz). Default 240: the cheapest rate whose root-pinned tracking error on
    /// the walk clip stays within 10% of 1200 Hz's (measured in docs/PERFORMANCE.md).
    pub sim_hz: f64,
    /// Policy (control) rate (Hz); `sim_hz` must be a whole multiple of it. Default 30.
    pub control_hz: f64,
    /// rapier solver iterations per physics step (each is a substep). Default 1.
    pub solver_iterations: usize,
    /// Friction coefficient of every collider; pairs multiply (0.9 × 0.9 = 0.81, as Bullet).
    /// Default 0.9.
    pub friction: f32,
    /// PD method. Default `spring_limited`.
    pub pd_method: PdMethod,
    /// Spherical-joint action encoding. Default `axis_angle` (DeepMimic v2018, 36-D).
    pub action_encoding: ActionEncoding,
    /// Targets absolute (DeepMimic) or residual to the reference pose. Default `absolute`.
    pub action_mode: ActionMode,
    /// Bodies whose ground contact ends the episode as a fall, by joint name. Empty = the
    /// character's own `fall_contact` flags. Default: DeepMimic's humanoid's every body except
    /// the ankles (the DeepMimic walk/run/jump arguments `--fall_contact_bodies 0 1 2 3 4 6 7
    /// 8 9 10 12 13 14`), [`SimConfig::humanoid_fall_contact_bodies`]; a character without
    /// those bodies keeps its own flags under the default.
    pub fall_contact_bodies: Vec<String>,
    /// Whether ground contact of a fall-contact body ends the episode at all (DeepMimic
    /// `--enable_char_contact_fall`; its roll and get-up arguments turn it off). Default true.
    pub contact_fall: bool,
    /// Half extent (m) of the ground in x and z; leaving it is a fall. Default none: the
    /// ground is unbounded, as DeepMimic's plane (Bullet's static plane has an effectively
    /// infinite AABB, so `HasFallen`'s bounds check never fires on it). A bound of 50 m ends
    /// a 3.4 m/s run after 15 s, inside the 20 s test episode.
    pub ground_half_extent_m: Option<f32>,
    /// A body speed component above this (m/s or rad/s) marks the episode invalid (discarded,
    /// as DeepMimic's `HasVelExploded`). Default 100.
    pub max_body_speed: f32,
    /// Per-body mass and gain changes. Default none.
    pub body_overrides: Vec<BodyOverride>,
    /// rapier speed/accuracy settings (`[sim.tuning]`).
    pub tuning: PhysicsTuning,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            sim_hz: 240.0,
            control_hz: 30.0,
            solver_iterations: 1,
            friction: 0.9,
            pd_method: PdMethod::SpringLimited,
            action_encoding: ActionEncoding::AxisAngle,
            action_mode: ActionMode::Absolute,
            fall_contact_bodies: Self::humanoid_fall_contact_bodies(),
            contact_fall: true,
            ground_half_extent_m: None,
            max_body_speed: 100.0,
            body_overrides: Vec::new(),
            tuning: PhysicsTuning::default(),
        }
    }
}

impl SimConfig {
    /// The default fall-contact list: DeepMimic's humanoid's bodies but the ankles.
    pub fn humanoid_fall_contact_bodies() -> Vec<String> {
        [
            "root",
            "chest",
            "neck",
            "right_hip",
            "right_knee",
            "right_shoulder",
            "right_elbow",
            "right_wrist",
            "left_hip",
            "left_knee",
            "left_shoulder",
            "left_elbow",
            "left_wrist",
        ]
        .map(String::from)
        .to_vec()
    }

    /// Physics steps per control step (`sim_hz / control_hz`), checked to be a whole number.
    pub fn substeps(&self) -> Result<usize> {
        if !(self.control_hz.is_finite() && self.control_hz > 0.0) {
            return Err(Error::config("sim.control_hz", "must be a positive number"));
        }
        if !(self.sim_hz.is_finite() && self.sim_hz >= self.control_hz) {
            return Err(Error::config(
                "sim.sim_hz",
                format!("must be at least control_hz ({})", self.control_hz),
            ));
        }
        let ratio = self.sim_hz / self.control_hz;
        let n = ratio.round();
        if (ratio - n).abs() > 1e-9 {
            return Err(Error::config(
                "sim.sim_hz",
                format!(
                    "{} Hz is not a whole multiple of control_hz {} Hz",
                    self.sim_hz, self.control_hz
                ),
            ));
        }
        Ok(n as usize)
    }

    /// Whether a root at `root_m` has left the ground (`ground_half_extent_m` in x or z);
    /// never, when the ground is unbounded (the default).
    pub fn off_the_ground(&self, root_m: glam::Vec3) -> bool {
        self.ground_half_extent_m
            .is_some_and(|h| root_m.x.abs() > h || root_m.z.abs() > h)
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        self.substeps()?;
        if self.solver_iterations == 0 || self.solver_iterations > 64 {
            return Err(Error::config(
                "sim.solver_iterations",
                "must be between 1 and 64",
            ));
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return Err(Error::config("sim.friction", "must be a number >= 0"));
        }
        if let Some(half) = self.ground_half_extent_m
            && !(half.is_finite() && half > 0.0)
        {
            return Err(Error::config(
                "sim.ground_half_extent_m",
                "must be a positive number",
            ));
        }
        if self.tuning.stabilization_iterations > 16 {
            return Err(Error::config(
                "sim.tuning.stabilization_iterations",
                "must be between 0 and 16",
            ));
        }
        if !(self.tuning.prediction_distance_m.is_finite()
            && self.tuning.prediction_distance_m >= 0.001)
        {
            return Err(Error::config(
                "sim.tuning.prediction_distance_m",
                "must be at least 0.001 m (the ground-contact distance)",
            ));
        }
        if !(self.max_body_speed.is_finite() && self.max_body_speed > 0.0) {
            return Err(Error::config(
                "sim.max_body_speed",
                "must be a positive number",
            ));
        }
        for (i, o) in self.body_overrides.iter().enumerate() {
            for (name, v) in [("mass_scale", o.mass_scale), ("gain_scale", o.gain_scale)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(Error::config(
                        format!("sim.body_overrides[{i}].{name}"),
                        "must be a positive number",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The most phase bins of `[episode] start_bins`.
pub const MAX_START_BINS: usize = 1000;

/// The episode section, `[episode]`: initial state and termination.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EpisodeConfig {
    /// Episode time limit (s); reaching it is a truncation, not a failure; `inf` for none.
    /// Default 20 (DeepMimic's test episode length; training curricula override it).
    pub time_limit_secs: f64,
    /// Reference state initialisation: start at a uniformly random time of the clip. When
    /// false, every episode starts at `start_time_secs`. Default true.
    pub random_start: bool,
    /// Clip time (s) of the start when `random_start` is false. Default 0.
    pub start_time_secs: f64,
    /// Re-sync the reference root's x and z to the character's at each new clip cycle
    /// (DeepMimic `--sync_char_root_pos true`). Default true.
    pub sync_root_each_cycle: bool,
    /// Re-sync the reference's heading to the character's at each new clip cycle: the rest
    /// of the cycle is turned about the vertical through the reference's root (DeepMimic
    /// `--sync_char_root_rot true`, which the study's jump-hop arguments set; DeepMimic's own
    /// argument files leave it false). Default false.
    pub sync_heading_each_cycle: bool,
    /// Bodies are lifted so that the lowest point is this far above the ground at the start
    /// (m). Default 0.001 (DeepMimic).
    pub start_clearance_m: f32,
    /// For clips that do not loop: time (s) held on the last frame before the episode ends
    /// as a success. Default 0.
    pub hold_end_secs: f64,
    /// Pose termination: the episode fails when any body centre is farther than this (m)
    /// from the reference's, checked from the second control step on (MimicKit's
    /// `pose_termination_dist`). 0 turns it off. Default 0 (DeepMimic has none; the test
    /// protocol never uses it).
    pub pose_termination_m: f32,
    /// Root-rotation fail: the episode fails when the root's rotation differs from the
    /// reference's by more than π/2 (DeepMimic `--enable_root_rot_fail`, which every one of
    /// its argument files leaves off). Default false.
    pub root_rot_fail: bool,
    /// Fall-weighted starts (training only; `start_sampler`): with a boost `b > 0` the
    /// clip is cut into `start_bins` equal phase bins and a start is drawn from bin `k` in
    /// proportion to `1 + b · r_k`, `r_k` the share of the episodes started there that fell
    /// within one cycle. 0 is DeepMimic's uniform draw. Default 0.
    pub start_fall_boost: f64,
    /// Phase bins of the fall-weighted starts. Default 20.
    pub start_bins: usize,
}

impl Default for EpisodeConfig {
    fn default() -> Self {
        Self {
            time_limit_secs: 20.0,
            random_start: true,
            start_time_secs: 0.0,
            sync_root_each_cycle: true,
            sync_heading_each_cycle: false,
            start_clearance_m: 0.001,
            hold_end_secs: 0.0,
            pose_termination_m: 0.0,
            root_rot_fail: false,
            start_fall_boost: 0.0,
            start_bins: 20,
        }
    }
}

impl EpisodeConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<()> {
        if self.time_limit_secs.is_nan() || self.time_limit_secs <= 0.0 {
            return Err(Error::config(
                "episode.time_limit_secs",
                "must be a positive number of seconds (inf for no limit)",
            ));
        }
        if !self.start_time_secs.is_finite() {
            return Err(Error::config("episode.start_time_secs", "must be finite"));
        }
        if !(self.start_clearance_m.is_finite() && self.start_clearance_m >= 0.0) {
            return Err(Error::config(
                "episode.start_clearance_m",
                "must be a number >= 0",
            ));
        }
        if !(self.hold_end_secs.is_finite() && self.hold_end_secs >= 0.0) {
            return Err(Error::config(
                "episode.hold_end_secs",
                "must be a number >= 0",
            ));
        }
        if !(self.pose_termination_m.is_finite() && self.pose_termination_m >= 0.0) {
            return Err(Error::config(
                "episode.pose_termination_m",
                "must be a number >= 0 (0: off)",
            ));
        }
        if !(self.start_fall_boost.is_finite() && self.start_fall_boost >= 0.0) {
            return Err(Error::config(
                "episode.start_fall_boost",
                "must be a number >= 0 (0: uniform starts)",
            ));
        }
        if !(1..=MAX_START_BINS).contains(&self.start_bins) {
            return Err(Error::config(
                "episode.start_bins",
                format!("must be a whole number from 1 to {MAX_START_BINS}"),
            ));
        }
        Ok(())
    }
}

/// Which imitation reward formula.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardFormula {
    /// The released code's reward (`cSceneImitate::CalcRewardImitate`): pose, velocity, end
    /// effector, root and centre-of-mass velocity terms.
    Code,
    /// The paper's reward (Peng et al. 2018, eq. 5-9): no root term, end-effector scale 40,
    /// centre-of-mass position; unweighted joint sums.
    Paper,
}

/// Weights (or scales) of the five reward terms.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardTermValues {
    /// Pose term.
    pub pose: f32,
    /// Joint velocity term.
    pub vel: f32,
    /// End-effector term.
    pub end_effector: f32,
    /// Root term (zero weight in the paper formula).
    pub root: f32,
    /// Centre-of-mass term.
    pub com: f32,
}

/// The reward section, `[reward]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// Formula. Default `code` (the released code's, which the published policies used).
    pub formula: RewardFormula,
    /// Term weights; when absent, the formula's own (code: 0.5, 0.05, 0.15, 0.2, 0.1; paper:
    /// 0.65, 0.1, 0.15, 0, 0.1). They are divided by their sum.
    pub weights: Option<RewardTermValues>,
    /// Term scales k in exp(−k · err); when absent, the formula's own (code: 2, 0.1, 10, 5,
    /// 10; paper: 2, 0.1, 40, 0, 10).
    pub scales: Option<RewardTermValues>,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            formula: RewardFormula::Code,
            weights: None,
            scales: None,
        }
    }
}

impl RewardConfig {
    /// The weights in use, normalised to sum 1.
    pub fn resolved_weights(&self) -> Result<RewardTermValues> {
        let w = self.weights.unwrap_or(match self.formula {
            RewardFormula::Code => RewardTermValues {
                pose: 0.5,
                vel: 0.05,
                end_effector: 0.15,
                root: 0.2,
                com: 0.1,
            },
            RewardFormula::Paper => RewardTermValues {
                pose: 0.65,
                vel: 0.1,
                end_effector: 0.15,
                root: 0.0,
                com: 0.1,
            },
        });
        let all = [w.pose, w.vel, w.end_effector, w.root, w.com];
        if all.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(Error::config(
                "reward.weights",
                "every weight must be a finite number >= 0",
            ));
        }
        let sum: f32 = all.iter().sum();
        if sum <= 0.0 {
            return Err(Error::config("reward.weights", "the weights sum to 0"));
        }
        Ok(RewardTermValues {
            pose: w.pose / sum,
            vel: w.vel / sum,
            end_effector: w.end_effector / sum,
            root: w.root / sum,
            com: w.com / sum,
        })
    }

    /// The scales in use.
    pub fn resolved_scales(&self) -> Result<RewardTermValues> {
        let s = self.scales.unwrap_or(match self.formula {
            RewardFormula::Code => RewardTermValues {
                pose: 2.0,
                vel: 0.1,
                end_effector: 10.0,
                root: 5.0,
                com: 10.0,
            },
            RewardFormula::Paper => RewardTermValues {
                pose: 2.0,
                vel: 0.1,
                end_effector: 40.0,
                root: 0.0,
                com: 10.0,
            },
        });
        let all = [s.pose, s.vel, s.end_effector, s.root, s.com];
        if all.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(Error::config(
                "reward.scales",
                "every scale must be a finite number >= 0",
            ));
        }
        Ok(s)
    }

    /// Checks the weights and scales (finite, non-negative, weights not all zero).
    pub fn validate(&self) -> Result<()> {
        self.resolved_weights()?;
        self.resolved_scales().map(|_| ())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ground_is_unbounded_unless_a_bound_is_set() {
        // DeepMimic's ground is Bullet's static plane, whose AABB is effectively infinite
        // (docs/DEEPMIMIC.md §6): a 20 s test run at 3.4 m/s reaches x = 68 m and must not
        // end there. With a 50 m bound the same root is off the ground, on either axis.
        let far = glam::Vec3::new(68.0, 0.9, 0.0);
        let mut c = SimConfig::default();
        assert_eq!(c.ground_half_extent_m, None);
        assert!(!c.off_the_ground(far));
        assert!(!c.off_the_ground(glam::Vec3::new(-1.0e6, 0.9, 1.0e6)));
        c.ground_half_extent_m = Some(50.0);
        assert!(c.off_the_ground(far));
        assert!(c.off_the_ground(glam::Vec3::new(0.0, 0.9, -50.5)));
        assert!(!c.off_the_ground(glam::Vec3::new(49.9, 0.9, -49.9)));
        c.ground_half_extent_m = Some(0.0);
        assert!(c.validate().is_err());
    }

    #[test]
    fn substeps_must_divide() {
        let mut c = SimConfig::default();
        assert_eq!(c.substeps().ok(), Some(8));
        c.sim_hz = 600.0;
        assert_eq!(c.substeps().ok(), Some(20));
        c.sim_hz = 250.0;
        let e = c
            .substeps()
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("sim.sim_hz"), "{e}");
    }

    #[test]
    fn toml_sections_reject_unknown_keys() {
        let ok: SimConfig = toml::from_str(
            "sim_hz = 600\n[[body_overrides]]\nbody = \"left_hip\"\nmass_scale = 10\n",
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(ok.sim_hz, 600.0);
        assert_eq!(ok.body_overrides[0].gain_scale, 1.0);
        assert_eq!(ok.control_hz, 30.0);
        let e = toml::from_str::<SimConfig>("sim_hz = 600\nsim_hertz = 1\n")
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("sim_hertz"), "{e}");
        let e = toml::from_str::<RewardConfig>("formula = \"papers\"\n")
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("papers"), "{e}");
    }

    #[test]
    fn fall_weighted_starts_are_range_checked() {
        let ok = EpisodeConfig {
            start_fall_boost: 4.0,
            start_bins: 20,
            ..EpisodeConfig::default()
        };
        assert!(ok.validate().is_ok());
        for (boost, bins, field) in [
            (-1.0, 20, "episode.start_fall_boost"),
            (f64::INFINITY, 20, "episode.start_fall_boost"),
            (4.0, 0, "episode.start_bins"),
            (4.0, MAX_START_BINS + 1, "episode.start_bins"),
        ] {
            let e = EpisodeConfig {
                start_fall_boost: boost,
                start_bins: bins,
                ..EpisodeConfig::default()
            }
            .validate()
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
            assert!(e.contains(field), "{boost} {bins}: {e}");
        }
    }

    #[test]
    fn code_weights_sum_to_one() {
        let w = RewardConfig::default().resolved_weights().ok();
        let w = w.map(|w| w.pose + w.vel + w.end_effector + w.root + w.com);
        assert!((w.unwrap_or(0.0) - 1.0).abs() < 1e-6);
    }
}
