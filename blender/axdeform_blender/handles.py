"""LCF handles as Empties (docs/blender.md): an Empty at the LCF at t, its local X, Y, Z the
LCF's lx, ly, lz. Moving it moves the handle's position; turning it turns the tangent (its Z) and
x (its X); keyframing it animates the handle, and undo undoes it, as with any Empty."""

import bpy
import mathutils
import numpy as np
from bpy.props import FloatProperty

import axdeform

from . import binding
from .report import report


def lcf_matrix(rig_dict, curve, t):
    """The LCF at t of the rig's posed curve as a 4 × 4 world matrix (columns lx, ly, lz, origin)."""
    frames = axdeform.lcf(axdeform.Rig.from_dict(rig_dict), curve, [t])
    m = np.identity(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = frames["lx"][0], frames["ly"][0], frames["lz"][0], frames["origin"][0]
    return m


def add_handle(obj, t, name=None, matrix=None):
    """Adds a handle at t held by a new Empty (at the LCF there, or at `matrix`); returns it."""
    s = obj.axdeform
    rig = binding.rig_of(obj)
    curve = rig["curves"][0]["name"]
    m = lcf_matrix(rig, curve, t) if matrix is None else np.asarray(matrix, dtype=np.float64)
    k = len(s.handles)
    empty = bpy.data.objects.new(name or f"{obj.name}.handle.{k}", None)
    empty.empty_display_type = "ARROWS"
    empty.empty_display_size = 0.25
    collection = obj.users_collection[0] if obj.users_collection else bpy.context.scene.collection
    collection.objects.link(empty)
    empty.matrix_world = mathutils.Matrix([list(row) for row in m])
    item = s.handles.add()
    item.empty = empty
    item.t = t
    return empty


class AXDEFORM_OT_add_handle(bpy.types.Operator):
    """Add an LCF handle at t: an Empty at the frame there that the curve and its frames follow"""

    bl_idname = "axdeform.add_handle"
    bl_label = "Add handle"
    bl_options = {"REGISTER", "UNDO"}

    t: FloatProperty(name="t", min=0.0, max=1.0, default=0.5)

    def execute(self, context):
        obj = context.active_object
        if obj is None or not obj.axdeform.bound:
            return report(self, {"ERROR"}, "the active object is not bound to a curve (axdeform.bind first)")
        if any(abs(h.t - self.t) < 1e-12 for h in obj.axdeform.handles):
            return report(self, {"ERROR"}, f"{obj.name!r} has a handle at t = {self.t} already")
        try:
            empty = add_handle(obj, self.t)
        except (ValueError, RuntimeError) as e:
            return report(self, {"ERROR"}, str(e))
        binding.update(obj, force=True)
        report(self, {"INFO"}, f"added {empty.name} at t = {self.t}")
        return {"FINISHED"}


class AXDEFORM_OT_remove_handle(bpy.types.Operator):
    """Remove the active object's last handle and its Empty"""

    bl_idname = "axdeform.remove_handle"
    bl_label = "Remove handle"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        obj = context.active_object
        if obj is None or not obj.axdeform.bound or not obj.axdeform.handles:
            return report(self, {"ERROR"}, "no handle to remove")
        s = obj.axdeform
        h = s.handles[len(s.handles) - 1]
        if h.empty is not None:
            bpy.data.objects.remove(h.empty, do_unlink=True)
        s.handles.remove(len(s.handles) - 1)
        binding.update(obj, force=True)
        return {"FINISHED"}


CLASSES = [AXDEFORM_OT_add_handle, AXDEFORM_OT_remove_handle]
