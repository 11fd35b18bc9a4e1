#!/usr/bin/env bash
# Everything a fresh checkout needs before building: the DeepMimic clips (data/motions) and
# libtorch (PyTorch 2.13.0 in .venv). Both steps are no-ops when already done.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup-data.sh
scripts/setup-torch.sh
