#!/usr/bin/env bash
# Builds the WebAssembly core (build-wasm/) and the native tree (build/), Release.
# Used by run.sh and test.sh after setup.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${MRTA_JOBS:-$(nproc)}

# WebAssembly first: the native test suite runs its output under node.
# Debian's em++ needs NODE_PATH for its JS optimiser (spec/toolchain.md).
export NODE_PATH=/usr/share/nodejs
if [[ ! -f build-wasm/build.ninja ]]; then
  emcmake cmake -S . -B build-wasm -G Ninja -DCMAKE_BUILD_TYPE=Release > build-wasm.log 2>&1 \
    || { cat build-wasm.log; exit 1; }
fi
cmake --build build-wasm -j "$jobs"

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DMRTA_WASM_DIR="$PWD/build-wasm" > /dev/null
cmake --build build -j "$jobs"
