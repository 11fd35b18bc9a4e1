#!/usr/bin/env bash
# Everything a fresh checkout needs before building: the DeepMimic clips (data/motions), the
# third-party character files the import is tested on (data/characters/imported), and
# libtorch (PyTorch 2.13.0 in .venv). Each step is a no-op when already done.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/setup-data.sh
scripts/setup-characters.sh
scripts/setup-torch.sh
