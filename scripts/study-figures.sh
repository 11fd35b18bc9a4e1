#!/usr/bin/env bash
# Renders the study's figures (docs/STUDY.md) from the shipped run folders in data/study
# with the viewer's headless mode, into docs/study/. Each figure is one viewer command,
# printed before it runs; a figure whose run folder is not there yet is skipped with a note.
#
# Usage: scripts/study-figures.sh [FIGURE...]
#   FIGURE: fig2 fig3 fig4 fig5 fig6 fig7 fig8 (default: all)
#   fig2, fig3  the run row at 2.2 M samples and at the end: side-view snapshots, the value
#               function's prediction in the corner of each
#   fig4, fig5  the same for the heavy left hip at 1.3 M samples and at the end
#   fig6        front view, heavy left hip (top row) against the original (bottom row)
#   fig7        the jump-hop clip (top row) against the simulated character (bottom row)
#   fig8        beyond the study: the same for the repaired jump hop (docs/STUDY.md, point 8)
# Environment: VIEWER (default target/release/viewer), STUDY (default data/study),
#   OUT (default docs/study).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
case "${1:-}" in
  -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
esac
viewer=${VIEWER:-target/release/viewer}
study=${STUDY:-data/study}
out=${OUT:-docs/study}
[ -x "$viewer" ] || cargo build --release --locked -p viewer
mkdir -p "$out"
# Every snapshot is 320 x 360 px; the default strip is 8 snapshots 0.4 s apart, about four
# strides of the run.
size=(--width 320 --height 360)
strip=(--every 0.4 --count 8 "${size[@]}")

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

figs=("$@")
for f in "${figs[@]}"; do
  case "$f" in
    fig[2-8]) ;;
    *) echo "study-figures: unknown figure '$f' (figures: fig2 ... fig8)" >&2; exit 2 ;;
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
# Figure 2's policy (4 passes) stays up for 4.5 s from the clip's start, so its strip is
# 0.5 s apart and ends at the fall.
sel fig2 && figure fig2 "$run_early" --headless "$run_early" --every 0.5 --count 10 "${size[@]}" \
  --out "$out/fig2_run_2.2M.png"
sel fig3 && figure fig3 "$study/run" --headless "$study/run" "${strip[@]}" --out "$out/fig3_run_final.png"
sel fig4 && figure fig4 "$heavy_early" --headless "$heavy_early" "${strip[@]}" --out "$out/fig4_heavy_hip_1.3M.png"
# The shipped heavy hip falls within 0.7-2.2 s when started at the clip's very
# beginning (phases 0-0.008), and runs the whole 20 s from every later start tried
# (phases 0.009-0.99, docs/STUDY.md); Figures 5 and 6 start at phase 0.02, clear of that
# band, both rows of Figure 6 alike.
heavy_start=(--phase 0.02)
sel fig5 && figure fig5 "$study/run_heavy_left_hip" --headless "$study/run_heavy_left_hip" "${heavy_start[@]}" \
  "${strip[@]}" --out "$out/fig5_heavy_hip_final.png"
if sel fig6; then
  if [ -e "$study/run" ]; then
    figure fig6 "$study/run_heavy_left_hip" --headless --compare "$study/run_heavy_left_hip" "$study/run" \
      --view front --no-value "${heavy_start[@]}" "${strip[@]}" --out "$out/fig6_front_heavy_vs_original.png"
  else
    echo "study-figures: fig6 skipped: $study/run is not there yet"
  fi
fi
sel fig7 && figure fig7 "$study/jump_hop" --headless --compare data/motions/jump_hop.txt "$study/jump_hop" \
  --no-value --every 0.25 --count 8 "${size[@]}" --out "$out/fig7_jump_hop_clip_vs_sim.png"
sel fig8 && figure fig8 "$study/jump_hop_repaired" --headless --compare data/motions/jump_hop_repaired.txt "$study/jump_hop_repaired" \
  --no-value --every 0.1 --count 8 "${size[@]}" --out "$out/fig8_jump_hop_repaired_clip_vs_sim.png"
echo "study-figures: done ($out)"
