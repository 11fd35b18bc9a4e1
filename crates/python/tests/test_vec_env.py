"""The vector environment: gymnasium's API and checks, and the same numbers as the Rust
VecEnv stepped from Rust alone (bit for bit)."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode
from gymnasium.wrappers.vector import RecordEpisodeStatistics

import deepmimic_rs
from deepmimic_rs import _native

# DeepMimic's humanoid: 197 observations (2 + 13 per body for 15 bodies), 36 actions (8
# spherical joints x 4 axis-angle numbers + 4 revolute joints), docs/PYTHON.md, "Spaces".
OBS_DIM, ACT_DIM = 197, 36


def random_actions(envs, steps: int, seed: int, spread: float = 1.0) -> np.ndarray:
    """`steps` batches of actions: the action space's centre plus uniform noise over
    `spread` of its half-width, float32 (steps, num_envs, act_dim)."""
    rng = np.random.default_rng(seed)
    low, high = envs.single_action_space.low, envs.single_action_space.high
    mid, half = (low + high) / 2, (high - low) / 2
    noise = rng.uniform(-1, 1, size=(steps, envs.num_envs, low.shape[0]))
    return (mid + spread * half * noise).astype(np.float32)


def test_spaces_and_metadata(walk_run):
    envs = deepmimic_rs.make_vec_env(walk_run, num_envs=3)
    assert isinstance(envs, gymnasium.vector.VectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert envs.single_observation_space.shape == (OBS_DIM,)
    assert envs.observation_space.shape == (3, OBS_DIM)
    assert envs.single_action_space.shape == (ACT_DIM,)
    assert envs.action_space.shape == (3, ACT_DIM)
    assert envs.single_action_space.dtype == np.float32
    # The bounds are the character's (sim::ActionSpace): each axis-angle angle within
    # twice its joint's range about the centre, each axis component in [-1, 1].
    assert np.array_equal(envs.single_action_space.low, _native.VecEnv(walk_run, 1).action_low)
    assert np.all(envs.single_action_space.low < envs.single_action_space.high)
    assert np.all(envs.single_action_space.low[1:4] == -1.0)
    # The phase is the one bounded observation.
    assert envs.single_observation_space.low[0] == 0.0
    assert envs.single_observation_space.high[0] == 1.0
    assert np.isinf(envs.single_observation_space.low[1:]).all()


def test_observations_stay_in_space_and_infos_are_complete(walk_run):
    envs = deepmimic_rs.make_vec_env(walk_run, num_envs=4, time_limit_secs=0.5)
    obs, info = envs.reset(seed=3)
    assert info == {}
    assert obs.dtype == np.float32 and obs.shape == (4, OBS_DIM)
    assert envs.observation_space.contains(obs)
    acts = random_actions(envs, 40, seed=1, spread=0.3)
    ended = 0
    for t in range(40):
        obs, rewards, terminated, truncated, info = envs.step(acts[t])
        assert envs.observation_space.contains(obs)
        assert rewards.dtype == np.float64 and rewards.shape == (4,)
        assert np.all((rewards >= 0) & (rewards <= 1))
        assert terminated.dtype == np.bool_ and truncated.dtype == np.bool_
        for key in ("phase", "invalid", "reward_pose", "reward_velocity",
                    "reward_end_effector", "reward_root", "reward_com"):
            assert info[key].shape == (4,) and info["_" + key].all(), key
        done = terminated | truncated
        if done.any():
            ended += int(done.sum())
            assert np.array_equal(info["_final_obs"], done)
            for i in np.flatnonzero(done):
                assert info["final_obs"][i].shape == (OBS_DIM,)
                assert info["phase"][i] == info["final_obs"][i][0]
        else:
            assert "final_obs" not in info
            assert np.array_equal(info["phase"], obs[:, 0])
    # 0.5 s episodes at 30 Hz end every 15 steps: 40 steps end at least 2 per environment.
    assert ended >= 8


def test_same_trajectory_as_the_rust_vec_env(walk_run):
    """Every observation, reward and end of 150 steps of 5 environments equals, bit for bit,
    the Rust VecEnv stepped by a Rust loop (its own buffers, `VecEnv::step`): the Python path
    (NumPy in, observations written into NumPy, same-step autoreset) changes no number."""
    n, steps, seed = 5, 150, 11
    # 0.5 s episodes under actions spread over 60 % of the bounds: both falls and time
    # limits happen (27 falls and 25 time limits in 750 environment steps).
    envs = deepmimic_rs.make_vec_env(walk_run, num_envs=n, threads=2, time_limit_secs=0.5)
    acts = random_actions(envs, steps, seed=5, spread=0.6)
    ref_obs, ref_rewards, ref_ends, _ = _native.rust_rollout(
        walk_run, n, seed, acts, time_limit_secs=0.5, threads=1
    )
    obs, _ = envs.reset(seed=seed)
    assert np.array_equal(obs, ref_obs[0])
    kinds = set()
    for t in range(steps):
        obs, rewards, terminated, truncated, _ = envs.step(acts[t])
        assert np.array_equal(obs, ref_obs[t + 1]), f"step {t}"
        assert np.array_equal(rewards, ref_rewards[t].astype(np.float64)), f"step {t}"
        ends = ref_ends[t]
        assert np.array_equal(terminated, np.isin(ends, (1, 3, 4))), f"step {t}"
        assert np.array_equal(truncated, ends == 2), f"step {t}"
        kinds.update(ends.tolist())
    # Both kinds of end happened: falls (1) and time limits (2).
    assert {1, 2} <= kinds


def test_same_seed_same_episodes_and_reset_without_seed_goes_on(walk_run):
    envs = deepmimic_rs.make_vec_env(walk_run, num_envs=2)
    first, _ = envs.reset(seed=7)
    other, _ = envs.reset(seed=8)
    again, _ = envs.reset(seed=7)
    assert np.array_equal(first, again)
    assert not np.array_equal(first, other)
    cont, _ = envs.reset()
    assert not np.array_equal(cont, again)


def test_copy_false_reuses_one_array_copy_true_does_not(walk_run):
    acts = np.zeros((2, ACT_DIM), np.float32)
    shared = deepmimic_rs.make_vec_env(walk_run, num_envs=2, copy=False)
    a, _ = shared.reset(seed=0)
    b, *_ = shared.step(acts)
    assert a is b
    fresh = deepmimic_rs.make_vec_env(walk_run, num_envs=2)
    c, _ = fresh.reset(seed=0)
    d, *_ = fresh.step(acts)
    assert c is not d and not np.shares_memory(c, d)
    assert np.array_equal(b, d)


def test_gymnasium_env_checker_passes_on_one_environment(walk_run):
    # gymnasium's own checks (spaces, reset and step types, seed determinism, data reuse).
    env = deepmimic_rs.make_env(walk_run)
    check_env(env, skip_render_check=True)


def test_one_environment_returns_the_last_observation_of_an_episode(walk_run):
    env = deepmimic_rs.make_env(walk_run, time_limit_secs=0.2)
    obs, _ = env.reset(seed=0)
    zero = np.zeros(ACT_DIM, np.float32)
    for _ in range(6):
        obs, reward, terminated, truncated, info = env.step(zero)
        if terminated or truncated:
            break
    # 0.2 s at 30 Hz: the sixth step ends the episode at phase 0.2 s into the clip.
    assert truncated and not terminated
    assert obs[0] == info["phase"] and obs[0] > 0


def test_gymnasium_wrappers_compose(walk_run):
    envs = RecordEpisodeStatistics(deepmimic_rs.make_vec_env(walk_run, num_envs=2, time_limit_secs=0.2))
    envs.reset(seed=0)
    acts = np.zeros((2, ACT_DIM), np.float32)
    for _ in range(6):
        _, _, _, truncated, info = envs.step(acts)
    assert truncated.all()
    assert np.array_equal(info["episode"]["l"], [6, 6])


@pytest.mark.parametrize("threads", [1, 2])
def test_thread_count_changes_nothing(walk_run, threads):
    acts = random_actions(deepmimic_rs.make_vec_env(walk_run, num_envs=3), 20, seed=2)
    ref, _, _, _ = _native.rust_rollout(walk_run, 3, 4, acts, threads=1)
    envs = deepmimic_rs.make_vec_env(walk_run, num_envs=3, threads=threads)
    obs, _ = envs.reset(seed=4)
    for t in range(20):
        obs, *_ = envs.step(acts[t])
    assert np.array_equal(obs, ref[-1])
