//! Opening a run: a run.toml to start, or a run folder to resume.

use std::path::Path;

use anyhow::{Context as _, Result};

use crate::config::RunConfig;
use runspec::run_folder::RunFolder;

/// Opens the run: a run.toml to start (its folder must not hold a run yet), or a run folder
/// to resume (its config.toml and saved state). Returns the configuration, the folder and
/// whether it is a resume. Only the rank that writes the folder (`root`) checks what it
/// holds; the others read the configuration only.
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
            anyhow::ensure!(
                !root || dir.agent_state().is_file(),
                "{}: no saved state to resume from (no {})",
                run.display(),
                dir.agent_state().display()
            );
            Ok((cfg, dir, true))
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
