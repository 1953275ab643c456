"""Python bindings of tqw.

- `tqw.Controller` runs the very `Controller::step` the firmware runs, on the wire forms of its
  frames (bit for bit).
- `tqw.VecEnv` (a `gymnasium.vector.VectorEnv`) and `tqw.Env` (a `gymnasium.Env`) are the
  training environments.
- `tqw.Policy` runs a policy file's network through the controller's inference (its bits);
  `tqw.MlpPolicy` is the same network as a NumPy forward pass whose weights a learner can change.
"""

from ._tqw import Controller, Policy, RawVecEnv, golden_ticks, policy_tensors
from .policy import MlpPolicy
from .vec_env import Env, VecEnv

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
