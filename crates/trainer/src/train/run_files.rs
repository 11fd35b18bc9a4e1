//! The run folder's files as the trainer writes and reads them (the names are
//! `runspec::RunFolder`'s): config.toml, metrics.jsonl cut back on a resume, the resumable
//! state, stale temporaries of a killed write, and the metadata every checkpoint carries.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context as _, Result};
use runspec::{MetricsRow, RunFolder};

use super::TrainerState;
use crate::config::RunConfig;

/// Prepares the run folder: its sub-folders, and config.toml and an empty metrics.jsonl for
/// a new run; for a resumed one (saved at `iteration`), the stale temporaries of a killed
/// write removed and metrics.jsonl cut back to the whole lines of the iterations the saved
/// state covers. Returns metrics.jsonl open for appending.
pub fn prepare_folder(cfg: &RunConfig, dir: &RunFolder, iteration: u64) -> Result<std::fs::File> {
    for d in [dir.checkpoints(), dir.state()] {
        std::fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
    }
    let stored = portable(cfg, &dir.root)?;
    if iteration == 0 {
        atomic_write::write(&dir.config(), config_text(&stored)?.as_bytes())?;
        atomic_write::write(&dir.metrics(), b"")?;
    } else {
        remove_stale_temporaries(dir)?;
        let text = std::fs::read_to_string(dir.metrics()).unwrap_or_default();
        let kept: String = text
            .lines()
            .filter(|l| {
                serde_json::from_str::<MetricsRow>(l).is_ok_and(|r| r.iteration <= iteration)
            })
            .map(|l| format!("{l}\n"))
            .collect();
        atomic_write::write(&dir.metrics(), kept.as_bytes())?;
    }
    std::fs::OpenOptions::new()
        .append(true)
        .open(dir.metrics())
        .with_context(|| format!("opening {}", dir.metrics().display()))
}

/// The metadata every checkpoint of the run carries.
pub fn checkpoint_meta(
    cfg: &RunConfig,
    stored: &RunConfig,
    model: &sim::EnvModel,
) -> BTreeMap<String, String> {
    BTreeMap::from([
        ("character".to_string(), model.character.name.clone()),
        (
            "motion".to_string(),
            stored.motion.file.display().to_string(),
        ),
        ("sim_hz".to_string(), cfg.sim.sim_hz.to_string()),
        ("control_hz".to_string(), cfg.sim.control_hz.to_string()),
        (
            "action_mode".to_string(),
            format!("{:?}", cfg.sim.action_mode).to_lowercase(),
        ),
        ("run".to_string(), cfg.name()),
    ])
}

/// The configuration as config.toml stores it: the character and clip paths written so that
/// the run folder stays valid when moved (see `runspec::paths::portable`), and every PPO
/// value written out (`ppo::Resolved::to_config`), so that a later change to a preset's
/// values does not change a run that exists. The checkpoints' hash and clip name come from
/// it, so that they are the same in every start and resume of a run, wherever it was started
/// from.
pub fn portable(cfg: &RunConfig, run_dir: &Path) -> Result<RunConfig> {
    let mut spec = cfg.env_spec();
    spec.make_portable(run_dir);
    let mut out = cfg.clone();
    out.character = spec.character;
    out.motion = spec.motion;
    out.ppo = cfg.ppo.resolve()?.to_config();
    Ok(out)
}

/// config.toml's text.
fn config_text(stored: &RunConfig) -> Result<String> {
    Ok(format!(
        "# The resolved configuration of this run, written by `trainer` before its first step.\n\
         # Relative paths: to this folder when the file is inside it, else to the deepmimic-rs\n\
         # repository root.\n{}",
        toml::to_string(stored)?
    ))
}

/// Saves the resumable state. The trainer's state travels inside `state/agent.pt` with the
/// agent's, so the two are always of the same iteration, whenever the process is killed;
/// `state/trainer.json` repeats it for people and scripts.
pub fn save_state(agent: &ppo::Agent, state: &TrainerState, dir: &RunFolder) -> Result<()> {
    let json = serde_json::to_string_pretty(state)?;
    agent.save_state(&dir.agent_state(), json.as_bytes())?;
    Ok(atomic_write::write(&dir.trainer_state(), json.as_bytes())?)
}

/// Removes the temporary files a killed run left behind (`.NAME.tmpPID`, see
/// `atomic_write`): their targets still hold the last complete contents.
fn remove_stale_temporaries(dir: &RunFolder) -> Result<()> {
    for folder in [dir.root.clone(), dir.checkpoints(), dir.state()] {
        for entry in
            std::fs::read_dir(&folder).with_context(|| format!("reading {}", folder.display()))?
        {
            let path = entry?.path();
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            if name.is_some_and(|n| n.starts_with('.') && n.contains(".tmp")) && path.is_file() {
                std::fs::remove_file(&path)
                    .with_context(|| format!("removing {}", path.display()))?;
            }
        }
    }
    Ok(())
}

/// The trainer's state of a run folder: the `extra` bytes of `state/agent.pt` (see
/// [`save_state`]), or `state/trainer.json` for a state saved before it travelled with the
/// agent.
pub fn trainer_state(extra: Option<Vec<u8>>, dir: &RunFolder) -> Result<TrainerState> {
    match extra {
        Some(bytes) => serde_json::from_slice(&bytes)
            .with_context(|| format!("{}: trainer state", dir.agent_state().display())),
        None => {
            let path = dir.trainer_state();
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("reading {}", path.display()))?;
            serde_json::from_str(&text).with_context(|| path.display().to_string())
        }
    }
}
