"""Gymnasium interfaces of tqw's training environments.

`VecEnv` is a `gymnasium.vector.VectorEnv` over the Rust environments (rapier physics, the
controller's own observation and action pipeline, the reference's rewards, terminations,
commands and terrain curriculum): `num_envs` robots stepped in parallel by rayon, without the GIL.
It resets an environment in the step its episode ends (`AutoresetMode.SAME_STEP`): the returned
row is the new episode's first observation, and the one the episode ended on is in
`infos["final_obs"]`.

`Env` is one such environment as a `gymnasium.Env`, for tools that take single environments
(`gymnasium.utils.env_checker.check_env`, Stable-Baselines3's `make_vec_env`).

Both render (`render_mode`): "rgb_array" gives `height x width x 3` uint8 frames drawn by the
Rust software rasteriser (the robot's collision primitives and the terrain, a camera following the
base); "rerun" logs those frames and the rewards to a Rerun recording stream (`rerun-sdk`):
`rerun_stream`, a `rerun.RecordingStream` or the path of an `.rrd` file to write, or by default
a new stream that spawns a viewer at the first frame. `tqw/Walking-v0` and `tqw/Wheeled-v0` are registered with gymnasium (`tqw/__init__.py`).
"""

from __future__ import annotations

from os import PathLike
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from ._tqw import RawVecEnv

_SEED_BOUND = 2**63

#: The render modes both environments draw; frames are control ticks apart (50 Hz).
RENDER_METADATA = {"render_modes": ["rgb_array", "rerun"], "render_fps": 50}

#: Frame size of `render()`, pixels (width, height).
RENDER_SIZE = (320, 240)


class _Renderer:
    """`render()` of one or more environments: frames from the Rust rasteriser, or those frames
    logged to Rerun (`render_mode="rerun"`)."""

    def __init__(self, raw: RawVecEnv, render_mode: str | None, rerun_stream: Any) -> None:
        if render_mode not in (None, *RENDER_METADATA["render_modes"]):
            raise ValueError(f"render_mode {render_mode!r}: one of {RENDER_METADATA['render_modes']}")
        self.raw, self.mode, self.stream, self.step = raw, render_mode, rerun_stream, 0

    def frames(self, count: int) -> list[np.ndarray]:
        width, height = RENDER_SIZE
        return [self.raw.render(i, width, height) for i in range(count)]

    def render(self, count: int, rewards: np.ndarray | None = None) -> Any:
        if self.mode is None:
            return None
        frames = self.frames(count)
        if self.mode == "rgb_array":
            return frames
        import rerun as rr

        if self.stream is None or isinstance(self.stream, (str, PathLike)):
            # No stream given: a viewer of its own, started at the first frame; a path: that file.
            target, self.stream = self.stream, rr.RecordingStream("tqw")
            if target is None:
                self.stream.spawn()
            else:
                self.stream.save(target)
        self.stream.set_time("step", sequence=self.step)
        for i, frame in enumerate(frames):
            self.stream.log(f"env{i}/camera", rr.Image(frame))
            if rewards is not None:
                self.stream.log(f"env{i}/reward", rr.Scalars(float(rewards[i])))
        self.step += 1
        return None


def _spaces(raw: RawVecEnv) -> tuple[spaces.Box, spaces.Box]:
    """One environment's observation space (unbounded float32) and action space (the clip)."""
    obs = spaces.Box(-np.inf, np.inf, shape=(raw.obs_dim,), dtype=np.float32)
    clip = raw.action_clip
    act = spaces.Box(-clip, clip, shape=(raw.action_dim,), dtype=np.float32)
    return obs, act


def _attach(owner: Any, raw: RawVecEnv, seed: int) -> None:
    """What both interfaces keep of their raw environments, and the generator of unseeded resets."""
    owner._raw = raw
    owner.obs_terms = raw.obs_terms
    owner.dt_s = raw.dt_s
    owner.episode_s = raw.episode_s
    owner._np_random, owner._np_random_seed = seeding.np_random(seed)


def _reset_raw(owner: Any, seed: int | None, keep: bool) -> None:
    """Rebuilds the raw environments from `seed`; without one, keeps the episodes they prepared if
    `keep`, else rebuilds them from a seed drawn from `np_random`."""
    if seed is not None:
        owner._raw.reset(seed % _SEED_BOUND)
    elif not keep:
        owner._raw.reset(int(owner.np_random.integers(_SEED_BOUND)))


def _final_info(ended: tuple, k: int) -> dict[str, Any]:
    """The statistics of the `k`-th episode that ended in a step."""
    _, _, returns, lengths, levels, causes, terrains, track, yaw = ended
    return {
        "episode": {"r": float(returns[k]), "l": int(lengths[k])},
        "end_cause": causes[k],
        "terrain": terrains[k],
        "level": int(levels[k]),
        "tracking_rms_m_s": float(track[k]),
        "yaw_rate_rms_rad_s": float(yaw[k]),
    }


class VecEnv(gym.vector.VectorEnv):
    """`num_envs` training environments of `mode` ("walking" or "wheeled").

    Args:
        mode: the locomotion mode, with its own terrains, rewards and curriculum.
        num_envs: number of environments.
        seed: the seed of the first episodes (a `reset()` without a seed keeps them); environment
            `i` draws from its own stream of it, so the arrays equal the Rust `VecEnv`'s for the
            same seed.
        policy: "teacher" (the mode's own observation and action layout) or "student" (the
            mode-conditioned one the controller ships).
        urdf_path: the robot; by default the repository's fixture (built into the package).
        episode_s: episode length in seconds; by default the reference's 20.
        levels: `(lo, hi)`: every environment at a fixed level drawn from `lo..=hi` instead of the
            curriculum (levels 0-9), as an evaluation runs.
        terrains: sub-terrain names (as `final_info["terrain"]` reports them, "PyramidStairs",
            "InvertedPyramidStairs", "Boxes", "RandomRough", "PyramidSlope", "InvertedPyramidSlope",
            "Flat") instead of the mode's own; environment `i` gets the `i % len(terrains)`-th.

    Observations are float32 `num_envs x obs_dim`; actions the policy's raw outputs, float32
    `num_envs x action_dim` (read in place when C-contiguous float32, clipped to +-action_clip
    by the pipeline). Every step's `infos` holds `level` (each environment's curriculum level)
    and, where episodes ended, gymnasium's `final_obs` and `final_info` (with `episode` `r` and
    `l`, `end_cause`, `terrain`, `level`, `tracking_rms_m_s`, `yaw_rate_rms_rad_s`), each with
    its `_`-mask.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, **RENDER_METADATA}

    def __init__(
        self,
        mode: str = "walking",
        num_envs: int = 16,
        seed: int = 0,
        policy: str = "teacher",
        urdf_path: str | None = None,
        episode_s: float | None = None,
        levels: tuple[int, int] | None = None,
        terrains: list[str] | None = None,
        render_mode: str | None = None,
        rerun_stream: Any = None,
    ) -> None:
        raw = RawVecEnv(mode, num_envs, seed, policy, urdf_path, episode_s, levels, terrains)
        _attach(self, raw, seed)
        self.render_mode = render_mode
        self._renderer = _Renderer(raw, render_mode, rerun_stream)
        self._rewards: np.ndarray | None = None
        self.mode, self.policy = mode, policy
        self.num_envs = num_envs
        self.single_observation_space, self.single_action_space = _spaces(self._raw)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._fresh = True

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """New episodes in every environment: from `seed`, or, without one, from the constructor's
        seed the first time and a seed drawn from `np_random` after that."""
        super().reset(seed=seed)
        _reset_raw(self, seed, keep=self._fresh)
        self._fresh = False
        return self._raw.observations(), self._level_info()

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One control tick (`dt_s`) of every environment; see the class's doc for `infos`."""
        actions = np.ascontiguousarray(actions, dtype=np.float32).reshape(
            self.num_envs, -1
        )
        self._fresh = False
        obs, rewards, terminated, truncated, ended = self._raw.step(actions)
        infos: dict[str, Any] = {}
        envs, final_obs = ended[0], ended[1]
        for k, i in enumerate(envs):
            infos = self._add_info(
                infos, {"final_obs": final_obs[k], "final_info": _final_info(ended, k)}, int(i)
            )
        infos.update(self._level_info())
        self._rewards = rewards
        return obs, rewards, terminated, truncated, infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        """Every environment's frame (`render_mode="rgb_array"`), or, for `"rerun"`, the frames and
        the last rewards logged to the Rerun stream (and `None`)."""
        frames = self._renderer.render(self.num_envs, self._rewards)
        return None if frames is None else tuple(frames)

    def levels(self) -> np.ndarray:
        """Curriculum level per environment."""
        return self._raw.levels()

    def _level_info(self) -> dict[str, Any]:
        return {"level": self._raw.levels(), "_level": np.ones(self.num_envs, dtype=bool)}


class Env(gym.Env):
    """One training environment of `mode` as a `gymnasium.Env` (arguments as `VecEnv`'s).

    It ends an episode with `terminated` (a fall or a rejected frame) or `truncated` (the time
    limit), returning the observation the episode ended on; the next `reset()` without a seed
    starts the episode the environment already prepared.
    """

    metadata = RENDER_METADATA

    def __init__(
        self,
        mode: str = "walking",
        seed: int = 0,
        policy: str = "teacher",
        urdf_path: str | None = None,
        episode_s: float | None = None,
        levels: tuple[int, int] | None = None,
        terrains: list[str] | None = None,
        render_mode: str | None = None,
        rerun_stream: Any = None,
    ) -> None:
        raw = RawVecEnv(mode, 1, seed, policy, urdf_path, episode_s, levels, terrains)
        _attach(self, raw, seed)
        self.render_mode = render_mode
        self._renderer = _Renderer(raw, render_mode, rerun_stream)
        self._reward: float | None = None
        self.observation_space, self.action_space = _spaces(self._raw)
        self._ready = True

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """A new episode: from `seed`, or without one the episode prepared by the constructor or by
        the end of the last one, else one from a seed drawn from `np_random`."""
        super().reset(seed=seed)
        _reset_raw(self, seed, keep=self._ready)
        self._ready = False
        return self._raw.observations()[0], {"level": int(self._raw.levels()[0])}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One control tick."""
        action = np.ascontiguousarray(action, dtype=np.float32).reshape(1, -1)
        obs, rewards, terminated, truncated, ended = self._raw.step(action)
        self._reward = float(rewards[0])
        if len(ended[0]):
            self._ready = True
            return (
                ended[1][0],
                float(rewards[0]),
                bool(terminated[0]),
                bool(truncated[0]),
                _final_info(ended, 0),
            )
        info = {"level": int(self._raw.levels()[0])}
        return obs[0], float(rewards[0]), False, False, info

    def render(self) -> np.ndarray | None:
        """The frame (`render_mode="rgb_array"`), or, for `"rerun"`, the frame and the last reward
        logged to the Rerun stream (and `None`)."""
        rewards = None if self._reward is None else np.array([self._reward])
        frames = self._renderer.render(1, rewards)
        return None if frames is None else frames[0]
