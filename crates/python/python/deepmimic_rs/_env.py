"""``DeepMimicEnv``: one imitation environment as a plain ``gymnasium.Env``."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import gymnasium

from deepmimic_rs._vec_env import DeepMimicVecEnv


class DeepMimicEnv(gymnasium.Env):
    """One imitation environment of a run file, for code that takes a single ``Env``
    (Stable-Baselines3's vector environments, gymnasium's env checker).

    Spaces, rewards and ``info`` are those of one row of ``DeepMimicVecEnv``. An episode
    that ends is not restarted until ``reset``: the step returns its last observation.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        run_file: str | os.PathLike[str],
        seed: int = 0,
        time_limit_secs: float | None = None,
    ) -> None:
        self._vec = DeepMimicVecEnv(
            run_file, num_envs=1, threads=1, seed=seed, time_limit_secs=time_limit_secs
        )
        self.observation_space = self._vec.single_observation_space
        self.action_space = self._vec.single_action_space
        self.metadata = dict(self._vec.metadata)
        self.render_mode = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts a new episode; with ``seed``, restarts the random stream from it."""
        super().reset(seed=seed)
        obs, _ = self._vec.reset(seed=seed, options=options)
        return obs[0], {}

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One control step."""
        obs, rewards, terminated, truncated, vinfo = self._vec.step(
            np.asarray(action)[None, :]
        )
        info = {k: v[0] for k, v in vinfo.items() if not k.startswith("_") and k != "final_obs"}
        if terminated[0] or truncated[0]:
            return vinfo["final_obs"][0], float(rewards[0]), bool(terminated[0]), bool(truncated[0]), info
        return obs[0], float(rewards[0]), bool(terminated[0]), bool(truncated[0]), info

    def close(self) -> None:
        """Frees the environment."""
        self._vec.close()


def make_env(
    run_file: str | os.PathLike[str],
    seed: int = 0,
    time_limit_secs: float | None = None,
) -> DeepMimicEnv:
    """One environment of a run file, as a ``gymnasium.Env`` (see ``make_vec_env``)."""
    return DeepMimicEnv(run_file, seed, time_limit_secs)


__all__ = ["DeepMimicEnv", "make_env"]
