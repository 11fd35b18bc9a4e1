//! Opening a run: a run.toml to start, or a run folder to resume.

use std::path::Path;

use anyhow::{Context as _, Result};

use crate::config::RunConfig;
use runspec::run_folder::RunFolder;

/// Opens the run: a run.toml to start (its folder must not hold a run yet), or a run folder
/// to resume (its config.toml and saved state). A run folder with no saved state yet (a run
/// stopped before its first state save) starts over from its config.toml, saying so.
/// Returns the configuration, the folder and whether it is a resume. Only the rank that
/// writes the folder (`root`) checks that a new run's folder is free and says what it does;
/// every rank reads the configuration and sees whether there is a saved state.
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
            let saved = dir.agent_state().is_file();
            if !saved && root {
                println!(
                    "trainer: {}: no saved state yet (the run stopped before its first state \
                     save, iteration {}); starting it over from its config.toml",
                    run.display(),
                    super::state::STATE_SAVE_EVERY_ITERS
                );
            }
            Ok((cfg, dir, saved))
        }
        (Some(path), None) => {
            let cfg = RunConfig::load_with(path, overrides)?;
            let dir = RunFolder::new(cfg.train.runs_dir.join(cfg.name()));
            if root && dir.config().exists() {
                anyhow::bail!(
                    "{} already holds a run; continue it with `--resume {}` or set another [train] name",
                    dir.root.display(),
                    dir.root.display()
                );
            }
            Ok((cfg, dir, false))
        }
        (None, None) => anyhow::bail!("give a run.toml, or --resume runs/<name>"),
    }
}
