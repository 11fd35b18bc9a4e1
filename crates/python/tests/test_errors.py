"""Bad arguments raise Python exceptions carrying the Rust error's message, before anything
steps; never a crash."""

from __future__ import annotations

import numpy as np
import pytest

import deepmimic_rs
from deepmimic_rs import _native

ACT_DIM = 36


def test_missing_run_file_is_file_not_found(tmp_path):
    missing = tmp_path / "nowhere.toml"
    with pytest.raises(FileNotFoundError, match="nowhere.toml: no such file"):
        deepmimic_rs.make_vec_env(missing)


def test_folder_without_config_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="a folder without config.toml"):
        deepmimic_rs.make_vec_env(tmp_path)


def test_bad_run_file_names_file_and_field(tmp_path, walk_run):
    bad = tmp_path / "bad.toml"
    text = walk_run.read_text().replace("[episode]", "[episode]\nno_such_key = 1", 1)
    bad.write_text(text)
    # The run-file reader's own message (runspec): the file, the unknown key, its line.
    with pytest.raises(ValueError, match=r"(?s)bad\.toml: TOML parse error at line \d+.*unknown field `no_such_key`"):
        deepmimic_rs.make_vec_env(bad)


def test_missing_clip_names_it(tmp_path, walk_run):
    bad = tmp_path / "run.toml"
    # The character stays where the walk's run file says (made absolute).
    text = walk_run.read_text().replace('"../', f'"{walk_run.parent.parent}/')
    start = text.index("[motion]")
    bad.write_text(text[:start] + '[motion]\nfile = "/no/such/clip.txt"\n' + text[text.index("\n[", start + 1):])
    with pytest.raises(ValueError, match="/no/such/clip.txt"):
        deepmimic_rs.make_vec_env(bad)


@pytest.mark.parametrize(
    ("num_envs", "message"),
    [(0, "num_envs must be at least 1"), (-2, "at least 1"), (2.5, "whole number")],
)
def test_bad_num_envs(walk_run, num_envs, message):
    with pytest.raises(ValueError, match=message):
        deepmimic_rs.make_vec_env(walk_run, num_envs=num_envs)


def test_bad_threads_and_time_limit(walk_run):
    with pytest.raises(ValueError, match="threads must be at least 1"):
        deepmimic_rs.make_vec_env(walk_run, num_envs=1, threads=0)
    with pytest.raises(ValueError, match="time_limit_secs must be above 0"):
        deepmimic_rs.make_vec_env(walk_run, num_envs=1, time_limit_secs=0.0)
    with pytest.raises(ValueError, match="time_limit_secs must be above 0"):
        deepmimic_rs.make_vec_env(walk_run, num_envs=1, time_limit_secs=float("nan"))


@pytest.mark.parametrize(
    ("actions", "message"),
    [
        (np.zeros((3, ACT_DIM), np.float32), r"expected a float32 array of shape \(2, 36\); got a float32 array of shape \(3, 36\)"),
        (np.zeros((2, 35), np.float32), r"got a float32 array of shape \(2, 35\)"),
        (np.zeros((2, ACT_DIM), np.float64), r"got a float64 array of shape \(2, 36\)"),
        (np.zeros((2, ACT_DIM), np.int32), r"got a int32 array"),
        (np.zeros(2 * ACT_DIM, np.float32), r"got a float32 array of shape \(72,\)"),
        ([[0.0] * ACT_DIM] * 2, "got a list"),
    ],
)
def test_bad_actions_raise_before_stepping(walk_run, actions, message):
    envs = deepmimic_rs.make_vec_env(walk_run, num_envs=2)
    envs.reset(seed=1)
    with pytest.raises(ValueError, match=message):
        envs.step(actions)
    assert_nothing_stepped(envs, walk_run)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_actions_raise_before_stepping(walk_run, bad):
    envs = deepmimic_rs.make_vec_env(walk_run, num_envs=2)
    envs.reset(seed=1)
    acts = np.zeros((2, ACT_DIM), np.float32)
    acts[1, 7] = bad
    with pytest.raises(ValueError, match=r"actions\[1, 7\] is (NaN|inf|-inf): every value must be finite"):
        envs.step(acts)
    assert_nothing_stepped(envs, walk_run)


def assert_nothing_stepped(envs, walk_run):
    """The environments are where `reset(seed=1)` left them: one good step now gives what
    one step gives a fresh pair (the Rust reference)."""
    acts = np.zeros((1, 2, ACT_DIM), np.float32)
    ref, _, _, _ = _native.rust_rollout(walk_run, 2, 1, acts)
    obs, *_ = envs.step(acts[0])
    assert np.array_equal(obs, ref[1])


def test_non_contiguous_actions_are_read_correctly(walk_run):
    wide = np.zeros((2, 2 * ACT_DIM), np.float32)
    envs = deepmimic_rs.make_vec_env(walk_run, num_envs=2)
    envs.reset(seed=1)
    obs, *_ = envs.step(wide[:, ::2])
    ref, _, _, _ = _native.rust_rollout(walk_run, 2, 1, np.zeros((1, 2, ACT_DIM), np.float32))
    assert np.array_equal(obs, ref[1])


def test_bad_seed_and_options(walk_run):
    envs = deepmimic_rs.make_vec_env(walk_run, num_envs=2)
    with pytest.raises(ValueError, match="one whole number"):
        envs.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="0 or more"):
        envs.reset(seed=-1)
    with pytest.raises(ValueError, match="no options"):
        envs.reset(options={"reset_mask": np.ones(2, bool)})


def test_policy_errors(tmp_path, walk_policy):
    with pytest.raises(FileNotFoundError, match="no such file"):
        deepmimic_rs.load_policy(tmp_path / "missing")
    with pytest.raises(ValueError, match="not a run folder"):
        deepmimic_rs.load_policy(tmp_path)
    policy = deepmimic_rs.load_policy(walk_policy)
    with pytest.raises(ValueError, match=r"expected a float32 array of shape \(batch, 197\); got a float32 array of shape \(4, 196\)"):
        policy.act(np.zeros((4, 196), np.float32))
    with pytest.raises(ValueError, match="got a float64 array"):
        policy.value(np.zeros((4, 197)))
