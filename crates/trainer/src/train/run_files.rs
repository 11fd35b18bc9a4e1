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
    // Temporaries of a killed write (a start over included) go first.
    remove_stale_temporaries(dir)?;
    if iteration == 0 {
        atomic_write::write(&dir.config(), config_text(&stored)?.as_bytes())?;
        atomic_write::write(&dir.metrics(), b"")?;
    } else {
        cut_metrics_back(dir, iteration)?;
    }
    std::fs::OpenOptions::new()
        .append(true)
        .open(dir.metrics())
        .with_context(|| format!("opening {}", dir.metrics().display()))
}

/// metrics.jsonl cut back to the rows of the iterations up to `iteration` (the saved
/// state's: the later ones are run again, bit for bit). A line that is not a metrics row (a
/// torn last line of a killed write, a hand edit) is not dropped: it is appended to
/// metrics.bad.jsonl, with a warning naming its line numbers. A missing metrics.jsonl starts
/// empty, with a warning; one that cannot be read is an error.
fn cut_metrics_back(dir: &RunFolder, iteration: u64) -> Result<()> {
    let path = dir.metrics();
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            eprintln!(
                "trainer: warning: {} is missing; the metrics start again from this resume",
                path.display()
            );
            Vec::new()
        }
        Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
    };
    let (kept, bad, bad_lines) = split_metrics(&bytes, iteration);
    if !bad.is_empty() {
        let aside = dir.metrics_bad();
        let mut all = match std::fs::read(&aside) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
            Err(e) => return Err(e).with_context(|| format!("reading {}", aside.display())),
        };
        all.extend_from_slice(&bad);
        atomic_write::write(&aside, &all)?;
        eprintln!(
            "trainer: warning: {}: line(s) {} are not metrics rows (a torn write, or edited); \
             moved to {}",
            path.display(),
            bad_lines
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", "),
            aside.display()
        );
    }
    Ok(atomic_write::write(&path, &kept)?)
}

/// metrics.jsonl's bytes split into the rows of iterations up to `iteration` (kept), the
/// lines that are not rows (set aside) and those lines' numbers (1-based). Blank lines and
/// the rows of later iterations go.
fn split_metrics(bytes: &[u8], iteration: u64) -> (Vec<u8>, Vec<u8>, Vec<usize>) {
    let (mut kept, mut bad, mut bad_lines) = (Vec::new(), Vec::new(), Vec::new());
    for (i, line) in bytes.split(|b| *b == b'\n').enumerate() {
        if line.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        let row = std::str::from_utf8(line)
            .ok()
            .and_then(|l| serde_json::from_str::<MetricsRow>(l).ok());
        match row {
            Some(r) if r.iteration <= iteration => {
                kept.extend_from_slice(line);
                kept.push(b'\n');
            }
            Some(_) => {}
            None => {
                bad.extend_from_slice(line);
                bad.push(b'\n');
                bad_lines.push(i + 1);
            }
        }
    }
    (kept, bad, bad_lines)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn row(iteration: u64) -> String {
        serde_json::to_string(&MetricsRow {
            iteration,
            samples: 100 * iteration,
            ..MetricsRow::default()
        })
        .unwrap()
    }

    #[test]
    fn a_resume_keeps_the_saved_iterations_and_sets_every_other_line_aside() {
        let dir = std::env::temp_dir().join(format!("trainer-metrics-cut-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let run = RunFolder::new(&dir);
        for d in [run.checkpoints(), run.state()] {
            std::fs::create_dir_all(d).unwrap();
        }
        // Rows of iterations 1-4, a hand-edited line 3, bytes that are not UTF-8 on line 5
        // and a torn last line (a write cut short); the state was saved at iteration 2.
        let torn = &row(5)[..20];
        let text = format!(
            "{}\n{}\nedited by hand\n{}\n\u{1}\n{}\n{torn}",
            row(1),
            row(2),
            row(3),
            row(4)
        );
        let mut bytes = text.into_bytes();
        let at = bytes.iter().position(|b| *b == 1).unwrap();
        bytes[at] = 0xff;
        std::fs::write(run.metrics(), &bytes).unwrap();
        let cfg = RunConfig::default();
        drop(prepare_folder(&cfg, &run, 2).unwrap());
        assert_eq!(
            std::fs::read_to_string(run.metrics()).unwrap(),
            format!("{}\n{}\n", row(1), row(2))
        );
        let mut aside = b"edited by hand\n\xff\n".to_vec();
        aside.extend_from_slice(format!("{torn}\n").as_bytes());
        assert_eq!(std::fs::read(run.metrics_bad()).unwrap(), aside);
        // A second resume appends to what was set aside before; nothing is lost.
        std::fs::write(run.metrics(), format!("{}\nagain\n", row(1))).unwrap();
        drop(prepare_folder(&cfg, &run, 2).unwrap());
        aside.extend_from_slice(b"again\n");
        assert_eq!(std::fs::read(run.metrics_bad()).unwrap(), aside);
        assert_eq!(split_metrics(b"\n  \n", 9), (vec![], vec![], vec![]));
        let (_, _, lines) = split_metrics(&bytes, 2);
        assert_eq!(lines, [3, 5, 7]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
