"""Shared paths of the Python package's tests (pytest, run by scripts/test.sh)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
WALK = ROOT / "data" / "runs" / "walk.toml"
WALK_POLICY = ROOT / "data" / "study" / "walk"


@pytest.fixture
def walk_run() -> Path:
    """The walk's run file (DeepMimic's humanoid on humanoid3d_walk)."""
    return WALK


@pytest.fixture
def walk_policy() -> Path:
    """The shipped walk policy (the study's walk row)."""
    return WALK_POLICY


def trainer_binary() -> Path:
    """The trainer binary: $DEEPMIMIC_TRAINER (scripts/test.sh sets it), else the first of
    target/release/trainer and target/debug/trainer that exists."""
    given = os.environ.get("DEEPMIMIC_TRAINER")
    if given:
        return Path(given)
    for profile in ("release", "debug"):
        path = ROOT / "target" / profile / "trainer"
        if path.is_file():
            return path
    raise FileNotFoundError(
        "no trainer binary: build it (cargo build --release -p trainer) or set DEEPMIMIC_TRAINER"
    )
