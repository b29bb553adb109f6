#!/usr/bin/env bash
# The viewer's frame beside the window floor of this stack, in one run on one X display:
# `vkcube` (package vulkan-tools) presenting at the viewer's window size, and `axdeform view
# --script` dragging handles on the fish (1,922 vertices) and on a generated 100 k-vertex tube.
# Each round measures every subject once, in turn, so a loaded host slows them alike; the
# summary gives the medians over rounds and each viewer frame as a multiple of vkcube's.
#
#   bash benches/view_frame.sh [ROUNDS]
#
# Environment: AXDEFORM (the binary; default target/release/axdeform), AXDEFORM_BASE (a second
# binary measured beside it, say the previous commit's), SIZE (default 1200x800). Without a
# DISPLAY it starts its own Xvfb. Needs python3 (the tube), vulkan-tools and xvfb.
set -euo pipefail
cd "$(dirname "$0")/.."
rounds="${1:-3}"
size="${SIZE:-1200x800}"
width="${size%x*}"
height="${size#*x}"
main="${AXDEFORM:-target/release/axdeform}"
base="${AXDEFORM_BASE:-}"
work="$(mktemp -d)"
trap 'rm -rf "$work"; [ -n "${xvfb:-}" ] && kill "$xvfb" 2>/dev/null || true' EXIT
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$work}"
if [ -z "${DISPLAY:-}" ]; then
  for n in $(seq 90 120); do [ -e "/tmp/.X11-unix/X$n" ] || break; done
  Xvfb ":$n" -screen 0 1920x1080x24 >/dev/null 2>&1 &
  xvfb=$!
  export DISPLAY=":$n"
  sleep 2
fi

# The 100 k tube: 400 rings of 250 along x over the rod rig's length (binary PLY).
python3 - "$work/tube.ply" <<'EOF'
import math, struct, sys
rings, around, radius, length = 400, 250, 0.25, 3.0
verts = [(length * i / (rings - 1), radius * math.cos(2 * math.pi * j / around), radius * math.sin(2 * math.pi * j / around))
         for i in range(rings) for j in range(around)]
faces = []
for i in range(rings - 1):
    for j in range(around):
        a, b = i * around + j, i * around + (j + 1) % around
        faces += [(a, b + around, b), (a, a + around, b + around)]
with open(sys.argv[1], "wb") as f:
    f.write(f"ply\nformat binary_little_endian 1.0\nelement vertex {len(verts)}\nproperty float x\nproperty float y\nproperty float z\n"
            f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n".encode())
    f.write(b"".join(struct.pack("<3f", *v) for v in verts))
    f.write(b"".join(struct.pack("<B3i", 3, *t) for t in faces))
EOF

drags() { # curve handle-moves... → a script that drags them three times over
  local curve="$1"; shift
  {
    echo '{ "events": [ { "wait_frames": 3 }'
    for _ in 1 2 3; do
      for d in "$@"; do echo ", { \"drag_handle\": { \"curve\": \"$curve\", $d } }"; done
    done
    echo ', { "quit": true } ] }'
  }
}
drags spine '"handle": 1, "part": "origin", "by_pixels": [-100, 120]' '"handle": 1, "part": "origin", "by_pixels": [100, -120]' \
  '"handle": 1, "part": "twist", "by_pixels": [80, 0]' '"handle": 1, "part": "twist", "by_pixels": [-80, 0]' > "$work/fish.json"
drags rod '"handle": 1, "part": "origin", "by_pixels": [100, -60]' '"handle": 1, "part": "twist", "by_pixels": [80, 0]' \
  '"handle": 2, "part": "origin", "by_pixels": [-60, 40]' > "$work/tube.json"

vkcube_ms() { # per frame: the difference of two runs' wall times over the difference of frames
  local t0 t1 t2
  t0=$(date +%s.%N); timeout 120 vkcube --width "$width" --height "$height" --c 60 >/dev/null 2>&1
  t1=$(date +%s.%N); timeout 120 vkcube --width "$width" --height "$height" --c 660 >/dev/null 2>&1
  t2=$(date +%s.%N)
  python3 -c "print(round(((${t2} - ${t1}) - (${t1} - ${t0})) / 600 * 1e3, 3))"
}

viewer() { # binary mesh rig script → the session log's last line (frame medians and phases)
  timeout 600 "$1" view --mesh "$2" --rig "$3" --size "$size" --script "$4" | grep median_drag_frame_ms
}

results="$work/results.jsonl"
for r in $(seq "$rounds"); do
  echo "{\"round\": $r, \"subject\": \"vkcube\", \"frame_ms\": $(vkcube_ms)}" | tee -a "$results"
  for bin in "$main" $base; do
    for scene in fish tube; do
      case $scene in
        fish) mesh=examples/fish/fish.obj rig=examples/fish/swim.json ;;
        tube) mesh="$work/tube.ply" rig=examples/rod/handles.json ;;
      esac
      line=$(viewer "$bin" "$mesh" "$rig" "$work/$scene.json")
      echo "{\"round\": $r, \"subject\": \"$scene\", \"binary\": \"$bin\", \"log\": $line}" | tee -a "$results"
    done
  done
done

python3 - "$results" "$size" <<'EOF'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
floor = statistics.median(r["frame_ms"] for r in rows if r["subject"] == "vkcube")
print(f"\nwindow {sys.argv[2]}, {max(r['round'] for r in rows)} rounds; vkcube {floor:.2f} ms a frame")
print("| binary | scene | drag frame (median of rounds) | × vkcube | phases (ms, median of rounds) |")
print("|---|---|---|---|---|")
keys = sorted({(r["binary"], r["subject"]) for r in rows if "log" in r})
for binary, scene in keys:
    logs = [r["log"] for r in rows if r.get("binary") == binary and r["subject"] == scene]
    frame = statistics.median(l["median_drag_frame_ms"] for l in logs)
    phases = {k: statistics.median(l["drag_phases_ms"][k] for l in logs) for k in logs[0]["drag_phases_ms"]}
    shown = ", ".join(f"{k} {v:.2f}" for k, v in phases.items() if v >= 0.05)
    print(f"| {binary} | {scene} | {frame:.2f} ms | {frame / floor:.2f} | {shown} |")
EOF
