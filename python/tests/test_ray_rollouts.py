"""The Ray example with 2 local actors: their rollouts are the ones the environments give for the
same seeds (replayed in this process through `tqw.VecEnv`, bit for bit), across an episode end and
a weight update sent by the learner."""

import sys
from pathlib import Path

import numpy as np
import pytest

ray = pytest.importorskip("ray")

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = str(ROOT / "python" / "examples")
sys.path.insert(0, EXAMPLES)

import ray_rollouts  # noqa: E402

import tqw  # noqa: E402

ENVS, STEPS, SEEDS = 3, 12, (3, 4)
EPISODE_S = 0.19  # 10 ticks: every rollout crosses an episode end


@pytest.fixture(scope="module")
def local_ray():
    # The actors import the example's module as this process does.
    env = {"env_vars": {"PYTHONPATH": EXAMPLES}}
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, runtime_env=env)
    yield
    ray.shutdown()


def test_two_actors_collect_what_the_environments_give(local_ray):
    policy = ray_rollouts.DEFAULT_POLICY
    workers = [
        ray_rollouts.RayWorker.options(num_cpus=1).remote(
            "walking", ENVS, seed, policy, 0.3, EPISODE_S
        )
        for seed in SEEDS
    ]
    learner = ray_rollouts.Learner(policy, 0.3, lr=1e-2)
    first = ray.get([w.rollout.remote(STEPS) for w in workers])
    weights = learner.update(first)
    ray.get([w.set_weights.remote(weights) for w in workers])
    second = ray.get([w.rollout.remote(STEPS) for w in workers])

    for seed, a, b in zip(SEEDS, first, second, strict=True):
        env = tqw.VecEnv("walking", ENVS, seed=0, episode_s=EPISODE_S)
        obs, _ = env.reset(seed=seed)
        ends = 0
        for rollout in (a, b):
            assert rollout.obs.shape == (STEPS, ENVS, 246)
            for t in range(STEPS):
                assert np.array_equal(rollout.obs[t], obs), f"seed {seed}, tick {t}"
                obs, rewards, terminated, truncated, infos = env.step(rollout.actions[t])
                assert np.array_equal(rollout.rewards[t], rewards)
                assert np.array_equal(rollout.terminated[t], terminated)
                assert np.array_equal(rollout.truncated[t], truncated)
                assert np.array_equal(rollout.levels[t], infos["level"])
                ends += int(infos.get("_final_obs", np.zeros(ENVS, bool)).sum())
        assert ends >= 2 * ENVS
        assert len(a.episode_returns) + len(b.episode_returns) == ends

    # The second rollouts ran the learner's weights: their actions are its policy plus the noise.
    updated = tqw.MlpPolicy.load(policy)
    updated.set_weights(weights)
    original = tqw.MlpPolicy.load(policy)
    for r in second:
        mean = r.actions - r.noise
        flat = r.obs.reshape(-1, 246)
        assert np.allclose(mean.reshape(flat.shape[0], -1), updated(flat), atol=1e-5)
        assert not np.allclose(mean.reshape(flat.shape[0], -1), original(flat), atol=1e-5)
