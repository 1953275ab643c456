//! Proximal policy optimisation (Schulman et al. 2017) as rsl_rl implements it, with its defaults
//! (REFERENCE 7.1).

use nalgebra::DVector;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use crate::modules::{Adam, Batch, GaussianPolicy, Mlp, MlpGrads, MlpState, MlpTape, MlpWorkspace};
use crate::storage::{RolloutStorage, compute_gae};

/// PPO settings; defaults are rsl_rl's as the reference configures them (REFERENCE 7.1).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Steps per environment per iteration (24).
    pub num_steps_per_env: usize,
    /// Passes over each rollout (5).
    pub learning_epochs: usize,
    /// Mini-batches per pass (4).
    pub num_mini_batches: usize,
    /// Surrogate and value clip (0.2).
    pub clip_param: f32,
    /// Value loss weight (1.0).
    pub value_loss_coef: f32,
    /// Clip the value loss around the old values (true).
    pub use_clipped_value_loss: bool,
    /// Entropy bonus weight (0.01).
    pub entropy_coef: f32,
    /// Initial learning rate (1e-3).
    pub learning_rate: f32,
    /// Target KL for the adaptive learning rate; `None` keeps it fixed (0.01).
    pub desired_kl: Option<f32>,
    /// Discount (0.99).
    pub gamma: f32,
    /// GAE lambda (0.95).
    pub lam: f32,
    /// Gradient norm clip (1.0).
    pub max_grad_norm: f32,
    /// Initial action standard deviation (1.0).
    pub init_noise_std: f32,
    /// Actor hidden sizes (teachers: 128, 128, 128).
    pub actor_hidden: Vec<usize>,
    /// Critic hidden sizes (128, 128, 128).
    pub critic_hidden: Vec<usize>,
    /// Seed of initialisation, sampling and shuffling.
    pub seed: u64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            num_steps_per_env: 24,
            learning_epochs: 5,
            num_mini_batches: 4,
            clip_param: 0.2,
            value_loss_coef: 1.0,
            use_clipped_value_loss: true,
            entropy_coef: 0.01,
            learning_rate: 1e-3,
            desired_kl: Some(0.01),
            gamma: 0.99,
            lam: 0.95,
            max_grad_norm: 1.0,
            init_noise_std: 1.0,
            actor_hidden: vec![128, 128, 128],
            critic_hidden: vec![128, 128, 128],
            seed: 42,
        }
    }
}

/// Means over an update.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct UpdateStats {
    /// Value loss.
    pub value_loss: f32,
    /// Surrogate loss.
    pub surrogate_loss: f32,
    /// Policy entropy.
    pub entropy: f32,
    /// KL between the old and new policies.
    pub kl: f32,
    /// Learning rate after the update.
    pub learning_rate: f32,
    /// Mean action standard deviation.
    pub action_std: f32,
}

/// Everything a learner needs to continue: settings, networks, optimiser, counters.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PpoCheckpoint {
    /// Settings.
    pub cfg: PpoConfig,
    /// Actor mean network.
    pub actor: MlpState,
    /// Actor log std.
    pub log_std: Vec<f32>,
    /// Critic.
    pub critic: MlpState,
    /// Optimiser state (moments, step count, current learning rate).
    pub adam: Adam,
    /// Updates done; the sampling RNG is the stream of `(seed, updates)`, as in the original run.
    pub updates: u64,
}

/// PPO: actor, critic, optimiser, rollout storage.
#[derive(Clone, Debug)]
pub struct Ppo {
    /// Settings.
    pub cfg: PpoConfig,
    /// The policy.
    pub actor: GaussianPolicy,
    /// The value function.
    pub critic: Mlp,
    adam: Adam,
    rng: ChaCha8Rng,
    /// The action log std while the current rollout was collected (the "old" policy's).
    rollout_log_std: DVector<f32>,
    updates: u64,
    /// The current rollout.
    pub storage: RolloutStorage,
    /// While set, updates train the critic only (the actor and its noise stay, while Adam's moments
    /// of them follow their gradients): a critic warm-up for an actor that did not come from PPO.
    /// Runtime only, not in checkpoints.
    pub actor_frozen: bool,
    work: Workspace,
}

/// A mini-batch's buffers, kept between mini-batches and iterations so that an update does not
/// allocate its batches.
#[derive(Clone, Debug, Default)]
struct Workspace {
    obs: Batch,
    actions: Batch,
    old_mean: Batch,
    mean: Batch,
    value: Batch,
    d_mean: Batch,
    d_value: Batch,
    actor_tape: MlpTape,
    critic_tape: MlpTape,
    backward: MlpWorkspace,
    actor_grads: Option<MlpGrads>,
    critic_grads: Option<MlpGrads>,
    log_probs: Vec<f32>,
    order: Vec<usize>,
}

/// The sampling stream used after `updates` updates: action noise and mini-batch shuffles draw from
/// it. A fresh stream per iteration means a restored learner draws exactly what the original would
/// have, without the generator's state in the checkpoint.
fn sampling_rng(seed: u64, updates: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(updates + 1);
    rng
}

fn rows(data: &[f32], n: usize, width: usize) -> Batch {
    Batch::from_rows(data, n, width)
}

impl Ppo {
    /// A new learner for `obs_dim` observations and `action_dim` actions.
    pub fn new(obs_dim: usize, action_dim: usize, num_envs: usize, cfg: PpoConfig) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let dims = |hidden: &[usize], out: usize| [&[obs_dim][..], hidden, &[out][..]].concat();
        let actor = GaussianPolicy {
            mean: Mlp::new(&dims(&cfg.actor_hidden, action_dim), 1.0, &mut rng),
            log_std: DVector::from_element(action_dim, cfg.init_noise_std.ln()),
        };
        let critic = Mlp::new(&dims(&cfg.critic_hidden, 1), 1.0, &mut rng);
        let mut lengths = actor.mean.param_lengths();
        lengths.push(action_dim);
        lengths.extend(critic.param_lengths());
        let adam = Adam::new(&lengths, cfg.learning_rate);
        let storage = RolloutStorage::new(cfg.num_steps_per_env, num_envs, obs_dim, action_dim);
        let rollout_log_std = actor.log_std.clone();
        Self {
            rng: sampling_rng(cfg.seed, 0),
            cfg,
            actor,
            critic,
            adam,
            rollout_log_std,
            updates: 0,
            storage,
            actor_frozen: false,
            work: Workspace::default(),
        }
    }

    /// Samples actions for `obs` (`num_envs x obs_dim`) and records the transition's first half.
    pub fn act(&mut self, obs: &[f32]) -> Vec<f32> {
        let (n, od, ad) = (
            self.storage.num_envs,
            self.storage.obs_dim,
            self.storage.action_dim,
        );
        let x = rows(obs, n, od);
        let mean = self.actor.mean.forward(&x);
        let actions = self.actor.sample(&mean, &mut self.rng);
        let log_probs = self.actor.log_prob(&mean, &actions);
        let values = self.critic.forward(&x);
        if self.storage.is_empty() {
            self.rollout_log_std = self.actor.log_std.clone();
        }
        self.storage.obs.extend_from_slice(&obs[..n * od]);
        for r in 0..n {
            for c in 0..ad {
                self.storage.actions.push(actions[(r, c)]);
                self.storage.means.push(mean[(r, c)]);
            }
            self.storage.values.push(values[(r, 0)]);
            self.storage.log_probs.push(log_probs[r]);
        }
        let start = self.storage.actions.len() - n * ad;
        self.storage.actions[start..].to_vec()
    }

    /// Records the step's rewards and dones. Time-out bootstrapping: a timed-out environment's
    /// reward gets `gamma V(s_t)` added, standing in for the value of the state it did not reach
    /// (rsl_rl).
    pub fn process_env_step(&mut self, rewards: &[f32], dones: &[bool], timeouts: &[bool]) {
        let n = self.storage.num_envs;
        let t = self.storage.rewards.len() / n;
        for e in 0..n {
            let bootstrap = if timeouts[e] {
                self.cfg.gamma * self.storage.values[t * n + e]
            } else {
                0.0
            };
            self.storage.rewards.push(rewards[e] + bootstrap);
            self.storage.dones.push(dones[e]);
        }
    }

    /// GAE over the rollout, bootstrapped with the values of `last_obs`; advantages normalised over
    /// the rollout.
    pub fn compute_returns(&mut self, last_obs: &[f32]) {
        let (n, od) = (self.storage.num_envs, self.storage.obs_dim);
        let last = self.critic.forward(&rows(last_obs, n, od));
        let last: Vec<f32> = (0..n).map(|e| last[(e, 0)]).collect();
        let s = &mut self.storage;
        let (mut adv, ret) = compute_gae(
            &s.rewards,
            &s.values,
            &s.dones,
            &last,
            self.cfg.gamma,
            self.cfg.lam,
        );
        let mean = adv.iter().sum::<f32>() / adv.len() as f32;
        let var =
            adv.iter().map(|a| (a - mean).powi(2)).sum::<f32>() / (adv.len() as f32 - 1.0).max(1.0);
        let std = var.sqrt() + 1e-8;
        adv.iter_mut().for_each(|a| *a = (*a - mean) / std);
        s.advantages = adv;
        s.returns = ret;
    }

    /// The learner's state (between iterations: the rollout storage is empty then).
    pub fn checkpoint(&self) -> PpoCheckpoint {
        PpoCheckpoint {
            cfg: self.cfg.clone(),
            actor: MlpState::from(&self.actor.mean),
            log_std: self.actor.log_std.as_slice().to_vec(),
            critic: MlpState::from(&self.critic),
            adam: self.adam.clone(),
            updates: self.updates,
        }
    }

    /// A learner continuing from `c` for `num_envs` environments; `None` if the checkpoint is
    /// inconsistent.
    pub fn restore(c: &PpoCheckpoint, num_envs: usize) -> Option<Self> {
        let mean = c.actor.to_mlp()?;
        let critic = c.critic.to_mlp()?;
        let dims = mean.dims();
        let (obs_dim, action_dim) = (dims[0], *dims.last()?);
        if c.log_std.len() != action_dim || critic.dims()[0] != obs_dim {
            return None;
        }
        let rng = sampling_rng(c.cfg.seed, c.updates);
        let actor = GaussianPolicy {
            mean,
            log_std: DVector::from_vec(c.log_std.clone()),
        };
        let storage = RolloutStorage::new(c.cfg.num_steps_per_env, num_envs, obs_dim, action_dim);
        Some(Self {
            cfg: c.cfg.clone(),
            rollout_log_std: actor.log_std.clone(),
            actor,
            critic,
            adam: c.adam.clone(),
            rng,
            updates: c.updates,
            storage,
            actor_frozen: false,
            work: Workspace::default(),
        })
    }

    /// Continues with the settings `cfg` (a resumed run given a config): everything but the network
    /// shapes may change; the checkpoint's seed is kept, so the sampling stream stays the
    /// checkpoint's. The learning rate restarts at `cfg.learning_rate` only when it differs from the
    /// checkpoint's initial one (otherwise the adapted rate carries on). Call between iterations.
    pub fn reconfigure(&mut self, cfg: PpoConfig) -> Result<(), crate::TrainError> {
        if cfg.actor_hidden != self.cfg.actor_hidden || cfg.critic_hidden != self.cfg.critic_hidden
        {
            return Err(crate::TrainError::Mismatch(format!(
                "the checkpoint's networks are actor {:?} critic {:?}, the config asks for {:?} {:?}",
                self.cfg.actor_hidden, self.cfg.critic_hidden, cfg.actor_hidden, cfg.critic_hidden
            )));
        }
        if cfg.learning_rate != self.cfg.learning_rate {
            self.adam.lr = cfg.learning_rate;
        }
        let (od, ad) = (self.storage.obs_dim, self.storage.action_dim);
        self.storage = RolloutStorage::new(cfg.num_steps_per_env, self.storage.num_envs, od, ad);
        self.cfg = PpoConfig {
            seed: self.cfg.seed,
            ..cfg
        };
        Ok(())
    }

    /// Sets every action's standard deviation to `std` (a fine-tune that explores less than the
    /// checkpoint did). Call between iterations.
    pub fn set_action_std(&mut self, std: f32) {
        self.actor.log_std.fill(std.ln());
        self.rollout_log_std = self.actor.log_std.clone();
    }

    /// Updates done so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// `learning_epochs` passes of `num_mini_batches` shuffled mini-batches; clears the storage.
    pub fn update(&mut self) -> UpdateStats {
        self.updates += 1;
        let total = self.storage.len();
        let batch = total / self.cfg.num_mini_batches.max(1);
        let mut stats = UpdateStats::default();
        let mut count = 0.0;
        let mut order = std::mem::take(&mut self.work.order);
        for _ in 0..self.cfg.learning_epochs {
            order.clear();
            order.extend(0..total);
            order.shuffle(&mut self.rng);
            for chunk in order.chunks(batch.max(1)).take(self.cfg.num_mini_batches) {
                let s = self.minibatch_step(chunk);
                stats.value_loss += s.value_loss;
                stats.surrogate_loss += s.surrogate_loss;
                stats.entropy += s.entropy;
                stats.kl += s.kl;
                count += 1.0;
            }
        }
        self.work.order = order;
        stats.value_loss /= count;
        stats.surrogate_loss /= count;
        stats.entropy /= count;
        stats.kl /= count;
        stats.learning_rate = self.adam.lr;
        stats.action_std = self.actor.log_std.map(f32::exp).mean();
        self.storage.clear();
        self.rng = sampling_rng(self.cfg.seed, self.updates);
        stats
    }

    fn minibatch_step(&mut self, idx: &[usize]) -> UpdateStats {
        let s = &self.storage;
        let w = &mut self.work;
        let (od, ad, b) = (s.obs_dim, s.action_dim, idx.len());
        w.obs.gather(&s.obs, od, idx);
        w.actions.gather(&s.actions, ad, idx);
        w.old_mean.gather(&s.means, ad, idx);
        self.actor
            .mean
            .forward_into(&w.obs, &mut w.actor_tape, &mut w.mean);
        self.critic
            .forward_into(&w.obs, &mut w.critic_tape, &mut w.value);
        let (mean, actions, old_mean, value) = (&w.mean, &w.actions, &w.old_mean, &w.value);
        let log_std = self.actor.log_std.clone();
        let std = log_std.map(f32::exp);

        let old_std = self.rollout_log_std.map(f32::exp);
        let kl = mean_gaussian_kl(old_mean, &old_std, mean, &std);
        if let Some(desired) = self.cfg.desired_kl {
            // rsl_rl's adaptive schedule: lr / 1.5 if KL > 2 desired, x 1.5 if KL < desired / 2.
            if kl > 2.0 * desired {
                self.adam.lr = (self.adam.lr / 1.5).max(1e-5);
            } else if kl < desired / 2.0 && kl > 0.0 {
                self.adam.lr = (self.adam.lr * 1.5).min(1e-2);
            }
        }

        self.actor.log_prob_into(mean, actions, &mut w.log_probs);
        let logp = &w.log_probs;
        let eps = self.cfg.clip_param;
        w.d_mean.reshape(b, ad);
        w.d_value.reshape(b, 1);
        let (d_mean, d_value) = (&mut w.d_mean, &mut w.d_value);
        let mut d_log_std = DVector::from_element(ad, -self.cfg.entropy_coef); // d(-c H)/d log std
        let (mut surrogate, mut value_loss) = (0.0, 0.0);
        for (r, &i) in idx.iter().enumerate() {
            let adv = s.advantages[i];
            // Surrogate: L = max(-A rho, -A clip(rho, 1 - eps, 1 + eps)), rho = exp(logp - logp_old).
            let ratio = (logp[r] - s.log_probs[i]).exp();
            let (s1, s2) = (-adv * ratio, -adv * ratio.clamp(1.0 - eps, 1.0 + eps));
            surrogate += s1.max(s2);
            let d_logp = if s1 >= s2 || (1.0 - eps..=1.0 + eps).contains(&ratio) {
                -adv * ratio
            } else {
                0.0
            } / b as f32;
            for c in 0..ad {
                let z = (actions[(r, c)] - mean[(r, c)]) / std[c];
                d_mean[(r, c)] = d_logp * z / std[c]; // d logp / d mu = (a - mu) / sigma^2
                d_log_std[c] += d_logp * (z * z - 1.0); // d logp / d log sigma = z^2 - 1
            }
            let coef = self.cfg.value_loss_coef / b as f32;
            let (loss, grad) = value_loss_and_grad(
                value[(r, 0)],
                s.values[i],
                s.returns[i],
                eps,
                self.cfg.use_clipped_value_loss,
            );
            value_loss += loss;
            d_value[(r, 0)] = coef * grad;
        }
        let g_actor = w
            .actor_grads
            .get_or_insert_with(|| MlpGrads::zeros_like(&self.actor.mean));
        self.actor
            .mean
            .backward_into(&w.obs, &w.actor_tape, &w.d_mean, &mut w.backward, g_actor);
        let g_critic = w
            .critic_grads
            .get_or_insert_with(|| MlpGrads::zeros_like(&self.critic));
        self.critic.backward_into(
            &w.obs,
            &w.critic_tape,
            &w.d_value,
            &mut w.backward,
            g_critic,
        );
        clip_gradient_norm(g_actor, &mut d_log_std, g_critic, self.cfg.max_grad_norm);
        Self::apply(
            &mut self.adam,
            &mut self.actor,
            &mut self.critic,
            self.actor_frozen,
            (g_actor, &d_log_std, g_critic),
        );
        UpdateStats {
            value_loss: value_loss / b as f32,
            surrogate_loss: surrogate / b as f32,
            entropy: self.actor.entropy(),
            kl,
            learning_rate: self.adam.lr,
            action_std: 0.0,
        }
    }

    fn apply(
        adam: &mut Adam,
        actor: &mut GaussianPolicy,
        critic: &mut Mlp,
        frozen: bool,
        (ga, gs, gc): (&MlpGrads, &DVector<f32>, &MlpGrads),
    ) {
        // Order: actor layers, log std, critic layers (as the Adam state was created).
        let mut params = actor.mean.param_slices_mut();
        params.push(actor.log_std.as_mut_slice());
        params.extend(critic.param_slices_mut());
        let mut grads = ga.slices();
        grads.push(gs.as_slice());
        let actor_tensors = grads.len();
        grads.extend(gc.slices());
        adam.step_where(&mut params, &grads, |k| !frozen || k >= actor_tensors);
    }
}

/// Clips the global gradient norm (actor, log std and critic together, as rsl_rl) to `max_norm`.
fn clip_gradient_norm(
    g_actor: &mut MlpGrads,
    d_log_std: &mut DVector<f32>,
    g_critic: &mut MlpGrads,
    max_norm: f32,
) {
    let norm = (g_actor.norm_sq() + d_log_std.norm_squared() + g_critic.norm_sq()).sqrt();
    if norm > max_norm {
        let k = max_norm / (norm + 1e-6);
        g_actor.scale(k);
        g_critic.scale(k);
        *d_log_std *= k;
    }
}
/// The mean over the batch's rows of KL(old || new) between diagonal Gaussians (rows of means,
/// one standard deviation per action): `sum_c log(s_new / s_old) + (s_old^2 + (mu_old -
/// mu_new)^2) / (2 s_new^2) - 1/2`.
fn mean_gaussian_kl(
    old_mean: &Batch,
    old_std: &DVector<f32>,
    mean: &Batch,
    std: &DVector<f32>,
) -> f32 {
    let (b, ad) = (mean.rows(), mean.cols());
    (0..b)
        .map(|r| {
            (0..ad)
                .map(|c| {
                    (std[c] / old_std[c]).ln()
                        + (old_std[c].powi(2) + (old_mean[(r, c)] - mean[(r, c)]).powi(2))
                            / (2.0 * std[c] * std[c])
                        - 0.5
                })
                .sum::<f32>()
        })
        .sum::<f32>()
        / b as f32
}

/// The value loss of one sample and its gradient in `v`: `max((V - R)^2, (V_old + clip(V - V_old,
/// -eps, eps) - R)^2)` when `clipped`, else `(V - R)^2`.
fn value_loss_and_grad(v: f32, v_old: f32, ret: f32, eps: f32, clipped: bool) -> (f32, f32) {
    let l1 = (v - ret).powi(2);
    let v_clipped = v_old + (v - v_old).clamp(-eps, eps);
    let l2 = (v_clipped - ret).powi(2);
    if !clipped || l1 >= l2 {
        (l1, 2.0 * (v - ret))
    } else if (v - v_old).abs() < eps {
        (l2, 2.0 * (v_clipped - ret))
    } else {
        (l2, 0.0)
    }
}
