"""load_policy: the plain-Rust policy of a run, and the same actions as its ONNX export run
by onnxruntime (an independent runtime)."""

from __future__ import annotations

import subprocess

import numpy as np
import onnxruntime as ort

import deepmimic_rs
from conftest import trainer_binary


def test_policy_sizes_and_metadata(walk_policy):
    policy = deepmimic_rs.load_policy(walk_policy)
    assert (policy.obs_dim, policy.act_dim) == (197, 36)
    assert policy.character == "humanoid3d"
    # The walk row's cap (docs/STUDY.md, Table 1): at most 15.0 M samples.
    assert 0 < policy.samples <= 15_000_000
    assert policy.checkpoint.parts[-2:] == ("checkpoints", "latest.safetensors")


def test_actions_match_the_onnx_export_in_onnxruntime(tmp_path, walk_policy, walk_run):
    model = tmp_path / "walk.onnx"
    subprocess.run(
        [str(trainer_binary()), "export", str(walk_policy), "--onnx", str(model), "--critic"],
        check=True,
        capture_output=True,
    )
    session = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    # Observations the policy meets: 200 steps of the walk under the policy itself.
    policy = deepmimic_rs.load_policy(walk_policy)
    envs = deepmimic_rs.make_vec_env(walk_run, num_envs=5)
    obs, _ = envs.reset(seed=0)
    rows = []
    for _ in range(40):
        rows.append(obs)
        obs, *_ = envs.step(policy.act(obs))
    batch = np.concatenate(rows)
    actions = policy.act(batch)
    values = policy.value(batch)
    onnx_actions, onnx_values = session.run(None, {"observation": batch})
    # f32 arithmetic in a different order (docs/USAGE.md, "ONNX": 1.4e-6 measured on the
    # walk's own observations); the bound is the 1e-5 relative to the action.
    tol = 1e-5 * np.maximum(1.0, np.abs(actions))
    assert np.all(np.abs(onnx_actions - actions) <= tol)
    assert np.allclose(onnx_values[:, 0], values, rtol=1e-5, atol=1e-5)


def test_policy_walks_the_walk(walk_policy, walk_run):
    # The shipped walk policy (NR 0.96 in docs/STUDY.md) keeps 4 humanoids up for 5 s.
    policy = deepmimic_rs.load_policy(walk_policy)
    envs = deepmimic_rs.make_vec_env(walk_run, num_envs=4, time_limit_secs=5.0)
    obs, _ = envs.reset(seed=1)
    total = np.zeros(4)
    for _ in range(150):
        obs, rewards, terminated, truncated, _ = envs.step(policy.act(obs))
        assert not terminated.any()
        total += rewards
    assert truncated.all()
    # The mean reward per step of a policy this good is above 0.8 (its NR 0.96).
    assert np.all(total / 150 > 0.8)
