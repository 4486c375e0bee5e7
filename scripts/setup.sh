#!/usr/bin/env bash
# Installs every Debian package MRTA Studio needs, the Dear ImGui sources of the web build
# (apt-get source) and the browser tests' npm package. Idempotent: what is present already
# is skipped, so the two README commands can both call it on every run.
set -euo pipefail

packages=(
  # build
  build-essential cmake ninja-build pkg-config
  # test scripts (the independent rules checker, trace tampering)
  python3
  # sim/ and the mrta command line
  nlohmann-json3-dev libcli11-dev
  # the networks: Eigen (inference), LibTorch with a fast BLAS (training)
  libeigen3-dev libtorch-dev libopenblas0-pthread
  # data-parallel training: c10d's ProcessGroupGloo includes Gloo's headers (libtorch-dev
  # does not pull them in)
  libgloo-dev
  # the trainer's baseline test (Boost.Math, header-only)
  libboost-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # WebAssembly build of the core and its node smoke tests; apt-get source (dpkg-dev)
  # unpacks the Dear ImGui sources the web studio is built from
  emscripten nodejs dpkg-dev
  # the web studio's tests: Debian's Chromium, driven by playwright-core (npm)
  chromium
  # mrta report: the figures; the SHA-256 in the policies' MANIFEST.json (OpenSSL's libcrypto)
  gnuplot-nox libssl-dev
  # mrta-studio: Dear ImGui (+ the GLFW/OpenGL3 backend sources it ships), GLFW, OpenGL,
  # stb_image_write for screenshots, a font
  libimgui-dev libstb-dev libglfw3-dev libgl-dev fonts-dejavu-core
  # studio tests: a virtual X server with Mesa, scripted input, PNG reading
  xvfb xauth libgl1-mesa-dri xdotool python3-pil
  # scripts/screenshots.sh: capturing the X screen
  imagemagick
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages present"
else
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# npm for the browser tests' package, if the node on the machine came without it.
if ! command -v npm > /dev/null; then
  $SUDO apt-get install -y -qq --no-install-recommends npm
fi

# Dear ImGui 1.86's sources for the web build (the desktop links Debian's libimgui-dev),
# unpacked outside the repository where app/studio/web.cmake looks (MRTA_IMGUI_SOURCE_DIR).
imgui_parent=/usr/local/src/mrta-imgui
if [[ ! -f $imgui_parent/imgui-1.86+ds/imgui.cpp ]]; then
  # apt-get source needs a deb-src entry for the archive the binary packages come from.
  if ! grep -rqs '^Types:.*deb-src' /etc/apt/sources.list.d/ && ! grep -qs '^deb-src ' /etc/apt/sources.list; then
    echo "setup: adding a deb-src entry (bookworm main) for apt-get source"
    $SUDO tee /etc/apt/sources.list.d/mrta-deb-src.sources > /dev/null <<'SOURCES'
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: bookworm
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SOURCES
    $SUDO apt-get update -qq
  fi
  echo "setup: unpacking the Dear ImGui sources into $imgui_parent"
  $SUDO mkdir -p "$imgui_parent"
  (cd "$imgui_parent" && $SUDO apt-get source -qq imgui)
  [[ -f $imgui_parent/imgui-1.86+ds/imgui.cpp ]] || { echo "setup: apt-get source imgui gave no imgui-1.86+ds/" >&2; exit 1; }
fi

# playwright-core, as pinned by tests/web/package-lock.json (it uses Debian's chromium).
web_tests="$(dirname "$0")/../tests/web"
if ! cmp -s "$web_tests/package-lock.json" "$web_tests/node_modules/.mrta-installed-lock.json"; then
  echo "setup: npm ci in tests/web (playwright-core)"
  (cd "$web_tests" && npm ci --no-audit --no-fund --loglevel=error &&
   cp package-lock.json node_modules/.mrta-installed-lock.json)
fi
