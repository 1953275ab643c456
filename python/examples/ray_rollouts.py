"""Rollouts on Ray: N actors, each holding a `tqw.VecEnv`, collect rollouts with the learner's
current weights and send them to it; the learner updates the weights and sends them back.

    python python/examples/ray_rollouts.py --actors 2 --envs 32 --steps 64 --iterations 5

On a Ray cluster the same script runs unchanged: `ray start --head` on one node, `ray start
--address=<head>:6379` on the others, then this script with `--address auto` (and as many actors
as the cluster has CPUs to spare).

The policy is a policy file's network as a NumPy forward pass (`tqw.MlpPolicy`) with Gaussian
exploration noise. The learner is deliberately small: one REINFORCE step with a mean baseline on
the output layer per iteration. It shows the data path (observations, actions, rewards,
episode ends, curriculum levels) a real learner such as PPO would consume; it is not the project's
trainer (`cargo run --release -p train`).
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass

# The forward pass is far too small to gain from BLAS threads, and idle BLAS threads spin on the
# cores the physics needs (this halves the samples/s on 2 cores); set before NumPy loads.
BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
for _name, _value in BLAS_THREADS.items():
    os.environ.setdefault(_name, _value)

import numpy as np  # noqa: E402
import ray  # noqa: E402

import tqw  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEFAULT_POLICY = os.path.join(ROOT, "fixtures", "policy", "walking.postcard")


@dataclass
class Rollout:
    """`steps` ticks of `num_envs` environments: arrays `steps x num_envs (x dim)`."""

    obs: np.ndarray
    noise: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    levels: np.ndarray
    episode_returns: list[float]
    episode_lengths: list[int]

    @property
    def samples(self) -> int:
        return self.rewards.size


def collect(env, policy, obs, rng, noise_std, steps):
    """Runs `steps` ticks of `env` from `obs` under `policy` plus `noise_std` Gaussian noise drawn
    from `rng`; returns the rollout and the observation it stopped at."""
    n, adim = env.num_envs, env.single_action_space.shape[0]
    buf = {k: [] for k in ("obs", "noise", "actions", "rewards", "terminated", "truncated", "levels")}
    returns, lengths = [], []
    for _ in range(steps):
        noise = rng.standard_normal((n, adim), dtype=np.float32) * np.float32(noise_std)
        actions = policy(obs) + noise
        buf["obs"].append(obs)
        buf["noise"].append(noise)
        buf["actions"].append(actions)
        obs, rewards, terminated, truncated, infos = env.step(actions)
        buf["rewards"].append(rewards)
        buf["terminated"].append(terminated)
        buf["truncated"].append(truncated)
        buf["levels"].append(infos["level"])
        if "final_info" in infos:
            done = infos["_final_info"]
            returns += infos["final_info"]["episode"]["r"][done].tolist()
            lengths += infos["final_info"]["episode"]["l"][done].tolist()
    arrays = {k: np.stack(v) for k, v in buf.items()}
    return Rollout(**arrays, episode_returns=returns, episode_lengths=lengths), obs


class Worker:
    """One rollout worker: a `VecEnv` of `num_envs` environments from `seed`, the policy, and the
    exploration noise's generator from the same seed."""

    def __init__(self, mode, num_envs, seed, policy_path, noise_std, episode_s=None):
        self.env = tqw.VecEnv(mode, num_envs, seed=seed, episode_s=episode_s)
        self.obs, _ = self.env.reset(seed=seed)
        self.policy = tqw.MlpPolicy.load(policy_path)
        self.rng = np.random.default_rng(seed)
        self.noise_std = noise_std

    def set_weights(self, arrays):
        self.policy.set_weights(arrays)

    def rollout(self, steps):
        rollout, self.obs = collect(self.env, self.policy, self.obs, self.rng, self.noise_std, steps)
        return rollout


RayWorker = ray.remote(Worker)


class Learner:
    """REINFORCE with a mean baseline on the output layer: `W += lr mean(A eps h^T) / sigma`, with
    `A` the normalised discounted return-to-go (cut at episode ends) and `eps` the noise."""

    def __init__(self, policy_path, noise_std, lr=1e-3, gamma=0.99):
        self.policy = tqw.MlpPolicy.load(policy_path)
        self.noise_std, self.lr, self.gamma = noise_std, lr, gamma

    def update(self, rollouts):
        grads_w, grads_b, count = 0.0, 0.0, 0
        for r in rollouts:
            g = np.zeros_like(r.rewards[0])
            adv = np.zeros_like(r.rewards)
            for t in reversed(range(len(r.rewards))):
                g = r.rewards[t] + self.gamma * g * ~(r.terminated[t] | r.truncated[t])
                adv[t] = g
            adv = (adv - adv.mean()) / (adv.std() + 1e-8)
            steps, n, _ = r.obs.shape
            h = self.policy.hidden(r.obs.reshape(steps * n, -1))
            score = (adv.reshape(-1, 1) * r.noise.reshape(steps * n, -1)) / self.noise_std
            grads_w = grads_w + score.T @ h
            grads_b = grads_b + score.sum(axis=0)
            count += steps * n
        w, b = self.policy.layers[-1]
        self.policy.layers[-1] = (w + self.lr * grads_w / count, b + self.lr * grads_b / count)
        return self.policy.weights()


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--address", default=None, help="a Ray cluster's address (`auto`); none starts a local one")
    p.add_argument("--actors", type=int, default=2)
    p.add_argument("--envs", type=int, default=32, help="environments per actor")
    p.add_argument("--steps", type=int, default=64, help="ticks per rollout")
    p.add_argument("--iterations", type=int, default=5)
    p.add_argument("--mode", default="walking")
    p.add_argument("--policy", default=DEFAULT_POLICY)
    p.add_argument("--noise-std", type=float, default=0.3)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--threads-per-actor", type=int, default=None,
                   help="rayon threads in each actor; by default the local CPUs over the actors")
    p.add_argument("--in-process", action="store_true",
                   help="no Ray: one worker in this process, the baseline the actors are measured against")
    args = p.parse_args()

    learner = Learner(args.policy, args.noise_std)
    if args.in_process:
        local = Worker(args.mode, args.envs, args.seed, args.policy, args.noise_std)
        print(f"in-process: {args.envs} envs x {args.steps} ticks, rayon's default threads")

        def step():
            rollouts = [local.rollout(args.steps)]
            local.set_weights(learner.update(rollouts))
            return rollouts
    else:
        ray.init(address=args.address, include_dashboard=False, log_to_driver=False)
        cpus = int(ray.available_resources().get("CPU", 1))
        threads = args.threads_per_actor or max(1, cpus // args.actors)
        workers = [
            RayWorker.options(
                num_cpus=threads,
                runtime_env={"env_vars": {**BLAS_THREADS, "RAYON_NUM_THREADS": str(threads)}},
            )
            .remote(args.mode, args.envs, args.seed + i, args.policy, args.noise_std)
            for i in range(args.actors)
        ]
        ray.get([w.set_weights.remote(learner.policy.weights()) for w in workers])
        print(f"{args.actors} actors x {args.envs} envs x {args.steps} ticks, {threads} rayon threads each")

        def step():
            rollouts = ray.get([w.rollout.remote(args.steps) for w in workers])
            ref = ray.put(learner.update(rollouts))
            ray.get([w.set_weights.remote(ref) for w in workers])
            return rollouts

    total, wall = 0, 0.0
    for it in range(args.iterations):
        start = time.perf_counter()
        rollouts = step()
        seconds = time.perf_counter() - start
        samples = sum(r.samples for r in rollouts)
        # Each iteration's time covers the collection, the update and the weights' way back.
        if it > 0:  # the first iteration warms the actors up
            total, wall = total + samples, wall + seconds
        ends = [x for r in rollouts for x in r.episode_returns]
        mean_reward = np.mean([r.rewards.mean() for r in rollouts])
        print(f"iteration {it}: {samples} samples in {seconds:.2f} s ({samples / seconds:.0f}/s), "
              f"mean reward {mean_reward:.4f}, {len(ends)} episodes ended")
    if wall > 0:
        print(f"collection: {total / wall:.0f} samples/s over iterations 1-{args.iterations - 1}")


if __name__ == "__main__":
    main()
