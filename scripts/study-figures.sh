#!/usr/bin/env bash
# Renders the study's figures (docs/STUDY.md) from the shipped run folders in data/study
# with the viewer's headless mode, and the learning curves with `trainer plot`, into
# docs/study/. Each figure is one command, printed before it runs; a figure whose run
# folder is not there yet is skipped with a note.
#
# Usage: scripts/study-figures.sh [FIGURE...]
#   FIGURE: fig2 fig3 fig4 fig5 fig6 fig7 fig8 walk curves (default: all)
#   fig2, fig3  the run row at 2.2 M samples and at the end: a grid of side-view snapshots,
#               8 evenly spaced over each clip cycle, a row per cycle, the value
#               function's prediction in the corner of each
#   fig4, fig5  the same for the heavy left hip at 1.3 M samples and at the end
#   fig6        front view, heavy left hip (top row) against the original (bottom row),
#               centre of mass and gait width marked
#   fig7        the jump-hop clip (top row) against the simulated character (bottom row),
#               every 0.25 s
#   fig8        beyond the study: the same for the repaired jump hop, every 0.1 s
#   walk        the walk row's shipped policy, as fig3
#   curves      every Table 1 row's and suite skill's learning curve: test NR against
#               samples, the median over its seeds with their band, its bar dashed
#               (`trainer plot`; docs/study/curve_NAME.png)
# Environment: VIEWER (default target/release/viewer), TRAINER (default
#   target/release/trainer), STUDY (default data/study), OUT (default docs/study).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
case "${1:-}" in
  -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
esac
viewer=${VIEWER:-target/release/viewer}
trainer=${TRAINER:-target/release/trainer}
study=${STUDY:-data/study}
out=${OUT:-docs/study}
[ -x "$viewer" ] && [ -x "$trainer" ] || cargo build --release --locked -p trainer -p viewer
mkdir -p "$out"
# Every snapshot is 320 x 360 px; a grid has 8 snapshots evenly spaced in phase over each
# of two clip cycles, one row per cycle.
size=(--width 320 --height 360)
grid=(--per-cycle 8 --cycles 2 "${size[@]}")

figure() {
  local name=$1; shift
  local need=$1; shift
  if [ ! -e "$need" ]; then
    echo "study-figures: $name skipped: $need is not there yet"
    return 0
  fi
  echo "+ $viewer $*"
  "$viewer" "$@"
}

# The learning curve of each row and skill that is shipped (scripts/study_table.py --bars).
curves() {
  local name folder bar
  while read -r name folder bar; do
    if [ ! -e "$folder/metrics.jsonl" ]; then
      echo "study-figures: curve_$name skipped: $folder is not there yet"
      continue
    fi
    echo "+ $trainer plot $folder --bar $bar --out $out/curve_$name.png"
    "$trainer" plot "$folder" --bar "$bar" --out "$out/curve_$name.png"
  done < <(python3 scripts/study_table.py --bars)
}

figs=("$@")
for f in "${figs[@]}"; do
  case "$f" in
    fig[2-8]|walk|curves) ;;
    *) echo "study-figures: unknown figure '$f' (figures: fig2 ... fig8, walk, curves)" >&2; exit 2 ;;
  esac
done
# Whether figure $1 was asked for (all when none were named).
sel() {
  [ "${#figs[@]}" -eq 0 ] && return 0
  local f
  for f in "${figs[@]}"; do [ "$f" = "$1" ] && return 0; done
  return 1
}

run_early=$study/run/checkpoints/samples_2200000.safetensors
heavy_early=$study/run_heavy_left_hip/checkpoints/samples_1300000.safetensors
sel fig2 && figure fig2 "$run_early" --headless "$run_early" "${grid[@]}" --out "$out/fig2_run_2.2M.png"
sel fig3 && figure fig3 "$study/run" --headless "$study/run" "${grid[@]}" --out "$out/fig3_run_final.png"
sel fig4 && figure fig4 "$heavy_early" --headless "$heavy_early" "${grid[@]}" --out "$out/fig4_heavy_hip_1.3M.png"
# The shipped heavy hip falls within 0.7-2.2 s when started at the clip's very
# beginning (phases 0-0.008), and runs the whole 20 s from every later start tried
# (phases 0.009-0.99, docs/STUDY.md); Figures 5 and 6 start at phase 0.02, clear of that
# band, both rows of Figure 6 alike.
heavy_start=(--phase 0.02)
sel fig5 && figure fig5 "$study/run_heavy_left_hip" --headless "$study/run_heavy_left_hip" "${heavy_start[@]}" \
  "${grid[@]}" --out "$out/fig5_heavy_hip_final.png"
if sel fig6; then
  if [ -e "$study/run" ]; then
    figure fig6 "$study/run_heavy_left_hip" --headless --compare "$study/run_heavy_left_hip" "$study/run" \
      --view front --no-value "${heavy_start[@]}" --per-cycle 8 "${size[@]}" \
      --out "$out/fig6_front_heavy_vs_original.png"
  else
    echo "study-figures: fig6 skipped: $study/run is not there yet"
  fi
fi
sel fig7 && figure fig7 "$study/jump_hop" --headless --compare data/motions/jump_hop.txt "$study/jump_hop" \
  --no-value --every 0.25 --count 8 "${size[@]}" --out "$out/fig7_jump_hop_clip_vs_sim.png"
sel fig8 && figure fig8 "$study/jump_hop_repaired" --headless --compare data/motions/jump_hop_repaired.txt "$study/jump_hop_repaired" \
  --no-value --every 0.1 --count 8 "${size[@]}" --out "$out/fig8_jump_hop_repaired_clip_vs_sim.png"
sel walk && figure walk "$study/walk" --headless "$study/walk" "${grid[@]}" --out "$out/walk_final.png"
if sel curves; then curves; fi
echo "study-figures: done ($out)"
