#!/usr/bin/env python3
"""docs/STUDY.md's Table 1 and suite table from the shipped folders, and the study's bars.

For each Table 1 row (data/study/ROW) and suite skill (data/suite/SKILL): the study's samples
and NR; ours: samples and wall-clock of the shipped checkpoint (the last line of
metrics.jsonl), NR of `trainer eval` (32 episodes, seed 12345) as median (min-max) over the
seeds (the shipped folder's eval.json and data/study/ROW/seeds/N/eval.json), the shipped
seed's NR and falls, the samples and wall-clock at which the shipped training's own test
phase first reached the study's NR, success rate, MPJPE, and whether the row meets its bar:
median NR at least the bar, `samples` of checkpoints/latest.safetensors at most the cap, and
the shipped seed the median one (for the repaired jump hop also the flight, the peak root
height and no falls). A row not shipped yet is listed as such, or, when its run is committed
in progress (runs-in-progress/ROW), as in training with its samples so far.

Usage: scripts/study_table.py                  the tables from the shipped eval.json files
       scripts/study_table.py --check TRAINER  evaluates every shipped folder with TRAINER
                                               (`trainer eval DIR --json`), prints the tables
                                               and exits 0 only if every bar is met
       scripts/study_table.py --bars           one line per Table 1 row and suite skill:
                                               NAME FOLDER BAR (scripts/study-figures.sh
                                               draws their learning curves)
"""
import json
import re
import statistics
import struct
import subprocess
import sys
from pathlib import Path

from metrics_jsonl import read_rows

ROOT = Path(__file__).resolve().parent.parent
# Trainings that span stops, committed so that they resume (runs-in-progress/README.md).
IN_PROGRESS = ROOT / "runs-in-progress"
EVAL_ARGS = ["--json", "--episodes", "32", "--seed", "12345"]

# Table 1: (row, label, the study's samples, the study's NR, the bar, the sample cap).
# The bar is the study's NR + 0.03 (the walk, not in the study: 0.93); the cap a quarter of
# the study's samples (the walk: the run's).
ROWS = [
    ("walk", "walk", None, None, 0.93, 15_000_000),
    ("run", "run", 60.1e6, 0.915, 0.945, 15_025_000),
    ("run_heavy_left_hip", "run, heavy left hip", 40.3e6, 0.783, 0.813, 10_075_000),
    ("jump_hop", "jump hop", 30e6, 0.620, 0.650, 7_510_000),
    ("jump_hop_repaired", "jump hop, repaired clip (beyond the study)", None, None, 0.70, 7_510_000),
]
# Documented extra rows: listed, no bar.
EXTRA_ROWS = [
    ("run_paper", "run, DeepMimic's settings (budget-limited)", 60.1e6, 0.915),
]
# The repaired jump hop must really hop: flight per cycle, peak root height, no falls.
HOP_BARS = {"flight_secs_per_cycle": 0.15, "peak_root_height_m": 0.15}
# The suite: (skill, DeepMimic paper Table 2's NR and samples where it reports the skill,
# the bar, the sample cap).
SUITE = [
    ("backflip", 0.729, 72e6, 0.729, 18_000_000),
    ("crawl", 0.932, 68e6, 0.932, 17_000_000),
    ("jump", 0.947, 86e6, 0.947, 21_500_000),
    ("kick", None, None, 0.80, 15_000_000),
    ("punch", None, None, 0.80, 15_000_000),
    ("roll", None, None, 0.80, 15_000_000),
    ("spin", None, None, 0.80, 15_000_000),
    ("dance_a", None, None, 0.80, 15_000_000),
    ("humanoid_cmu_walk", None, None, 0.80, 10_000_000),
]
# Suite rows that are not DeepMimic's skills on its humanoid: their run name (the folder under
# runs/ and runs-in-progress/) and the command that trains them.
SUITE_OWN = {
    "humanoid_cmu_walk": ("humanoid_cmu_walk",
                          "`cargo run --release -p trainer -- data/runs/humanoid_cmu_walk.toml`"),
}


def millions(n):
    return f"{n / 1e6:.2f} M"


def minutes(secs):
    return f"{secs / 60:.0f} min" if secs >= 600 else f"{secs / 60:.1f} min"


def checkpoint_samples(path):
    """`samples` from a policy checkpoint's safetensors metadata."""
    with open(path, "rb") as f:
        (n,) = struct.unpack("<Q", f.read(8))
        header = json.loads(f.read(n))
    return int(header["__metadata__"]["samples"])


def in_progress(name):
    """'in training (...)' for a run committed in progress, else 'not yet trained'."""
    folder = IN_PROGRESS / name
    metrics = folder / "metrics.jsonl"
    if not metrics.is_file():
        return "not yet trained"
    lines = read_rows(metrics)
    config = folder / "config.toml"
    text = config.read_text() if config.is_file() else ""
    budget = re.search(r"^max_samples = (\d+)", text, re.M)
    of = f" of {millions(int(budget.group(1)))}" if budget else ""
    tests = [l for l in lines if l.get("tested") and l.get("normalized_return") is not None]
    test = f", last test NR {tests[-1]['normalized_return']:.3f}" if tests else ""
    done = millions(lines[-1]["samples"]) if lines else "0 M"
    return f"in training (runs-in-progress/{name}: {done}{of} samples{test})"


class Folder:
    """A shipped row or skill: its shipped eval (fresh under --check) and its seeds' evals."""

    def __init__(self, folder, trainer):
        self.folder = folder
        if trainer:
            out = subprocess.run([trainer, "eval", str(folder)] + EVAL_ARGS,
                                 capture_output=True, text=True, check=False)
            if out.returncode != 0:
                raise SystemExit(f"study_table: `trainer eval {folder}` failed: {out.stderr.strip()}")
            self.eval = json.loads(out.stdout)
        else:
            self.eval = json.loads((folder / "eval.json").read_text())
        self.seed_evals = [json.loads(p.read_text()) for p in sorted(folder.glob("seeds/*/eval.json"))]
        self.lines = read_rows(folder / "metrics.jsonl")
        self.samples = checkpoint_samples(folder / "checkpoints" / "latest.safetensors")

    def nrs(self):
        return [self.eval["normalized_return"]] + [e["normalized_return"] for e in self.seed_evals]

    def nr_column(self):
        nrs = self.nrs()
        if len(nrs) == 1:
            return f"{nrs[0]:.3f} (1 seed)"
        return f"{statistics.median(nrs):.3f} ({min(nrs):.3f}-{max(nrs):.3f}, {len(nrs)} seeds)"

    def first_at(self, target):
        if target is None:
            return "-"
        first = next((l for l in self.lines if l.get("tested")
                      and (l.get("normalized_return") or 0) >= target), None)
        return f"{millions(first['samples'])}, {minutes(first['wall_secs'])}" if first else "not reached"

    def failures(self, bar, cap):
        """What keeps the folder from its bar (empty when it meets it)."""
        why = []
        nrs = self.nrs()
        median = statistics.median(nrs)
        if median < bar:
            why.append(f"median NR {median:.3f} < {bar}")
        if len(nrs) > 1 and abs(self.eval["normalized_return"] - median) > 1e-12:
            why.append("the shipped seed is not the median")
        if self.samples > cap:
            why.append(f"{self.samples} samples > {cap}")
        return why

    def cells(self):
        ev, last = self.eval, self.lines[-1]
        falls = f"{ev['falls']} {'fall' if ev['falls'] == 1 else 'falls'} of {ev['episodes']}"
        return (f"{millions(self.samples)}, {minutes(last['wall_secs'])}", self.nr_column(),
                f"{ev['normalized_return']:.3f} ({falls})", f"{ev['success_rate']:.3f}",
                f"{ev['mpjpe_mm']:.1f} / {ev['mpjpe_local_mm']:.1f}")


def main():
    args = sys.argv[1:]
    trainer = None
    if args == ["--bars"]:
        for row, _, _, _, bar, _ in ROWS:
            print(row, f"data/study/{row}", bar)
        for skill, _, _, bar, _ in SUITE:
            print(skill, f"data/suite/{skill}", bar)
        return 0
    if args[:1] == ["--check"]:
        if len(args) != 2:
            print(__doc__.strip(), file=sys.stderr)
            return 2
        trainer = args[1]
    elif args:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    study, suite = ROOT / "data" / "study", ROOT / "data" / "suite"
    unmet = []

    print("| row | study: samples, NR | ours: samples, wall-clock | NR, median (range) over seeds "
          "| shipped seed: NR (falls) | first at the study's NR | success | MPJPE global / "
          "root-relative (mm) | bar | command |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for row, label, s_samples, s_nr, bar, cap in ROWS + [r + (None, None) for r in EXTRA_ROWS]:
        study_col = f"{s_samples / 1e6:.1f} M, {s_nr:.3f}" if s_nr else "(not in the study)"
        cmd = f"`scripts/study.sh {row}`"
        bar_col = f"NR ≥ {bar} within {millions(cap)}" if bar else "(extra row)"
        if row == "jump_hop_repaired":
            bar_col += ", flight ≥ 0.15 s a cycle, peak ≥ 0.15 m, no falls"
        if not (study / row / "eval.json").is_file():
            print(f"| {label} | {study_col} | {in_progress(row)} | | | | | | {bar_col} | {cmd} |")
            if bar:
                unmet.append(f"{row}: not shipped")
            continue
        f = Folder(study / row, trainer)
        why = f.failures(bar, cap) if bar else []
        if row == "jump_hop_repaired":
            for key, least in HOP_BARS.items():
                v = f.eval.get(key)
                if v is None:
                    why.append(f"no {key} in the eval report")
                elif v < least:
                    why.append(f"{key} {v:.3f} < {least}")
            if f.eval["falls"] != 0:
                why.append(f"{f.eval['falls']} falls")
        if bar:
            bar_col += ": met" if not why else ": **not met** (" + "; ".join(why) + ")"
            unmet += [f"{row}: {w}" for w in why]
        samples, nr, shipped, success, mpjpe = f.cells()
        print(f"| {label} | {study_col} | {samples} | {nr} | **{shipped}** | {f.first_at(s_nr or bar)} "
              f"| {success} | {mpjpe} | {bar_col} | {cmd} |")

    print()
    print("| skill | DeepMimic paper: NR, samples | ours: samples, wall-clock | NR, median (range) over seeds "
          "| shipped: NR (falls) | success | MPJPE global / root-relative (mm) | bar | command |")
    print("|---|---|---|---|---|---|---|---|---|")
    for skill, p_nr, p_samples, bar, cap in SUITE:
        run_name, cmd = SUITE_OWN.get(skill, ("suite_" + skill, f"`scripts/suite.sh {skill}`"))
        if skill in SUITE_OWN:
            paper = "(not in DeepMimic)"
        else:
            paper = f"{p_nr:.3f}, {p_samples / 1e6:.0f} M" if p_nr else "(not reported)"
        bar_col = f"NR ≥ {bar} within {millions(cap)}"
        if not (suite / skill / "eval.json").is_file():
            print(f"| {skill} | {paper} | {in_progress(run_name)} | | | | | {bar_col} | {cmd} |")
            unmet.append(f"{skill}: not shipped")
            continue
        f = Folder(suite / skill, trainer)
        why = f.failures(bar, cap)
        bar_col += ": met" if not why else ": **not met** (" + "; ".join(why) + ")"
        unmet += [f"{skill}: {w}" for w in why]
        samples, nr, shipped, success, mpjpe = f.cells()
        print(f"| {skill} | {paper} | {samples} | {nr} | **{shipped}** | {success} | {mpjpe} | {bar_col} | {cmd} |")

    if trainer:
        print()
        if unmet:
            print(f"study: {len(unmet)} bar(s) not met:")
            for u in unmet:
                print(f"  {u}")
            return 1
        print("study: every bar is met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
