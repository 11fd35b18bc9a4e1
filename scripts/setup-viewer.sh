#!/usr/bin/env bash
# Run-time packages of the viewer on a machine without a GPU (Debian/Ubuntu): Mesa's software
# Vulkan driver (lavapipe) and Xvfb for the scripted window check, ImageMagick for its
# screenshot. Mesa's GL driver (llvmpipe, libegl-mesa0 + libgl1-mesa-dri) also works alone.
# No-op when everything is installed; without root or apt-get it prints what to install.
#   scripts/setup-viewer.sh [--check]
set -euo pipefail
pkgs=(mesa-vulkan-drivers libvulkan1 xvfb xauth imagemagick)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup-viewer: ok (${pkgs[*]} installed)"
  exit 0
fi
if [ "${1:-}" = "--check" ]; then
  echo "setup-viewer: missing ${missing[*]}" >&2
  exit 1
fi
if ! command -v apt-get >/dev/null; then
  echo "setup-viewer: no apt-get; install Mesa's Vulkan or GL software driver and Xvfb yourself (missing: ${missing[*]})" >&2
  exit 0
fi
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null; then sudo="sudo"; else
    echo "setup-viewer: not root and no sudo; run: apt-get install -y --no-install-recommends ${missing[*]}" >&2
    exit 0
  fi
fi
echo "setup-viewer: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup-viewer: ok"
