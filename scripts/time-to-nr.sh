#!/usr/bin/env bash
# How long a run file takes to reach a test NR, per seed, with the machine to itself: each
# seed trains alone on every core (the README's command with `train.seed` set) and is stopped
# (Ctrl-C: the trainer saves and exits) at its first test with a normalized return at or
# above NR; then the table of seed, that test's NR, samples, `wall_secs` (test phases
# included) and median samples/s. docs/PERFORMANCE.md §9 and §10 quote it.
#
# Usage: scripts/time-to-nr.sh CONFIG NR SEED...
#   e.g. scripts/time-to-nr.sh data/runs/walk.toml 0.8 1 2 3
#   Runs go to $TIME_TO_NR_RUNS (default runs/time_to_nr)/<config name>_s<seed>; a seed
#   whose folder already shows a test at or above NR is only read. Run it on an otherwise
#   idle machine: the wall-clock is the point.
#   scripts/time-to-nr.sh --table CONFIG NR SEED...   prints the table of the runs there.
set -euo pipefail

main() {
  cd "$(dirname "${BASH_SOURCE[0]}")/.."
  local table_only=''
  case "${1:-}" in
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    --table) table_only=1; shift ;;
  esac
  [ "$#" -ge 3 ] || { echo "usage: scripts/time-to-nr.sh [--table] CONFIG NR SEED..." >&2; exit 2; }
  local config=$1 nr=$2
  shift 2
  [ -f "$config" ] || { echo "time-to-nr: $config: no such file" >&2; exit 2; }
  python3 -c 'import sys; v = float(sys.argv[1]); sys.exit(0 if 0 < v <= 1 else 1)' "$nr" 2>/dev/null \
    || { echo "time-to-nr: NR '$nr' is not a number in (0, 1]" >&2; exit 2; }
  local seed
  for seed in "$@"; do
    case "$seed" in *[!0-9]*|'') echo "time-to-nr: seed '$seed' is not a whole number" >&2; exit 2 ;; esac
  done
  local runs=${TIME_TO_NR_RUNS:-runs/time_to_nr}
  local name
  name=$(basename "$config" .toml)
  if [ -z "$table_only" ]; then
    scripts/setup.sh
    cargo build --release --locked -p trainer
    mkdir -p "$runs"
    for seed in "$@"; do
      train_until "$config" "$nr" "$runs/${name}_s$seed" "$seed"
    done
  fi
  PYTHONPATH=scripts python3 - "$nr" "$runs" "$name" "$@" <<'EOF'
import statistics, sys
from metrics_jsonl import first_test_at_least, read_rows, untested_after_first
nr, runs, name, seeds = float(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4:]
print(f"| seed | first test NR >= {nr} | samples | wall_secs, test phases included | samples/s, median over the run |")
print("|---|---|---|---|---|")
walls = []
for s in seeds:
    path = f"{runs}/{name}_s{s}/metrics.jsonl"
    try:
        rows = read_rows(path)
    except OSError:
        print(f"| {s} | (no run) | | | |")
        continue
    hit = first_test_at_least(rows, nr)
    sps = [r["samples_per_s"] for r in untested_after_first(rows)]
    med = f"{statistics.median(sps):.0f}" if sps else "-"
    if hit is None:
        print(f"| {s} | not reached by {rows[-1]['samples'] / 1e6:.2f} M | | | {med} |")
        continue
    walls.append(hit["wall_secs"])
    print(f"| {s} | {hit['normalized_return']:.3f} | {hit['samples'] / 1e6:.2f} M | "
          f"{hit['wall_secs']:.0f} s ({hit['wall_secs'] / 60:.1f} min) | {med} |")
if walls:
    print(f"\nmedian over the seeds that reached it: {statistics.median(walls) / 60:.1f} min ({len(walls)} of {len(seeds)})")
EOF
}

# Trains one seed into DIR and stops it at its first test NR >= NR (or at its budget).
train_until() {
  local config=$1 nr=$2 dir=$3 seed=$4
  if [ -f "$dir/metrics.jsonl" ] && reached "$dir/metrics.jsonl" "$nr"; then
    echo "time-to-nr: $dir already reached $nr"
    return
  fi
  rm -rf "$dir"
  target/release/trainer "$config" --set "train.seed=$seed" \
    --set "train.name=\"$(basename "$dir")\"" --set "train.runs_dir=\"$(dirname "$dir")\"" &
  local pid=$!
  while kill -0 "$pid" 2>/dev/null; do
    sleep 2
    if [ -f "$dir/metrics.jsonl" ] && reached "$dir/metrics.jsonl" "$nr"; then
      kill -INT "$pid"
      break
    fi
  done
  wait "$pid" || true
}

# Whether a metrics.jsonl has a test at or above NR.
reached() {
  PYTHONPATH=scripts python3 - "$1" "$2" <<'EOF'
import sys
from metrics_jsonl import first_test_at_least, read_rows
sys.exit(0 if first_test_at_least(read_rows(sys.argv[1]), float(sys.argv[2])) else 1)
EOF
}

main "$@"
exit
