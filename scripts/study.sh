#!/usr/bin/env bash
# Reproduces the study of docs/STUDY.md: trains each row, evaluates it, ships its run folder
# to data/study/<row>, and renders the figures.
#
# Usage: scripts/study.sh [ROW...]
#   ROW: walk run run_heavy_left_hip jump_hop jump_hop_repaired run_paper (default: all six,
#   in this order).
#   Each row trains data/runs/<row>.toml into runs/<row>/ with the trainer's progress bar; a
#   row whose folder exists is resumed (`trainer --resume`), so an interrupted study goes
#   on where it stopped, and a finished row only re-evaluates and re-ships. On the 2-core
#   development machine a row takes one to three hours (each row's wall-clock as trained
#   there is in docs/STUDY.md, Table 1); the whole study most of a day.
#   scripts/study.sh --figures   renders the figures from data/study only.
# Environment: STUDY_RUNS (default runs) is where the run folders go.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

all=(walk run run_heavy_left_hip jump_hop jump_hop_repaired run_paper)
runs=${STUDY_RUNS:-runs}
case "${1:-}" in
  -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
  --figures) exec scripts/study-figures.sh ;;
esac
rows=("$@")
[ "${#rows[@]}" -gt 0 ] || rows=("${all[@]}")
for row in "${rows[@]}"; do
  case " ${all[*]} " in
    *" $row "*) ;;
    *) echo "study: unknown row '$row' (rows: ${all[*]})" >&2; exit 2 ;;
  esac
done
# The trainer saves and exits 0 on Ctrl-C: stop here then, instead of shipping a half-trained
# row and starting the next.
trap 'echo "study: interrupted; run the same command again to continue" >&2; exit 130' INT

scripts/setup.sh
cargo build --release --locked -p trainer -p viewer
trainer=target/release/trainer

i=0
for row in "${rows[@]}"; do
  i=$((i + 1))
  echo "== study: row $i of ${#rows[@]}: $row (data/runs/$row.toml -> $runs/$row)"
  budget=()
  if [ "$row" = run_paper ]; then
    # DeepMimic's settings get the wall-clock the fast run row took (its metrics' last line).
    if [ -f data/study/run/metrics.jsonl ]; then
      minutes=$(tail -n 1 data/study/run/metrics.jsonl | python3 -c 'import json, sys; print(round(json.load(sys.stdin)["wall_secs"] / 60, 1))')
      echo "study: run_paper trains for $minutes minutes, the run row's wall-clock"
      budget=(--set "train.max_minutes=$minutes")
    else
      echo "study: data/study/run is not there yet: run_paper keeps the max_minutes of data/runs/run_paper.toml" >&2
    fi
  fi
  if [ -f "$runs/$row/config.toml" ]; then
    if [ -f "$runs/$row/state/trainer.json" ]; then
      "$trainer" --resume "$runs/$row"
    else
      # Stopped before its first save (iteration 10): nothing to resume, start it again.
      rm -rf "$runs/$row"
      "$trainer" "data/runs/$row.toml" "${budget[@]}" --set "train.runs_dir=\"$runs\""
    fi
  else
    "$trainer" "data/runs/$row.toml" "${budget[@]}" --set "train.runs_dir=\"$runs\""
  fi
  scripts/study-ship.sh "$runs/$row" "data/study/$row"
done
scripts/study-figures.sh
echo "== study: done; Table 1 (docs/STUDY.md) from data/study:"
python3 scripts/study_table.py
