#!/usr/bin/env python3
"""Median end-to-end throughput of a run, from its metrics.jsonl (the trainer's own metrics).

Usage: scripts/trainer_throughput.py RUN_DIR [RUN_DIR ...]

Prints one line per run: the median over iterations without a test phase (the first
iteration, which includes the normaliser's rollout, left out) of samples_per_s and of the
per-iteration seconds the trainer records (rollout, environment stepping, rapier's step in
CPU-seconds summed over threads, policy inference, PPO update).
"""
import statistics
import sys
from pathlib import Path

from metrics_jsonl import read_rows, untested_after_first

FIELDS = ["samples_per_s", "secs_rollout", "secs_env", "secs_physics_cpu", "secs_inference", "secs_update"]


def main() -> int:
    if len(sys.argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    for run in sys.argv[1:]:
        path = Path(run) / "metrics.jsonl"
        try:
            rows = untested_after_first(read_rows(path))
        except (OSError, ValueError) as e:
            print(f"trainer_throughput: {path}: {e}", file=sys.stderr)
            return 1
        if not rows:
            print(f"trainer_throughput: {path}: no iteration without a test phase after the first", file=sys.stderr)
            return 1
        parts = []
        for f in FIELDS:
            vals = [r[f] for r in rows if isinstance(r.get(f), (int, float))]
            if vals:
                parts.append(f"{f}={statistics.median(vals):.4g}")
        print(f"throughput run={run} iterations={len(rows)} " + " ".join(parts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
