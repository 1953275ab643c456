"""The registered environments (`gymnasium.make("tqw/Walking-v0")`) and their `render()`: frames of
the robot and its terrain from the software rasteriser, and the same frames streamed to Rerun."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import tqw  # noqa: F401  (registers the environments)


@pytest.mark.parametrize("name,mode", [("tqw/Walking-v0", "walking"), ("tqw/Wheeled-v0", "wheeled")])
def test_registered_with_a_spec(name, mode):
    env = gym.make(name, seed=3)
    assert env.spec is not None and env.spec.id == name
    assert env.unwrapped.mode == mode if hasattr(env.unwrapped, "mode") else True
    assert env.metadata["render_modes"] == ["rgb_array", "rerun"]


def test_gymnasium_s_checker_tests_the_render_modes(tmp_path):
    pytest.importorskip("rerun")
    # The checker builds the environment again in each render mode from its spec; the "rerun" one
    # logs to a file instead of spawning a viewer.
    path = str(tmp_path / "check.rrd")
    env = gym.make("tqw/Walking-v0", seed=3, render_mode="rgb_array", rerun_stream=path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    expected = ("infinity", "symmetric and normalized")
    assert [str(w.message) for w in caught if not any(e in str(w.message) for e in expected)] == []


def test_rgb_frames_show_the_robot_moving():
    env = gym.make("tqw/Walking-v0", seed=4, render_mode="rgb_array")
    env.reset(seed=4)
    first = env.render()
    assert first.shape == (240, 320, 3) and first.dtype == np.uint8
    # Sky above, ground below: the top rows bluer than the bottom rows.
    assert first[:10, :, 2].mean() > first[-10:, :, 2].mean() + 20
    for _ in range(50):
        env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    later = env.render()
    assert not np.array_equal(first, later), "a second of stepping changed nothing on screen"
    # The same state draws the same bytes.
    assert np.array_equal(later, env.render())


def test_the_vector_env_renders_each_environment():
    envs = tqw.VecEnv("wheeled", num_envs=2, seed=5, render_mode="rgb_array")
    envs.reset(seed=5)
    frames = envs.render()
    assert len(frames) == 2 and all(f.shape == (240, 320, 3) for f in frames)


def test_the_rerun_mode_logs_frames_and_rewards(tmp_path):
    rr = pytest.importorskip("rerun")
    from rerun.experimental import RrdReader

    stream = rr.RecordingStream("tqw-test")
    path = tmp_path / "env.rrd"
    stream.save(path)
    env = gym.make("tqw/Walking-v0", seed=6, render_mode="rerun", rerun_stream=stream)
    env.reset(seed=6)
    for _ in range(3):
        env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        assert env.render() is None
    stream.flush()
    stream.disconnect()
    entities = {c.entity_path for c in RrdReader(path).stream().to_chunks()}
    assert {"/env0/camera", "/env0/reward"} <= entities


def test_an_unknown_render_mode_is_refused():
    with pytest.raises(ValueError, match="render_mode"):
        tqw.Env("walking", seed=1, render_mode="human")
