"""deepmimic-rs from Python.

DeepMimic's imitation environments (a simulated character that learns to follow a motion
clip) as a gymnasium vector environment, and the policies that ``trainer`` trains:

    >>> import deepmimic_rs
    >>> envs = deepmimic_rs.make_vec_env("data/runs/walk.toml", num_envs=16)
    >>> obs, info = envs.reset(seed=0)
    >>> policy = deepmimic_rs.load_policy("data/study/walk")
    >>> obs, rewards, terminated, truncated, info = envs.step(policy.act(obs))

The simulation runs in Rust threads with the GIL released; observations are written
straight into NumPy arrays. ``make_env`` is one environment as a plain ``gymnasium.Env``.
docs/PYTHON.md is the guide.
"""

from deepmimic_rs._native import __version__
from deepmimic_rs._env import DeepMimicEnv, make_env
from deepmimic_rs._policy import Policy, load_policy
from deepmimic_rs._vec_env import DeepMimicVecEnv, make_vec_env

__all__ = [
    "DeepMimicEnv",
    "DeepMimicVecEnv",
    "Policy",
    "__version__",
    "load_policy",
    "make_env",
    "make_vec_env",
]
