"""Train the walking task with rsl_rl's PPO (`OnPolicyRunner`) on `tqw.VecEnv`, then bring the
checkpoint under the controller's contract with `train import`.

    pip install ./python rsl-rl-lib        # rsl-rl-lib pulls in PyTorch
    python python/examples/train_rsl_rl.py --iterations 1500 --out walking_rsl_rl.pt
    cargo run --release -p train -- import --rsl-rl walking_rsl_rl.pt \\
        --layout python/examples/walking_layout.toml --out walking_rsl_rl.postcard

Written against rsl-rl-lib 6.1, whose checkpoints keep the actor in `actor_state_dict`; `train import`
reads that layout and the earlier `model_state_dict` one. Not run in CI (it needs PyTorch).
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from rsl_rl.env import VecEnv
from rsl_rl.runners import OnPolicyRunner
from tensordict import TensorDict

import tqw


class RslRlVecEnv(VecEnv):
    """A `tqw.VecEnv` under rsl_rl's `VecEnv` interface: observations as the `policy` group of a
    TensorDict, `time_outs` and `final_obs` in the extras, episode statistics under `log`."""

    def __init__(self, env: tqw.VecEnv, device: str = "cpu") -> None:
        self.env = env
        self.num_envs = env.num_envs
        self.num_actions = env.single_action_space.shape[0]
        self.max_episode_length = int(round(env.episode_s / env.dt_s))
        self.episode_length_buf = torch.zeros(self.num_envs, dtype=torch.long)
        self.device = device
        self.cfg = {"mode": env.mode, "policy": env.policy, "num_envs": env.num_envs}
        obs, _ = env.reset()
        self._obs = self._group(obs)

    def _group(self, obs: np.ndarray) -> TensorDict:
        return TensorDict({"policy": torch.from_numpy(obs)}, batch_size=[self.num_envs])

    def get_observations(self) -> TensorDict:
        return self._obs

    def step(self, actions: torch.Tensor):
        obs, rewards, terminated, truncated, infos = self.env.step(actions.detach().cpu().numpy())
        dones = terminated | truncated
        self.episode_length_buf += 1
        self.episode_length_buf[torch.from_numpy(dones)] = 0
        extras = {"time_outs": torch.from_numpy(truncated)}
        if "final_obs" in infos:
            ended = np.flatnonzero(infos["_final_obs"])
            final = obs.copy()
            final[ended] = np.stack([infos["final_obs"][i] for i in ended])
            extras["final_obs"] = self._group(final)
            episode = infos["final_info"]["episode"]
            extras["log"] = {
                "/episode_return": float(episode["r"][ended].mean()),
                "/episode_length": float(episode["l"][ended].mean()),
            }
        extras.setdefault("log", {})["/curriculum_level"] = float(infos["level"].mean())
        self._obs = self._group(obs)
        return self._obs, torch.from_numpy(rewards), torch.from_numpy(dones).long(), extras


def train_cfg(num_steps_per_env: int) -> dict:
    """PPO with the controller's teacher network (128-128-128 ELU) and rsl_rl's normaliser."""
    mlp = {"class_name": "MLPModel", "hidden_dims": [128, 128, 128], "activation": "elu",
           "obs_normalization": True}
    return {
        "num_steps_per_env": num_steps_per_env,
        "save_interval": 100,
        "obs_groups": {"actor": ["policy"], "critic": ["policy"]},
        "actor": {**mlp, "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": 1.0}},
        "critic": mlp,
        "algorithm": {
            "class_name": "PPO", "num_learning_epochs": 5, "num_mini_batches": 4,
            "learning_rate": 1e-3, "schedule": "adaptive", "desired_kl": 0.01, "gamma": 0.99,
            "lam": 0.95, "entropy_coef": 0.005, "value_loss_coef": 1.0, "clip_param": 0.2,
            "use_clipped_value_loss": True, "max_grad_norm": 1.0,
        },
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--iterations", type=int, default=1500)
    p.add_argument("--steps", type=int, default=24, help="ticks per environment per iteration")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="walking_rsl_rl.pt")
    p.add_argument("--log-dir", default=None, help="TensorBoard logs and periodic checkpoints")
    args = p.parse_args()

    torch.manual_seed(args.seed)
    env = RslRlVecEnv(tqw.VecEnv("walking", num_envs=args.envs, seed=args.seed))
    runner = OnPolicyRunner(env, train_cfg(args.steps), log_dir=args.log_dir, device="cpu")
    runner.learn(num_learning_iterations=args.iterations)
    runner.save(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
