//! The sim crate's `VecEnv` seen as a `ppo::Env`: normalised actions are mapped to physical
//! PD targets, `sim::Done` to `ppo::StepEnd`, and the reward terms are summed for metrics.

use std::sync::Arc;

use ppo::StepEnd;
use sim::{Done, EnvModel, VecEnv};

/// How a sim episode end bootstraps in PPO.
pub fn step_end(done: Done) -> StepEnd {
    match done {
        Done::Running => StepEnd::Continue,
        // A fall and a finished non-looping clip are terminal: the value after them is 0.
        Done::Fail | Done::Success => StepEnd::Terminal,
        Done::TimeLimit => StepEnd::Truncated,
        Done::Invalid => StepEnd::Discard,
    }
}

/// PPO's spaces for a sim environment: the phase has a fixed normalisation (mean 0.5, std
/// 0.5, i.e. DeepMimic's offset −0.5 and scale 2), the action normalisation is the sim's.
pub fn spaces(model: &EnvModel) -> ppo::Spaces {
    let a = &model.action_space;
    let norm = |x: &[f32]| -> Vec<f32> {
        x.iter()
            .zip(&a.offset)
            .zip(&a.scale)
            .map(|((v, o), s)| (v - o) / s)
            .collect()
    };
    ppo::Spaces {
        obs_dim: model.obs_dim(),
        act_dim: model.act_dim(),
        fixed_obs: vec![(sim::obs::PHASE_INDEX, 0.5, 0.5)],
        action_offset: a.offset.clone(),
        action_scale: a.scale.clone(),
        bound_low: norm(&a.low),
        bound_high: norm(&a.high),
    }
}

/// Reward terms and episode ends summed since the last [`SimEnvs::take_stats`].
#[derive(Clone, Copy, Debug, Default)]
pub struct StepStats {
    /// Sums of the pose, vel, end-effector, root and COM terms.
    pub terms: [f64; 5],
    /// Steps summed.
    pub steps: u64,
    /// Episodes that ended in a fall (pose terminations included).
    pub falls: u64,
    /// Of those, the episodes ended only by the pose-termination distance.
    pub pose_terminations: u64,
    /// Episodes that ended at the time limit.
    pub time_limits: u64,
    /// Episodes that ended as a success.
    pub successes: u64,
    /// Episodes discarded (exploded).
    pub invalid: u64,
}

/// The vectorised imitation environment for PPO.
pub struct SimEnvs {
    /// The environments.
    pub venv: VecEnv,
    model: Arc<EnvModel>,
    phys: Vec<f32>,
    stats: StepStats,
    /// The observations to hand out instead of the environments' own until the next step:
    /// the `nan_obs` fault of the test hooks (feature `test-hooks`).
    #[cfg(feature = "test-hooks")]
    pub poisoned_obs: Option<Vec<f32>>,
}

impl SimEnvs {
    /// Environments `first..first + num_envs` of a run of `model` seeded from `seed`,
    /// stepping in `pool`.
    pub fn new(
        pool: Arc<rayon::ThreadPool>,
        model: Arc<EnvModel>,
        first: usize,
        num_envs: usize,
        seed: u64,
    ) -> sim::Result<Self> {
        let venv = VecEnv::new_slice_in(Some(pool), model.clone(), first, num_envs, seed)?;
        Ok(Self {
            phys: vec![0.0; num_envs * model.act_dim()],
            venv,
            model,
            #[cfg(feature = "test-hooks")]
            poisoned_obs: None,
            stats: StepStats::default(),
        })
    }

    /// The statistics gathered since the last call.
    pub fn take_stats(&mut self) -> StepStats {
        std::mem::take(&mut self.stats)
    }
}

impl StepStats {
    /// The statistics as numbers, for summing over ranks.
    pub fn to_sums(self) -> [f64; 11] {
        let [a, b, c, d, e] = self.terms;
        [
            a,
            b,
            c,
            d,
            e,
            self.steps as f64,
            self.falls as f64,
            self.time_limits as f64,
            self.successes as f64,
            self.invalid as f64,
            self.pose_terminations as f64,
        ]
    }

    /// The inverse of [`StepStats::to_sums`].
    pub fn from_sums(s: [f64; 11]) -> Self {
        Self {
            terms: [s[0], s[1], s[2], s[3], s[4]],
            steps: s[5] as u64,
            falls: s[6] as u64,
            time_limits: s[7] as u64,
            successes: s[8] as u64,
            invalid: s[9] as u64,
            pose_terminations: s[10] as u64,
        }
    }
}

impl ppo::Env for SimEnvs {
    fn num_envs(&self) -> usize {
        self.venv.num_envs()
    }
    fn obs_dim(&self) -> usize {
        self.venv.obs_dim()
    }
    fn act_dim(&self) -> usize {
        self.venv.act_dim()
    }
    fn obs(&self) -> &[f32] {
        #[cfg(feature = "test-hooks")]
        if let Some(o) = &self.poisoned_obs {
            return o;
        }
        self.venv.obs()
    }
    fn step(&mut self, actions: &[f32], rewards: &mut [f32], ends: &mut [StepEnd]) {
        #[cfg(feature = "test-hooks")]
        {
            self.poisoned_obs = None;
        }
        let d = self.model.act_dim();
        for (p, a) in self.phys.chunks_mut(d).zip(actions.chunks(d)) {
            self.model.action_space.denormalize(a, p);
        }
        self.venv.step(&self.phys);
        for (i, info) in self.venv.infos().iter().enumerate() {
            rewards[i] = info.reward.total;
            ends[i] = step_end(info.done);
            let r = &info.reward;
            for (s, v) in
                self.stats
                    .terms
                    .iter_mut()
                    .zip([r.pose, r.vel, r.end_effector, r.root, r.com])
            {
                *s += f64::from(v);
            }
            self.stats.steps += 1;
            match info.done {
                Done::Fail => self.stats.falls += 1,
                Done::TimeLimit => self.stats.time_limits += 1,
                Done::Success => self.stats.successes += 1,
                Done::Invalid => self.stats.invalid += 1,
                Done::Running => {}
            }
            if info.pose_terminated {
                self.stats.pose_terminations += 1;
            }
        }
    }
    fn final_obs(&self) -> &[f32] {
        self.venv.final_obs()
    }
}

#[cfg(test)]
mod tests {
    use super::StepStats;

    #[test]
    fn stats_survive_the_sums_of_the_ranks() {
        // Distinct values in every field: a swapped or dropped index shows.
        let s = StepStats {
            terms: [1.0, 2.0, 3.0, 4.0, 5.0],
            steps: 6,
            falls: 7,
            time_limits: 8,
            successes: 9,
            invalid: 10,
            pose_terminations: 11,
        };
        let back = StepStats::from_sums(s.to_sums());
        assert_eq!(back.terms, s.terms);
        assert_eq!(
            (back.steps, back.falls, back.time_limits, back.successes),
            (6, 7, 8, 9)
        );
        assert_eq!((back.invalid, back.pose_terminations), (10, 11));
    }
}
