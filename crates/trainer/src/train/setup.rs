//! Building a trainer: environments, agent (restored on a resume), run folder; and the
//! normaliser's first rollout.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context as _, Result};

use crate::adapter::{self, SimEnvs};
use crate::cluster;
use crate::config::RunConfig;
use playback::evaluate;
use ppo::Collective;
use runspec::run_folder::RunFolder;

use super::Trainer;
use super::run_files::{checkpoint_meta, portable, prepare_folder, trainer_state};
use super::state::{TrainerState, iter_seed};
use super::threads::run_pool;

impl<'c> Trainer<'c> {
    /// Builds the environments (this rank's share), the agent (restoring its saved state on
    /// a resume: rank 0 reads it and every rank gets rank 0's), the vectorised environments
    /// seeded from (seed, iteration), and the run folder (rank 0); checks that the ranks
    /// agree on the configuration; prints the start line.
    pub(super) fn new(
        cfg: RunConfig,
        dir: RunFolder,
        resuming: bool,
        comm: &'c dyn Collective,
    ) -> Result<Self> {
        let ppo_cfg = cfg.ppo.resolve()?;
        let stored = portable(&cfg, &dir.root)?;
        let hash = stored.hash()?;
        cluster::check_same_config(comm, &hash)?;
        let mut spec = cfg.env_spec();
        spec.episode.time_limit_secs = cfg.train.episode_secs;
        let model = Arc::new(spec.build_model()?);
        let test_model = evaluate::test_model(&model, cfg.train.test_episode_secs)?;
        // A new run's folder and config.toml come first, before the agent and the
        // environments: a run stopped any time after this line can be resumed (`--resume`
        // starts it over when no state was saved yet).
        let mut metrics = if comm.is_root() && !resuming {
            Some(prepare_folder(&cfg, &dir, 0)?)
        } else {
            None
        };
        let (pool, threads) = run_pool(cfg.train.threads, comm.local_ranks())?;
        let seed = cfg.train.seed;
        anyhow::ensure!(
            cfg.train.num_envs >= comm.size(),
            "[train] num_envs = {} for {} ranks: every rank needs at least one environment",
            cfg.train.num_envs,
            comm.size()
        );
        let (first_env, envs_here) = cluster::share(cfg.train.num_envs, comm);
        let (mut agent, state) =
            Self::agent_and_state(&cfg, &ppo_cfg, &model, &dir, resuming, comm)?;
        agent.broadcast_from_root(comm);
        let envs = SimEnvs::new(
            Arc::clone(&pool),
            model.clone(),
            first_env,
            envs_here,
            iter_seed(seed, state.iteration, 1),
        )?;
        let rollout = ppo::Rollout::new(
            ppo_cfg.steps_per_env,
            envs_here,
            model.obs_dim(),
            model.act_dim(),
        )
        .with_first_env(first_env);
        if comm.is_root() && resuming {
            metrics = Some(prepare_folder(&cfg, &dir, state.iteration)?);
        }
        let meta = checkpoint_meta(&cfg, &stored, &model);
        let resumed = state.iteration > 0;
        if comm.is_root() {
            println!(
                "trainer: {} run {} ({} envs, {}{} threads, {} Hz physics, ppo preset {}){}",
                if resumed { "resuming" } else { "starting" },
                dir.root.display(),
                cfg.train.num_envs,
                if comm.is_parallel() {
                    format!("{} ranks × ", comm.size())
                } else {
                    String::new()
                },
                threads,
                cfg.sim.sim_hz,
                ppo_cfg.preset,
                if resumed {
                    format!(
                        " at iteration {}, {} samples",
                        state.iteration, state.samples
                    )
                } else {
                    String::new()
                }
            );
        }
        let wall_before = state.wall_secs;
        Ok(Self {
            comm,
            cfg,
            ppo_cfg,
            dir,
            test_model,
            seed,
            agent,
            state,
            envs,
            rollout,
            metrics,
            hash,
            meta,
            started_at: Instant::now(),
            wall_before,
            update_threads: threads,
            pool,
        })
    }

    /// A fresh agent, or on a resume rank 0's saved one and the trainer's state (sent to
    /// every rank; the agent's weights follow in [`ppo::Agent::broadcast_from_root`]).
    pub(super) fn agent_and_state(
        cfg: &RunConfig,
        ppo_cfg: &ppo::Resolved,
        model: &sim::EnvModel,
        dir: &RunFolder,
        resuming: bool,
        comm: &dyn Collective,
    ) -> Result<(ppo::Agent, TrainerState)> {
        let seed = cfg.train.seed;
        let new_agent = || {
            tch::manual_seed(seed as i64);
            ppo::Agent::new(ppo_cfg.clone(), adapter::spaces(model))
        };
        let mut agent = new_agent()?;
        let mut state = TrainerState::default();
        if resuming {
            let mut bytes = Vec::new();
            if comm.is_root() {
                let extra = agent.load_state(&dir.agent_state())?;
                state = trainer_state(extra, dir)?;
                bytes = serde_json::to_vec(&state)?;
            }
            comm.broadcast_bytes(&mut bytes);
            state = serde_json::from_slice(&bytes).context("rank 0's trainer state")?;
            if state.iteration == 0 {
                // Saved before its first iteration: nothing was learnt, start afresh.
                agent = new_agent()?;
            }
        }
        Ok((agent, state))
    }

    pub(super) fn resumed(&self) -> bool {
        self.state.iteration > 0
    }

    /// Seeds the observation normaliser with one rollout before the first update
    /// (DeepMimic's initial samples), so that the first update does not see raw inputs.
    pub(super) fn seed_normaliser(&mut self) -> Result<()> {
        self.rollout
            .collect(&self.agent, &mut self.envs, 1.0, iter_seed(self.seed, 0, 4))?;
        self.agent
            .norm
            .update_all(self.rollout.observations(), self.rollout.len(), self.comm);
        self.agent.refresh_norm();
        self.state.samples += self.samples_per_iteration();
        let _ = self.envs.take_stats();
        let _ = self.envs.venv.take_start_outcomes();
        // The clock starts here, as it always has.
        self.started_at = Instant::now();
        Ok(())
    }
}
