#!/usr/bin/env bash
# A/B study of training settings: every arm of an arms file trained with each of its seeds to
# a sample budget, two trainings at a time on one thread each, then the table of
# scripts/ab_study_table.py (test NR at the scoring point, samples to NR 0.8, training
# episode length, samples/s). Learning is compared in samples: the parallel runs' wall-clock
# does not enter the table.
#
# Usage: scripts/ab-study.sh ARMS_FILE           train what is missing, then print the table
#        scripts/ab-study.sh ARMS_FILE --table   print the table of the runs there
#
# An arms file (data/ab/*.txt) holds one setting per line, '#' starts a comment:
#   config  data/runs/walk.toml     the run file every arm starts from
#   samples 2_100_000               each training's sample budget (train.max_samples)
#   score   2_000_000               the table reads test NR at the first test at or past this
#   seeds   1 2 3                   the seeds every arm trains with
#   runs    runs/ab/screen_walk     where the run folders go (<arm>_s<seed>)
#   arm NAME [KEY=VALUE ...]        an arm: its name and its trainer --set overrides
# A finished run (its last iteration is the last whole one within the budget) is left as it
# is, one with a saved state resumes (`trainer --resume`), any other starts over. The
# trainings run a copy of the trainer, and bash reads this script whole before it starts, so
# a rebuild or an edit meanwhile changes nothing under way.
set -euo pipefail

main() {
  cd "$(dirname "${BASH_SOURCE[0]}")/.."

  usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
  case "${1:-}" in
    -h|--help) usage; exit 0 ;;
    '') usage >&2; exit 2 ;;
  esac
  arms_file=$1
  [ -f "$arms_file" ] || { echo "ab-study: $arms_file: no such file" >&2; exit 2; }

  config='' samples='' score='' runs='' seeds=() arms=()
  lineno=0
  while IFS= read -r line || [ -n "$line" ]; do
    lineno=$((lineno + 1))
    line=${line%%#*}
    read -r -a words <<<"$line"
    [ "${#words[@]}" -gt 0 ] || continue
    key=${words[0]}
    rest=("${words[@]:1}")
    case "$key" in
      config|samples|score|runs)
        [ "${#rest[@]}" -eq 1 ] || { echo "ab-study: $arms_file:$lineno: '$key' takes one value" >&2; exit 2; }
        printf -v "$key" '%s' "${rest[0]}" ;;
      seeds)
        [ "${#rest[@]}" -ge 1 ] || { echo "ab-study: $arms_file:$lineno: 'seeds' takes one or more seeds" >&2; exit 2; }
        seeds=("${rest[@]}") ;;
      arm)
        [ "${#rest[@]}" -ge 1 ] || { echo "ab-study: $arms_file:$lineno: 'arm' takes a name and overrides" >&2; exit 2; }
        case "${rest[0]}" in
          *[!A-Za-z0-9_-]*) echo "ab-study: $arms_file:$lineno: arm name '${rest[0]}' is not [A-Za-z0-9_-]+" >&2; exit 2 ;;
        esac
        for kv in "${rest[@]:1}"; do
          case "$kv" in
            *=*) ;;
            *) echo "ab-study: $arms_file:$lineno: override '$kv' is not KEY=VALUE" >&2; exit 2 ;;
          esac
        done
        arms+=("${rest[*]}") ;;
      *) echo "ab-study: $arms_file:$lineno: unknown setting '$key' (expected config, samples, score, seeds, runs or arm)" >&2; exit 2 ;;
    esac
  done <"$arms_file"
  for need in config samples score runs; do
    [ -n "${!need}" ] || { echo "ab-study: $arms_file: no '$need' line" >&2; exit 2; }
  done
  [ "${#seeds[@]}" -gt 0 ] || { echo "ab-study: $arms_file: no 'seeds' line" >&2; exit 2; }
  [ "${#arms[@]}" -gt 0 ] || { echo "ab-study: $arms_file: no 'arm' line" >&2; exit 2; }
  samples=${samples//_/}
  score=${score//_/}

  table() { python3 scripts/ab_study_table.py "$runs" "$score" "${arms[@]%% *}"; }
  if [ "${2:-}" = "--table" ]; then table; exit 0; fi

  scripts/setup.sh
  cargo build --release --locked -p trainer
  # The trainings run a copy, so that a rebuild meanwhile does not change them.
  mkdir -p "$runs"
  trainer=$runs/.trainer
  cp target/release/trainer "$trainer"

  # Whether a run's metrics reach its budget: its last iteration is the last whole one within
  # it (the iteration's size from the last two rows).
  finished() {
    PYTHONPATH=scripts python3 - "$@" <<'EOF'
import sys
from metrics_jsonl import read_rows
rows = read_rows(sys.argv[1])
step = rows[-1]["samples"] - rows[-2]["samples"] if len(rows) > 1 else 0
sys.exit(0 if step > 0 and rows[-1]["samples"] + step > int(sys.argv[2]) else 1)
EOF
  }

  train() {
    local name=$1 seed=$2
    shift 2
    local run=${name}_s$seed
    local dir=$runs/$run
    if [ -f "$dir/metrics.jsonl" ] && finished "$dir/metrics.jsonl" "$samples"; then
      echo "ab-study: $run is finished"
      return
    fi
    local sets=()
    for kv in "$@"; do sets+=(--set "$kv"); done
    if [ -f "$dir/state/trainer.json" ]; then
      "$trainer" --resume "$dir" >"$dir.log" 2>&1 || true
    else
      rm -rf "$dir"
      "$trainer" "$config" --set "train.seed=$seed" --set train.threads=1 \
        --set train.max_minutes=0 --set "train.max_samples=$samples" \
        --set "train.name=\"$run\"" --set "train.runs_dir=\"$runs\"" "${sets[@]}" \
        >"$dir.log" 2>&1 || true
    fi
    echo "ab-study: $run done ($(tail -n 1 "$dir.log"))"
  }

  running=0
  for seed in "${seeds[@]}"; do
    for arm in "${arms[@]}"; do
      read -r -a words <<<"$arm"
      train "${words[@]:0:1}" "$seed" "${words[@]:1}" &
      running=$((running + 1))
      if [ "$running" -ge 2 ]; then
        wait -n || true
        running=$((running - 1))
      fi
    done
  done
  wait
  table
}

main "$@"
exit
