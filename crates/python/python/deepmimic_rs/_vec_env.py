"""``DeepMimicVecEnv``: the simulator's vectorised environment as a gymnasium VectorEnv."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from gymnasium.spaces import Box
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from deepmimic_rs import _native

#: Index of the clip phase in an observation (the rest is the character's state).
PHASE_INDEX = 0

#: The reward terms reported in ``info``, in the order the native step returns them.
REWARD_TERMS = ("pose", "velocity", "end_effector", "root", "com")


class DeepMimicVecEnv(VectorEnv):
    """``num_envs`` imitation environments of one run file, stepped together in Rust.

    Spaces: observations are float32 ``(num_envs, obs_dim)`` (``obs_dim`` 197 for DeepMimic's
    humanoid), unbounded except the clip phase (index 0) in [0, 1]; actions are float32
    ``(num_envs, act_dim)`` PD targets in physical units within the character's bounds
    (``act_dim`` 36 for the humanoid: a 4-number axis-angle per spherical joint, an angle per
    revolute joint).

    Autoreset is gymnasium's ``SAME_STEP``: an environment whose episode ends starts its
    next episode within the same ``step``; the returned row is the new episode's first
    observation and the last one is ``info["final_obs"][i]`` (``info["_final_obs"]`` marks
    which). ``terminated`` is a fall, a clip played to its end or an invalid (exploded)
    episode (``info["invalid"]``, to be discarded); ``truncated`` is the time limit.

    ``info`` also holds, for every environment: ``phase`` (the clip phase the step ended at)
    and ``reward_<term>`` for the reward's terms (pose, velocity, end_effector, root, com),
    each with gymnasium's ``_<key>`` mask.

    With ``copy=False`` the observations are written into one array that every ``reset``
    and ``step`` return again (valid until the next call); with ``copy=True`` (the default)
    each call returns a new array. Neither copies the simulator's buffer: Rust writes the
    observations straight into the array.

    Actions must be a float32 NumPy array of shape ``(num_envs, act_dim)`` with finite
    values; anything else raises ``ValueError`` before any environment steps.
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(
        self,
        run_file: str | os.PathLike[str],
        num_envs: int = 16,
        threads: int | None = None,
        seed: int = 0,
        time_limit_secs: float | None = None,
        copy: bool = True,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int):
            raise ValueError(f"num_envs must be a whole number, got {num_envs!r}")
        if num_envs < 1:
            raise ValueError(f"num_envs must be at least 1 (got {num_envs})")
        self._native = _native.VecEnv(
            os.fspath(run_file), num_envs, threads, seed, time_limit_secs
        )
        self.num_envs = num_envs
        self.copy = copy
        self.render_mode = None
        d = self._native.obs_dim
        low = np.full(d, -np.inf, dtype=np.float32)
        high = np.full(d, np.inf, dtype=np.float32)
        low[PHASE_INDEX], high[PHASE_INDEX] = 0.0, 1.0
        self.single_observation_space = Box(low, high, dtype=np.float32)
        self.single_action_space = Box(
            self._native.action_low, self._native.action_high, dtype=np.float32
        )
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._obs = np.zeros((num_envs, d), dtype=np.float32)
        self._all = np.ones(num_envs, dtype=bool)
        self.metadata = dict(self.metadata)
        self.metadata["character"] = self._native.character
        self.metadata["render_fps"] = self._native.control_hz

    @property
    def character(self) -> str:
        """The character's name."""
        return self._native.character

    @property
    def action_offset(self) -> np.ndarray:
        """The trainer's action normalisation: the physical action of a normalised action
        ``u`` is ``action_offset + action_scale * u``. Policies learn best in ``u`` (the
        trainer's act in it; DeepMimic's normalisation); the bounds' centre is not the
        offset (an axis-angle's axis leans to +z, its angle centres on 0)."""
        return self._native.action_offset

    @property
    def action_scale(self) -> np.ndarray:
        """See ``action_offset``."""
        return self._native.action_scale

    @property
    def control_hz(self) -> float:
        """Control rate (Hz): one step is ``1 / control_hz`` seconds of simulation."""
        return self._native.control_hz

    def _out(self) -> np.ndarray:
        if self.copy:
            return np.empty_like(self._obs)
        return self._obs

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts every environment over.

        With ``seed`` environment ``i`` restarts its random stream from ``seed + 41 i``, so
        the same seed gives the same episodes; without, each goes on with its stream.
        """
        if options:
            raise ValueError(f"reset takes no options (got {sorted(options)})")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
            raise ValueError(
                f"seed must be one whole number for all environments, got {seed!r}"
            )
        if seed is not None and seed < 0:
            raise ValueError(f"seed must be 0 or more (got {seed})")
        super().reset(seed=None if seed is None else int(seed))
        out = self._out()
        self._native.reset(None if seed is None else int(seed), out)
        return out, {}

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Steps every environment one control step (``1 / control_hz`` s)."""
        out = self._out()
        (rewards, terminated, truncated, invalid, terms, phase, ended, final_obs) = (
            self._native.step(actions, out)
        )
        info: dict[str, Any] = {
            "phase": phase,
            "_phase": self._all,
            "invalid": invalid,
            "_invalid": self._all,
        }
        for k, name in enumerate(REWARD_TERMS):
            info[f"reward_{name}"] = terms[:, k]
            info[f"_reward_{name}"] = self._all
        if len(ended):
            finals = np.full(self.num_envs, None, dtype=object)
            mask = np.zeros(self.num_envs, dtype=bool)
            for row, i in enumerate(ended):
                finals[i] = final_obs[row]
                mask[i] = True
            info["final_obs"] = finals
            info["_final_obs"] = mask
        return out, rewards, terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        """Frees the environments."""
        self._native = None


def make_vec_env(
    run_file: str | os.PathLike[str],
    num_envs: int = 16,
    threads: int | None = None,
    seed: int = 0,
    time_limit_secs: float | None = None,
    copy: bool = True,
) -> DeepMimicVecEnv:
    """``num_envs`` environments of a run file, as a ``gymnasium.vector.VectorEnv``.

    ``run_file`` is a run.toml (``data/runs/walk.toml``) or a run folder (its
    ``config.toml``): its ``[character]``, ``[motion]``, ``[sim]``, ``[episode]`` and
    ``[reward]`` sections make the environment, exactly as ``trainer`` builds it.
    ``threads``: threads to step in (None: one per core). ``seed``: the base seed until the
    first ``reset(seed=...)``. ``time_limit_secs``: the episode length (None: the run file's
    ``[episode] time_limit_secs``, 20 s by default). ``copy``: see ``DeepMimicVecEnv``.

    Raises ``FileNotFoundError`` for a missing file and ``ValueError`` (the Rust error's
    message, naming the file and field) for a run file that does not make an environment.
    """
    return DeepMimicVecEnv(run_file, num_envs, threads, seed, time_limit_secs, copy)


__all__ = ["PHASE_INDEX", "REWARD_TERMS", "DeepMimicVecEnv", "make_vec_env"]
