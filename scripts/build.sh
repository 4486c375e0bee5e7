#!/usr/bin/env bash
# Builds, Release:
#   build.sh          both trees: the WebAssembly one (build-wasm/: the core's smoke
#                     programs and the studio's web page, assembled in build-web/site/),
#                     then the native one (build/), pointed at it for the web tests
#   build.sh native   the native tree only (run.sh: the desktop studio needs no em++)
#   build.sh web      the WebAssembly tree and the site only
# Used by run.sh and test.sh after setup.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${MRTA_JOBS:-$(nproc)}
what=${1:-all}
case "$what" in all|native|web) ;; *) echo "usage: build.sh [all|native|web]" >&2; exit 2 ;; esac

if [[ $what != native ]]; then
  # WebAssembly first: the native test suite runs its output under node and Chromium.
  # Debian's em++ needs NODE_PATH for its JS optimiser (spec/toolchain.md).
  export NODE_PATH=/usr/share/nodejs
  emcmake cmake -S . -B build-wasm -G Ninja -DCMAKE_BUILD_TYPE=Release -DMRTA_WEB_SITE_DIR="$PWD/build-web/site" \
    > build-wasm.log 2>&1 || { cat build-wasm.log; exit 1; }
  cmake --build build-wasm -j "$jobs"
fi
if [[ $what == web ]]; then
  exit 0
fi

wasm=()
if [[ $what == all ]]; then
  wasm=(-DMRTA_WASM_DIR="$PWD/build-wasm" -DMRTA_WEB_SITE_DIR="$PWD/build-web/site")
fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release "${wasm[@]}" > /dev/null
cmake --build build -j "$jobs"
