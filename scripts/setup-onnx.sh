#!/usr/bin/env bash
# Installs onnxruntime 1.31.1 and onnx 1.24.0 (PyPI, MIT and Apache-2.0) into the project's
# .venv: an independent ONNX runtime and the ONNX checker, which scripts/check-onnx.py uses to
# check `trainer export --onnx` (crates/trainer/tests/onnx_export.rs runs it).
#
# Usage: scripts/setup-onnx.sh   (a second run is a no-op; needs scripts/setup-torch.sh's .venv
# or creates it)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
ort=1.31.1
onnx=1.24.0
[ -x .venv/bin/python ] || python3 -m venv .venv
if ! .venv/bin/python -c "import importlib.metadata as m, sys; sys.exit(m.version('onnxruntime') != '$ort' or m.version('onnx') != '$onnx')" 2>/dev/null; then
  echo "setup-onnx: installing onnxruntime==$ort onnx==$onnx into .venv"
  .venv/bin/pip install --quiet --disable-pip-version-check "onnxruntime==$ort" "onnx==$onnx"
fi
echo "setup-onnx: onnxruntime $ort and onnx $onnx ready"
