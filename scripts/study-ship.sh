#!/usr/bin/env bash
# Copies what a study row ships from a run folder into data/study/<row>: config.toml,
# metrics.jsonl, checkpoints/latest.safetensors, the checkpoints kept at the study's sample
# counts (checkpoints/samples_*.safetensors), checkpoints/best.safetensors when there is one
# (the highest return of the training's own test phases, whose start times differ from
# eval's; a second policy to look at, not the row's), and eval.json (`trainer eval --json`
# of latest, 32 episodes, seed 12345). The copy is a run folder that `trainer eval` and the
# viewer read. Each SEED_RUN_DIR (another seed of the same row) adds its config.toml,
# metrics.jsonl and eval.json under DEST_DIR/seeds/<its train.seed>/. A run folder's eval
# is taken from RUN_DIR.eval.json beside it when that file is newer than the folder's
# latest checkpoint (scripts/study.sh writes it, with the same eval command, to pick the
# median seed), else evaluated here.
#
# Usage: scripts/study-ship.sh RUN_DIR DEST_DIR [SEED_RUN_DIR...]
# Environment: TRAINER, a trainer binary to evaluate with (default: `cargo run --release`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
[ "$#" -ge 2 ] || { echo "usage: scripts/study-ship.sh RUN_DIR DEST_DIR [SEED_RUN_DIR...]" >&2; exit 2; }
src=$1 dest=$2
shift 2
for run in "$src" "$@"; do
  for f in config.toml metrics.jsonl checkpoints/latest.safetensors; do
    [ -f "$run/$f" ] || { echo "study-ship: $run/$f is missing (is $run a finished run folder?)" >&2; exit 1; }
  done
done
mkdir -p "$(dirname "$dest")"
# Beside the destination (a rename within one file system); a hidden name, so that nothing
# takes a half-written copy for a row.
tmp=$(mktemp -d "$(dirname "$dest")/.$(basename "$dest").tmp.XXXXXX")
chmod 755 "$tmp"
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/checkpoints"
cp "$src/config.toml" "$src/metrics.jsonl" "$tmp/"
cp "$src/checkpoints/latest.safetensors" "$tmp/checkpoints/"
for f in "$src"/checkpoints/samples_*.safetensors "$src"/checkpoints/best.safetensors; do
  [ -e "$f" ] && cp "$f" "$tmp/checkpoints/"
done
if [ -n "${TRAINER:-}" ]; then
  eval_cmd=("$TRAINER")
else
  eval_cmd=(cargo run --release --locked --quiet -p trainer --)
fi
# The eval of run folder $1 into file $2: its cached RUN_DIR.eval.json when that is newer
# than the checkpoint it evaluates, else `trainer eval`.
eval_into() {
  local run=${1%/} out=$2
  if [ -s "$run.eval.json" ] && [ "$run.eval.json" -nt "$run/checkpoints/latest.safetensors" ]; then
    cp "$run.eval.json" "$out"
  else
    "${eval_cmd[@]}" eval "$run" --json --episodes 32 --seed 12345 > "$out"
  fi
}
eval_into "$src" "$tmp/eval.json"
for run in "$@"; do
  seed=$(sed -n 's/^seed = \([0-9]*\)$/\1/p' "$run/config.toml" | head -n 1)
  [ -n "$seed" ] || { echo "study-ship: $run/config.toml has no [train] seed" >&2; exit 1; }
  mkdir -p "$tmp/seeds/$seed"
  cp "$run/config.toml" "$run/metrics.jsonl" "$tmp/seeds/$seed/"
  eval_into "$run" "$tmp/seeds/$seed/eval.json"
done
rm -rf "$dest"
mv "$tmp" "$dest"
trap - EXIT
echo "study-ship: $dest ($(du -sh "$dest" | cut -f1)); normalized return $(grep -o '"normalized_return": [0-9.]*' "$dest/eval.json" | cut -d' ' -f2)"
