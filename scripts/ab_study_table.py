#!/usr/bin/env python3
"""The table of scripts/ab-study.sh: per arm, over its seeds, the test NR at the first test at
or past the scoring point (median and range), the samples to the first test NR >= 0.8, the
mean training episode length (control steps) at the scoring point, and the median samples/s
over iterations without a test (one thread beside another training: read it against the
other arms of the same study only).

Usage: scripts/ab_study_table.py RUNS_DIR SCORE_SAMPLES ARM [ARM ...]
   (run folders named <arm>_s<seed>; arms print in the order given)
"""
import re
import statistics
import sys
from pathlib import Path

from metrics_jsonl import read_rows, tests as metrics_tests, untested_after_first


def read(run: Path, score: int):
    rows = read_rows(run)
    tests = metrics_tests(rows)
    past = [r for r in tests if r["samples"] >= score]
    nr = past[0]["normalized_return"] if past else None
    to08 = next((r["samples"] for r in tests if r["normalized_return"] >= 0.8), None)
    at = [r for r in rows if r["samples"] >= score and isinstance(r.get("episode_len_mean"), (int, float))]
    ep = at[0]["episode_len_mean"] if at else None
    sps = [r["samples_per_s"] for r in untested_after_first(rows)]
    return {
        "nr": nr,
        "to08": to08,
        "ep": ep,
        "sps": statistics.median(sps) if sps else None,
        "samples": rows[-1]["samples"] if rows else 0,
    }


def fmt_m(x):
    return "-" if x is None else f"{x / 1e6:.2f} M"


def median_range(xs, fmt):
    xs = [x for x in xs if x is not None]
    if not xs:
        return "-"
    if len(xs) == 1:
        return fmt(xs[0])
    return f"{fmt(statistics.median(xs))} ({fmt(min(xs))}-{fmt(max(xs))})"


def main() -> int:
    if len(sys.argv) < 4:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    runs_dir, score, arms = Path(sys.argv[1]), int(sys.argv[2].replace("_", "")), sys.argv[3:]
    print(f"| arm | seeds | test NR at {score / 1e6:g} M, median (range) | samples to NR 0.8 (per seed) "
          f"| training episode at {score / 1e6:g} M, steps | samples/s |")
    print("|---|---|---|---|---|---|")
    for arm in arms:
        found = []
        for run in sorted(runs_dir.glob(f"{arm}_s*")):
            m = re.fullmatch(re.escape(arm) + r"_s(\d+)", run.name)
            if m and (run / "metrics.jsonl").is_file():
                found.append((int(m.group(1)), read(run, score)))
        if not found:
            print(f"| {arm} | 0 | - | - | - | - |")
            continue
        found.sort()
        unfinished = [f"s{s} at {r['samples'] / 1e6:.2f} M" for s, r in found if r["nr"] is None]
        note = f" (in progress: {', '.join(unfinished)})" if unfinished else ""
        to08 = ", ".join("not reached" if r["to08"] is None else fmt_m(r["to08"]) for _, r in found)
        print(
            f"| {arm} | {len(found)} | {median_range([r['nr'] for _, r in found], lambda x: f'{x:.3f}')}{note} "
            f"| {to08} | {median_range([r['ep'] for _, r in found], lambda x: f'{x:.0f}')} "
            f"| {median_range([r['sps'] for _, r in found], lambda x: f'{x:.0f}')} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
