//! run.toml: one section per crate. Unknown keys are errors naming the key; every field has a
//! documented default. Paths are relative to the run.toml's folder.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};
use serde::{Deserialize, Serialize};

pub use runspec::{CharacterSection, MotionSection};

/// Sets `section.key=value` (dotted path, TOML value) in a parsed run file.
fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<()> {
    let (key, value) = assignment
        .split_once('=')
        .context("expected section.key=value, e.g. train.seed=2")?;
    let parts: Vec<&str> = key.trim().split('.').collect();
    anyhow::ensure!(
        parts.len() >= 2 && parts.iter().all(|p| !p.is_empty()),
        "expected a dotted key section.key, e.g. train.seed"
    );
    let value = value.trim();
    let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    let mut at = table;
    for part in &parts[..parts.len() - 1] {
        let entry = at
            .entry((*part).to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        at = entry
            .as_table_mut()
            .with_context(|| format!("`{part}` is not a section"))?;
    }
    at.insert(parts[parts.len() - 1].to_string(), parsed);
    Ok(())
}

/// The episode-length curriculum (DeepMimic: 0.5 s growing to 20 s).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Curriculum {
    /// Training episode limit at the start (s). Default 0.5.
    pub start_secs: f64,
    /// Limit at the end (s). Default 20.
    pub end_secs: f64,
    /// Samples over which it grows. Default 32 000 000.
    pub anneal_samples: u64,
    /// The limit is `start + (end − start) · (samples / anneal)^power`. Default 4.
    pub power: f64,
}

impl Default for Curriculum {
    fn default() -> Self {
        Self {
            start_secs: 0.5,
            end_secs: 20.0,
            anneal_samples: 32_000_000,
            power: 4.0,
        }
    }
}

impl Curriculum {
    /// The training time limit after `samples`.
    pub fn limit_secs(&self, samples: u64) -> f64 {
        let x = (samples as f64 / self.anneal_samples.max(1) as f64).min(1.0);
        self.start_secs + (self.end_secs - self.start_secs) * x.powf(self.power)
    }
}

/// `[train]`: the training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Run name: the folder under `runs_dir`. Default: the run.toml's file stem.
    pub name: Option<String>,
    /// Where run folders go, relative to the current directory. Default "runs".
    pub runs_dir: PathBuf,
    /// Environments stepped in parallel. Default 64.
    pub num_envs: usize,
    /// Worker threads for the environments; 0 = one per core. Default 0.
    pub threads: usize,
    /// The sample budget (control steps): training stops at the last whole iteration
    /// within it, so a checkpoint never records more. At least the first iteration's two
    /// rollouts (2 x `num_envs` x `ppo.steps_per_env`). Default 100 000 000.
    pub max_samples: u64,
    /// Stop after this many minutes of wall-clock; 0 = no limit. Default 0.
    pub max_minutes: f64,
    /// Seed of everything random. Default 1.
    pub seed: u64,
    /// Run the test phase every this many iterations (and after the first and the last).
    /// Default 25.
    pub test_every_iters: u64,
    /// Test episodes per test phase. Default 32.
    pub test_episodes: usize,
    /// Test episode length (s): the normalised return divides by its control steps.
    /// Default 20 (600 steps at 30 Hz).
    pub test_episode_secs: f64,
    /// Also keep a checkpoint every this many iterations. Default 100.
    pub checkpoint_every_iters: u64,
    /// Also keep `checkpoints/samples_N.safetensors` at the first iteration that reaches
    /// each of these sample counts (the study's figures show the policy at 2.2 M and 1.3 M
    /// samples). Default none.
    pub keep_at_samples: Vec<u64>,
    /// Training episode limit (s) when there is no curriculum. Default 10.
    pub episode_secs: f64,
    /// The episode-length curriculum; absent = fixed `episode_secs`. Default absent.
    pub curriculum: Option<Curriculum>,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            name: None,
            runs_dir: PathBuf::from("runs"),
            num_envs: 64,
            threads: 0,
            max_samples: 100_000_000,
            max_minutes: 0.0,
            seed: 1,
            test_every_iters: 25,
            test_episodes: runspec::test_protocol::DEFAULT_TEST_EPISODES,
            test_episode_secs: runspec::test_protocol::DEFAULT_TEST_EPISODE_SECS,
            checkpoint_every_iters: 100,
            keep_at_samples: Vec::new(),
            episode_secs: 10.0,
            curriculum: None,
        }
    }
}

/// The whole run.toml.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// `[train]`.
    pub train: TrainConfig,
    /// `[character]`.
    pub character: CharacterSection,
    /// `[motion]`.
    pub motion: MotionSection,
    /// `[sim]` (sim::SimConfig).
    pub sim: sim::SimConfig,
    /// `[episode]` (sim::EpisodeConfig).
    pub episode: sim::EpisodeConfig,
    /// `[reward]` (sim::RewardConfig).
    pub reward: sim::RewardConfig,
    /// `[ppo]` (ppo::PpoConfig).
    pub ppo: ppo::PpoConfig,
}

impl RunConfig {
    /// Reads a run.toml; relative paths inside it become relative to its folder (falling
    /// back to the repository root for the shipped data).
    pub fn load(path: &Path) -> Result<Self> {
        Self::load_with(path, &[])
    }

    /// [`RunConfig::load`] with `overrides` applied first: `section.key=value` each, the value
    /// in TOML syntax (`train.seed=2`, `train.name="walk_seed2"`, `ppo.actor_hidden=[64,64]`;
    /// a value that is not TOML is taken as a string).
    pub fn load_with(path: &Path, overrides: &[String]) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        Self::from_text(&text, path, overrides)
    }

    /// [`RunConfig::load_with`] of a run file's text; `path` names it in errors and anchors
    /// its relative paths.
    pub fn from_text(text: &str, path: &Path, overrides: &[String]) -> Result<Self> {
        let parse_error = |e: toml::de::Error| anyhow::anyhow!("{}: {e}", path.display());
        // Without overrides the file is parsed as text, so that errors give its line.
        let mut cfg: Self = if overrides.is_empty() {
            toml::from_str(text).map_err(parse_error)?
        } else {
            let mut table: toml::Table = toml::from_str(text).map_err(parse_error)?;
            for o in overrides {
                apply_override(&mut table, o).with_context(|| format!("--set {o}"))?;
            }
            toml::Value::Table(table).try_into().map_err(|e| {
                anyhow::anyhow!("{} with --set {}: {e}", path.display(), overrides.join(" "))
            })?
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut spec = cfg.env_spec();
        spec.resolve_paths(dir);
        cfg.character = spec.character;
        cfg.motion = spec.motion;
        if cfg.train.name.is_none() {
            cfg.train.name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        }
        cfg.validate()
            .with_context(|| format!("{}", path.display()))?;
        Ok(cfg)
    }

    /// Range checks of the sections that are not checked elsewhere.
    pub fn validate(&self) -> Result<()> {
        let t = &self.train;
        if let Some(name) = &t.name {
            crate::run_name::check(name)?;
        }
        anyhow::ensure!(t.num_envs > 0, "`train.num_envs` must be at least 1");
        anyhow::ensure!(
            t.test_episodes > 0,
            "`train.test_episodes` must be at least 1"
        );
        anyhow::ensure!(
            t.test_every_iters > 0,
            "`train.test_every_iters` must be at least 1"
        );
        anyhow::ensure!(
            t.checkpoint_every_iters > 0,
            "`train.checkpoint_every_iters` must be at least 1"
        );
        anyhow::ensure!(
            t.test_episode_secs.is_finite() && t.test_episode_secs > 0.0,
            "`train.test_episode_secs` must be a positive number"
        );
        anyhow::ensure!(
            t.episode_secs.is_finite() && t.episode_secs > 0.0,
            "`train.episode_secs` must be a positive number"
        );
        anyhow::ensure!(
            t.max_minutes.is_finite() && t.max_minutes >= 0.0,
            "`train.max_minutes` must be a number >= 0 (0: no limit)"
        );
        if let Some(c) = &t.curriculum {
            anyhow::ensure!(
                c.start_secs > 0.0
                    && c.end_secs >= c.start_secs
                    && c.end_secs.is_finite()
                    && c.power.is_finite()
                    && c.power > 0.0,
                "`train.curriculum`: need 0 < start_secs <= end_secs (finite) and power > 0"
            );
        }
        let ppo = self.ppo.resolve()?;
        // Iteration 1 ends after two rollouts (the first only seeds the observation
        // normaliser); a smaller budget would end there with more samples than it allows.
        let first_iteration_samples = self.samples_per_rollout(&ppo).saturating_mul(2);
        anyhow::ensure!(
            t.max_samples >= first_iteration_samples,
            "`train.max_samples` = {} is less than the first iteration's {first_iteration_samples} \
             samples (two rollouts of train.num_envs {} x ppo.steps_per_env {}; the first seeds \
             the observation normaliser): set it to at least {first_iteration_samples}",
            t.max_samples,
            t.num_envs,
            ppo.steps_per_env
        );
        self.sim.validate()?;
        self.episode.validate()?;
        self.reward.validate()?;
        Ok(())
    }

    /// Samples of one rollout of the whole run (every rank's environments together): each
    /// environment steps `steps_per_env` control steps. Saturates rather than overflow, so
    /// that [`RunConfig::validate`] can refuse an absurd `num_envs` by its budget.
    pub fn samples_per_rollout(&self, ppo: &ppo::Resolved) -> u64 {
        (self.train.num_envs as u64).saturating_mul(ppo.steps_per_env as u64)
    }

    /// The environment sections (what the viewer reads back from the run folder).
    pub fn env_spec(&self) -> runspec::EnvSpec {
        runspec::EnvSpec {
            character: self.character.clone(),
            motion: self.motion.clone(),
            sim: self.sim.clone(),
            episode: self.episode.clone(),
            reward: self.reward.clone(),
        }
    }

    /// The run's name.
    pub fn name(&self) -> String {
        self.train.name.clone().unwrap_or_else(|| "run".into())
    }

    /// A stable hash of the resolved configuration (FNV-1a of its TOML), for checkpoints.
    pub fn hash(&self) -> anyhow::Result<String> {
        let text = toml::to_string(self)?;
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        Ok(format!("{h:016x}"))
    }
}

#[cfg(test)]
mod fuzz_tests {
    //! The trainer's run.toml reader (every section, `[train]` and `[ppo]` included) under the
    //! reader fuzzer's mutations, seeded with the shipped run files and study configs:
    //! every input ends in a config or an error that names the file, in under a second,
    //! with no allocation over the cap. FUZZ_SECS (default 8) sets the time; the long mode
    //! is `FUZZ_SECS=600 cargo test --release -p trainer --bin trainer fuzz_run_toml --
    //! --nocapture` (docs/RELIABILITY.md).
    use super::*;

    #[test]
    fn the_fuzzers_silent_acceptances_are_errors_naming_the_key() {
        // Each of these loaded without a word before the fuzzer found it (docs/RELIABILITY.md,
        // "Fuzzed readers").
        let repo = runspec::paths::repo_root().unwrap_or_else(|| panic!("no repository"));
        let path = repo.join("data/runs/smoke.toml");
        for (set, key) in [
            ("train.episode_secs=inf", "train.episode_secs"),
            ("train.max_minutes=inf", "train.max_minutes"),
            ("train.curriculum={end_secs = inf}", "train.curriculum"),
            (
                "episode.pose_termination_m=-inf",
                "episode.pose_termination_m",
            ),
            (
                "reward.weights={pose = nan, vel = 0.1, end_effector = 0.1, root = 0.1, com = 0.1}",
                "reward.weights",
            ),
        ] {
            let e = RunConfig::load_with(&path, &[set.to_string()])
                .map(|_| ())
                .expect_err(set);
            let msg = format!("{e:#}");
            assert!(msg.contains(key), "{set}: {msg}");
            assert!(msg.contains("smoke.toml"), "{set}: {msg}");
        }
    }

    #[test]
    fn fuzz_run_toml() {
        let secs = fuzz::short_mode_secs();
        let repo = runspec::paths::repo_root().unwrap_or_else(|| panic!("no repository"));
        let mut seeds = Vec::new();
        let mut dirs = vec![repo.join("data/runs")];
        if let Ok(d) = std::fs::read_dir(repo.join("data/study")) {
            dirs.extend(d.filter_map(|e| e.ok().map(|e| e.path())));
        }
        for d in dirs {
            for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
                let p = e.path();
                if p.extension().is_some_and(|x| x == "toml") {
                    seeds.push(std::fs::read(&p).unwrap_or_else(|e| panic!("{e}")));
                }
            }
        }
        assert!(seeds.len() >= 10, "seeds: {}", seeds.len());
        let path = repo.join("data/runs/fuzz-run.toml");
        let source = path.display().to_string();
        let target = fuzz::Target {
            name: "run_toml",
            what: "run.toml / config.toml, every section (trainer)",
            seeds,
            binary: false,
            source: source.clone(),
            read: Box::new(move |b| {
                let text = String::from_utf8(b.to_vec())
                    .map_err(|e| format!("{source}: not UTF-8 ({e})"))?;
                let cfg = RunConfig::from_text(&text, &path, &[]).map_err(|e| format!("{e:#}"))?;
                let back = toml::to_string(&cfg).map_err(|e| format!("{source}: {e}"))?;
                if fuzz::non_finite(&back, &["time_limit_secs"]) {
                    return Err(format!("{}a non-finite number: {back}", fuzz::SILENT));
                }
                Ok(())
            }),
        };
        let budget = fuzz::Budget {
            secs,
            max_cases: u64::MAX,
            slow_secs: 5.0,
        };
        let r = fuzz::fuzz(&target, budget, 1, None, &|_| {});
        println!("{}", fuzz::table(std::slice::from_ref(&r)));
        if let Err(e) = fuzz::check_report(&r) {
            panic!("{e}");
        }
    }
}
