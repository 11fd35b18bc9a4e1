#!/usr/bin/env bash
# Run-time packages of the viewer on a machine without a GPU (Debian/Ubuntu): Mesa's software
# Vulkan driver (lavapipe) and Xvfb for the scripted window check, ImageMagick for its
# screenshot, ffmpeg for `viewer --headless --video FILE.mp4`. Mesa's GL driver (llvmpipe, libegl-mesa0 + libgl1-mesa-dri) also works alone.
# No-op when everything is installed; without root or apt-get it prints what to install.
#   scripts/setup-viewer.sh [--check]
set -euo pipefail
# --no-install-recommends: the viewer's packages need none of their recommendations.
. "$(dirname "${BASH_SOURCE[0]}")/apt-ensure.sh"
APT_NO_RECOMMENDS=1 apt_ensure setup-viewer \
  "install Mesa's Vulkan or GL software driver and Xvfb yourself" "$@" -- \
  mesa-vulkan-drivers libvulkan1 xvfb xauth imagemagick ffmpeg
