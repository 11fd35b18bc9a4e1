#!/usr/bin/env bash
# Scripted check of the real window: starts the viewer under Xvfb (software Vulkan or GL),
# takes a screenshot of the X screen after a few seconds, and finds the character in it.
#   scripts/check-viewer-window.sh [TARGET] [SHOT.png]
# TARGET: a run folder or checkpoint (default: the walk clip, played back). The viewer closes
# itself after 20 s and prints its frame statistics (ms per frame, real-time factor).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
target=${1:-}
shot=${2:-target/viewer-window.png}
scripts/setup-viewer.sh
cargo build --release --locked -p viewer --bin viewer --example find_character
if [ -z "$target" ]; then
  args=(--motion data/motions/humanoid3d_walk.txt)
else
  args=("$target")
fi
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
mkdir -p "$(dirname "$shot")"
rm -f "$shot"
xvfb-run -a -s "-screen 0 1280x720x24" bash -c '
  target/release/viewer "$@" --exit-after 20 &
  pid=$!
  sleep 12
  import -window root "'"$shot"'"
  wait $pid' _ "${args[@]}"
target/release/examples/find_character "$shot"
