"""A frame change on a ~1 M-vertex mesh: the axdeform extension beside Blender's own Curve
modifier on the same mesh and curve, in one run (BENCHMARKS.md, *Blender*). Run by hand, in the
bpy venv with the wheel installed:

    python blender/bench.py [--vertices 1000000] [--frames 8]

The mesh is a tube along x; the curve a NURBS one whose second point is keyframed to move, so
every frame poses anew. Each side runs alone in its own scene (the other not evaluated); a frame
is `scene.frame_set(f)` until the evaluated mesh holds the new pose, median of the frames. The
extension's frame is split into its parts: reading the rig (curve, Empties, settings), the pose
and its read-back (the engine), the world → mesh-space transform, and writing the positions
into Blender (`foreach_set`, `mesh.update`, re-evaluation). Last, the same pose on each of the
module's backends alone (`cpu-fast`, `cpu`, and `gpu` where an adapter opens): frames + deform +
read-back, what the modifier's frame is weighed against in BENCHMARKS.md.
"""

import argparse
import json
import pathlib
import statistics
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

import axdeform  # noqa: E402
import axdeform_blender  # noqa: E402
from axdeform_blender import binding  # noqa: E402


def tube(vertices):
    seg = 64
    rings = max(vertices // seg, 2)
    x = np.repeat(np.linspace(0.0, 4.0, rings), seg)
    a = np.tile(2 * np.pi * np.arange(seg) / seg, rings)
    pts = np.stack([x, 0.3 * np.cos(a), 0.3 * np.sin(a)], axis=1).astype(np.float32)
    r = np.arange(rings - 1)[:, None] * seg
    k = np.arange(seg)[None, :]
    quads = np.stack([r + k, r + (k + 1) % seg, r + seg + (k + 1) % seg, r + seg + k], axis=-1).reshape(-1, 4)
    me = bpy.data.meshes.new("tube")
    me.vertices.add(len(pts))
    me.attributes["position"].data.foreach_set("vector", pts.ravel())
    me.loops.add(quads.size)
    me.loops.foreach_set("vertex_index", quads.ravel().astype(np.int32))
    me.polygons.add(len(quads))
    me.polygons.foreach_set("loop_start", (4 * np.arange(len(quads))).astype(np.int32))
    me.update(calc_edges=True)
    return me


def animated_curve(scene, name):
    cu = bpy.data.curves.new(name, "CURVE")
    cu.dimensions = "3D"
    sp = cu.splines.new("NURBS")
    sp.points.add(4)
    for i, p in enumerate(sp.points):
        p.co = (float(i), 0, 0, 1)
    sp.order_u, sp.use_endpoint_u = 4, True
    obj = bpy.data.objects.new(name, cu)
    scene.collection.objects.link(obj)
    for f, y in ((1, 0.0), (50, 1.5)):
        sp.points[2].co = (2.0, y, 0.3 * y, 1)
        cu.keyframe_insert('splines[0].points[2].co', frame=f)
    return obj


def frames(scene, obj, count):
    """Median ms of a frame change until the evaluated mesh holds the new pose."""
    times = []
    for f in range(2, 2 + count):
        clock = time.perf_counter()
        scene.frame_set(f)
        data = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
        data.vertices[len(data.vertices) - 1].co.to_tuple()
        times.append((time.perf_counter() - clock) * 1e3)
    return statistics.median(times)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--vertices", type=int, default=1_000_000)
    p.add_argument("--frames", type=int, default=8)
    args = p.parse_args()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    axdeform_blender.register()

    scene = bpy.context.scene
    # Blender's Curve modifier, alone in the scene.
    ob = bpy.data.objects.new("tube_modifier", tube(args.vertices))
    scene.collection.objects.link(ob)
    curve = animated_curve(scene, "path_modifier")
    mod = ob.modifiers.new("curve", "CURVE")
    mod.object, mod.deform_axis = curve, "POS_X"
    scene.frame_set(1)
    modifier_ms = frames(scene, ob, args.frames)
    vertices = len(ob.data.vertices)
    bpy.data.objects.remove(ob, do_unlink=True)
    bpy.data.objects.remove(curve, do_unlink=True)

    # The extension, alone in the scene after it.
    ob2 = bpy.data.objects.new("tube_axdeform", tube(args.vertices))
    scene.collection.objects.link(ob2)
    curve2 = animated_curve(scene, "path_axdeform")
    bpy.context.view_layer.objects.active = ob2
    bpy.ops.axdeform.bind(curve=curve2.name)
    scene.frame_set(1)
    extension_ms = frames(scene, ob2, args.frames)

    # The extension's frame in parts, on the last pose.
    dg = bpy.context.evaluated_depsgraph_get()
    clock = time.perf_counter()
    rig = axdeform.Rig.from_dict(binding.rig_of(ob2, dg))
    rig_ms = (time.perf_counter() - clock) * 1e3
    bound = binding.scene_of(ob2)
    eng = binding.engine()
    clock = time.perf_counter()
    world = eng.pose(bound, rig=rig)
    pose_ms = (time.perf_counter() - clock) * 1e3
    clock = time.perf_counter()
    local = binding.to_mesh_space(ob2, world)
    transform_ms = (time.perf_counter() - clock) * 1e3
    clock = time.perf_counter()
    binding.set_mesh_positions(ob2.data, local)
    ob2.data.update()
    bpy.context.view_layer.update()
    write_ms = (time.perf_counter() - clock) * 1e3
    # The same bound scene and pose on each of the module's backends, alone (no Blender
    # write): frames + deform + the read-back into a kept numpy array, and frames + deform
    # alone (the engine's own timings), medians of the frames.
    engines = {}
    for name in ("cpu-fast", "cpu", "gpu"):
        try:
            e = axdeform.Engine(name)
        except axdeform.GpuError:
            continue
        out = e.pose(bound, rig=rig)
        times, inner = [], []
        for _ in range(args.frames):
            clock = time.perf_counter()
            e.pose(bound, rig=rig, out=out)
            times.append((time.perf_counter() - clock) * 1e3)
            t = e.timings(bound)
            inner.append(t.get("frames", 0.0) + t["deform"])
        label = name if name != "gpu" else f"gpu ({e.adapter})"
        engines[label] = {"pose_and_readback": round(statistics.median(times), 2),
                          "frames_plus_deform": round(statistics.median(inner), 2)}
    print(json.dumps({
        "vertices": vertices,
        "frames": args.frames,
        "blender": bpy.app.version_string,
        "engine": eng.backend,
        "adapter": eng.adapter,
        "curve_modifier_frame_ms": round(modifier_ms, 1),
        "axdeform_frame_ms": round(extension_ms, 1),
        "ratio_modifier_to_axdeform": round(modifier_ms / extension_ms, 2),
        "axdeform_parts_ms": {"rig": round(rig_ms, 1), "pose_and_readback": round(pose_ms, 1),
                              "to_mesh_space": round(transform_ms, 1), "write_and_evaluate": round(write_ms, 1)},
        "engine_pose_ms": engines,
        "ratio_modifier_to_cpu_fast_frames_plus_deform": round(modifier_ms / engines["cpu-fast"]["frames_plus_deform"], 1),
    }, indent=2))


if __name__ == "__main__":
    main()
