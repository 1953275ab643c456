"""Python bindings of tqw.

- `tqw.Controller` runs the very `Controller::step` the firmware runs, on the wire forms of its
  frames (bit for bit).
- `tqw.VecEnv` (a `gymnasium.vector.VectorEnv`) and `tqw.Env` (a `gymnasium.Env`) are the
  training environments.
- `tqw.Policy` runs a policy file's network through the controller's inference (its bits);
  `tqw.MlpPolicy` is the same network as a NumPy forward pass whose weights a learner can change.
- `gymnasium.make("tqw/Walking-v0")` and `gymnasium.make("tqw/Wheeled-v0")` build `tqw.Env` (and
  `gymnasium.make_vec` `tqw.VecEnv`), with `render_mode="rgb_array"` or `"rerun"`.
"""

import gymnasium as _gym

from ._tqw import Controller, Policy, RawVecEnv, golden_ticks, policy_tensors
from .policy import MlpPolicy
from .vec_env import Env, VecEnv

for _name, _mode in (("Walking", "walking"), ("Wheeled", "wheeled")):
    _id = f"tqw/{_name}-v0"
    if _id not in _gym.registry:
        # The environment ends its own episodes (20 s), so no TimeLimit wrapper; its actions are the
        # policy's raw outputs, clipped by the pipeline, so no order-enforcing of bounds either.
        _gym.register(
            id=_id,
            entry_point="tqw.vec_env:Env",
            vector_entry_point="tqw.vec_env:VecEnv",
            kwargs={"mode": _mode},
            disable_env_checker=True,
        )

__all__ = [
    "Controller",
    "Env",
    "MlpPolicy",
    "Policy",
    "RawVecEnv",
    "VecEnv",
    "golden_ticks",
    "policy_tensors",
]
