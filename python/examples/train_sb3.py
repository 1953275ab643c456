"""Train the walking task with Stable-Baselines3's PPO on `tqw.VecEnv`, then save the actor as an
rsl_rl checkpoint, which `train import` brings under the controller's contract.

    pip install ./python stable-baselines3          # stable-baselines3 pulls in PyTorch
    python python/examples/train_sb3.py --timesteps 2000000 --out walking_sb3.pt
    cargo run --release -p train -- import --rsl-rl walking_sb3.pt \\
        --layout python/examples/walking_layout.toml --out walking_sb3.postcard

Not run in CI (it needs PyTorch). `Sb3VecEnv` hands SB3 the environments as one batch, so that the
Rust side steps them in parallel; SB3's own `make_vec_env(lambda: tqw.Env("walking"), n_envs=...)`
works too, one environment per `step`.
"""

from __future__ import annotations

import argparse
import collections

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv

import tqw


class Sb3VecEnv(VecEnv):
    """A `tqw.VecEnv` under SB3's `VecEnv` interface: both reset an environment in the step its
    episode ends, SB3 with the last observation in `infos[i]["terminal_observation"]`."""

    def __init__(self, env: tqw.VecEnv) -> None:
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self.env = env
        self._actions = None

    def reset(self) -> np.ndarray:
        seeds = getattr(self, "_seeds", [None])
        obs, _ = self.env.reset(seed=seeds[0])
        if hasattr(self, "_reset_seeds"):
            self._reset_seeds()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.env.step(self._actions)
        out = [{} for _ in range(self.num_envs)]
        if "final_obs" in infos:
            episode = infos["final_info"]["episode"]
            for i in np.flatnonzero(infos["_final_obs"]):
                out[i] = {
                    "terminal_observation": infos["final_obs"][i],
                    "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
                    "episode": {"r": float(episode["r"][i]), "l": int(episode["l"][i])},
                    "level": int(infos["final_info"]["level"][i]),
                }
        return obs, rewards, terminated | truncated, out

    def close(self) -> None:
        self.env.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.env, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name, value, indices=None):
        setattr(self.env, attr_name, value)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        return [getattr(self.env, method_name)(*args, **kwargs)] * len(self._get_indices(indices))

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._get_indices(indices))


def save_rsl_rl(model: PPO, path: str) -> None:
    """The actor as rsl_rl saves it: `model_state_dict` with `actor.{0,2,4,6}.weight/bias`."""
    sd = model.policy.state_dict()
    actor = collections.OrderedDict()
    for i in range(3):
        for p in ("weight", "bias"):
            actor[f"actor.{2 * i}.{p}"] = sd[f"mlp_extractor.policy_net.{2 * i}.{p}"]
    for p in ("weight", "bias"):
        actor[f"actor.6.{p}"] = sd[f"action_net.{p}"]
    torch.save({"model_state_dict": actor, "iter": model.num_timesteps}, path)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--timesteps", type=int, default=2_000_000)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="walking_sb3.pt")
    args = p.parse_args()

    env = Sb3VecEnv(tqw.VecEnv("walking", num_envs=args.envs, seed=args.seed))
    # The controller's teacher network: 128-128-128 ELU (docs/design.md, "Checkpoint import").
    policy_kwargs = dict(net_arch=dict(pi=[128] * 3, vf=[128] * 3), activation_fn=torch.nn.ELU)
    model = PPO("MlpPolicy", env, n_steps=24, batch_size=args.envs * 6, n_epochs=5,
                learning_rate=1e-3, gamma=0.99, policy_kwargs=policy_kwargs, seed=args.seed, verbose=1)
    model.learn(total_timesteps=args.timesteps)
    save_rsl_rl(model, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
