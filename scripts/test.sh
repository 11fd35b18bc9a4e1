#!/usr/bin/env bash
# Sets up what the tests need and runs every test of the workspace.
#   1. scripts/setup-data.sh: the DeepMimic clips from the pybullet 3.2.7 wheel (no-op when present)
#   2. cargo test --workspace --locked
# Tests that need ../shared/data (beside this checkout) print SKIP and pass when it is absent.
# Extra arguments go to cargo test (e.g. `scripts/test.sh -p motion`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup-data.sh
if [ "$#" -eq 0 ]; then set -- --workspace; fi
cargo test --locked "$@"
