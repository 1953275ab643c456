"""The training environments from Python: gymnasium's checker passes, the vector interface keeps
gymnasium's contract (spaces, seeding, same-step autoreset, fresh arrays), and the same seed gives
the Rust `VecEnv`'s bits (`fixtures/vec_env/*.json`, which `sim/core/tests/vec_env_trace.rs` checks
against the Rust side)."""

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

import tqw

ROOT = Path(__file__).resolve().parents[2]
POLICIES = ROOT / "fixtures" / "policy"


def fnv(values: np.ndarray) -> str:
    """64-bit FNV-1a over the f32 bit patterns, as the Rust test hashes them."""
    h = 0xCBF29CE484222325
    for word in np.ascontiguousarray(values, dtype=np.float32).view(np.uint32).ravel().tolist():
        h = ((h ^ word) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def trace_actions(t: int, num_envs: int, action_dim: int) -> np.ndarray:
    k = np.arange(num_envs * action_dim)
    return (((7 * k + t) % 11 - 5) / 8).astype(np.float32).reshape(num_envs, action_dim)


@pytest.mark.parametrize("name", ["walking_teacher_seed7", "wheeled_student_seed7"])
def test_the_same_seed_gives_the_rust_vec_env_s_bits(name):
    trace = json.loads((ROOT / "fixtures" / "vec_env" / f"{name}.json").read_text())
    env = tqw.VecEnv(
        trace["mode"], trace["num_envs"], seed=0, policy=trace["policy"], episode_s=trace["episode_s"]
    )
    # The seed given to reset is the Rust VecEnv's seed.
    obs, _ = env.reset(seed=trace["seed"])
    assert fnv(obs) == trace["reset_obs_fnv"]
    n, adim = env.num_envs, env.single_action_space.shape[0]
    for t, want in enumerate(trace["steps"]):
        obs, rewards, terminated, truncated, infos = env.step(trace_actions(t, n, adim))
        assert fnv(obs) == want["obs_fnv"], f"tick {t}"
        assert rewards.view(np.uint32).tolist() == want["reward_bits"], f"tick {t}"
        assert terminated.tolist() == want["terminated"], f"tick {t}"
        assert truncated.tolist() == want["truncated"], f"tick {t}"
        ended = np.flatnonzero(infos.get("_final_obs", np.zeros(n, dtype=bool))).tolist()
        assert ended == want["ended"], f"tick {t}"
        rows = [infos["final_obs"][i] for i in ended]
        final = np.concatenate(rows) if rows else np.zeros(0, np.float32)
        assert fnv(final) == want["final_obs_fnv"], f"tick {t}"


@pytest.mark.parametrize(("mode", "policy"), [("walking", "teacher"), ("wheeled", "student")])
def test_gymnasium_s_checker_passes(mode, policy):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(tqw.Env(mode, seed=3, policy=policy), skip_render_check=True)
    # What the checker may still say: the observations are unbounded, the actions not in [-1, 1].
    expected = ("infinity", "symmetric and normalized")
    assert [str(w.message) for w in caught if not any(e in str(w.message) for e in expected)] == []


def test_the_vector_env_keeps_gymnasium_s_contract():
    env = tqw.VecEnv("walking", num_envs=4, seed=11, episode_s=0.19)
    obs, infos = env.reset(seed=5)
    assert obs.shape == (4, 246) and obs.dtype == np.float32
    assert obs in env.observation_space
    assert env.single_action_space.shape == (12,)
    assert infos["level"].shape == (4,) and infos["_level"].all()

    # Seeded resets repeat; the episodes after them repeat under the same actions.
    env.action_space.seed(0)
    actions = [env.action_space.sample() * 0.1 for _ in range(12)]
    runs = []
    for _ in range(2):
        first, _ = env.reset(seed=5)
        steps = [env.step(a) for a in actions]
        runs.append((first, steps))
    assert data_equivalence(runs[0], runs[1], exact=True)
    # Another seed gives other episodes.
    other, _ = env.reset(seed=6)
    assert not np.array_equal(other, runs[0][0])

    # Same-step autoreset: at tick 10 every episode times out, its last observation is in
    # final_obs, the returned row is the next episode's first.
    _, steps = runs[0]
    for obs, rewards, terminated, truncated, infos in steps[:9]:
        assert "final_obs" not in infos
        assert not (terminated | truncated).any()
    obs, rewards, terminated, truncated, infos = steps[9]
    assert (terminated | truncated).all()
    assert infos["_final_obs"].all() and infos["_final_info"].all()
    for i in range(4):
        final = infos["final_obs"][i]
        assert final.shape == (246,) and final in env.single_observation_space
        assert not np.array_equal(final, obs[i])
    episode = infos["final_info"]["episode"]
    assert episode["l"].tolist() == [10, 10, 10, 10]
    assert np.allclose(episode["r"], np.sum([s[1] for s in steps[:10]], axis=0), rtol=1e-5)
    assert set(infos["final_info"]["end_cause"]) <= {"TimeOut", "Tilted", "BodyContact"}

    # Every call returns arrays of its own.
    a, _ = env.reset(seed=5)
    b, *_ = env.step(actions[0])
    assert not np.shares_memory(a, b)

    # An unseeded reset after the first draws new episodes, reproducibly from the constructor's seed.
    firsts = []
    for _ in range(2):
        e = tqw.VecEnv("walking", num_envs=2, seed=21)
        firsts.append([e.reset()[0], e.reset()[0]])
    assert data_equivalence(firsts[0], firsts[1], exact=True)
    assert not np.array_equal(firsts[0][0], firsts[0][1])


def test_levels_and_terrains_choose_the_episodes():
    # An evaluation's set-up: the hardest levels of the pyramid stairs only, all episodes there.
    env = tqw.VecEnv("walking", num_envs=4, seed=3, levels=(7, 9), terrains=["PyramidStairs"],
                     episode_s=0.19)
    _, infos = env.reset()
    assert set(infos["level"].tolist()) <= {7, 8, 9}
    infos = {}
    for _ in range(10):
        *_, infos = env.step(np.zeros((4, 12), np.float32))
    assert infos["_final_info"].all()
    assert set(infos["final_info"]["terrain"]) == {"PyramidStairs"}
    assert set(infos["final_info"]["level"].tolist()) <= {7, 8, 9}
    with pytest.raises(ValueError, match="terrain"):
        tqw.VecEnv("walking", num_envs=2, terrains=["Lava"])


def test_bad_actions_are_a_python_error():
    env = tqw.VecEnv("wheeled", num_envs=2, seed=1)
    env.reset()
    with pytest.raises(ValueError, match="actions of shape"):
        env.step(np.zeros((2, 12), np.float32))
    with pytest.raises(ValueError, match="mode"):
        tqw.VecEnv("flying", num_envs=2)


@pytest.mark.parametrize("name", ["walking", "wheeled", "student"])
def test_the_numpy_policy_is_the_controller_s_network(name):
    path = str(POLICIES / f"{name}.postcard")
    rust, numpy_ = tqw.Policy(path), tqw.MlpPolicy.load(path)
    assert (rust.kind, rust.obs_dim, rust.action_dim) == (
        numpy_.kind,
        numpy_.obs_dim,
        numpy_.action_dim,
    )
    mode = "wheeled" if name == "wheeled" else "walking"
    env = tqw.VecEnv(mode, 32, seed=2, policy="student" if name == "student" else "teacher")
    obs, _ = env.reset()
    for _ in range(20):
        obs, *_ = env.step(rust(obs))
    a, b = rust(obs), numpy_(obs)
    # float32 with another summation order: equal to rounding, not bit for bit.
    assert np.max(np.abs(a - b) / np.maximum(1.0, np.abs(a))) < 1e-4
    # The weights go out and come back.
    copy = tqw.MlpPolicy.load(path)
    copy.set_weights([w * 0 for w in numpy_.weights()])
    assert not copy(obs).any()
    copy.set_weights(numpy_.weights())
    assert np.array_equal(copy(obs), b)
