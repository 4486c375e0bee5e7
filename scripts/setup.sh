#!/usr/bin/env bash
# Installs every Debian package MRTA Studio needs. Idempotent: packages already present
# are skipped, so the two README commands can both call it on every run.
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
  # WebAssembly build of the core and its node smoke tests
  emscripten nodejs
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

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
