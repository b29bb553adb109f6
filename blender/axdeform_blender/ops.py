"""Bind and unbind (docs/blender.md): `bpy.ops.axdeform.bind(curve="NAME")` on the active mesh
object, `bpy.ops.axdeform.unbind()`."""

import bpy
from bpy.props import StringProperty

from . import binding, curve_map
from .report import report


class AXDEFORM_OT_bind(bpy.types.Operator):
    """Bind the active mesh to a curve: the curve as it is now is the rest, as it is later the pose"""

    bl_idname = "axdeform.bind"
    bl_label = "Bind to curve"
    bl_options = {"REGISTER", "UNDO"}

    curve: StringProperty(name="Curve", description="The curve object's name")

    def execute(self, context):
        obj = context.active_object
        curve_obj = bpy.data.objects.get(self.curve)
        if obj is None or obj.type != "MESH":
            return report(self, {"ERROR"}, "the active object must be a mesh")
        if curve_obj is None:
            return report(self, {"ERROR"}, f"there is no object named {self.curve!r}")
        if obj.axdeform.bound:
            return report(self, {"ERROR"}, f"{obj.name!r} is bound already (unbind it first)")
        try:
            binding.bind(obj, curve_obj)
        except (curve_map.CurveRefused, ValueError, RuntimeError) as e:
            return report(self, {"ERROR"}, f"cannot bind {obj.name!r} to {self.curve!r}: {e}")
        return report(self, {"INFO"}, f"bound {obj.name!r} ({len(obj.data.vertices)} vertices) to {curve_obj.name!r}")


class AXDEFORM_OT_unbind(bpy.types.Operator):
    """Unbind the active mesh: its rest positions come back exactly, its handle Empties go"""

    bl_idname = "axdeform.unbind"
    bl_label = "Unbind"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        obj = context.active_object
        if obj is None or not obj.axdeform.bound:
            return report(self, {"ERROR"}, "the active object is not bound")
        binding.unbind(obj)
        return report(self, {"INFO"}, f"unbound {obj.name!r}: rest positions restored")


CLASSES = [AXDEFORM_OT_bind, AXDEFORM_OT_unbind]
