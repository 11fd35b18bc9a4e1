#!/usr/bin/env bash
# Installs bvhio 1.5.4 (PyPI, MIT; with PyGLM and spatial-transform) into the project's .venv:
# an independent BVH reader with its own forward kinematics, which scripts/check-bvh.py uses
# to check `trainer export`'s BVH files (crates/trainer/tests/cli.rs runs it).
#
# Usage: scripts/setup-bvhio.sh   (a second run is a no-op; needs scripts/setup-torch.sh's .venv
# or creates it)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
want=1.5.4
[ -x .venv/bin/python ] || python3 -m venv .venv
if ! .venv/bin/python -c "import importlib.metadata as m, sys; sys.exit(m.version('bvhio') != '$want')" 2>/dev/null; then
  echo "setup-bvhio: installing bvhio==$want into .venv"
  .venv/bin/pip install --quiet --disable-pip-version-check "bvhio==$want"
fi
echo "setup-bvhio: bvhio $want ready"
