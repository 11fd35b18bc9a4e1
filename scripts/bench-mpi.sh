#!/usr/bin/env bash
# Throughput of training over MPI against one process (docs/PERFORMANCE.md §7): the shipped
# walk configuration for ITERS iterations, 1 process × 2 threads and 2 ranks × 1 thread,
# alternated ROUNDS times (the machine is shared: compare within a round). Prints, per run,
# the median samples/s of iterations without a test phase, the update's seconds, the
# seconds in collectives and the bytes handed to them per iteration, then the ratio.
#   scripts/bench-mpi.sh [ITERS] [ROUNDS]      (defaults 12 and 2)
# Needs the MPI build: scripts/setup-mpi.sh; cargo build --release -p trainer --features mpi
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
iters=${1:-12} rounds=${2:-2}
trainer=${TRAINER:-target/release/trainer}
[ -x "$trainer" ] || { echo "bench-mpi: no $trainer (cargo build --release -p trainer --features mpi)" >&2; exit 1; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# 64 envs × 128 steps = 8192 samples per iteration; the first rollout seeds the normaliser.
samples=$(( 8192 * (iters + 1) ))
common=(data/runs/walk.toml --set train.max_minutes=0 --set "train.max_samples=$samples"
        --set train.test_every_iters=1000000 --set train.checkpoint_every_iters=1000000)
summary() {
  python3 - "$1" "$2" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[2] + "/metrics.jsonl")]
rows = [r for r in rows if not r.get("tested")]
med = lambda k: statistics.median(r.get(k, 0) for r in rows)
print(f"bench-mpi: {sys.argv[1]:<22} samples/s {med('samples_per_s'):7.1f}  update {med('secs_update'):.3f} s"
      f"  collectives {med('secs_allreduce'):.3f} s  {med('allreduce_bytes') / 1e6:.2f} MB/iteration"
      f"  ({len(rows)} iterations)")
print(f"RESULT {sys.argv[1]} {med('samples_per_s')}")
PY
}
for r in $(seq "$rounds"); do
  "$trainer" "${common[@]}" --set train.threads=2 --set "train.runs_dir=\"$out/one$r\"" > /dev/null
  summary "1 process x 2 threads" "$out/one$r/walk" | tee -a "$out/results" | grep -v "^RESULT"
  mpirun -n 2 "$trainer" "${common[@]}" --set train.threads=1 --set "train.runs_dir=\"$out/two$r\"" > /dev/null
  summary "2 ranks x 1 thread" "$out/two$r/walk" | tee -a "$out/results" | grep -v "^RESULT"
done
python3 - "$out/results" <<'PY'
import sys
one = [float(l.split()[-1]) for l in open(sys.argv[1]) if l.startswith("RESULT 1 process")]
two = [float(l.split()[-1]) for l in open(sys.argv[1]) if l.startswith("RESULT 2 ranks")]
for i, (a, b) in enumerate(zip(one, two), 1):
    print(f"bench-mpi: round {i}: 2 ranks x 1 thread / 1 process x 2 threads = {b / a:.3f}")
PY
