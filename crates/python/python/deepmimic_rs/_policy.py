"""Trained policies: ``load_policy``."""

from __future__ import annotations

import os

from deepmimic_rs._native import Policy


def load_policy(run_dir: str | os.PathLike[str]) -> Policy:
    """The deterministic policy of a trained run.

    ``run_dir`` is a run folder (its ``checkpoints/latest.safetensors`` is used) or a
    checkpoint file in a run folder's ``checkpoints/``. The run's ``config.toml`` must build
    its environment, so that the checkpoint is checked against it (sizes, character).

    ``policy.act(observations)`` takes raw float32 observations of shape
    ``(batch, obs_dim)`` and returns the mean actions in physical units,
    ``offset + scale * mean``, float32 ``(batch, act_dim)``: what ``trainer eval`` plays and
    what ``trainer export --onnx`` writes. ``policy.value(observations)`` is the critic's
    value, ``(batch,)``.

    Raises ``FileNotFoundError`` when the path does not exist and ``ValueError`` (with the
    Rust error's message) when it is not a run folder or its files do not read.
    """
    return Policy(os.fspath(run_dir))


__all__ = ["Policy", "load_policy"]
