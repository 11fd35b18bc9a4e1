//! The test protocol's two keys of `[train]`: how many test episodes and how long each is.
//! The rest of `[train]` (and `[ppo]`) is the trainer's and is ignored here.

use std::path::Path;

use serde::Deserialize;

use crate::error::{Error, Result};

/// Test episodes per test phase when `[train] test_episodes` is absent (DeepMimic's
/// `TestEpisodes`).
pub const DEFAULT_TEST_EPISODES: usize = 32;

/// Test episode length (s) when `[train] test_episode_secs` is absent: 600 control steps at
/// 30 Hz, DeepMimic's test horizon.
pub const DEFAULT_TEST_EPISODE_SECS: f64 = 20.0;

/// How a run is tested: `[train] test_episodes` and `test_episode_secs`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TestProtocol {
    /// Test episodes per test phase (at least 1).
    pub episodes: usize,
    /// Test episode length (s); the normalised return divides by its control steps.
    pub episode_secs: f64,
}

impl Default for TestProtocol {
    fn default() -> Self {
        Self {
            episodes: DEFAULT_TEST_EPISODES,
            episode_secs: DEFAULT_TEST_EPISODE_SECS,
        }
    }
}

#[derive(Deserialize)]
struct File {
    #[serde(default)]
    train: Train,
}

#[derive(Deserialize)]
#[serde(default)]
struct Train {
    test_episodes: usize,
    test_episode_secs: f64,
}

impl Default for Train {
    fn default() -> Self {
        let d = TestProtocol::default();
        Self {
            test_episodes: d.episodes,
            test_episode_secs: d.episode_secs,
        }
    }
}

impl TestProtocol {
    /// Reads the protocol from a run file's text (a run.toml or a run folder's config.toml);
    /// `path` names it in errors, which name the key.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let f: File = toml::from_str(text).map_err(|e| Error::Parse {
            path: path.to_owned(),
            msg: e.to_string(),
        })?;
        let bad = |msg: String| Error::Parse {
            path: path.to_owned(),
            msg,
        };
        if f.train.test_episodes == 0 {
            return Err(bad("`train.test_episodes` must be at least 1".into()));
        }
        let secs = f.train.test_episode_secs;
        if !(secs.is_finite() && secs > 0.0) {
            return Err(bad(format!(
                "`train.test_episode_secs` must be a positive number of seconds, not {secs}"
            )));
        }
        Ok(Self {
            episodes: f.train.test_episodes,
            episode_secs: secs,
        })
    }

    /// Reads the protocol from a run file.
    pub fn load_run_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<TestProtocol> {
        TestProtocol::parse(text, Path::new("run.toml"))
    }

    #[test]
    fn the_two_keys_and_their_defaults() {
        let p = parse("[train]\nnum_envs = 64\ntest_episodes = 8\n[ppo]\npreset = \"fast\"\n");
        assert_eq!(
            p.ok(),
            Some(TestProtocol {
                episodes: 8,
                episode_secs: 20.0
            })
        );
        assert_eq!(parse("").ok(), Some(TestProtocol::default()));
        assert_eq!(
            parse("[train]\ntest_episode_secs = 4.5\n")
                .ok()
                .map(|p| p.episode_secs),
            Some(4.5)
        );
    }

    #[test]
    fn bad_values_are_errors_naming_the_file_and_key() {
        for (text, key) in [
            ("[train]\ntest_episodes = 0\n", "train.test_episodes"),
            (
                "[train]\ntest_episode_secs = -1.0\n",
                "train.test_episode_secs",
            ),
            (
                "[train]\ntest_episode_secs = nan\n",
                "train.test_episode_secs",
            ),
            ("[train]\ntest_episodes = \"many\"\n", "test_episodes"),
        ] {
            let e = parse(text).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(e.starts_with("run.toml") && e.contains(key), "{text}: {e}");
        }
    }
}
