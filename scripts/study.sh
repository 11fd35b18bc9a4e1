#!/usr/bin/env bash
# Reproduces the study of docs/STUDY.md: trains each row with its seeds, evaluates them,
# ships the median seed to data/study/<row> (the other seeds' config, metrics and eval to
# data/study/<row>/seeds/<seed>/), and checks the bars.
#
# Usage: scripts/study.sh ROW...           train, evaluate and ship these rows
#        scripts/study.sh all              the four Table 1 rows and the repaired jump hop
#        scripts/study.sh ROW --seed N     one seed of one row only (trains runs/ROW_sN)
#        scripts/study.sh --check          evaluate every shipped row and suite skill, print
#                                          Table 1 and the suite table, exit 0 only if every
#                                          bar is met (needs only the release trainer)
#        scripts/study.sh --figures        render the figures from data/study
#   ROW: walk run run_heavy_left_hip jump_hop (seeds 1 2 3), jump_hop_repaired and run_paper
#   (seed 1; run_paper, DeepMimic's own settings, is a documented extra row outside `all`).
#   Each seed trains data/runs/<row>.toml with `train.seed` set into runs/<row>_s<seed>/ with
#   the trainer's progress bar; a folder with a saved state is resumed (`trainer --resume`),
#   so an interrupted study goes on where it stopped, and a finished seed is left as it is; a
#   seed that stopped short of its budget (the trainer saves and exits 0 on a signal) stops
#   the script before anything is shipped.
#   The seeds train one after another with the CPU to themselves (their wall-clock is the
#   table's). The bars and caps are in scripts/study_table.py. The whole study takes most of
#   a day on a 2-core machine.
# Environment: STUDY_RUNS (default runs) is where the run folders go.
set -euo pipefail

main() {
  cd "$(dirname "${BASH_SOURCE[0]}")/.."
  local table=(walk run run_heavy_left_hip jump_hop)
  local every=("${table[@]}" jump_hop_repaired run_paper)
  local runs=${STUDY_RUNS:-runs}
  local trainer=target/release/trainer
  case "${1:-}" in
    -h|--help|'')
      awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"
      [ -n "${1:-}" ] || exit 2
      exit 0 ;;
    --figures) exec scripts/study-figures.sh ;;
    --check)
      [ -x "$trainer" ] || { echo "study: $trainer is missing: run \`cargo build --release -p trainer\` first" >&2; exit 2; }
      exec python3 scripts/study_table.py --check "$trainer" ;;
  esac
  local rows=() only_seed=''
  while [ "$#" -gt 0 ]; do
    case "$1" in
      all) rows+=("${table[@]}" jump_hop_repaired) ;;
      --seed)
        [ "$#" -ge 2 ] || { echo "study: --seed needs a number" >&2; exit 2; }
        case "$2" in *[!0-9]*|'') echo "study: --seed '$2' is not a whole number" >&2; exit 2 ;; esac
        only_seed=$2
        shift ;;
      *)
        case " ${every[*]} " in
          *" $1 "*) rows+=("$1") ;;
          *) echo "study: unknown row '$1' (rows: ${every[*]}, or all)" >&2; exit 2 ;;
        esac ;;
    esac
    shift
  done
  [ "${#rows[@]}" -gt 0 ] || { echo "study: no row given (rows: ${every[*]}, or all)" >&2; exit 2; }
  if [ -n "$only_seed" ] && [ "${#rows[@]}" -ne 1 ]; then
    echo "study: --seed takes one row" >&2
    exit 2
  fi
  # The trainer saves and exits 0 on Ctrl-C: stop here then, instead of shipping a
  # half-trained row and starting the next.
  trap 'echo "study: interrupted; run the same command again to continue" >&2; exit 130' INT

  scripts/setup.sh
  cargo build --release --locked -p trainer -p viewer
  mkdir -p "$runs"
  local i=0 row
  for row in "${rows[@]}"; do
    i=$((i + 1))
    local seeds=(1)
    case " ${table[*]} " in *" $row "*) seeds=(1 2 3) ;; esac
    [ -z "$only_seed" ] || seeds=("$only_seed")
    echo "== study: row $i of ${#rows[@]}: $row, seeds ${seeds[*]} (data/runs/$row.toml -> $runs/${row}_s<seed>)"
    local seed
    for seed in "${seeds[@]}"; do
      train_seed "$row" "$seed"
      reached_budget "$runs/${row}_s$seed"
    done
    [ -z "$only_seed" ] || continue
    ship_median "$row" "${seeds[@]}"
  done
  echo "== study: Table 1 (docs/STUDY.md) from data/study:"
  python3 scripts/study_table.py
}

# Trains one seed of a row into $runs/<row>_s<seed> (resumed when it has a saved state).
train_seed() {
  local row=$1 seed=$2
  local name=${row}_s$seed
  local dir=$runs/$name
  local budget=()
  if [ "$row" = run_paper ]; then
    # DeepMimic's settings get the wall-clock the fast run row took (its metrics' last line).
    if [ -f data/study/run/metrics.jsonl ]; then
      local minutes
      minutes=$(tail -n 1 data/study/run/metrics.jsonl | python3 -c 'import json, sys; print(round(json.load(sys.stdin)["wall_secs"] / 60, 1))')
      echo "study: run_paper trains for $minutes minutes, the run row's wall-clock"
      budget=(--set "train.max_minutes=$minutes")
    else
      echo "study: data/study/run is not there yet: run_paper keeps the max_minutes of data/runs/run_paper.toml" >&2
    fi
  fi
  if [ -f "$dir/state/agent.pt" ]; then
    "$trainer" --resume "$dir"
  else
    # Stopped before its first save (iteration 10), or new: start it (again).
    rm -rf "$dir"
    "$trainer" "data/runs/$row.toml" "${budget[@]}" --set "train.seed=$seed" \
      --set "train.name=\"$name\"" --set "train.runs_dir=\"$runs\""
  fi
}

# Exits 1 unless the run's metrics reach its budget (its last iteration is the last whole
# one within `train.max_samples`, or within `train.max_minutes` where that is set): a trainer
# stopped by a signal saves and exits 0, and a row is shipped only from seeds trained to the
# end.
reached_budget() {
  python3 scripts/reached_budget.py "$1" study || exit 1
}

# Evaluates every seed of a row, ships the median one (by NR) to data/study/<row> and the
# others' files to data/study/<row>/seeds/<seed>/.
ship_median() {
  local row=$1
  shift
  local seed dirs=()
  for seed in "$@"; do
    dirs+=("$runs/${row}_s$seed")
    "$trainer" eval "$runs/${row}_s$seed" --json --episodes 32 --seed 12345 >"$runs/${row}_s$seed.eval.json"
  done
  local median
  median=$(python3 - "${dirs[@]}" <<'EOF'
import json, sys
nrs = sorted((json.load(open(d + ".eval.json"))["normalized_return"], d) for d in sys.argv[1:])
print(nrs[(len(nrs) - 1) // 2][1])
EOF
)
  local others=()
  for d in "${dirs[@]}"; do [ "$d" = "$median" ] || others+=("$d"); done
  echo "study: $row ships $median, the median seed by NR"
  TRAINER=$trainer scripts/study-ship.sh "$median" "data/study/$row" "${others[@]}"
}

main "$@"
exit
