#!/usr/bin/env bash
# The physics-rate study of docs/PERFORMANCE.md ("The physics rate"): the walk
# (data/runs/walk.toml) trained at each rate with three seeds to 4.1 M samples, then the
# table of test NR at 4 M samples (median and range over seeds) and samples to NR 0.8.
#
# Usage: scripts/rate-study.sh [RATE...]     (default: 30 60 90 120)
#   Trainings run two at a time, one thread each (the 2-core machine), into
#   $RATE_STUDY_RUNS (default runs/rate_study)/walk_<rate>hz_s<seed>; a run whose folder
#   has a saved state is resumed (`trainer --resume`), and one whose metrics reach the budget
#   is left as it is (a finished run needs only its config.toml and metrics.jsonl). Learning
#   is compared in samples, so the parallel runs' wall-clock does not enter the table. A
#   120 Hz run takes about 30 minutes beside another on the 2-core machine, lower rates less;
#   the default rates about two hours in all.
#   scripts/rate-study.sh --table   prints the table of the runs there.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

runs=${RATE_STUDY_RUNS:-runs/rate_study}
case "${1:-}" in
  -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
  --table) exec python3 scripts/rate_study_table.py "$runs" ;;
esac
rates=("$@")
[ "${#rates[@]}" -gt 0 ] || rates=(30 60 90 120)
for r in "${rates[@]}"; do
  case "$r" in
    *[!0-9]*|'') echo "rate-study: '$r' is not a whole number of Hz" >&2; exit 2 ;;
  esac
  if [ $((r % 30)) -ne 0 ]; then
    echo "rate-study: $r Hz is not a whole multiple of the 30 Hz control rate" >&2
    exit 2
  fi
done

scripts/setup.sh
cargo build --release --locked -p trainer
trainer=target/release/trainer
mkdir -p "$runs"

train() {
  local hz=$1 seed=$2
  local name=walk_${hz}hz_s$seed
  local dir=$runs/$name
  if [ -f "$dir/metrics.jsonl" ] && python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip().endswith("}")]
sys.exit(0 if rows and rows[-1]["samples"] >= 4_096_000 else 1)' "$dir/metrics.jsonl"; then
    echo "rate-study: $name is finished"
    return
  fi
  if [ -f "$dir/state/trainer.json" ]; then
    "$trainer" --resume "$dir" >"$dir.log" 2>&1
  else
    rm -rf "$dir"
    "$trainer" data/runs/walk.toml --set "sim.sim_hz=$hz" --set "train.seed=$seed" \
      --set train.threads=1 --set train.max_minutes=0 --set train.max_samples=4_100_000 \
      --set "train.name=\"$name\"" --set "train.runs_dir=\"$runs\"" >"$dir.log" 2>&1
  fi
  echo "rate-study: $name done ($(tail -n 1 "$dir.log"))"
}

jobs_list=()
for hz in "${rates[@]}"; do
  for seed in 1 2 3; do
    jobs_list+=("$hz $seed")
  done
done
running=0
for job in "${jobs_list[@]}"; do
  # shellcheck disable=SC2086
  train $job &
  running=$((running + 1))
  if [ "$running" -ge 2 ]; then
    wait -n
    running=$((running - 1))
  fi
done
wait
python3 scripts/rate_study_table.py "$runs"
