#!/usr/bin/env bash
# Trains DeepMimic's own skills (docs/STUDY.md, "The suite"): each skill's run file
# data/runs/suite/<skill>.toml (DeepMimic's per-clip settings), one seed, into
# runs/suite_<skill>/, then ships it to data/suite/<skill> (config.toml, metrics.jsonl,
# checkpoints/latest.safetensors and eval.json, as a study row) with scripts/study-ship.sh.
#
# Usage: scripts/suite.sh               the whole suite, in the order below
#        scripts/suite.sh SKILL...      these skills
#   SKILL: backflip crawl jump kick punch roll spin dance_a
#   Resumable after any stop: a folder with a saved state is resumed (`trainer --resume`),
#   one stopped before its first save is started over, a finished one is only shipped, and
#   a skill committed in progress (runs-in-progress/suite_<skill>) is copied to runs/ and
#   continued there; a skill whose trainer was stopped by a signal short of its budget stops
#   the script before it is shipped. Each skill trains with the CPU to itself; the suite's 131.5 M samples
#   take about nine hours on a 2-core machine (about 4,000 samples/s). `scripts/study.sh
#   --check` checks the shipped skills' bars.
# Environment: SUITE_RUNS (default runs) is where the run folders go.
set -euo pipefail

main() {
  cd "$(dirname "${BASH_SOURCE[0]}")/.."
  local every=(backflip crawl jump kick punch roll spin dance_a)
  local runs=${SUITE_RUNS:-runs}
  local trainer=target/release/trainer
  case "${1:-}" in
    -h|--help)
      awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"
      exit 0 ;;
  esac
  local skills=() skill
  for skill in "$@"; do
    case " ${every[*]} " in
      *" $skill "*) skills+=("$skill") ;;
      *) echo "suite: unknown skill '$skill' (skills: ${every[*]})" >&2; exit 2 ;;
    esac
  done
  [ "${#skills[@]}" -gt 0 ] || skills=("${every[@]}")
  # The trainer saves and exits 0 on Ctrl-C: stop here then, instead of shipping a
  # half-trained skill and starting the next.
  trap 'echo "suite: interrupted; run the same command again to continue" >&2; exit 130' INT

  scripts/setup.sh
  cargo build --release --locked -p trainer
  mkdir -p "$runs"
  local i=0
  for skill in "${skills[@]}"; do
    i=$((i + 1))
    local name=suite_$skill
    local dir=$runs/$name
    echo "== suite: skill $i of ${#skills[@]}: $skill (data/runs/suite/$skill.toml -> $dir)"
    if [ ! -e "$dir" ] && [ -f "runs-in-progress/$name/state/agent.pt" ]; then
      echo "suite: continuing runs-in-progress/$name in $dir"
      cp -r "runs-in-progress/$name" "$dir"
      sed -i "s|^runs_dir = .*|runs_dir = \"$runs\"|" "$dir/config.toml"
    fi
    if [ -f "$dir/state/agent.pt" ]; then
      "$trainer" --resume "$dir"
    else
      rm -rf "$dir"
      "$trainer" "data/runs/suite/$skill.toml" --set "train.runs_dir=\"$runs\""
    fi
    # A trainer stopped by a signal saves and exits 0: ship only a skill trained to the end.
    python3 scripts/reached_budget.py "$dir" suite || exit 1
    TRAINER=$trainer scripts/study-ship.sh "$dir" "data/suite/$skill"
  done
  echo "== suite: the suite table (docs/STUDY.md) from data/suite:"
  python3 scripts/study_table.py
}

main "$@"
exit
