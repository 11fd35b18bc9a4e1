"""Samples per second through the Python package against the Rust VecEnv, same env count.

Both sides step the same environments with the same actions: `DeepMimicVecEnv.step` from a
Python loop (NumPy actions in, observations written into NumPy, infos built) and
`deepmimic_rs._native.rust_rollout`, the Rust VecEnv stepped by a Rust loop. Their
trajectories are bit for bit the same (crates/python/tests/test_vec_env.py), so the two do
the same physics; the difference is the Python layer's cost.

Usage: scripts/setup-python.sh && .venv/bin/python benches/python_throughput.py
       [--run data/runs/walk.toml] [--envs 16 64] [--steps 300] [--threads N] [--repeats 3]
Prints one line per env count: samples/s of each side (best of the repeats) and their ratio.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import deepmimic_rs
from deepmimic_rs import _native

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--run", default=str(ROOT / "data" / "runs" / "walk.toml"), help="run file")
    p.add_argument("--envs", type=int, nargs="+", default=[16, 64], help="env counts")
    p.add_argument("--steps", type=int, default=300, help="control steps per measurement")
    p.add_argument("--threads", type=int, default=None, help="threads (default: one per core)")
    p.add_argument("--repeats", type=int, default=3, help="measurements per side (best kept)")
    args = p.parse_args()
    for n in args.envs:
        envs = deepmimic_rs.make_vec_env(args.run, num_envs=n, threads=args.threads)
        rng = np.random.default_rng(0)
        # Small residuals about the reference pose: the episodes run and fall as a weak
        # policy's do, so resets are part of the work.
        acts = (envs.action_offset + envs.action_scale * 0.05 * rng.standard_normal(
            (args.steps, n, envs.single_action_space.shape[0]))).astype(np.float32)
        py_best = rust_best = 0.0
        for _ in range(args.repeats):
            envs.reset(seed=1)
            t0 = time.perf_counter()
            for t in range(args.steps):
                envs.step(acts[t])
            py_best = max(py_best, n * args.steps / (time.perf_counter() - t0))
            # The Rust loop's own clock: building its environments is left out.
            *_, secs = _native.rust_rollout(args.run, n, 1, acts, threads=args.threads)
            rust_best = max(rust_best, n * args.steps / secs)
        print(
            f"envs {n:4d}: python {py_best:9.0f} samples/s, rust {rust_best:9.0f} samples/s, "
            f"python/rust {py_best / rust_best:.3f}"
        )


if __name__ == "__main__":
    main()
