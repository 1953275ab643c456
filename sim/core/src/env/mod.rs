//! The vectorised environment `train` learns in: `N` independent worlds stepped in parallel with
//! rayon, each with its own seeded RNG, so results do not depend on the thread count.

mod commands;
mod curriculum;
mod rewards;
mod snapshot;
mod vec_env;

pub use commands::{CommandConfig, CommandState, HeadingRange};
pub use curriculum::{Curriculum, CurriculumConfig};
pub use rewards::{
    NUM_REWARD_TERMS, REWARD_TERMS, RewardInputs, RewardTerm, RewardTerms, RewardWeights,
};
pub use vec_env::{EndCause, EnvConfig, EpisodeEnd, StepResult, VecEnv};
