//! The environment interface the algorithms see.

/// A batch of environments stepped together.
///
/// Shapes: observations `num_envs x obs_dim` row-major; actions `num_envs x action_dim` row-major;
/// rewards, dones and time-outs `num_envs`. An environment that is done has already been reset, and
/// its observation row is the new episode's first.
pub trait VecEnv {
    /// Number of environments.
    fn num_envs(&self) -> usize;
    /// Observation size.
    fn obs_dim(&self) -> usize;
    /// Action size.
    fn action_dim(&self) -> usize;
    /// Current observations.
    fn observations(&self) -> &[f32];
    /// Steps every environment; returns `(rewards, dones, time_outs)`.
    fn step(&mut self, actions: &[f32]) -> (Vec<f32>, Vec<bool>, Vec<bool>);
}

impl VecEnv for sim_core::env::VecEnv {
    fn num_envs(&self) -> usize {
        sim_core::env::VecEnv::num_envs(self)
    }
    fn obs_dim(&self) -> usize {
        sim_core::env::VecEnv::obs_dim(self)
    }
    fn action_dim(&self) -> usize {
        sim_core::env::VecEnv::action_dim(self)
    }
    fn observations(&self) -> &[f32] {
        sim_core::env::VecEnv::observations(self)
    }
    fn step(&mut self, actions: &[f32]) -> (Vec<f32>, Vec<bool>, Vec<bool>) {
        let r = sim_core::env::VecEnv::step(self, actions);
        (r.rewards, r.dones, r.timeouts)
    }
}
