#!/usr/bin/env python3
"""Prints docs/STUDY.md's Table 1 (markdown) from the shipped rows in data/study.

For each row: the study's samples and NR; ours: samples and wall-clock of the shipped
checkpoint (the last line of metrics.jsonl), NR of `trainer eval` (eval.json: 32 episodes,
seed 12345), the samples and wall-clock at which the training's own test phase first
reached the study's NR (the walk: 0.9), success rate and MPJPE. A row not shipped yet is
listed as such, or, when its run is committed in progress (runs-in-progress/ROW),
as in training with its samples so far, its budget and its last test.

Usage: scripts/study_table.py [STUDY_DIR]   (default data/study)
"""
import json
import re
import sys
from pathlib import Path

# Trainings that span stops, committed so that they resume (runs-in-progress/README.md).
IN_PROGRESS = Path(__file__).resolve().parent.parent / "runs-in-progress"

# (row, label, the study's samples, the study's NR or the row's bar)
ROWS = [
    ("walk", "walk", None, 0.9),
    ("run", "run", 60.1e6, 0.915),
    ("run_heavy_left_hip", "run, heavy left hip", 40.3e6, 0.783),
    ("jump_hop", "jump hop", 30e6, 0.620),
    ("jump_hop_repaired", "jump hop, repaired clip (beyond the study)", None, 0.620),
    ("run_paper", "run, DeepMimic's settings (budget-limited)", 60.1e6, 0.915),
]


def millions(n):
    return f"{n / 1e6:.2f} M"


def minutes(secs):
    return f"{secs / 60:.0f} min" if secs >= 600 else f"{secs / 60:.1f} min"


def in_progress(folder):
    """'in training (...)' for a run committed in progress, else 'not yet trained'."""
    metrics = folder / "metrics.jsonl"
    if not metrics.is_file():
        return "not yet trained"
    lines = [json.loads(l) for l in metrics.read_text().splitlines() if l]
    config = folder / "config.toml"
    text = config.read_text() if config.is_file() else ""
    budget = re.search(r"^max_samples = (\d+)", text, re.M)
    of = f" of {millions(int(budget.group(1)))}" if budget else ""
    nr = lines[-1].get("normalized_return") if lines else None
    test = f", last test NR {nr:.3f}" if nr is not None else ""
    done = millions(lines[-1]["samples"]) if lines else "0 M"
    return f"in training ({folder.as_posix()}: {done}{of} samples{test})"


def row_line(study, row, label, study_samples, target):
    folder = study / row
    study_col = (
        f"{study_samples / 1e6:.1f} M, {target:.3f}"
        if study_samples
        else f"(not in the study; bar {target})"
    )
    cmd = f"`scripts/study.sh {row}`"
    if not (folder / "eval.json").is_file():
        return f"| {label} | {study_col} | {in_progress(IN_PROGRESS / row)} | | | | | {cmd} |"
    ev = json.loads((folder / "eval.json").read_text())
    lines = [json.loads(l) for l in (folder / "metrics.jsonl").read_text().splitlines() if l]
    last = lines[-1]
    first = next(
        (l for l in lines if l.get("tested") and (l.get("normalized_return") or 0) >= target),
        None,
    )
    first_col = (
        f"{millions(first['samples'])}, {minutes(first['wall_secs'])}" if first else "not reached"
    )
    return (
        f"| {label} | {study_col} | {millions(last['samples'])}, {minutes(last['wall_secs'])} "
        f"| **{ev['normalized_return']:.3f}** ({ev['falls']} {'fall' if ev['falls'] == 1 else 'falls'} of {ev['episodes']}) "
        f"| {first_col} | {ev['success_rate']:.3f} "
        f"| {ev['mpjpe_mm']:.1f} / {ev['mpjpe_local_mm']:.1f} | {cmd} |"
    )


def main():
    study = Path(sys.argv[1] if len(sys.argv) > 1 else "data/study")
    print(
        "| row | study: samples, NR | ours: samples, wall-clock | ours: NR (`trainer eval`) "
        "| first at the study's NR | success | MPJPE global / root-relative (mm) | command |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for r in ROWS:
        print(row_line(study, *r))


if __name__ == "__main__":
    main()
