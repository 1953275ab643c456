#!/usr/bin/env python3
"""Writes fixtures/rsl_rl/walking_tiny.pt: a checkpoint laid out the way rsl_rl's OnPolicyRunner.save
writes one (torch.save of {"model_state_dict", "optimizer_state_dict", "iter", "infos"}), in PyTorch's
zip format, without PyTorch: Python's pickle and zipfile with stand-ins for the two torch globals the
format names (torch._utils._rebuild_tensor_v2, torch.FloatStorage). The actor has the walking
teacher's shape (246 -> 128 -> 128 -> 128 -> 12, ELU), seeded weights, and an empirical observation
normaliser (rsl_rl's EmpiricalNormalization: _mean, _var, _std, count). Also writes
walking_tiny_mlp_model.pt, the same actor in the layout of rsl_rl's newer MLPModel ("actor_state_dict"
with "mlp.N" and "obs_normalizer"), and no_bias.pt, a broken one. Run once; the files are committed
(a re-run changes the zip entries' timestamps only). `python3 scripts/make_rsl_rl_fixture.py`"""

import collections
import io
import pickle
import random
import struct
import sys
import types
import zipfile
from pathlib import Path

# Stand-ins so that pickle writes the globals torch.load expects.
torch = types.ModuleType("torch")
torch_utils = types.ModuleType("torch._utils")


class FloatStorage:  # noqa: D101 - the name is what matters
    pass


def _rebuild_tensor_v2(*args):  # noqa: D103
    raise RuntimeError("stand-in")


FloatStorage.__module__ = "torch"
_rebuild_tensor_v2.__module__ = "torch._utils"
torch.FloatStorage = FloatStorage
torch_utils._rebuild_tensor_v2 = _rebuild_tensor_v2
torch._utils = torch_utils
sys.modules["torch"] = torch
sys.modules["torch._utils"] = torch_utils


class Tensor:
    """A float32 tensor: its values (row-major) and shape; pickled as torch pickles one."""

    def __init__(self, values, shape):
        self.values, self.shape = list(values), tuple(shape)

    def __reduce__(self):
        stride = []
        s = 1
        for d in reversed(self.shape):
            stride.insert(0, s)
            s *= d
        return (_rebuild_tensor_v2,
                (StorageRef(self), 0, self.shape, tuple(stride), False, collections.OrderedDict()))


class StorageRef:
    def __init__(self, tensor):
        self.tensor = tensor


class Pickler(pickle.Pickler):
    def __init__(self, f):
        super().__init__(f, protocol=2)
        self.storages = []

    def persistent_id(self, obj):
        if isinstance(obj, StorageRef):
            key = str(len(self.storages))
            self.storages.append(obj.tensor)
            return ("storage", FloatStorage, key, "cpu", len(obj.tensor.values))
        return None


def linear(rng, n_in, n_out):
    bound = 1.0 / n_in ** 0.5
    w = Tensor([rng.uniform(-bound, bound) for _ in range(n_in * n_out)], (n_out, n_in))
    b = Tensor([rng.uniform(-bound, bound) for _ in range(n_out)], (n_out,))
    return w, b


def save(path, checkpoint):
    buf = io.BytesIO()
    p = Pickler(buf)
    p.dump(checkpoint)
    root = path.stem
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED) as z:
        z.writestr(f"{root}/data.pkl", buf.getvalue())
        z.writestr(f"{root}/byteorder", "little")
        for i, t in enumerate(p.storages):
            z.writestr(f"{root}/data/{i}", struct.pack(f"<{len(t.values)}f", *t.values))
        z.writestr(f"{root}/version", "3\n")
    print(path, path.stat().st_size, "bytes,", len(p.storages), "tensors")


def forward(state, obs, eps=1e-2):
    """The actor as rsl_rl runs it: (x - mean) / (std + eps), Linear and ELU layers."""
    import math
    x = [(v - m) / (s + eps) for v, m, s in zip(obs, state["actor_obs_normalizer._mean"].values,
                                                state["actor_obs_normalizer._std"].values)]
    layers = sorted(int(k.split(".")[1]) for k in state if k.startswith("actor.") and k.endswith(".weight"))
    for n, l in enumerate(layers):
        w, b = state[f"actor.{l}.weight"], state[f"actor.{l}.bias"]
        n_out, n_in = w.shape
        y = [b.values[o] + sum(w.values[o * n_in + i] * x[i] for i in range(n_in)) for o in range(n_out)]
        if n + 1 < len(layers):
            y = [v if v > 0 else math.expm1(v) for v in y]
        x = y
    return x


def actor_state():
    """The checkpoint's state dict (seeded) and the generator, at the point main() goes on from."""
    rng = random.Random(21)
    obs, hidden, act = 246, [128, 128, 128], 12
    state = collections.OrderedDict()
    state["std"] = Tensor([0.5] * act, (act,))
    dims = [obs] + hidden + [act]
    for l in range(len(dims) - 1):
        w, b = linear(rng, dims[l], dims[l + 1])
        # rsl_rl's actor is nn.Sequential(Linear, ELU, Linear, ELU, ...): layers at 0, 2, 4, 6.
        state[f"actor.{2 * l}.weight"], state[f"actor.{2 * l}.bias"] = w, b
    # A small critic (its shape does not matter to the import).
    w, b = linear(rng, obs, 8)
    state["critic.0.weight"], state["critic.0.bias"] = w, b
    w, b = linear(rng, 8, 1)
    state["critic.2.weight"], state["critic.2.bias"] = w, b
    mean = [rng.uniform(-0.5, 0.5) for _ in range(obs)]
    var = [rng.uniform(0.25, 4.0) for _ in range(obs)]
    state["actor_obs_normalizer._mean"] = Tensor(mean, (1, obs))
    state["actor_obs_normalizer._var"] = Tensor(var, (1, obs))
    state["actor_obs_normalizer._std"] = Tensor([v ** 0.5 for v in var], (1, obs))
    state["actor_obs_normalizer.count"] = Tensor([1.0e6], ())
    return state, rng


def main():
    state, rng = actor_state()
    obs = 246
    checkpoint = {
        "model_state_dict": state,
        "optimizer_state_dict": {"state": {}, "param_groups": []},
        "iter": 1500,
        "infos": None,
    }
    folder = Path(__file__).resolve().parent.parent / "fixtures" / "rsl_rl"
    folder.mkdir(parents=True, exist_ok=True)
    save(folder / "walking_tiny.pt", checkpoint)
    # Two observations in the checkpoint's order and the actor's outputs on them, computed here, for
    # the import test to check the reading of the tensors independently of the Rust side.
    cases = []
    for k in range(2):
        o = [rng.uniform(-1.0, 1.0) for _ in range(obs)]
        cases.append({"obs": o, "actions": forward(state, o)})
    import json
    (folder / "walking_tiny.expected.json").write_text(json.dumps(cases) + "\n")
    # The same actor in the layout rsl-rl-lib 6.1 saves (`MLPModel`): `actor_state_dict` with
    # `obs_normalizer.*`, `mlp.N.*` and the Gaussian's `distribution.std_param`.
    actor = collections.OrderedDict()
    for k in ("_mean", "_var", "_std", "count"):
        actor[f"obs_normalizer.{k}"] = state[f"actor_obs_normalizer.{k}"]
    for k, v in state.items():
        if k.startswith("actor."):
            actor["mlp." + k[len("actor."):]] = v
    actor["distribution.std_param"] = state["std"]
    critic = collections.OrderedDict(
        ("mlp." + k[len("critic."):], v) for k, v in state.items() if k.startswith("critic."))
    save(folder / "walking_tiny_mlp_model.pt", {
        "actor_state_dict": actor,
        "critic_state_dict": critic,
        "optimizer_state_dict": {"state": {}, "param_groups": []},
        "iter": 1500,
        "infos": None,
    })
    # A broken checkpoint: an actor layer without its bias.
    broken = collections.OrderedDict()
    broken["actor.0.weight"] = Tensor([0.0] * 6, (2, 3))
    save(folder / "no_bias.pt", {"model_state_dict": broken, "iter": 0})


if __name__ == "__main__":
    main()
