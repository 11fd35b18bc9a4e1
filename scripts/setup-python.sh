#!/usr/bin/env bash
# Builds the deepmimic_rs Python package (crates/python: PyO3 0.29, maturin 1.16, CPython's
# stable ABI from 3.9) into a wheel and installs it into the project's .venv, with what its
# users and tests need from PyPI: gymnasium 1.4.0, pytest 9.2.0 and maturin 1.16.0
# (onnxruntime comes from scripts/setup-onnx.sh, torch from scripts/setup-torch.sh).
#
# Usage: scripts/setup-python.sh [--profile PROFILE]
#   PROFILE: the cargo profile of the wheel, release (default; what the benchmark and users
#   want) or dev (what scripts/test.sh builds: it reuses the tests' compiled dependencies).
#   The wheel goes to target/wheels/; a second run rebuilds only what changed.
# Then: .venv/bin/python -c "import deepmimic_rs"   (docs/PYTHON.md)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
profile=release
while [ "$#" -gt 0 ]; do
  case "$1" in
    --profile)
      [ "$#" -ge 2 ] || { echo "setup-python: --profile needs a name (release or dev)" >&2; exit 2; }
      profile=$2
      shift ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "setup-python: unknown argument '$1' (usage: scripts/setup-python.sh [--profile release|dev])" >&2; exit 2 ;;
  esac
  shift
done
case "$profile" in
  release|dev) ;;
  *) echo "setup-python: --profile '$profile': expected release or dev" >&2; exit 2 ;;
esac
scripts/setup-torch.sh
scripts/setup-onnx.sh
gym=1.4.0 pytest=9.2.0 maturin=1.16.0
if ! .venv/bin/python - "$gym" "$pytest" "$maturin" <<'PY' 2>/dev/null
import sys, importlib.metadata as m
want = dict(zip(("gymnasium", "pytest", "maturin"), sys.argv[1:]))
sys.exit(any(m.version(k) != v for k, v in want.items()))
PY
then
  echo "setup-python: installing gymnasium==$gym pytest==$pytest maturin==$maturin into .venv"
  .venv/bin/pip install --quiet --disable-pip-version-check \
    "gymnasium==$gym" "pytest==$pytest" "maturin==$maturin"
fi
rm -f target/wheels/deepmimic_rs-*.whl
echo "setup-python: building the deepmimic_rs wheel ($profile profile)"
.venv/bin/maturin build --quiet --locked --profile "$profile" -m crates/python/Cargo.toml \
  -i .venv/bin/python --out target/wheels
wheel=$(ls target/wheels/deepmimic_rs-*.whl)
.venv/bin/pip install --quiet --disable-pip-version-check --force-reinstall --no-deps "$wheel"
echo "setup-python: deepmimic_rs installed into .venv ($wheel)"
