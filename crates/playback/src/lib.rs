//! Playing a trained run, without libtorch: open a run folder or one of its checkpoints
//! ([`TrainedRun`]), step its deterministic policy in the run's own environment, and measure
//! it: the test protocol ([`evaluate`]), the push test ([`push_test`]) and a recorded
//! rollout ([`record`], what `trainer export` writes). The trainer's `eval` and `export`
//! and its training-time test phase use it, and the viewer opens runs through
//! [`RunTarget`].

pub mod error;
pub mod evaluate;
pub mod push_spec;
pub mod push_test;
pub mod record;
pub mod run;
pub mod target;

pub use error::{Error, Result};
pub use evaluate::{EvalReport, EvalSums};
pub use push_spec::{PushSpec, ResolvedPush};
pub use run::TrainedRun;
pub use target::RunTarget;
