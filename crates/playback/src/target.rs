//! What names a trained policy: a run folder (its latest checkpoint) or a checkpoint file
//! inside `<run folder>/checkpoints/`.

use std::path::{Path, PathBuf};

use runspec::RunFolder;

use crate::error::{Error, Result};

/// A run folder and one of its checkpoints.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunTarget {
    /// The run folder.
    pub run_dir: PathBuf,
    /// Its config.toml.
    pub config: PathBuf,
    /// The checkpoint file.
    pub checkpoint: PathBuf,
}

impl RunTarget {
    /// The run folder and checkpoint that `path` names: a run folder (its
    /// `checkpoints/latest.safetensors`) or a checkpoint file inside a run folder's
    /// `checkpoints/`. Errors name the path and what it lacks.
    pub fn locate(path: &Path) -> Result<Self> {
        let err = |msg: &str| Error::Target {
            path: path.to_owned(),
            msg: msg.into(),
        };
        if path.is_dir() {
            if !RunFolder::is_run_folder(path) {
                return Err(err(
                    "not a run folder: no config.toml (the trainer writes runs/<name>/ with \
                     config.toml, metrics.jsonl and checkpoints/)",
                ));
            }
            let run = RunFolder::new(path);
            let checkpoint = run.latest();
            if !checkpoint.is_file() {
                return Err(err(
                    "no checkpoints/latest.safetensors yet in this run folder",
                ));
            }
            return Ok(Self {
                run_dir: path.to_owned(),
                config: run.config(),
                checkpoint,
            });
        }
        if !path.is_file() {
            return Err(err("no such run folder or checkpoint"));
        }
        let run_dir = path
            .parent()
            .filter(|d| d.file_name().is_some_and(|n| n == "checkpoints"))
            .and_then(Path::parent)
            .filter(|r| RunFolder::is_run_folder(r))
            .ok_or_else(|| {
                err("a checkpoint must sit in <run folder>/checkpoints/ beside the run's config.toml")
            })?;
        Ok(Self {
            run_dir: run_dir.to_owned(),
            config: RunFolder::new(run_dir).config(),
            checkpoint: path.to_owned(),
        })
    }

    /// A short name for titles: the run folder's name and the checkpoint's, e.g.
    /// `walk (latest)`.
    pub fn label(&self) -> String {
        let name = |p: &Path| {
            p.file_name().map_or_else(
                || p.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            )
        };
        let ck = name(&self.checkpoint);
        format!(
            "{} ({})",
            name(&self.run_dir),
            ck.trim_end_matches(".safetensors")
        )
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "test code")]
    use super::*;

    #[test]
    fn run_folders_and_checkpoints_inside_them() {
        let d = std::env::temp_dir().join(format!("playback-target-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("checkpoints")).unwrap();
        let msg = |p: &Path| RunTarget::locate(p).unwrap_err().to_string();
        assert!(msg(&d).contains("no config.toml"), "{}", msg(&d));
        std::fs::write(d.join("config.toml"), "").unwrap();
        assert!(msg(&d).contains("latest.safetensors"), "{}", msg(&d));
        let ck = d.join("checkpoints/latest.safetensors");
        std::fs::write(&ck, b"x").unwrap();
        let t = RunTarget::locate(&d).unwrap();
        assert_eq!(
            t,
            RunTarget {
                run_dir: d.clone(),
                config: d.join("config.toml"),
                checkpoint: ck.clone(),
            }
        );
        assert!(t.label().ends_with("(latest)"), "{}", t.label());
        assert_eq!(RunTarget::locate(&ck).unwrap(), t);
        // A checkpoint elsewhere, or a path that is not there.
        let stray = d.join("stray.safetensors");
        std::fs::write(&stray, b"x").unwrap();
        assert!(msg(&stray).contains("must sit in"), "{}", msg(&stray));
        assert!(msg(&d.join("nope")).contains("no such run folder"));
        let _ = std::fs::remove_dir_all(&d);
    }
}
