#!/usr/bin/env python3
"""ONNX Runtime beside the controller, in the same run on this machine: the shipped student's f32
ONNX export (`train export-onnx`) and its int8 QDQ quantisation (ONNX Runtime's own static
quantisation, per-channel int8 weights and int8 activations, calibrated on observations of the
vector environment in both modes), each one call of one observation on one thread, against the
controller's own f32 and int8 networks (`cargo bench -p controller`, the MLP alone) as ratios.

    target/pyvenv/bin/pip install onnx      # once, beside what scripts/test.sh installs
    target/pyvenv/bin/python scripts/ort_bench.py

Needs the venv of scripts/test.sh (tqw built into it by maturin, onnxruntime).
"""

import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import onnxruntime as ort
from onnxruntime.quantization import (
    CalibrationDataReader,
    QuantFormat,
    QuantType,
    quantize_static,
)

import tqw

ROOT = Path(__file__).resolve().parents[1]
STUDENT = ROOT / "fixtures" / "policy" / "student.postcard"
WARMUP, SAMPLES = 500, 5000


def observations(n_envs: int = 16, ticks: int = 40) -> np.ndarray:
    """What the f32 student meets driving the vector environment in each mode."""
    rust, out = tqw.Policy(str(STUDENT)), []
    for mode in ("walking", "wheeled"):
        env = tqw.VecEnv(mode, n_envs, seed=7, policy="student")
        obs, _ = env.reset()
        for _ in range(ticks):
            out.append(obs.copy())
            obs, *_ = env.step(rust(obs))
    return np.concatenate(out).astype(np.float32)


class Reader(CalibrationDataReader):
    def __init__(self, name: str, data: np.ndarray) -> None:
        self.rows = iter([{name: row[None, :]} for row in data])

    def get_next(self):
        return next(self.rows, None)


def session(path: Path) -> ort.InferenceSession:
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    return ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])


def median_us(run) -> float:
    for _ in range(WARMUP):
        run()
    times = []
    for _ in range(SAMPLES):
        t = time.perf_counter_ns()
        run()
        times.append(time.perf_counter_ns() - t)
    return float(np.median(times)) / 1000.0


def controller_mlp_us() -> dict[str, float]:
    """The student's MLP medians from `cargo bench -p controller`: f32 and each int8 kernel."""
    out = subprocess.run(
        ["cargo", "bench", "-q", "-p", "controller"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout
    figures = {}
    for line in out.splitlines():
        if not line.startswith("Student"):
            continue
        times = re.findall(r"([0-9.]+)/([0-9.]+)\s*us", line)
        label = "f32" if "int8" not in line else re.search(r"int8, (\w+)", line).group(1)
        figures[label] = float(times[-1][0])
    return figures


def main() -> int:
    data = observations()
    with tempfile.TemporaryDirectory() as tmp:
        f32 = Path(tmp) / "student.onnx"
        int8 = Path(tmp) / "student_int8.onnx"
        subprocess.run(
            ["cargo", "run", "--release", "-q", "-p", "train", "--", "export-onnx",
             "--policy", str(STUDENT), "--out", str(f32)],
            cwd=ROOT, check=True, stdout=subprocess.DEVNULL,
        )
        name = session(f32).get_inputs()[0].name
        quantize_static(
            str(f32), str(int8), Reader(name, data[::4]),
            quant_format=QuantFormat.QDQ, per_channel=True,
            activation_type=QuantType.QInt8, weight_type=QuantType.QInt8,
        )
        one = data[:1]
        ort_f32, ort_int8 = session(f32), session(int8)
        reference = tqw.Policy(str(STUDENT))(data)
        (q,) = ort_int8.run(None, {name: data})
        span = reference.max(axis=0) - reference.min(axis=0)
        ort_error = float(np.max(np.abs(q - reference) / span))
        ort_f32_us = median_us(lambda: ort_f32.run(None, {name: one}))
        ort_int8_us = median_us(lambda: ort_int8.run(None, {name: one}))
    ours = controller_mlp_us()
    print(f"ONNX Runtime {ort.__version__}, one thread, one observation (the student, 260-512-256-128-20)")
    print(f"  ORT f32                 {ort_f32_us:8.2f} us")
    print(f"  ORT int8 (QDQ)          {ort_int8_us:8.2f} us   largest error {100 * ort_error:.2f} % of an action's range")
    for label, us in ours.items():
        kind = "f32" if label == "f32" else f"int8, {label}"
        print(
            f"  controller {kind:<13}{us:8.2f} us   {us / ort_f32_us:5.2f} x ORT f32, "
            f"{us / ort_int8_us:5.2f} x ORT int8"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
