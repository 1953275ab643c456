//! PPO: a hand-computed GAE, and PPO learning a small control task within a fixed budget,
//! deterministically.

use train::algorithms::{Ppo, PpoConfig};
use train::env::VecEnv;
use train::storage::compute_gae;

#[test]
fn gae_by_hand() {
    // One environment, three steps, gamma 0.5, lambda 0.5, done after step 1.
    let rewards = [1.0, 2.0, 3.0];
    let values = [0.5, 1.0, 1.5];
    let dones = [false, true, false];
    let last = [2.0];
    let (adv, ret) = compute_gae(&rewards, &values, &dones, &last, 0.5, 0.5);
    // t = 2: delta = 3 + 0.5 * 2 - 1.5 = 2.5; A = 2.5.
    // t = 1: done, delta = 2 - 1 = 1; A = 1 (the trace is cut).
    // t = 0: delta = 1 + 0.5 * 1.0 - 0.5 = 1.0; A = 1.0 + 0.25 * 1 = 1.25.
    let want = [1.25, 1.0, 2.5];
    for (a, w) in adv.iter().zip(want) {
        assert!((a - w).abs() < 1e-6, "{adv:?}");
    }
    assert!(
        (ret[0] - 1.75).abs() < 1e-6 && (ret[1] - 2.0).abs() < 1e-6 && (ret[2] - 4.0).abs() < 1e-6
    );
    // Two environments interleave time-major without mixing.
    let (adv2, _) = compute_gae(
        &[1.0, 0.0, 1.0, 0.0],
        &[0.0; 4],
        &[false, false, true, true],
        &[0.0, 0.0],
        1.0,
        1.0,
    );
    assert_eq!(adv2, vec![2.0, 0.0, 1.0, 0.0]);
}

/// A point mass on a line: observation (x, v), action a force, `v += 0.1 clamp(a, -2, 2)`,
/// `x += 0.1 v`, reward `-x^2 - 0.1 v^2` per step, 50-step episodes from x in [-1, 1], v = 0.
struct PointMass {
    state: Vec<[f32; 2]>,
    t: Vec<u32>,
    obs: Vec<f32>,
    seed: u64,
    episodes: u64,
}

impl PointMass {
    fn new(n: usize) -> Self {
        let mut s = Self {
            state: vec![[0.0; 2]; n],
            t: vec![0; n],
            obs: vec![0.0; 2 * n],
            seed: 7,
            episodes: 0,
        };
        for e in 0..n {
            s.reset(e);
        }
        s.sync();
        s
    }
    fn reset(&mut self, e: usize) {
        // A deterministic sequence of starts.
        self.episodes += 1;
        let u = ((self.episodes.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ self.seed) >> 40) as f32
            / (1u64 << 24) as f32;
        self.state[e] = [2.0 * u - 1.0, 0.0];
        self.t[e] = 0;
    }
    fn sync(&mut self) {
        for (e, s) in self.state.iter().enumerate() {
            self.obs[2 * e] = s[0];
            self.obs[2 * e + 1] = s[1];
        }
    }
}

impl VecEnv for PointMass {
    fn num_envs(&self) -> usize {
        self.state.len()
    }
    fn obs_dim(&self) -> usize {
        2
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn observations(&self) -> &[f32] {
        &self.obs
    }
    fn step(&mut self, actions: &[f32]) -> (Vec<f32>, Vec<bool>, Vec<bool>) {
        let n = self.state.len();
        let (mut r, mut d, mut to) = (vec![0.0; n], vec![false; n], vec![false; n]);
        for e in 0..n {
            let [x, v] = &mut self.state[e];
            *v += 0.1 * actions[e].clamp(-2.0, 2.0);
            *x += 0.1 * *v;
            r[e] = -(*x * *x) - 0.1 * *v * *v;
            self.t[e] += 1;
            if self.t[e] >= 50 {
                d[e] = true;
                to[e] = true;
                self.reset(e);
            }
        }
        self.sync();
        (r, d, to)
    }
}

fn train_point_mass(iterations: usize) -> Vec<f32> {
    let mut env = PointMass::new(64);
    let cfg = PpoConfig {
        actor_hidden: vec![32, 32],
        critic_hidden: vec![32, 32],
        seed: 3,
        ..PpoConfig::default()
    };
    let mut ppo = Ppo::new(2, 1, 64, cfg);
    let mut mean_rewards = Vec::new();
    for _ in 0..iterations {
        let mut sum = 0.0;
        for _ in 0..ppo.cfg.num_steps_per_env {
            let actions = ppo.act(env.observations());
            let (r, d, to) = env.step(&actions);
            sum += r.iter().sum::<f32>();
            ppo.process_env_step(&r, &d, &to);
        }
        ppo.compute_returns(env.observations());
        let stats = ppo.update();
        assert!(stats.value_loss.is_finite() && stats.kl.is_finite());
        mean_rewards.push(sum / (64.0 * ppo.cfg.num_steps_per_env as f32));
    }
    mean_rewards
}

#[test]
fn ppo_learns_to_hold_a_point_mass_at_the_origin() {
    let curve = train_point_mass(60);
    let first = curve[..5].iter().sum::<f32>() / 5.0;
    let last = curve[curve.len() - 5..].iter().sum::<f32>() / 5.0;
    println!("mean reward per step: first 5 iterations {first:.3}, last 5 {last:.3}");
    // An untrained policy leaves the mass about where it started (E[x^2] = 1/3, and noise pushes it
    // further); a learnt one brings it in.
    assert!(last > -0.12, "did not learn: {last}");
    assert!(last > first + 0.1, "no improvement: {first} -> {last}");
    assert_eq!(curve, train_point_mass(60), "deterministic");
}

#[test]
fn checkpoint_restores_the_learner() {
    let mut env = PointMass::new(16);
    let cfg = PpoConfig {
        actor_hidden: vec![8, 8],
        critic_hidden: vec![8, 8],
        seed: 4,
        ..PpoConfig::default()
    };
    let mut ppo = Ppo::new(2, 1, 16, cfg);
    for _ in 0..3 {
        for _ in 0..ppo.cfg.num_steps_per_env {
            let a = ppo.act(env.observations());
            let (r, d, t) = env.step(&a);
            ppo.process_env_step(&r, &d, &t);
        }
        ppo.compute_returns(env.observations());
        ppo.update();
    }
    let c = ppo.checkpoint();
    let bytes = postcard::to_allocvec(&c).unwrap();
    let back: train::algorithms::PpoCheckpoint = postcard::from_bytes(&bytes).unwrap();
    assert_eq!(back, c);
    let restored = Ppo::restore(&back, 16).unwrap();
    assert_eq!(restored.actor, ppo.actor);
    assert_eq!(restored.critic, ppo.critic);
    assert_eq!(restored.updates(), 3);
    assert_eq!(
        restored.checkpoint(),
        c,
        "the optimiser state and counters come back too"
    );
}

#[test]
fn a_resumed_learner_takes_new_settings_but_keeps_its_networks() {
    let cfg = PpoConfig {
        actor_hidden: vec![8, 8],
        critic_hidden: vec![8, 8],
        seed: 4,
        ..PpoConfig::default()
    };
    let mut ppo = Ppo::restore(&Ppo::new(2, 1, 16, cfg.clone()).checkpoint(), 16).unwrap();
    let wider = PpoConfig {
        actor_hidden: vec![16, 8],
        ..cfg.clone()
    };
    assert!(
        ppo.reconfigure(wider).is_err(),
        "another actor shape is refused"
    );
    let fine_tune = PpoConfig {
        entropy_coef: 0.0,
        num_steps_per_env: 12,
        seed: 99,
        ..cfg.clone()
    };
    ppo.reconfigure(fine_tune).unwrap();
    assert_eq!(ppo.cfg.entropy_coef, 0.0);
    assert_eq!(ppo.cfg.num_steps_per_env, 12);
    assert_eq!(ppo.storage.steps, 12, "the rollout storage follows");
    assert_eq!(ppo.cfg.seed, 4, "the checkpoint's sampling stream is kept");

    ppo.set_action_std(0.25);
    assert!(ppo.actor.log_std.iter().all(|&l| l == 0.25f32.ln()));
    // The next update measures its KL against the reset noise, not the checkpoint's.
    let mut env = PointMass::new(16);
    for _ in 0..ppo.cfg.num_steps_per_env {
        let a = ppo.act(env.observations());
        let (r, d, t) = env.step(&a);
        ppo.process_env_step(&r, &d, &t);
    }
    ppo.compute_returns(env.observations());
    let stats = ppo.update();
    assert!(stats.kl.is_finite() && stats.kl < 0.5, "KL {}", stats.kl);
}

#[test]
fn a_frozen_actor_keeps_its_weights_while_the_critic_learns() {
    let cfg = PpoConfig {
        actor_hidden: vec![8, 8],
        critic_hidden: vec![8, 8],
        seed: 6,
        ..PpoConfig::default()
    };
    let mut ppo = Ppo::new(2, 1, 16, cfg);
    let mut env = PointMass::new(16);
    let mut rollout_and_update = |ppo: &mut Ppo| {
        for _ in 0..ppo.cfg.num_steps_per_env {
            let a = ppo.act(env.observations());
            let (r, d, t) = env.step(&a);
            ppo.process_env_step(&r, &d, &t);
        }
        ppo.compute_returns(env.observations());
        ppo.update()
    };
    let (actor, log_std, critic) = (
        ppo.actor.mean.clone(),
        ppo.actor.log_std.clone(),
        ppo.critic.clone(),
    );
    ppo.actor_frozen = true;
    let stats = rollout_and_update(&mut ppo);
    assert_eq!(ppo.actor.mean, actor, "the actor moved");
    assert_eq!(ppo.actor.log_std, log_std, "the noise moved");
    assert_ne!(ppo.critic, critic, "the critic did not learn");
    assert_eq!(stats.kl, 0.0);
    ppo.actor_frozen = false;
    rollout_and_update(&mut ppo);
    assert_ne!(ppo.actor.mean, actor, "unfrozen, the actor learns again");
}
