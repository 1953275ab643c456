#!/usr/bin/env python3
"""Writes ONNX policies of fixtures/rsl_rl/walking_tiny.pt's actor (the same seeded tensors, from
make_rsl_rl_fixture.actor_state) without the onnx package: the protobuf wire format written by hand.

- walking_tiny.onnx: the graph Isaac Lab's exporter (isaaclab_rl's export_policy_as_onnx, through
  torch.onnx.export with constant folding) gives rsl_rl's actor: Sub(obs, mean) and Div by the
  folded std + eps, then Gemm (transB = 1) and Elu nodes; tensors as raw_data.
- walking_tiny_matmul.onnx: the same actor as a graph exporters write without folding or Gemm:
  a Constant eps added to std, MatMul with in x out weights and an Add for each bias, an Identity
  at the end; some tensors as float_data.
- relu.onnx: a one-layer network with a Relu, which the importer must refuse.

`train/tests/import.rs` imports them and checks the actions against walking_tiny.expected.json.
Run once; the files are committed. `python3 scripts/make_onnx_fixture.py`"""

import struct
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from make_rsl_rl_fixture import actor_state  # noqa: E402

EPS = 1e-2  # rsl_rl's EmpiricalNormalization eps, as in the layout file


def varint(n):
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def key(field, wire):
    return varint(field << 3 | wire)


def v_int(field, n):
    return key(field, 0) + varint(n)


def v_bytes(field, data):
    return key(field, 2) + varint(len(data)) + data


def v_str(field, s):
    return v_bytes(field, s.encode())


def v_float(field, f):
    return key(field, 5) + struct.pack("<f", f)


def tensor(name, dims, values, raw=True):
    out = b"".join(v_int(1, d) for d in dims) + v_int(2, 1)  # dims, FLOAT
    if raw:
        out += v_str(8, name) + v_bytes(9, struct.pack(f"<{len(values)}f", *values))
    else:
        out += v_bytes(4, struct.pack(f"<{len(values)}f", *values)) + v_str(8, name)
    return out


def attr_int(name, i):
    return v_str(1, name) + v_int(3, i) + v_int(20, 2)


def attr_float(name, f):
    return v_str(1, name) + v_float(2, f) + v_int(20, 1)


def attr_tensor(name, t):
    return v_str(1, name) + v_bytes(5, t) + v_int(20, 4)


def node(op, inputs, output, name, attrs=()):
    out = b"".join(v_str(1, i) for i in inputs) + v_str(2, output) + v_str(3, name) + v_str(4, op)
    return out + b"".join(v_bytes(5, a) for a in attrs)


def value_info(name, width):
    dims = v_bytes(1, v_str(2, "batch")) + v_bytes(1, v_int(1, width))
    tensor_type = v_int(1, 1) + v_bytes(2, dims)
    return v_str(1, name) + v_bytes(2, v_bytes(1, tensor_type))


def model(nodes, initializers, inputs, outputs, producer):
    graph = b"".join(v_bytes(1, n) for n in nodes) + v_str(2, "policy")
    graph += b"".join(v_bytes(5, t) for t in initializers)
    graph += b"".join(v_bytes(11, v) for v in inputs) + b"".join(v_bytes(12, v) for v in outputs)
    opset = v_str(1, "") + v_int(2, 17)
    return v_int(1, 8) + v_str(2, producer) + v_bytes(7, graph) + v_bytes(8, opset)


def main():
    state, _ = actor_state()
    obs, act = 246, 12
    mean = state["actor_obs_normalizer._mean"].values
    std = state["actor_obs_normalizer._std"].values
    layers = sorted(int(k.split(".")[1]) for k in state if k.startswith("actor.") and k.endswith(".weight"))
    folder = Path(__file__).resolve().parent.parent / "fixtures" / "rsl_rl"

    # Isaac Lab's form.
    inits = [tensor("normalizer._mean", [1, obs], mean),
             tensor("onnx::Div_std_eps", [1, obs], [s + EPS for s in std])]
    nodes = [node("Sub", ["obs", "normalizer._mean"], "/normalizer/Sub_output_0", "/normalizer/Sub"),
             node("Div", ["/normalizer/Sub_output_0", "onnx::Div_std_eps"], "/normalizer/Div_output_0",
                  "/normalizer/Div")]
    x = "/normalizer/Div_output_0"
    for n, l in enumerate(layers):
        w, b = state[f"actor.{l}.weight"], state[f"actor.{l}.bias"]
        inits += [tensor(f"actor.{l}.weight", list(w.shape), w.values),
                  tensor(f"actor.{l}.bias", list(b.shape), b.values)]
        last = n + 1 == len(layers)
        y = "actions" if last else f"/actor/actor.{l}/Gemm_output_0"
        nodes.append(node("Gemm", [x, f"actor.{l}.weight", f"actor.{l}.bias"], y, f"/actor/actor.{l}/Gemm",
                          [attr_float("alpha", 1.0), attr_float("beta", 1.0), attr_int("transB", 1)]))
        x = y
        if not last:
            h = f"/actor/actor.{l + 1}/Elu_output_0"
            nodes.append(node("Elu", [x], h, f"/actor/actor.{l + 1}/Elu", [attr_float("alpha", 1.0)]))
            x = h
    data = model(nodes, inits, [value_info("obs", obs)], [value_info("actions", act)], "pytorch")
    (folder / "walking_tiny.onnx").write_bytes(data)

    # The unfolded MatMul form.
    inits = [tensor("mean", [obs], mean, raw=False), tensor("std", [1, obs], std)]
    nodes = [node("Constant", [], "eps", "eps", [attr_tensor("value", tensor("", [], [EPS], raw=False))]),
             node("Add", ["std", "eps"], "std_eps", "std_plus_eps"),
             node("Sub", ["obs", "mean"], "centred", "centre"),
             node("Div", ["centred", "std_eps"], "normalised", "scale")]
    x = "normalised"
    for n, l in enumerate(layers):
        w, b = state[f"actor.{l}.weight"], state[f"actor.{l}.bias"]
        n_out, n_in = w.shape
        wt = [w.values[o * n_in + i] for i in range(n_in) for o in range(n_out)]
        inits += [tensor(f"w{n}", [n_in, n_out], wt), tensor(f"b{n}", [n_out], b.values, raw=False)]
        nodes.append(node("MatMul", [x, f"w{n}"], f"mm{n}", f"matmul{n}"))
        # The bias as the first input of its Add, as some exporters order it.
        nodes.append(node("Add", [f"b{n}", f"mm{n}"], f"lin{n}", f"bias{n}"))
        x = f"lin{n}"
        if n + 1 < len(layers):
            nodes.append(node("Elu", [x], f"elu{n}", f"elu{n}"))
            x = f"elu{n}"
    nodes.append(node("Identity", [x], "actions", "out"))
    data = model(nodes, inits, [value_info("obs", obs)], [value_info("actions", act)], "hand-written")
    (folder / "walking_tiny_matmul.onnx").write_bytes(data)

    # A network with an activation the controller does not run.
    inits = [tensor("w", [2, 3], [0.1] * 6), tensor("b", [2], [0.0, 0.0]),
             tensor("w2", [1, 2], [1.0, 1.0]), tensor("b2", [1], [0.0])]
    nodes = [node("Gemm", ["obs", "w", "b"], "h", "gemm0", [attr_int("transB", 1)]),
             node("Relu", ["h"], "r", "relu0"),
             node("Gemm", ["r", "w2", "b2"], "actions", "gemm1", [attr_int("transB", 1)])]
    data = model(nodes, inits, [value_info("obs", 3)], [value_info("actions", 1)], "hand-written")
    (folder / "relu.onnx").write_bytes(data)
    for name in ("walking_tiny.onnx", "walking_tiny_matmul.onnx", "relu.onnx"):
        print(folder / name, (folder / name).stat().st_size, "bytes")


if __name__ == "__main__":
    main()
