#!/usr/bin/env bash
# Peer-simulator figures for docs/PERFORMANCE.md: the PyBullet DeepMimic port and MuJoCo on
# the same humanoid, measured with the shared peer scripts (../shared/bench/peers).
#
# Usage: scripts/bench-peers.sh [--quick]
#   Creates .cache/peers-venv (pybullet 3.2.7, mujoco 4.0.1, numpy) unless PEERS_PYTHON names
#   an interpreter that already has them. Prints each script's result lines. Run it right
#   after `cargo bench -p sim`, with nothing else running, so that the figures compare.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
peers=../shared/bench/peers
if [ ! -d "$peers" ]; then
  echo "bench-peers: $peers is absent (the shared material is not beside this checkout)" >&2
  exit 1
fi
py=${PEERS_PYTHON:-}
if [ -z "$py" ]; then
  if [ ! -x .cache/peers-venv/bin/python ]; then
    python3 -m venv .cache/peers-venv
    .cache/peers-venv/bin/pip install --quiet pybullet==3.2.7 mujoco==4.0.1 numpy
  fi
  py=.cache/peers-venv/bin/python
fi
secs=5; reps=3
if [ "${1:-}" = "--quick" ]; then secs=2; reps=1; fi
cd "$peers"
"$py" pybullet_deepmimic_bench.py --mode env --actions zero --seconds "$secs" --reps "$reps"
"$py" pybullet_deepmimic_bench.py --mode env --actions random --seconds "$secs" --reps "$reps"
"$py" pybullet_deepmimic_bench.py --mode physics --hz 240 --seconds "$secs" --reps "$reps"
for hz in 1200 600 240; do
  "$py" mujoco_humanoid_bench.py --hz "$hz" --seconds "$secs" --reps "$reps"
done
"$py" mujoco_humanoid_bench.py --mode track --hz 1200
