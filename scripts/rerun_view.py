"""Views of tqw's Rerun recordings (`sim --record run.rrd`).

    python scripts/rerun_view.py blueprint tqw.rbl          # the layout: rerun run.rrd tqw.rbl
    python scripts/rerun_view.py cut run.rrd 12.5 cut.rrd   # the recording up to 12.5 s of sim_time
    python scripts/rerun_view.py shot run.rrd 12.5 shot     # shot.rrd and shot.rbl: that moment, framed

The blueprint gives the 3D world most of the window, the camera following the base, with the
fail-safe's action and reason, the stance margin, the base's attitude and the events under it. A cut
recording ends at a chosen moment, which is where the viewer opens it (a screenshot of that moment:
`scripts/rerun_screenshots.sh`).
"""

from __future__ import annotations

import argparse

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
from rerun.experimental import Chunk, LazyChunkStream, RrdReader

APPLICATION_ID = "tqw"  # the recorder's (sim/src/record/mod.rs)
TIMELINE = "sim_time"


def blueprint(eye: rrb.EyeControls3D | None = None, follow: bool = False) -> rrb.Blueprint:
    """The layout of a tqw recording: `eye` (by default the camera follows the base), the time
    cursor at the recording's end when `follow`."""
    eye = eye or rrb.EyeControls3D(tracking_entity="/world/robot/base")
    world = rrb.Spatial3DView(origin="/world", name="world", eye_controls=eye)
    events = rrb.TextLogView(
        origin="/events", name="events", columns=rrb.TextLogColumns(text_log_columns=["body"])
    )
    signals = rrb.Vertical(
        rrb.TimeSeriesView(
            origin="/signals/base",
            contents=["/signals/base/roll_rad", "/signals/base/pitch_rad"],
            name="roll, pitch rad",
        ),
        rrb.TimeSeriesView(origin="/signals/failsafe", name="fail-safe action, reason"),
        rrb.TimeSeriesView(origin="/signals/stance", name="stance margin m"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(world, events, row_shares=[3, 1]), signals, column_shares=[2, 1]
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", play_state="following" if follow else "paused"),
    )


def base_pose_at(source: str, at_s: float) -> tuple[np.ndarray, float]:
    """The base's position (m) and yaw (rad) at the last recorded state at or before `at_s`."""
    best_ns, position, yaw = -1, np.zeros(3), 0.0
    for chunk in RrdReader(source).stream().filter(content="/world/robot/base").to_chunks():
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        times = batch.column(TIMELINE).cast(pa.int64()).to_numpy()
        names = batch.schema.names
        xyz = np.asarray(batch.column(names.index("Transform3D:translation")).flatten().flatten())
        quat = np.asarray(batch.column(names.index("Transform3D:quaternion")).flatten().flatten())
        for k, t in enumerate(times):
            if best_ns < t <= at_s * 1e9:
                x, y, z, w = quat[4 * k : 4 * k + 4]
                best_ns, position = t, xyz[3 * k : 3 * k + 3]
                yaw = float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
    return position, yaw


def shot(source: str, at_s: float, prefix: str, offset_m: tuple[float, float, float]) -> None:
    """`prefix.rrd` (the recording up to `at_s`) and `prefix.rbl` (the camera at `offset_m` from the
    base then, in its heading frame, looking at it): open both for that moment's picture."""
    base, yaw = base_pose_at(source, at_s)
    c, s = np.cos(yaw), np.sin(yaw)
    dx, dy, dz = offset_m
    eye = base + np.array([c * dx - s * dy, s * dx + c * dy, dz])
    cut(source, at_s, f"{prefix}.rrd")
    camera = rrb.EyeControls3D(position=eye.tolist(), look_target=base.tolist(), eye_up=(0, 0, 1))
    blueprint(camera, follow=True).save(APPLICATION_ID, f"{prefix}.rbl")


def cut(source: str, until_s: float, target: str) -> None:
    """Writes `source` up to `until_s` of sim_time (static data whole) to `target`."""
    limit_ns = round(until_s * 1e9)
    kept: list[Chunk] = []
    for chunk in RrdReader(source).stream().to_chunks():
        if chunk.is_static or TIMELINE not in chunk.timeline_names:
            kept.append(chunk)
            continue
        batch = chunk.to_record_batch()
        times = batch.column(TIMELINE).cast(pa.int64()).to_numpy()
        mask = times <= limit_ns
        if np.any(mask):
            kept.extend(Chunk.from_record_batch(batch.filter(pa.array(mask))))
    LazyChunkStream.from_iter(kept).write_rrd(
        target, application_id=APPLICATION_ID, recording_id=f"{source}@{until_s}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    b = sub.add_parser("blueprint", help="write the blueprint (.rbl)")
    b.add_argument("out")
    c = sub.add_parser("cut", help="the recording up to a time")
    c.add_argument("source")
    c.add_argument("until_s", type=float)
    c.add_argument("out")
    h = sub.add_parser("shot", help="a moment framed: PREFIX.rrd and PREFIX.rbl")
    h.add_argument("source")
    h.add_argument("at_s", type=float)
    h.add_argument("prefix")
    h.add_argument(
        "--eye", type=float, nargs=3, default=(-1.8, 2.4, 1.3), help="camera from the base, m"
    )
    args = parser.parse_args()
    if args.command == "blueprint":
        blueprint().save(APPLICATION_ID, args.out)
    elif args.command == "cut":
        cut(args.source, args.until_s, args.out)
    else:
        shot(args.source, args.at_s, args.prefix, tuple(args.eye))


if __name__ == "__main__":
    main()
