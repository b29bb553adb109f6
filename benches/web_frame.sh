#!/usr/bin/env bash
# The web page's frame time in headless Chromium (WebGPU on SwiftShader): the bench's rod at
# 2 k, 100 k and 1 M vertices (or the sizes given), a handle dragged back and forth one move a
# frame, with detection's live colours off, then on. Prints one JSON line per size: the median
# interval between frames drawn back to back and from a frame's submit to its work done, each
# way, and the wasm's size. Needs what web/build.sh needs, plus chromium, node and `npm ci --prefix web`.
#   bash benches/web_frame.sh [FRAMES] [SIZES...]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
frames="${1:-60}"
shift || true
sizes=("${@:-2000 100000 1000000}")
read -r -a sizes <<< "${sizes[*]}"
bash "$root/web/build.sh" >&2
port="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')"
python3 -m http.server "$port" --bind 127.0.0.1 --directory "$root/web/dist" >/dev/null 2>&1 &
server=$!
trap 'kill $server' EXIT
sleep 1
work="$(mktemp -d)"
for n in "${sizes[@]}"; do
    cat > "$work/plan.json" <<JSON
{"url": "http://127.0.0.1:$port/", "width": 1200, "height": 800, "steps": [
  {"tube": $n}, {"detect": false},
  {"time": {"curve": 0, "handle": 1, "part": "origin", "by": [40, 30], "frames": $frames}},
  {"detect": true},
  {"time": {"curve": 0, "handle": 1, "part": "origin", "by": [40, 30], "frames": $frames}}]}
JSON
    node "$root/web/test/page.mjs" "$work/plan.json" "$work/result.json"
    python3 - "$work/result.json" "$root/web/dist/pkg/axdeform_web_bg.wasm" <<'PY'
import gzip, json, sys
r = json.load(open(sys.argv[1]))
if r.get("error"):
    sys.exit(f"web_frame: {r['error']}\n" + "\n".join(r["log"][-10:]))
wasm = open(sys.argv[2], "rb").read()
s, _, plain, _, live = r["steps"]
print(json.dumps({"vertices": s["summary"]["vertices"],
                  "frame_ms": plain["frame_ms"], "gpu_ms": plain["gpu_ms"],
                  "detect_frame_ms": live["frame_ms"], "detect_gpu_ms": live["gpu_ms"],
                  "adapter": r["adapter"], "wasm_bytes": len(wasm), "wasm_gzip_bytes": len(gzip.compress(wasm, 9))}))
PY
done
