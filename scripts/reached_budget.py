#!/usr/bin/env python3
"""Exits 1 unless a run folder's metrics reach its budget: its last iteration is the last
whole one within `train.max_samples`, or within `train.max_minutes` where that is set.

A trainer stopped by a signal saves and exits 0, so scripts/study.sh and scripts/suite.sh
ship a run only after this says it was trained to the end.

Usage: scripts/reached_budget.py RUN_DIR WHO   (WHO names the calling script in the message)
"""
import sys
import tomllib

from metrics_jsonl import read_rows


def main() -> int:
    run, who = sys.argv[1], sys.argv[2]
    train = tomllib.load(open(run + "/config.toml", "rb"))["train"]
    budget, minutes = train["max_samples"], train.get("max_minutes", 0)
    rows = read_rows(run + "/metrics.jsonl")
    last, before = rows[-1], rows[-2] if len(rows) > 1 else rows[-1]
    step = last["samples"] - before["samples"]
    by_samples = budget > 0 and step > 0 and last["samples"] + step > budget
    # A wall-clock budget (run_paper's) ends within one iteration of its minutes.
    by_minutes = minutes > 0 and last["wall_secs"] + (last["wall_secs"] - before["wall_secs"]) >= 60 * minutes
    if (budget > 0 or minutes > 0) and not (by_samples or by_minutes):
        of = f"{budget:,} samples" if budget > 0 else f"{minutes} minutes"
        print(f"{who}: {run} stopped at {last['samples']:,} samples ({last['wall_secs'] / 60:.1f} min) "
              f"of {of}; run the same command again to continue it", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
