#!/usr/bin/env bash
# Installs libtorch for the `ppo` and `trainer` crates: PyTorch 2.13.0 (the exact version tch
# 0.26 needs) into the project-local virtual environment .venv, and links .venv/libtorch to
# its torch package. .cargo/config.toml points torch-sys at that link (LIBTORCH), and the
# binaries carry an rpath to it, so nothing needs LD_LIBRARY_PATH.
#
# Usage: scripts/setup-torch.sh [--check]
#   A second run is a no-op. The Linux wheel with its CUDA libraries is about 4.7 GB and
#   installs in about 2 minutes; the CUDA build also runs on machines without a GPU.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
want=2.13.0
have() {
  [ -x .venv/bin/python ] && .venv/bin/python - "$want" <<'PY' 2>/dev/null
import sys, importlib.metadata as m
sys.exit(0 if m.version("torch").split("+")[0] == sys.argv[1] else 1)
PY
}
if [ "${1:-}" = "--check" ]; then
  if have && [ -e .venv/libtorch/lib/libtorch.so ]; then echo "setup-torch: torch $want ready"; exit 0; fi
  echo "setup-torch: torch $want is not installed (run scripts/setup-torch.sh)" >&2; exit 1
fi
if ! have; then
  echo "setup-torch: installing torch==$want into .venv (about 4.7 GB, a few minutes)"
  python3 -m venv .venv
  .venv/bin/pip install --quiet --disable-pip-version-check "torch==$want"
fi
site=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
ln -sfn "$site/torch" .venv/libtorch
if [ ! -e .venv/libtorch/lib/libtorch.so ]; then
  echo "setup-torch: .venv/libtorch/lib/libtorch.so is missing after the install" >&2
  exit 1
fi
echo "setup-torch: torch $want ready (.venv/libtorch)"
