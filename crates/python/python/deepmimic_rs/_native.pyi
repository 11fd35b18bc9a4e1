"""Type stubs of deepmimic_rs._native, the Rust half of the package."""

import os
from pathlib import Path

import numpy as np
import numpy.typing as npt

__version__: str

class VecEnv:
    """N imitation environments of one run file, stepped side by side in Rust threads."""

    def __init__(
        self,
        run_file: str | os.PathLike[str],
        num_envs: int,
        threads: int | None = None,
        seed: int = 0,
        time_limit_secs: float | None = None,
    ) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def act_dim(self) -> int: ...
    @property
    def action_low(self) -> npt.NDArray[np.float32]: ...
    @property
    def action_high(self) -> npt.NDArray[np.float32]: ...
    @property
    def action_offset(self) -> npt.NDArray[np.float32]: ...
    @property
    def action_scale(self) -> npt.NDArray[np.float32]: ...
    @property
    def character(self) -> str: ...
    @property
    def control_hz(self) -> float: ...
    @property
    def run_file(self) -> Path: ...
    def reset(self, seed: int | None, out: npt.NDArray[np.float32]) -> None:
        """Starts every environment over, writing the first observations into ``out``."""
    def step(
        self, actions: npt.NDArray[np.float32], out: npt.NDArray[np.float32]
    ) -> tuple[
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.float32],
        npt.NDArray[np.float32],
        npt.NDArray[np.int64],
        npt.NDArray[np.float32],
    ]:
        """One control step: rewards, terminated, truncated, invalid, reward terms
        ``(n, 5)``, phase, indices of the ended environments and their last observations."""

class Policy:
    """The deterministic policy of one checkpoint of a trained run."""

    def __init__(self, path: str | os.PathLike[str]) -> None: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def act_dim(self) -> int: ...
    @property
    def checkpoint(self) -> Path: ...
    @property
    def run_dir(self) -> Path: ...
    @property
    def samples(self) -> int: ...
    @property
    def iteration(self) -> int: ...
    @property
    def character(self) -> str: ...
    def act(self, observations: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]:
        """Mean actions in physical units, ``(batch, act_dim)``, for raw observations
        ``(batch, obs_dim)``."""
    def value(self, observations: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]:
        """The critic's values, ``(batch,)``."""

def rust_rollout(
    run_file: str | os.PathLike[str],
    num_envs: int,
    seed: int,
    actions: npt.NDArray[np.float32],
    time_limit_secs: float | None = None,
    threads: int | None = None,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[np.uint8], float]:
    """A rollout driven from Rust alone (the tests' reference): observations
    ``(steps + 1, n, obs_dim)``, rewards ``(steps, n)``, ends ``(steps, n)`` and the seconds
    the steps took."""
