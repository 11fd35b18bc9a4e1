#!/usr/bin/env python3
"""The table of scripts/rate-study.sh: per physics rate, the walk's test NR at 4 M samples
(the first test at or past 4 M; median and range over seeds) and the samples to its first
test NR >= 0.8.

Usage: scripts/rate_study_table.py RUNS_DIR   (run folders named walk_<hz>hz_s<seed>)
"""
import json
import re
import statistics
import sys
from pathlib import Path

AT_SAMPLES = 4_000_000


def read(run: Path):
    rows = []
    for line in (run / "metrics.jsonl").read_text().splitlines():
        if line.strip():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                pass  # a torn last line of a run in progress
    tests = [r for r in rows if r.get("tested") and isinstance(r.get("normalized_return"), (int, float))]
    # NR at 4 M samples: the first test at or past 4 M samples (the run's last, at 4.1 M).
    past = [r for r in tests if r["samples"] >= AT_SAMPLES]
    nr = past[0]["normalized_return"] if past else None
    to08 = next((r["samples"] for r in tests if r["normalized_return"] >= 0.8), None)
    sps = [r["samples_per_s"] for r in rows if not r.get("tested") and r.get("iteration", 0) > 1]
    return nr, to08, (statistics.median(sps) if sps else None), (rows[-1]["samples"] if rows else 0)


def fmt_m(x):
    return "not reached" if x is None else f"{x / 1e6:.2f} M"


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    by_rate = {}
    for run in sorted(Path(sys.argv[1]).glob("walk_*hz_s*")):
        m = re.fullmatch(r"walk_(\d+)hz_s(\d+)", run.name)
        if not m or not (run / "metrics.jsonl").is_file():
            continue
        by_rate.setdefault(int(m.group(1)), []).append((int(m.group(2)),) + read(run))
    print("| sim_hz | seeds | test NR at 4 M samples, median (min-max) | samples to NR 0.8, median (per seed) | samples/s, 1 thread (median) |")
    print("|---|---|---|---|---|")
    for hz in sorted(by_rate):
        runs = by_rate[hz]
        nrs = [r[1] for r in runs if r[1] is not None]
        nr = f"{statistics.median(nrs):.3f} ({min(nrs):.3f}-{max(nrs):.3f})" if nrs else "-"
        to = [r[2] for r in runs]
        reached = sorted(x for x in to if x is not None)
        med = statistics.median([x if x is not None else float("inf") for x in to])
        per_seed = ", ".join(fmt_m(x) for x in to)
        sps = [r[3] for r in runs if r[3]]
        unfinished = [f"s{r[0]} at {r[4] / 1e6:.2f} M" for r in runs if r[4] < AT_SAMPLES]
        note = f" (in progress: {', '.join(unfinished)})" if unfinished else ""
        print(f"| {hz} | {len(runs)}{note} | {nr} | {fmt_m(None if med == float('inf') else med)} ({per_seed}) | {statistics.median(sps):.0f} |" if sps else f"| {hz} | {len(runs)}{note} | {nr} | - | - |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
