#!/usr/bin/env bash
# System libraries for offscreen rendering (MuJoCo via EGL, or OSMesa) on Debian/Ubuntu,
# and Debian's Chromium for the web page's browser tests (Playwright drives it; its own
# browser download is not used). Idempotent: installs only what is missing.
set -euo pipefail
pkgs=(libegl1 libgl1-mesa-dri libglx-mesa0 libosmesa6 chromium)
missing=()
for p in "${pkgs[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if ! command -v apt-get >/dev/null 2>&1; then
  echo "install these system packages (offscreen rendering, browser tests): ${missing[*]}" >&2
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
