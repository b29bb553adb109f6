"""The bench rod posed through Python beside the Rust engine, in one run (BENCHMARKS.md, *Python*).

    python python/bench.py [--vertices 1000000] [--frames 12] [--backend gpu|cpu] [--axdeform PATH]

Python side: `Engine.pose(scene, rig=...)` on the rod `axdeform bench` poses (a tube 5 long,
radius 0.3, 64 vertices a ring), with the bench's rig of each frame, positions back as a new
numpy array: the median over the frames. Rust side, in the same run: `axdeform bench --json`
on the same rod and rigs, its `frames + deform + readback` medians (the pose and the read-back
of its positions through the Rust engine). Prints one JSON object with both, their ratio, and
what the Python call spends apart from the engine (the new array, the call itself).
"""

import argparse
import json
import math
import pathlib
import statistics
import subprocess
import sys
import time

import numpy as np

# The installed module, not python/axdeform/ beside this script (which holds no extension).
HERE = pathlib.Path(__file__).resolve().parent
sys.path = [p for p in sys.path if pathlib.Path(p or ".").resolve() != HERE]
import axdeform  # noqa: E402

REPO = HERE.parent


def bench_tube(vertices: int) -> axdeform.Mesh:
    """The bench's rod, vertex for vertex as `scenes::bench_tube` builds it (`shapes::tube`):
    rings along x from 0 to 5, 64 vertices a ring, the two cap centres last."""
    segments, x0, x1, radius = 64, 0.0, 5.0, 0.3
    rings = max(vertices // segments, 2)
    s = np.arange(rings) / (rings - 1)
    a = 2 * math.pi * np.arange(segments) / segments
    ring = np.stack([np.zeros(segments), radius * np.cos(a), radius * np.sin(a)], axis=1)
    positions = np.repeat(ring[None], rings, axis=0)
    positions[:, :, 0] = (x0 + (x1 - x0) * s)[:, None]
    positions = np.concatenate([positions.reshape(-1, 3), [[x0, 0, 0], [x1, 0, 0]]])
    r = np.arange(rings - 1)[:, None] * segments
    k = np.arange(segments)[None, :]
    a_, b_ = r + k, r + (k + 1) % segments
    c_, d_ = a_ + segments, b_ + segments
    sides = np.stack([np.stack([a_, b_, d_], -1), np.stack([a_, d_, c_], -1)], axis=2).reshape(-1, 3)
    start, end, last = rings * segments, rings * segments + 1, (rings - 1) * segments
    ks = np.arange(segments)
    caps = np.stack(
        [
            np.stack([np.full(segments, start), (ks + 1) % segments, ks], -1),
            np.stack([np.full(segments, end), last + ks, last + (ks + 1) % segments], -1),
        ],
        axis=1,
    ).reshape(-1, 3)
    return axdeform.Mesh(positions, np.concatenate([sides, caps]))


def bench_rig(frame: int) -> axdeform.Rig:
    """The bench's rig at `frame` (`scenes::bench_rig_json`)."""
    phase = frame * 0.1
    a, b, c = math.sin(phase), -math.cos(phase), 180.0 + 30.0 * math.sin(phase)
    return axdeform.Rig.from_dict(
        {
            "version": 1,
            "samples_per_curve": 1024,
            "curves": [
                {
                    "name": "rod",
                    "control_points": [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0], [5, 0, 0]],
                    "pose": {"control_points": [[0, 0, 0], [1, a, 0], [2, 0, a], [3, b, 0], [4, 0, b], [5, 0, 0]]},
                    "twist": {
                        "interpolation": "cubic",
                        "keys": [{"t": 0, "degrees": 0}, {"t": 0.5, "degrees": c}, {"t": 1, "degrees": 90}],
                    },
                }
            ],
        }
    )


def median_ms(f, rounds: int) -> float:
    times = []
    for i in range(rounds):
        clock = time.perf_counter()
        f(i)
        times.append((time.perf_counter() - clock) * 1e3)
    return statistics.median(times)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--vertices", type=int, default=1_000_000)
    p.add_argument("--frames", type=int, default=12)
    p.add_argument("--backend", choices=["gpu", "cpu"], default="gpu")
    p.add_argument("--axdeform", default=str(REPO / "target" / "release" / "axdeform"))
    args = p.parse_args()

    mesh = bench_tube(args.vertices)
    scene = axdeform.Scene(mesh, bench_rig(0))
    rigs = [bench_rig(f + 1) for f in range(args.frames)]
    engine = axdeform.Engine(args.backend)
    engine.pose(scene, rig=rigs[0])  # warm-up: the upload, and the first dispatches compile

    python_ms = median_ms(lambda i: engine.pose(scene, rig=rigs[i]), args.frames)
    array_ms = median_ms(lambda i: np.zeros((mesh.vertex_count, 3), np.float32), args.frames)

    done = subprocess.run(
        [args.axdeform, "bench", "--vertices", str(args.vertices), "--frames", str(args.frames),
         "--backend", args.backend, "--json"],
        capture_output=True, text=True, check=True,
    )
    rust = json.loads(done.stdout)
    stages = rust["stages"]
    # The CPU reference's positions are in memory already: it has no read-back stage.
    parts = [k for k in ("frames", "deform", "readback") if k in stages]
    rust_ms = sum(stages[k]["ms"] for k in parts)
    print(json.dumps({
        "vertices": mesh.vertex_count,
        "frames": args.frames,
        "backend": engine.backend,
        "adapter": engine.adapter,
        "python_pose_ms": round(python_ms, 3),
        "rust_pose_and_readback_ms": round(rust_ms, 3),
        "rust_stages_ms": {k: round(stages[k]["ms"], 3) for k in parts},
        "ratio_python_to_rust": round(python_ms / rust_ms, 3),
        "new_array_ms": round(array_ms, 3),
        "python": sys.version.split()[0],
    }, indent=2))


if __name__ == "__main__":
    main()
