//! Physics for deepmimic-rs: a character of the `motion` crate simulated as a rapier3d
//! multibody with stable PD control, the DeepMimic imitation environment (state, reward,
//! termination, reference state initialisation) and a vectorized environment stepped in
//! rayon threads.
//!
//! What this crate does not do: learn (that is `ppo`), draw (`viewer`), or parse files
//! (`motion`). rapier types stay inside [`world`]; the public API is plain data.
//!
//! Conventions: y up, the character faces +x, metres, kilograms, seconds, radians. Joint `j`
//! and body `j` share an index, in the character's joint order.

pub mod action;
pub mod character;
pub mod config;
pub mod env;
pub mod error;
pub mod obs;
pub mod pd;
pub mod reference;
pub mod reward;
pub mod start_sampler;
pub mod state;
pub mod termination;
pub mod tracking;
pub mod vec_env;
pub mod world;

pub use action::ActionSpace;
pub use character::prepare_character;
pub use config::{
    ActionEncoding, ActionMode, BodyOverride, EpisodeConfig, PdMethod, PhysicsTuning, RewardConfig,
    RewardFormula, RewardTermValues, SimConfig,
};
pub use env::{EnvCounters, EnvModel, ImitationEnv, PUSH_SURVIVAL_SECS, Push, StepInfo};
pub use error::{Error, Result};
pub use pd::JointTarget;
pub use reward::{RewardModel, RewardTerms};
pub use start_sampler::{StartCounts, StartWeights};
pub use state::CharState;
pub use termination::Done;
pub use vec_env::VecEnv;
#[doc(hidden)]
pub use world::{BodyInertia, JointSpaceDynamics};
pub use world::{GRAVITY_M_PER_S2, RootMode, SimWorld};

#[cfg(test)]
mod test_support {
    /// Our humanoid (data/characters/humanoid3d.toml, in git), for unit tests.
    pub fn humanoid() -> motion::Character {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/characters/humanoid3d.toml"
        );
        motion::character_toml::load(std::path::Path::new(path)).unwrap_or_else(|e| panic!("{e}"))
    }
}
