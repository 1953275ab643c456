//! Rollouts of `T` steps of `N` environments, and generalised advantage estimation.

/// Everything PPO needs from one rollout; time-major (`t * num_envs + env`).
#[derive(Clone, Debug, Default)]
pub struct RolloutStorage {
    /// Steps per environment.
    pub steps: usize,
    /// Environments.
    pub num_envs: usize,
    /// Observation size.
    pub obs_dim: usize,
    /// Action size.
    pub action_dim: usize,
    /// Observations, `T x N x obs_dim`.
    pub obs: Vec<f32>,
    /// Actions taken, `T x N x action_dim`.
    pub actions: Vec<f32>,
    /// Rewards after time-out bootstrapping, `T x N`.
    pub rewards: Vec<f32>,
    /// Episode ended after the step, `T x N`.
    pub dones: Vec<bool>,
    /// Critic values, `T x N`.
    pub values: Vec<f32>,
    /// Log-probabilities of the actions, `T x N`.
    pub log_probs: Vec<f32>,
    /// Action means, `T x N x action_dim`.
    pub means: Vec<f32>,
    /// Advantages (after [`compute_gae`]).
    pub advantages: Vec<f32>,
    /// Returns (after [`compute_gae`]).
    pub returns: Vec<f32>,
}

impl RolloutStorage {
    /// Empty storage for `steps x num_envs`.
    pub fn new(steps: usize, num_envs: usize, obs_dim: usize, action_dim: usize) -> Self {
        Self {
            steps,
            num_envs,
            obs_dim,
            action_dim,
            ..Default::default()
        }
    }

    /// Forgets the last rollout.
    pub fn clear(&mut self) {
        self.obs.clear();
        self.actions.clear();
        self.rewards.clear();
        self.dones.clear();
        self.values.clear();
        self.log_probs.clear();
        self.means.clear();
        self.advantages.clear();
        self.returns.clear();
    }

    /// Number of stored transitions.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether empty.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

/// GAE (Schulman et al. 2016), as rsl_rl computes it, time-major over `num_envs` columns:
///
/// `delta_t = r_t + gamma (1 - done_t) V_{t+1} - V_t`,
/// `A_t = delta_t + gamma lambda (1 - done_t) A_{t+1}`, `R_t = A_t + V_t`,
///
/// with `V_T = last_values`. Time-outs are not terminal: the caller has already added
/// `gamma V_t` to the reward of a timed-out step (time-out bootstrapping), so `done` cuts the trace
/// for both. Returns `(advantages, returns)`.
pub fn compute_gae(
    rewards: &[f32],
    values: &[f32],
    dones: &[bool],
    last_values: &[f32],
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    let n = last_values.len();
    let t_len = rewards.len() / n;
    let mut adv = vec![0.0; rewards.len()];
    let mut next_adv = vec![0.0; n];
    for t in (0..t_len).rev() {
        for e in 0..n {
            let i = t * n + e;
            let next_value = if t + 1 == t_len {
                last_values[e]
            } else {
                values[i + n]
            };
            let not_done = if dones[i] { 0.0 } else { 1.0 };
            let delta = rewards[i] + gamma * not_done * next_value - values[i];
            next_adv[e] = delta + gamma * lambda * not_done * next_adv[e];
            adv[i] = next_adv[e];
        }
    }
    let returns = adv.iter().zip(values).map(|(a, v)| a + v).collect();
    (adv, returns)
}
