#!/usr/bin/env bash
# Serves the web studio (build-web/site/, built by `scripts/build.sh web`) on 127.0.0.1
# at a free port and prints its address; Ctrl-C stops it. Any static host will do: the
# page needs no special headers (no threads, no SharedArrayBuffer).
# Usage: serve-web.sh [PORT]   (default: a free port)
set -euo pipefail
cd "$(dirname "$0")/.."
site=build-web/site
if [[ ! -f $site/index.html || ! -f $site/mrta-studio.wasm ]]; then
  echo "serve-web: $site is not built yet; run: bash scripts/build.sh web" >&2
  exit 1
fi
port=${1:-$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')}
echo "MRTA Studio on the web: http://127.0.0.1:$port/"
exec python3 -m http.server "$port" --bind 127.0.0.1 --directory "$site"
