#!/usr/bin/env python3
"""Writes TorchScript archives of fixtures/rsl_rl/walking_tiny.pt's actor (the same seeded tensors,
from make_rsl_rl_fixture.actor_state) without PyTorch: the module tree pickled as TorchScript's
serializer writes it (protocol 2; each module a NEWOBJ of its `__torch__` class, then BUILD with a
dict of its attributes; tensors as torch._utils._rebuild_tensor_v2 over persistent storage ids), in
a zip with the code/ files that state the modules' constants.

- walking_tiny_jit.pt: what Isaac Lab's `export_policy_as_jit` writes (`_TorchPolicyExporter`): an
  `actor` Sequential of Linear and ELU (the later Linear classes mangled, `___torch_mangle_N`, as
  TorchScript names classes whose constants differ) and a `normalizer`, rsl_rl's
  EmpiricalNormalization with its `_mean`, `_var`, `_std`, `count` and `eps` attribute.
- walking_tiny_mlp_model_jit.pt: the same actor as rsl-rl-lib's newer `MLPModel` scripts it: an
  `actor` holding its layers in `mlp` and the normaliser in `obs_normalizer` (the exporter's own
  `normalizer` an `Identity`).
- relu_jit.pt: a two-layer actor with a ReLU, which the importer must refuse.
- wrapper_jit.pt: an exporter inside a module of pre- and post-processing (as the reference's
  `PreprocessPolicyWrapper`), which the importer must refuse, naming the wrapped policy.

`train/tests/import.rs` imports them and checks the actions against walking_tiny.expected.json.
Run once; the files are committed (a re-run changes the zip entries' timestamps only).
`python3 scripts/make_torchscript_fixture.py`"""

import io
import random
import struct
import sys
import types
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from make_rsl_rl_fixture import Pickler, Tensor, actor_state, linear  # noqa: E402

EPS = 1e-2  # rsl_rl's EmpiricalNormalization eps, as in the layout file


def torch_class(module, name):
    """A stand-in class that pickles as the TorchScript class `module.name`."""
    if module not in sys.modules:
        sys.modules[module] = types.ModuleType(module)
    cls = type(name, (), {})
    cls.__module__ = module
    cls.__qualname__ = name
    setattr(sys.modules[module], name, cls)
    return cls


def module(cls, **attributes):
    """A module object whose pickled state is `training`, the backward-hook flag, then `attributes`."""
    m = cls.__new__(cls)
    m.__dict__.update({"training": False, "_is_full_backward_hook": None})
    m.__dict__.update(attributes)
    return m


NN = "__torch__.torch.nn.modules"
Sequential = torch_class(f"{NN}.container", "Sequential")
Identity = torch_class(f"{NN}.linear", "Identity")
Elu = torch_class(f"{NN}.activation", "ELU")
Relu = torch_class(f"{NN}.activation", "ReLU")
Exporter = torch_class("__torch__.isaaclab_rl.rsl_rl.exporter", "_TorchPolicyExporter")
Normaliser = torch_class("__torch__.rsl_rl.modules.normalizer", "EmpiricalNormalization")
MlpModel = torch_class("__torch__.rsl_rl.models.mlp_model", "MLPModel")
Wrapper = torch_class("__torch__", "PreprocessPolicyWrapper")
LINEARS = [torch_class(f"{NN}.linear", "Linear")] + [
    torch_class(f"{NN}.linear.___torch_mangle_{k}", "Linear") for k in (3, 4, 5)
]

# The code TorchScript writes for the classes used; the importer reads the ELU's alpha from it.
CODE = {
    "code/__torch__/torch/nn/modules/activation.py": """class ELU(Module):
  __parameters__ = []
  __buffers__ = []
  training : bool
  _is_full_backward_hook : NoneType
  inplace : Final[bool] = False
  alpha : Final[float] = 1.
  def forward(self: __torch__.torch.nn.modules.activation.ELU,
    input: Tensor) -> Tensor:
    _0 = __torch__.torch.nn.functional.elu(input, 1., False, )
    return _0
class ReLU(Module):
  __parameters__ = []
  __buffers__ = []
  training : bool
  _is_full_backward_hook : NoneType
  inplace : Final[bool] = False
  def forward(self: __torch__.torch.nn.modules.activation.ReLU,
    input: Tensor) -> Tensor:
    return torch.relu(input)
""",
    "code/__torch__/torch/nn/modules/container.py": """class Sequential(Module):
  __parameters__ = []
  __buffers__ = []
  training : bool
""",
    "code/__torch__/isaaclab_rl/rsl_rl/exporter.py": """class _TorchPolicyExporter(Module):
  __parameters__ = []
  __buffers__ = []
  training : bool
  def forward(self: __torch__.isaaclab_rl.rsl_rl.exporter._TorchPolicyExporter,
    x: Tensor) -> Tensor:
    actor = self.actor
    normalizer = self.normalizer
    _0 = (actor).forward((normalizer).forward(x, ), )
    return _0
""",
}


def sequential(layers, activation):
    """`nn.Sequential(Linear, act, Linear, act, ..., Linear)` from (weight, bias) pairs."""
    children = {}
    for i, (w, b) in enumerate(layers):
        if i > 0:
            children[str(2 * i - 1)] = module(activation)
        children[str(2 * i)] = module(LINEARS[min(i, len(LINEARS) - 1)], weight=w, bias=b)
    return module(Sequential, **children)


def save(path, root, top):
    buf = io.BytesIO()
    p = Pickler(buf)
    p.dump(top)
    folder = path.stem
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED) as z:
        z.writestr(f"{folder}/data.pkl", buf.getvalue())
        for name, text in CODE.items():
            z.writestr(f"{folder}/{name}", text)
        z.writestr(f"{folder}/constants.pkl", b"\x80\x02).")
        z.writestr(f"{folder}/version", "2\n")
        z.writestr(f"{folder}/byteorder", "little")
        for i, t in enumerate(p.storages):
            z.writestr(f"{folder}/data/{i}", struct.pack(f"<{len(t.values)}f", *t.values))
    print(path, path.stat().st_size, "bytes,", len(p.storages), "tensors,", root)


def main():
    state, _ = actor_state()
    folder = Path(__file__).resolve().parent.parent / "fixtures" / "rsl_rl"
    layers = []
    l = 0
    while f"actor.{l}.weight" in state:
        layers.append((state[f"actor.{l}.weight"], state[f"actor.{l}.bias"]))
        l += 2
    normaliser = module(
        Normaliser,
        eps=EPS,
        until=None,
        _mean=state["actor_obs_normalizer._mean"],
        _var=state["actor_obs_normalizer._var"],
        _std=state["actor_obs_normalizer._std"],
        count=state["actor_obs_normalizer.count"],
    )
    exporter = module(Exporter, is_recurrent=False, actor=sequential(layers, Elu),
                      normalizer=normaliser)
    save(folder / "walking_tiny_jit.pt", "the exporter", exporter)
    model = module(MlpModel, obs_normalizer=normaliser, mlp=sequential(layers, Elu))
    save(folder / "walking_tiny_mlp_model_jit.pt", "an MLPModel actor",
         module(Exporter, is_recurrent=False, actor=model, normalizer=module(Identity)))

    rng = random.Random(5)
    small = [linear(rng, 3, 4), linear(rng, 4, 2)]
    save(folder / "relu_jit.pt", "a ReLU actor",
         module(Exporter, is_recurrent=False, actor=sequential(small, Relu),
                normalizer=module(Identity)))
    inner = module(Exporter, is_recurrent=False, actor=sequential(small, Elu),
                   normalizer=module(Identity))
    save(folder / "wrapper_jit.pt", "a wrapper",
         module(Wrapper, keep_mask=Tensor([1.0, 0.0, 1.0], (3,)), policy_wk=inner))


if __name__ == "__main__":
    main()
