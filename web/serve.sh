#!/usr/bin/env bash
# Serves web/dist/ (bash web/build.sh first) on http://127.0.0.1:${PORT:-8080}/.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
if [ ! -f "$here/dist/index.html" ]; then
    echo "web/serve.sh: $here/dist is not built: run bash web/build.sh" >&2
    exit 2
fi
echo "axdeform web: http://127.0.0.1:${PORT:-8080}/"
exec python3 -m http.server "${PORT:-8080}" --bind 127.0.0.1 --directory "$here/dist"
