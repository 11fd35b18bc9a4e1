//! Following a training in progress: a stage opened on a run folder's latest checkpoint
//! notices when the trainer replaces the checkpoint or appends to the learning curve and
//! loads the new ones in place (the character keeps moving; the new policy takes over at the
//! next step). The trainer writes checkpoints atomically (a temporary file, then a rename),
//! so a checkpoint seen here is whole; it appends to metrics.jsonl line by line, so the
//! curve is re-read only when the file ends with a complete line.

use std::path::Path;
use std::time::SystemTime;

use playback::run::check_fits;

use super::{Driver, Stage};
use crate::error::Result;
use crate::source::{Source, read_metrics};

/// A file's identity for change detection: modification time, length and (on Unix) inode.
/// Checkpoints of one network are all the same length, and a rename onto the name always
/// brings a new inode, so a replaced checkpoint is seen even within the clock's resolution.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Stamp {
    modified: Option<SystemTime>,
    len: u64,
    inode: u64,
}

impl Stamp {
    pub(super) fn of(path: &Path) -> Option<Self> {
        let m = std::fs::metadata(path).ok()?;
        #[cfg(unix)]
        let inode = std::os::unix::fs::MetadataExt::ino(&m);
        #[cfg(not(unix))]
        let inode = 0;
        Some(Self {
            modified: m.modified().ok(),
            len: m.len(),
            inode,
        })
    }
}

/// Whether the file ends with a newline (a line being appended is not complete yet).
fn ends_with_newline(path: &Path) -> bool {
    use std::io::{Read as _, Seek as _, SeekFrom};
    let Ok(mut f) = std::fs::File::open(path) else {
        return false;
    };
    let mut last = [0u8; 1];
    f.seek(SeekFrom::End(-1)).is_ok() && f.read_exact(&mut last).is_ok() && last[0] == b'\n'
}

/// What [`Stage::follow`] found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Followed {
    /// A newer checkpoint was loaded.
    pub checkpoint: bool,
    /// The learning curve was re-read.
    pub metrics: bool,
}

/// The files a following stage watches, as last seen.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Watch {
    pub(super) checkpoint: Option<Stamp>,
    pub(super) metrics: Option<Stamp>,
}

impl Watch {
    /// The files of `source` as they are now (what a stage opened on it has loaded).
    pub(super) fn of(source: &Source) -> Self {
        match source {
            Source::Run {
                run_dir,
                checkpoint,
            } => Self {
                checkpoint: Stamp::of(checkpoint),
                metrics: Stamp::of(&runspec::RunFolder::new(run_dir.as_path()).metrics()),
            },
            Source::Clip { .. } => Self::default(),
        }
    }
}

impl Stage {
    /// Whether it follows its run: opened on a run folder (or its
    /// `latest.safetensors`), whose latest checkpoint the trainer replaces as it trains.
    pub fn follows_training(&self) -> bool {
        match &self.source {
            Source::Run {
                run_dir,
                checkpoint,
            } => *checkpoint == runspec::RunFolder::new(run_dir.as_path()).latest(),
            Source::Clip { .. } => false,
        }
    }

    /// The training iteration and samples of the checkpoint being shown.
    pub fn checkpoint_iteration(&self) -> Option<(u64, u64)> {
        match &self.driver {
            Driver::Policy(p) => Some((p.checkpoint.iteration, p.checkpoint.samples)),
            Driver::Clip(_) => None,
        }
    }

    /// Checks the run folder once: loads a replaced latest checkpoint (keeping the episode
    /// going) and re-reads a grown learning curve. A checkpoint that cannot be loaded or does
    /// not fit the run's environment is an error (once: the same file is not tried again)
    /// and the old policy stays.
    pub fn follow(&mut self) -> Result<Followed> {
        let mut out = Followed::default();
        if !self.follows_training() {
            return Ok(out);
        }
        let Source::Run {
            run_dir,
            checkpoint,
        } = &self.source
        else {
            return Ok(out);
        };
        let (run_dir, checkpoint) = (run_dir.clone(), checkpoint.clone());
        let metrics_path = runspec::RunFolder::new(run_dir.as_path()).metrics();
        let ck_stamp = Stamp::of(&checkpoint);
        if ck_stamp.is_some() && ck_stamp != self.watch.checkpoint {
            self.watch.checkpoint = ck_stamp;
            let policy = policy::Policy::load(&checkpoint)?;
            check_fits(&policy, &self.model, &checkpoint)?;
            if let Driver::Policy(p) = &mut self.driver {
                **p = policy;
            }
            out.checkpoint = true;
        }
        let m_stamp = Stamp::of(&metrics_path);
        if m_stamp != self.watch.metrics && ends_with_newline(&metrics_path) {
            self.watch.metrics = m_stamp;
            let (metrics, problem) = read_metrics(&run_dir);
            self.metrics = metrics;
            self.metrics_problem = problem;
            out.metrics = true;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A copy of the shipped run folder `row` in a fresh temporary directory, or `None` when
    /// its clip is absent (the walk and run clips come from scripts/setup-data.sh).
    fn copy_study_row(row: &str, test: &str) -> Option<std::path::PathBuf> {
        let root = test_data::repo_root();
        let src = root.join("data/study").join(row);
        let clip = root.join("data/motions/humanoid3d_run.txt");
        if !clip.is_file() {
            println!(
                "SKIP {test}: {} is absent (run scripts/setup-data.sh)",
                clip.display()
            );
            return None;
        }
        let dst = std::env::temp_dir().join(format!("viewer-follow-{test}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dst);
        std::fs::create_dir_all(dst.join("checkpoints")).ok()?;
        // config.toml names its clip relative to the repository root; make it absolute.
        let config = std::fs::read_to_string(src.join("config.toml")).ok()?;
        let config = config.replace("\"data/", &format!("\"{}/data/", root.display()));
        std::fs::write(dst.join("config.toml"), config).ok()?;
        for f in ["metrics.jsonl", "checkpoints/latest.safetensors"] {
            std::fs::copy(src.join(f), dst.join(f)).ok()?;
        }
        Some(dst)
    }

    #[test]
    fn a_followed_run_loads_a_replaced_checkpoint_and_a_grown_curve() {
        let Some(dir) = copy_study_row("run", "replaced") else {
            return;
        };
        let mut s = Stage::open(&dir, None).unwrap_or_else(|e| panic!("{e}"));
        assert!(s.follows_training());
        // The first check takes the files as they are.
        s.follow().unwrap_or_else(|e| panic!("{e}"));
        let (it_final, _) = s.checkpoint_iteration().unwrap_or_default();
        assert_eq!(
            s.follow().unwrap_or_else(|e| panic!("{e}")),
            Followed::default()
        );
        // The trainer replaces latest.safetensors (here: with the run's checkpoint kept at
        // 2.2 M samples, for Figure 2) and appends a metrics row.
        let root = test_data::repo_root().join("data/study/run/checkpoints");
        let early = std::fs::read_dir(&root)
            .unwrap_or_else(|e| panic!("{e}"))
            .filter_map(|e| e.ok().map(|e| e.path()))
            .find(|p| {
                p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("samples_"))
            })
            .unwrap_or_else(|| panic!("no samples_* checkpoint in {}", root.display()));
        let latest = dir.join("checkpoints/latest.safetensors");
        let tmp = dir.join("checkpoints/.latest.tmp");
        std::fs::copy(&early, &tmp).unwrap_or_else(|e| panic!("{e}"));
        std::fs::rename(&tmp, &latest).unwrap_or_else(|e| panic!("{e}"));
        let rows_before = s.metrics.len();
        let metrics = dir.join("metrics.jsonl");
        let last = std::fs::read_to_string(&metrics)
            .unwrap_or_else(|e| panic!("{e}"))
            .lines()
            .last()
            .map(str::to_owned)
            .unwrap_or_default();
        // Half a line appended first: the curve waits for the rest.
        let mut text = std::fs::read_to_string(&metrics).unwrap_or_else(|e| panic!("{e}"));
        text.push_str(&last[..last.len() / 2]);
        std::fs::write(&metrics, &text).unwrap_or_else(|e| panic!("{e}"));
        let got = s.follow().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            got,
            Followed {
                checkpoint: true,
                metrics: false
            }
        );
        text.push_str(&last[last.len() / 2..]);
        text.push('\n');
        std::fs::write(&metrics, text).unwrap_or_else(|e| panic!("{e}"));
        let got = s.follow().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            got,
            Followed {
                checkpoint: false,
                metrics: true
            }
        );
        let (it_early, samples_early) = s.checkpoint_iteration().unwrap_or_default();
        // The kept checkpoint is the first at or past 2.2 M samples, long before the end.
        assert!(
            it_early < it_final && (2_200_000..2_300_000).contains(&samples_early),
            "{it_early} {samples_early}"
        );
        assert_eq!(s.metrics.len(), rows_before + 1);
        // The character keeps going with the new policy.
        let t = s.time_secs;
        s.step();
        assert!(s.time_secs > t);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
