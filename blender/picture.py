"""The README's Blender picture: a flat bar bound to a NURBS curve in bpy, three LCF handle
Empties — the root held, the middle lifted and its x turned, the tip swung down and turned —
rendered with Cycles on the CPU, headless. The curve as axdeform solves it is drawn as a thin
tube, each handle's place as a small sphere (Empties do not render).

    python blender/picture.py docs/blender_bar.png      (in the bpy venv, the wheel installed)
"""

import math
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import bpy  # noqa: E402
import mathutils  # noqa: E402
import numpy as np  # noqa: E402

import axdeform  # noqa: E402
import axdeform_blender  # noqa: E402
from axdeform_blender import binding  # noqa: E402


def main(out: str) -> None:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    axdeform_blender.register()
    scene = bpy.context.scene
    # A flat bar 4 long (an octagonal section twice as wide as thick), as the demo's.
    rings, seg = 160, 8
    x = np.repeat(np.linspace(0.0, 4.0, rings), seg)
    a = np.tile(2 * np.pi * np.arange(seg) / seg, rings)
    pts = np.stack([x, 0.12 * np.cos(a), 0.24 * np.sin(a)], axis=1)
    faces = [[r * seg + k, r * seg + (k + 1) % seg, (r + 1) * seg + (k + 1) % seg, (r + 1) * seg + k]
             for r in range(rings - 1) for k in range(seg)]
    faces += [list(range(seg))[::-1], [(rings - 1) * seg + k for k in range(seg)]]
    me = bpy.data.meshes.new("bar")
    me.from_pydata(pts.tolist(), [], faces)
    me.update()
    for p in me.polygons:
        p.use_smooth = True
    fish = bpy.data.objects.new("bar", me)
    scene.collection.objects.link(fish)
    cu = bpy.data.curves.new("spine", "CURVE")
    cu.dimensions = "3D"
    sp = cu.splines.new("NURBS")
    sp.points.add(8)
    for i, p in enumerate(sp.points):
        p.co = (0.5 * i, 0, 0, 1)
    sp.order_u, sp.use_endpoint_u = 4, True
    spine = bpy.data.objects.new("spine", cu)
    spine.hide_render = True
    scene.collection.objects.link(spine)
    bpy.context.view_layer.objects.active = fish
    bpy.ops.axdeform.bind(curve="spine")
    for t in (0.0, 0.5, 1.0):
        bpy.ops.axdeform.add_handle(t=t)
    middle, tip = fish.axdeform.handles[1].empty, fish.axdeform.handles[2].empty
    # Turned about their own axes, from the frames they were added at: Z is the tangent.
    def turn(empty, location, about, degrees):
        m = empty.matrix_world.copy()
        for axis, angle in zip(about, degrees):
            m = m @ mathutils.Matrix.Rotation(math.radians(angle), 4, axis)
        m.translation = location
        empty.matrix_world = m

    turn(middle, (1.9, 0.0, 0.5), "Z", (45,))
    turn(tip, (3.7, 0.0, -0.4), "YZ", (35, 150))
    bpy.context.view_layer.update()
    # The curve as axdeform solved it, as a thin tube.
    rig = axdeform.Rig.from_dict(binding.rig_of(fish))
    origins = axdeform.lcf(rig, "spine", np.linspace(0, 1, 200).tolist())["origin"]
    solved = bpy.data.curves.new("solved", "CURVE")
    solved.dimensions, solved.bevel_depth = "3D", 0.012
    line = solved.splines.new("POLY")
    line.points.add(len(origins) - 1)
    for p, q in zip(line.points, origins):
        p.co = (*q, 1)
    curve_obj = bpy.data.objects.new("solved", solved)
    scene.collection.objects.link(curve_obj)
    # Materials: the bar, the curve, the handles' marks.
    def material(name, rgb, alpha=1.0):
        mat = bpy.data.materials.new(name)
        mat.use_nodes = True
        bsdf = mat.node_tree.nodes["Principled BSDF"]
        bsdf.inputs["Base Color"].default_value = (*rgb, 1)
        bsdf.inputs["Alpha"].default_value = alpha
        return mat

    # The bar see-through, so the curve inside it shows.
    fish.data.materials.append(material("bar", (0.35, 0.45, 0.62), alpha=0.7))
    curve_obj.data.materials.append(material("curve", (0.02, 0.02, 0.02)))
    mark = material("handle", (1.0, 0.45, 0.0))
    mark.node_tree.nodes["Principled BSDF"].inputs["Emission Color"].default_value = (1.0, 0.45, 0.0, 1)
    mark.node_tree.nodes["Principled BSDF"].inputs["Emission Strength"].default_value = 2.0
    for h in fish.axdeform.handles:
        bpy.ops.mesh.primitive_uv_sphere_add(radius=0.08, location=h.empty.matrix_world.translation)
        bpy.context.active_object.data.materials.append(mark)
    bpy.context.view_layer.objects.active = fish
    # Camera, light, world.
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(cam)
    cam.location = (2.0, -6.5, 2.8)
    target = mathutils.Vector((1.9, 0.0, 0.05))
    cam.rotation_euler = (target - cam.location).to_track_quat("-Z", "Y").to_euler()
    scene.camera = cam
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    sun.data.energy = 3.0
    sun.rotation_euler = (math.radians(40), math.radians(20), math.radians(30))
    scene.collection.objects.link(sun)
    scene.world = bpy.data.worlds.new("world")
    scene.world.use_nodes = True
    scene.world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.97, 0.97, 0.98, 1)
    scene.view_settings.view_transform = "Standard"
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 24
    scene.render.resolution_x, scene.render.resolution_y = 900, 520
    scene.render.filepath = str(pathlib.Path(out).resolve())
    bpy.ops.render.render(write_still=True)
    print(out)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/blender_bar.png")
