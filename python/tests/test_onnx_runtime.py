"""ONNX Runtime runs `train export-onnx`'s graphs as the controller runs the policy files: within
3e-5 of the controller's outputs (relative to max(1, |output|): float32 rounding, the two summing
the same products in other orders) on 400 observations each of the three shipped policies meets in
the vector environment."""

import subprocess
from pathlib import Path

import numpy as np
import onnxruntime as ort
import pytest

import tqw

ROOT = Path(__file__).resolve().parents[2]
POLICIES = ROOT / "fixtures" / "policy"


def export(policy: Path, out: Path) -> None:
    subprocess.run(
        ["cargo", "run", "--release", "-q", "-p", "train", "--", "export-onnx",
         "--policy", str(policy), "--out", str(out)],
        cwd=ROOT, check=True, stdout=subprocess.DEVNULL,
    )


@pytest.mark.parametrize("name", ["walking", "wheeled", "student"])
def test_onnx_runtime_gives_the_controller_s_outputs(name, tmp_path):
    path = POLICIES / f"{name}.postcard"
    onnx = tmp_path / f"{name}.onnx"
    export(path, onnx)
    session = ort.InferenceSession(str(onnx), providers=["CPUExecutionProvider"])
    (input_,) = session.get_inputs()
    rust = tqw.Policy(str(path))
    mode = "wheeled" if name == "wheeled" else "walking"
    env = tqw.VecEnv(mode, 16, seed=3, policy="student" if name == "student" else "teacher")
    obs, _ = env.reset()
    recorded = []
    for _ in range(25):
        recorded.append(obs.copy())
        obs, *_ = env.step(rust(obs))
    observations = np.concatenate(recorded).astype(np.float32)
    want = rust(observations)
    (got,) = session.run(None, {input_.name: observations})
    assert got.shape == want.shape
    gap = np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want)))
    print(f"{name}: ONNX Runtime {ort.__version__} against the controller, {gap:.2e}")
    assert gap < 3e-5, f"{name}: {gap:.2e}"
