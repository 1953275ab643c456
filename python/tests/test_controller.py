"""A policy loaded in Python gives the Rust controller's bits: every golden trace replayed through
tqw.Controller answers each tick with the recorded actuator frame, byte for byte."""

from pathlib import Path

import tqw

ROOT = Path(__file__).resolve().parents[2]


def test_golden_traces_replay_bit_for_bit():
    traces = sorted((ROOT / "fixtures" / "golden").glob("*.postcard"))
    assert traces
    for trace in traces:
        mode, ticks = tqw.golden_ticks(str(trace))
        c = tqw.Controller(str(ROOT / "fixtures" / "policy" / "student.postcard"))
        c.with_initial_mode(mode)
        for i, (now_us, frame, command, output) in enumerate(ticks):
            got = c.step(now_us, frame, command)
            assert got == bytes(output), f"{trace.name}: tick {i}"


def test_bad_input_is_a_python_error():
    c = tqw.Controller(str(ROOT / "fixtures" / "policy" / "student.postcard"))
    try:
        c.step(0, b"\x00", b"")
    except ValueError as e:
        assert "sensor frame" in str(e)
    else:
        raise AssertionError("a truncated frame was accepted")
