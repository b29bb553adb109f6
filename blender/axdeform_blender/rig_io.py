"""Rig files in and out (docs/blender.md): `bpy.ops.axdeform.export_rig(filepath=…)` writes the
active mesh's rig — the curve as bound (rest), the curve now (pose), the handles from their
Empties, the panel's settings — so `axdeform deform` on the mesh's rest gives the pose Blender
shows; `import_rig(filepath=…)` makes the rig's curve a NURBS curve object, binds the active mesh
to it, poses it and adds an Empty for each handle."""

import json

import bpy
import numpy as np
from bpy.props import StringProperty

import axdeform

from . import binding, handles
from .report import report


def rig_json(obj):
    """The active rig through the library: a rig file's text, every field written."""
    return axdeform.Rig.from_dict(binding.rig_of(obj)).to_json()


class AXDEFORM_OT_export_rig(bpy.types.Operator):
    """Write the active mesh's rig (curve, pose, handles, keys) as an axdeform rig file"""

    bl_idname = "axdeform.export_rig"
    bl_label = "Export rig"

    filepath: StringProperty(name="File", subtype="FILE_PATH", default="//rig.json")

    def execute(self, context):
        obj = context.active_object
        if obj is None or not obj.axdeform.bound:
            return report(self, {"ERROR"}, "the active object is not bound to a curve")
        try:
            text = rig_json(obj)
            with open(bpy.path.abspath(self.filepath), "w") as f:
                f.write(text)
        except (ValueError, RuntimeError, OSError) as e:
            return report(self, {"ERROR"}, f"cannot export the rig: {e}")
        return report(self, {"INFO"}, f"wrote {self.filepath}")


def _matrix(handle):
    """An Empty's matrix for a handle's targets (position, tangent as Z, x as X where given)."""
    z = np.array(handle.get("tangent", [0, 0, 1]), dtype=np.float64)
    z /= np.linalg.norm(z)
    x = np.array(handle.get("x", [1, 0, 0] if abs(z[0]) < 0.9 else [0, 1, 0]), dtype=np.float64)
    x -= z * x.dot(z)
    x /= np.linalg.norm(x)
    m = np.identity(4)
    m[:3, 0], m[:3, 1], m[:3, 2] = x, np.cross(z, x), z
    m[:3, 3] = handle.get("position", [0, 0, 0])
    return m


class AXDEFORM_OT_import_rig(bpy.types.Operator):
    """Read an axdeform rig file: its curve becomes a NURBS curve object the active mesh is bound to"""

    bl_idname = "axdeform.import_rig"
    bl_label = "Import rig"
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(name="File", subtype="FILE_PATH")

    def execute(self, context):
        obj = context.active_object
        if obj is None or obj.type != "MESH":
            return report(self, {"ERROR"}, "the active object must be a mesh")
        if obj.axdeform.bound:
            return report(self, {"ERROR"}, f"{obj.name!r} is bound already (unbind it first)")
        try:
            rig = axdeform.Rig.load(bpy.path.abspath(self.filepath))
        except axdeform.InputError as e:
            return report(self, {"ERROR"}, str(e))
        doc = rig.to_dict()
        if len(doc["curves"]) != 1:
            return report(self, {"ERROR"}, f"{self.filepath}: {len(doc['curves'])} curves; the extension binds a mesh to one")
        c = doc["curves"][0]
        name = c["name"]
        data = bpy.data.curves.new(name, "CURVE")
        data.dimensions = "3D"
        spline = data.splines.new("POLY" if c["degree"] == 1 else "NURBS")
        rest = rig.control_points(name)
        spline.points.add(len(rest) - 1)
        for p, q in zip(spline.points, rest):
            p.co = (*q, 1.0)
        spline.use_cyclic_u = c["closed"]
        if spline.type == "NURBS":
            spline.order_u = c["degree"] + 1
            spline.use_endpoint_u = not c["closed"]
        curve_obj = bpy.data.objects.new(name, data)
        context.scene.collection.objects.link(curve_obj)
        try:
            binding.bind(obj, curve_obj)
        except (ValueError, RuntimeError) as e:
            bpy.data.objects.remove(curve_obj, do_unlink=True)
            return report(self, {"ERROR"}, f"cannot bind {obj.name!r} to the rig's curve: {e}")
        # The pose: the curve's points moved, the settings and keys, the handles' Empties.
        for p, q in zip(spline.points, rig.control_points(name, pose=True)):
            p.co = (*q, 1.0)
        s = obj.axdeform
        s.method = c["frames"]["method"]
        s.up = c["frames"]["up"]
        s.twist_interpolation = c["twist"]["interpolation"]
        for k in c["twist"]["keys"]:
            item = s.twist_keys.add()
            item.t, item.value = k["t"], k["degrees"]
        s.scale_interpolation = c["scale"]["interpolation"]
        for k in c["scale"]["keys"]:
            item = s.scale_keys.add()
            item.t, item.value = k["t"], k["value"]
        s.solve, s.falloff = c["edit"]["solve"], c["edit"]["falloff"]
        s.slide, s.length = c["slide"], c["length"]
        for h in c.get("handles", []):
            handles.add_handle(obj, h["t"], matrix=_matrix(h))
            item = s.handles[len(s.handles) - 1]
            item.use_position, item.use_tangent, item.use_x = "position" in h, "tangent" in h, "x" in h
            if "twist_degrees" in h:
                item.use_twist, item.twist = True, h["twist_degrees"]
            if "scale" in h:
                item.use_scale, item.scale = True, h["scale"]
            if "reach" in h:
                item.use_reach, item.reach = True, h["reach"]
        binding.update(obj, force=True)
        return report(self, {"INFO"}, f"imported {self.filepath}: {obj.name!r} bound to {name!r}")


CLASSES = [AXDEFORM_OT_export_rig, AXDEFORM_OT_import_rig]
