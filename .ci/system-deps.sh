#!/usr/bin/env bash
# Debian packages for off-screen rendering (MuJoCo's Renderer with MUJOCO_GL=egl) on a headless
# machine without GPU: the GLVND EGL/GL loaders and Mesa's EGL vendor library and software
# (llvmpipe) driver. Video encoding needs no system package (imageio-ffmpeg ships ffmpeg).
# xvfb: a virtual X display, on which the test suite opens render_mode="human"'s window.
# Idempotent: installs only what is missing; does nothing when everything is there.
set -euo pipefail

PACKAGES=(libegl1 libgl1 libglvnd0 libegl-mesa0 libgl1-mesa-dri xvfb)

missing=()
for pkg in "${PACKAGES[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$pkg")
    fi
done

if [ ${#missing[@]} -eq 0 ]; then
    echo "system-deps: all present (${PACKAGES[*]})"
    exit 0
fi

echo "system-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
        SUDO="sudo"
    else
        echo "system-deps: not root and no sudo; install these Debian packages: ${missing[*]}" >&2
        exit 1
    fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends "${missing[@]}"
