//! One interface for whatever labels the training's states with a teacher's actions: the analytic
//! wheeled driver and the walking expert here (privileged: they read each environment's world), a
//! teacher network in `train` (it reads its observation). Behaviour cloning, DAgger and
//! distillation collect through it, and `train eval` runs an expert through it.

use controller::layout::ActionKind;
use sim_core::env::VecEnv;

/// Labels every environment of a [`VecEnv`] with an action in a teacher's raw action space.
pub trait Labeller {
    /// The teacher action space of the labels ([`ActionKind::Walking`] or [`ActionKind::Wheeled`]).
    fn kind(&self) -> ActionKind;

    /// Whether it reads the environments' observations of its [`Labeller::kind`] (a network)
    /// rather than their worlds (an expert). When a student drives, the environments then compute
    /// those observations beside the student's (their shadow). `false` unless said otherwise.
    fn reads_observations(&self) -> bool {
        false
    }

    /// One raw action per environment, `num_envs x kind().action_dim()`, for the states `env` is in
    /// now. Called once per tick before `env` steps; an expert with a clock of its own advances it
    /// here and follows each environment's episode resets.
    fn label(&mut self, env: &VecEnv) -> Vec<f32>;
}
