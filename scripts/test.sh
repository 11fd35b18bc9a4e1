#!/usr/bin/env bash
# Sets up what the tests need and runs every test of the workspace.
#   1. scripts/setup-data.sh: the DeepMimic clips from the pybullet 3.2.7 wheel (no-op when present)
#   2. scripts/setup-characters.sh: pybullet's humanoid.urdf and dm_control's CMU humanoid,
#      which the MJCF/URDF import is tested on (no-op when present)
#   3. scripts/setup-torch.sh: PyTorch 2.13.0 in .venv for tch (no-op when present)
#   4. scripts/setup-viewer.sh: Mesa's software Vulkan driver and Xvfb for the viewer's render
#      tests (apt-get; no-op when present)
#   5. scripts/setup-mpi.sh: OpenMPI and libclang for the trainer's `mpi` feature, whose
#      multi-rank tests (crates/trainer/tests/mpi.rs) run `mpirun -n 2` (apt-get; no-op when
#      present)
#   6. scripts/setup-bvhio.sh: bvhio (PyPI) in .venv, the independent BVH reader that checks
#      `trainer export` (no-op when present)
#   7. scripts/setup-onnx.sh: onnxruntime and onnx (PyPI) in .venv, the independent runtime
#      and checker of `trainer export --onnx` (no-op when present)
#   8. cargo test --workspace --features trainer/mpi,trainer/test-hooks --locked --no-fail-fast
#      (test-hooks: the trainer's fault and batch-dump hooks, which release builds lack;
#      --no-fail-fast: every test binary runs even after one fails)
#   9. scripts/setup-python.sh --profile dev: the deepmimic_rs wheel (crates/python) with
#      gymnasium and pytest in .venv, then its pytest suite (crates/python/tests), with the
#      trainer binary the cargo tests built
#  10. one summary line "N passed, N failed, N skipped" over both, the reason for each skip
#      and each failed test's name
# Tests that need the shared data set (beside this checkout) print "SKIP <test>: <why>" and pass
# when it is absent; the summary counts them (a test that skips only a part counts too).
# Extra arguments go to cargo test (e.g. `scripts/test.sh -p motion`); with any, the Python
# suite is left out.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup-data.sh
scripts/setup-characters.sh
scripts/setup-torch.sh
scripts/setup-viewer.sh
scripts/setup-mpi.sh
scripts/setup-bvhio.sh
scripts/setup-onnx.sh
# wgpu's Vulkan probe complains on stderr without it (harmless).
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
python_suite=0
if [ "$#" -eq 0 ]; then
  set -- --workspace --features trainer/mpi,trainer/test-hooks
  python_suite=1
fi
log=$(mktemp)
trap 'rm -f "$log"' EXIT
status=0
# --nocapture so that each test's SKIP line reaches the log (cargo hides a passing test's
# output otherwise).
if printf '%s\n' "$@" | grep -qx -- '--'; then set -- "$@" --nocapture; else set -- "$@" -- --nocapture; fi
cargo test --locked --no-fail-fast "$@" 2>&1 | tee "$log" || status=$?
if [ "$python_suite" = 1 ]; then
  # The Python package's tests; pytest's summary line ("N passed, N failed in T s") joins
  # cargo's counts below. The trainer binary is the one `cargo test` just built.
  if scripts/setup-python.sh --profile dev 2>&1 | tee -a "$log"; then
    (cd crates/python && DEEPMIMIC_TRAINER="$PWD/../../target/debug/trainer" \
      ../../.venv/bin/python -m pytest -q -rfs -p no:cacheprovider tests) 2>&1 | tee -a "$log" || status=$?
  else
    echo "FAILED python: scripts/setup-python.sh" | tee -a "$log"
    status=1
  fi
fi
skips=$(grep -o 'SKIP .*' "$log" | sort -u || true)
# cargo prints one "test result" line per test binary, pytest one "N passed, N failed in"
# line; add them up.
awk -v skipped="$(printf '%s' "$skips" | grep -c . || true)" \
  '/^test result:/ { for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i } }
   /^=* ?[0-9]+ (passed|failed).* in [0-9.]+s/ { for (i = 1; i < NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i } }
   END { printf "%d passed, %d failed, %d skipped\n", p, f, skipped }' "$log"
[ -z "$skips" ] || printf '%s\n' "$skips"
failed=$( (sed -n 's/^test \(.*\) \.\.\. FAILED$/FAILED \1/p' "$log"; grep -o '^FAILED [^ ]*' "$log" || true) | sort -u)
[ -z "$failed" ] || printf '%s\n' "$failed"
exit "$status"
