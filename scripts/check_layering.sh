#!/usr/bin/env bash
# Layering check: fails when a crate pulls in a dependency its layer forbids (ARCHITECTURE.md).
#
#   atomic_write  the one atomic file writer: depends on nothing of the project
#   motion   formats + kinematics: no physics, no learning, no GPU
#   sim      physics: no learning, no GPU
#   policy   checkpoint + plain-Rust inference: no tch, no physics, no GPU
#   runspec  run-file environment sections: no learning, no GPU
#   playback a trained run played (open, evaluate, push test, record): never libtorch, no GPU
#   ppo      learning: no physics, no GPU
#   trainer  the binary: no GPU
#   viewer   the app: never libtorch
#   deepmimic_python  the Python package's native half: simulator and plain-Rust policy only
#            (never libtorch, no GPU)
#   test_data  where the tests find their data: depends on nothing of the project
#   fuzz     the reader fuzzer: the readers only (no learning, no GPU; the trainer's own
#            run.toml reader is fuzzed by a trainer test)
#
# Usage: scripts/check_layering.sh   (from anywhere; exits 1 on a violation)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

# crate: forbidden dependency names (matched against `cargo tree` package names)
rules=(
  "atomic_write:motion sim policy runspec playback ppo trainer viewer rapier3d tch torch-sys wgpu egui eframe"
  "motion:rapier3d tch torch-sys wgpu egui eframe sim runspec playback ppo policy viewer trainer"
  "sim:tch torch-sys wgpu egui eframe runspec playback ppo policy viewer trainer"
  "policy:tch torch-sys rapier3d wgpu egui eframe motion sim ppo viewer trainer"
  "runspec:tch torch-sys wgpu egui eframe ppo policy viewer trainer"
  "playback:tch torch-sys wgpu egui eframe ppo viewer trainer"
  "ppo:rapier3d wgpu egui eframe sim runspec playback viewer trainer"
  "trainer:wgpu egui eframe viewer"
  "viewer:tch torch-sys ppo trainer"
  "deepmimic_python:tch torch-sys wgpu egui eframe ppo viewer trainer"
  "fuzz:tch torch-sys wgpu egui eframe ppo viewer trainer"
  "test_data:motion sim policy runspec playback ppo trainer viewer rapier3d tch torch-sys wgpu egui eframe"
)

members=$(cargo metadata --no-deps --format-version 1 --offline \
  | python3 -c 'import json,sys; print(" ".join(p["name"] for p in json.load(sys.stdin)["packages"]))')

failed=0
for rule in "${rules[@]}"; do
  crate=${rule%%:*}
  forbidden=${rule#*:}
  if ! grep -qw "$crate" <<<"$members"; then
    echo "layering: $crate is not in the workspace yet (skipped)"
    continue
  fi
  deps=$(cargo tree -p "$crate" -e normal --prefix none --offline | awk '{print $1}' | sort -u)
  bad=""
  for f in $forbidden; do
    if grep -qx "$f" <<<"$deps"; then bad="$bad $f"; fi
  done
  if [ -n "$bad" ]; then
    echo "layering: FAIL: $crate depends on:$bad" >&2
    failed=1
  else
    echo "layering: $crate ok ($(wc -l <<<"$deps") packages, none of: $forbidden)"
  fi
done
# Within motion: the core never uses the offline tools (motion::mocap), and a character does
# not use the kinematics built on it (ARCHITECTURE.md, "Crates").
core_uses=$(grep -rn "crate::mocap\|motion::mocap" crates/motion/src --include=*.rs \
  | grep -v "^crates/motion/src/mocap/" | grep -v "^[^:]*:[0-9]*: *//" || true)
if [ -n "$core_uses" ]; then
  echo "layering: FAIL: motion's core uses motion::mocap:" >&2
  echo "$core_uses" >&2
  failed=1
else
  echo "layering: motion's core ok (no use of mocap)"
fi
if grep -n "crate::kinematics\|Kinematics" crates/motion/src/character.rs | grep -v "^[0-9]*: *//"; then
  echo "layering: FAIL: motion::character uses kinematics (a cycle)" >&2
  failed=1
else
  echo "layering: motion::character ok (no use of kinematics)"
fi
exit $failed
