//! What the viewer can open: a run folder (its latest checkpoint), a checkpoint file inside a
//! run folder, or a plain clip with a character; and the run's learning curve.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

use playback::RunTarget;
use runspec::RunFolder;
pub use runspec::{MetricsRow, read_metrics};

/// A resolved thing to show.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// A trained policy: the run folder's `config.toml` and a checkpoint.
    Run {
        /// The run folder.
        run_dir: PathBuf,
        /// The checkpoint file.
        checkpoint: PathBuf,
    },
    /// Kinematic playback of a clip.
    Clip {
        /// The clip (DeepMimic motion JSON).
        motion: PathBuf,
        /// The character; `None` = the project's humanoid.
        character: Option<PathBuf>,
    },
}

impl Source {
    /// A run folder, a checkpoint inside `<run>/checkpoints/` (both as
    /// [`RunTarget::locate`] finds them), or (for any other file) a clip played on the
    /// default character.
    pub fn from_path(path: &Path) -> Result<Self> {
        let is_checkpoint = path.extension().is_some_and(|e| e == "safetensors");
        if path.is_dir() || (path.is_file() && is_checkpoint) {
            let t = RunTarget::locate(path)?;
            return Ok(Self::Run {
                run_dir: t.run_dir,
                checkpoint: t.checkpoint,
            });
        }
        if !path.is_file() {
            return Err(Error::Path {
                path: path.to_owned(),
                msg: "no such run folder, checkpoint or clip".into(),
            });
        }
        Ok(Self::Clip {
            motion: path.to_owned(),
            character: None,
        })
    }

    /// A short name for titles: the run folder's or clip's file name.
    pub fn label(&self) -> String {
        let name = |p: &Path| {
            p.file_name().map_or_else(
                || p.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            )
        };
        match self {
            Self::Run {
                run_dir,
                checkpoint,
            } => RunTarget {
                run_dir: run_dir.clone(),
                config: RunFolder::new(run_dir.as_path()).config(),
                checkpoint: checkpoint.clone(),
            }
            .label(),
            Self::Clip { motion, .. } => name(motion),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("viewer-source-{name}-{}", std::process::id()));
        std::fs::create_dir_all(d.join("checkpoints")).unwrap_or_else(|e| panic!("{e}"));
        d
    }

    #[test]
    fn run_folders_checkpoints_and_clips() {
        let d = temp_dir("kinds");
        let err = Source::from_path(&d).unwrap_err().to_string();
        assert!(err.contains("no config.toml"), "{err}");
        std::fs::write(d.join("config.toml"), "").unwrap_or_else(|e| panic!("{e}"));
        let err = Source::from_path(&d).unwrap_err().to_string();
        assert!(err.contains("latest.safetensors"), "{err}");
        let ck = d.join("checkpoints/latest.safetensors");
        std::fs::write(&ck, b"x").unwrap_or_else(|e| panic!("{e}"));
        let s = Source::from_path(&d).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            s,
            Source::Run {
                run_dir: d.clone(),
                checkpoint: ck.clone()
            }
        );
        assert!(s.label().ends_with("(latest)"), "{}", s.label());
        assert_eq!(Source::from_path(&ck).unwrap_or_else(|e| panic!("{e}")), s);
        let clip = d.join("walk.txt");
        std::fs::write(&clip, "{}").unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(
            Source::from_path(&clip).unwrap_or_else(|e| panic!("{e}")),
            Source::Clip { .. }
        ));
        let err = Source::from_path(&d.join("nope")).unwrap_err().to_string();
        assert!(err.contains("no such run folder"), "{err}");
    }
}
