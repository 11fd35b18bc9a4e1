#!/usr/bin/env bash
# The docs check (part of .ci/run): every scripts/ and data/ path the docs name exists, every
# trainer subcommand and flag they name is accepted, every embedded picture exists and is
# not empty, and no doc, code or config comment reads as a lab notebook ("session N",
# "this / last / next session", numbered attempts). scripts/check_docs.py says exactly what.
#
# Usage: scripts/check_docs.sh
#   TRAINER=path/to/trainer picks the binary whose --help the flags are checked against;
#   otherwise target/debug/trainer, built first (with the tests' features) when missing.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
case "${1:-}" in
  -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
esac
trainer=${TRAINER:-target/debug/trainer}
if [ -z "${TRAINER:-}" ] && [ ! -x "$trainer" ]; then
  cargo build --locked --workspace --features trainer/mpi,trainer/test-hooks --bin trainer
fi
exec python3 scripts/check_docs.py "$trainer"
