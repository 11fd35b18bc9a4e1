//! The environment half of a deepmimic-rs run.toml, readable without libtorch.
//!
//! A run file has one section per crate: `[character]`, `[motion]`, `[sim]`, `[episode]`,
//! `[reward]` (this crate and `sim`), plus `[train]` and `[ppo]` (the trainer's; of
//! `[train]`, [`TestProtocol`] reads the test protocol's two keys). The trainer
//! parses the whole file; the viewer reads a run folder's `config.toml` through
//! [`EnvSpec::load_run_file`] and builds the same [`sim::EnvModel`] the policy was trained in.

pub mod error;
pub mod metrics;
pub mod paths;
pub mod run_folder;
pub mod sections;
pub mod test_protocol;

pub use error::{Error, Result};
pub use metrics::{MetricsRow, parse_metrics, read_metrics};
pub use run_folder::RunFolder;
pub use sections::{CharacterSection, EnvSpec, LoopOverride, MotionSection};
pub use test_protocol::TestProtocol;
