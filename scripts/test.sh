#!/usr/bin/env bash
# README command 2: set up, build (native and WebAssembly) and run every test.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
cd build
ctest --output-on-failure -j "${MRTA_JOBS:-$(nproc)}"
