//! Opening a run: a run.toml to start, or a run folder to resume.

use std::path::Path;

use anyhow::{Context as _, Result};

use crate::config::RunConfig;
use runspec::run_folder::RunFolder;

/// Opens the run: a run.toml to start (its folder must not hold a run yet), or a run folder
/// to resume (its config.toml and saved state). A folder that holds a config.toml and no
/// progress (no saved state, no latest checkpoint, no metrics row past the first state save)
/// is a start that stopped or failed before its first state save: `--resume` starts it over
/// from its config.toml and a run.toml of the same name starts afresh in it, each saying
/// so. A folder with progress but no saved state (a shipped or finished folder, or one
/// whose state was lost) is never overwritten: that is an error. Returns the configuration,
/// the folder and whether it is a resume. Only the rank that writes the folder (`root`)
/// looks at what it holds; the caller gives the other ranks its answer.
pub(super) fn open_run(
    config_path: Option<&Path>,
    resume: Option<&Path>,
    overrides: &[String],
    root: bool,
) -> Result<(RunConfig, RunFolder, bool)> {
    match (config_path, resume) {
        (_, Some(run)) => {
            anyhow::ensure!(
                overrides.is_empty(),
                "--set cannot change a run being resumed (its config.toml is fixed)"
            );
            let dir = RunFolder::new(run);
            let cfg = RunConfig::load(&dir.config()).with_context(|| {
                format!(
                    "{} is not a run folder (no readable config.toml)",
                    run.display()
                )
            })?;
            if !root || dir.agent_state().is_file() {
                return Ok((cfg, dir, true));
            }
            if let Some(progress) = progress(&dir) {
                anyhow::bail!(
                    "{}: no saved state to resume from ({} is missing), but the folder holds \
                     {progress}: it is a finished or shipped run, or its state was lost; it is \
                     left as it is (evaluate it with `trainer eval {}`, or train a copy of its \
                     config.toml under another name)",
                    run.display(),
                    dir.agent_state().display(),
                    run.display()
                );
            }
            println!(
                "trainer: {}: no saved state yet (the run stopped before its first state \
                 save, iteration {}); starting it over from its config.toml",
                run.display(),
                super::state::STATE_SAVE_EVERY_ITERS
            );
            Ok((cfg, dir, false))
        }
        (Some(path), None) => {
            let cfg = RunConfig::load_with(path, overrides)?;
            let dir = RunFolder::new(cfg.train.runs_dir.join(cfg.name()));
            if root && dir.config().exists() {
                if dir.agent_state().is_file() || progress(&dir).is_some() {
                    anyhow::bail!(
                        "{} already holds a run; continue it with `--resume {}` or set another [train] name",
                        dir.root.display(),
                        dir.root.display()
                    );
                }
                println!(
                    "trainer: {}: a start that stopped before its first state save; starting \
                     afresh there from {}",
                    dir.root.display(),
                    path.display()
                );
            }
            Ok((cfg, dir, false))
        }
        (None, None) => anyhow::bail!("give a run.toml, or --resume runs/<name>"),
    }
}

/// What of a run's progress `dir` holds besides its saved state, if any: its latest
/// checkpoint (written with every state save, so only a finished, shipped or damaged folder
/// has one without a state), or more metrics rows than the first state save covers. `None`:
/// nothing that starting over would lose (a start stopped before its first state save
/// repeats bit for bit, its early checkpoints included).
fn progress(dir: &RunFolder) -> Option<String> {
    if dir.latest().is_file() {
        return Some(format!("{}", dir.latest().display()));
    }
    let rows = std::fs::read_to_string(dir.metrics())
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .count() as u64;
    (rows > super::state::STATE_SAVE_EVERY_ITERS).then(|| format!("{rows} metrics rows"))
}
