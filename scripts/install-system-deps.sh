#!/usr/bin/env bash
# System libraries for offscreen rendering (MuJoCo via EGL, or OSMesa) on Debian/Ubuntu.
# Idempotent: installs only what is missing. Later issues add Chromium here.
set -euo pipefail
pkgs=(libegl1 libgl1-mesa-dri libglx-mesa0 libosmesa6)
missing=()
for p in "${pkgs[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if ! command -v apt-get >/dev/null 2>&1; then
  echo "install these system packages for offscreen rendering: ${missing[*]}" >&2
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
