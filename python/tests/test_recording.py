"""A Rerun recording read back with the Python SDK's reader: it holds the robot, the terrain, the
expert's footholds, the contacts, the height scan and the signals, and the base's pose at every tick
equals the run's trace.csv bit for bit (both are the world's f32 values, the CSV in Rust's shortest
round-trip notation).

The recording comes from the lab built with its `record` feature (`scripts/test.sh` builds it first;
run alone, the fixture builds it).
"""

from __future__ import annotations

import csv
import subprocess
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

rr = pytest.importorskip("rerun")
from rerun.experimental import RrdReader  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SEED = 2
TIMELINE = "sim_time"


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A staircase run driven by the walking expert, with its trace and its recording."""
    out = tmp_path_factory.mktemp("recorded")
    subprocess.run(
        [
            "cargo", "run", "--profile", "record", "-q", "-p", "sim", "--features", "record", "--",
            "--scenario", "staircase", "--riser", "0.15", "--expert", "--seed", str(SEED),
            "--out", str(out), "--record", str(out / "run.rrd"),
        ],
        cwd=ROOT,
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return out


def chunks_by_entity(path: Path) -> dict[str, list]:
    by_entity: dict[str, list] = {}
    for chunk in RrdReader(path).stream().to_chunks():
        by_entity.setdefault(chunk.entity_path, []).append(chunk)
    return by_entity


def column(batch: pa.RecordBatch, suffix: str) -> pa.Array:
    names = [n for n in batch.schema.names if n.endswith(suffix)]
    assert len(names) == 1, f"{suffix}: {batch.schema.names}"
    return batch.column(names[0])


def test_holds_the_entities(run: Path) -> None:
    entities = chunks_by_entity(run / "run.rrd")
    for path in [
        "/world/robot/base",
        "/world/terrain/columns",
        "/world/feet",
        "/world/contacts/feet",
        "/world/expert/footholds",
        "/world/height_scan",
        "/world/passenger_com",
        "/signals/failsafe/action",
        "/signals/stance/margin_m",
        "/signals/command/vx_m_s",
        "/events",
        "/summary",
    ]:
        assert path in entities, f"{path} not in {sorted(entities)[:20]}..."
    # Every collision primitive of the URDF is drawn, each under its link.
    shapes = [e for e in entities if e.startswith("/world/robot/") and "/shape" in e]
    urdf = (ROOT / "fixtures" / "quadruped_wheelchair.urdf").read_text()
    assert len(shapes) == urdf.count("<collision"), shapes


def test_base_pose_equals_the_trace_bit_for_bit(run: Path) -> None:
    times, translations = [], []
    for chunk in chunks_by_entity(run / "run.rrd")["/world/robot/base"]:
        batch = chunk.to_record_batch()
        if TIMELINE not in batch.schema.names:
            continue
        times.append(batch.column(TIMELINE).cast(pa.int64()).to_numpy())
        xyz = column(batch, "Transform3D:translation").flatten().flatten()
        translations.append(np.asarray(xyz, dtype=np.float32).reshape(-1, 3))
    order = np.argsort(np.concatenate(times), kind="stable")
    t_ns = np.concatenate(times)[order]
    xyz = np.concatenate(translations)[order]
    with open(run / "trace.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    # The recording holds the world's state at the start and after every tick; the trace's row of a
    # tick the state its sensors were read in, at the tick's start: one state more in the recording.
    assert len(xyz) == len(rows) + 1 > 100
    trace_ns = np.array([float(r["t_s"]) * 1e9 for r in rows])
    at = np.searchsorted(t_ns, trace_ns - 0.5)
    assert np.abs(t_ns[at] - trace_ns).max() <= 1.0, "a trace time missing from the timeline"
    trace = np.array([[r["x_m"], r["y_m"], r["z_m"]] for r in rows], dtype=np.float32)
    assert np.array_equal(trace.view(np.uint32), xyz[at].view(np.uint32))
