"""Bake (docs/blender.md): every frame of a range posed and written as a PC2 point cache (the
axdeform module's writer), and Blender's own Mesh Cache modifier added to play it, so a render
farm plays the result without the extension. The mesh is left at rest under the modifier, and
the live pose is turned off for it (turn `Live` on again to edit)."""

import bpy
import numpy as np
from bpy.props import IntProperty, StringProperty

import axdeform

from . import binding
from .report import report

MODIFIER = "axdeform cache"


class AXDEFORM_OT_bake(bpy.types.Operator):
    """Bake the active mesh's pose over a frame range to a PC2 point cache and play it with a Mesh Cache modifier"""

    bl_idname = "axdeform.bake"
    bl_label = "Bake to PC2"
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(name="File", subtype="FILE_PATH", default="//axdeform.pc2")
    frame_start: IntProperty(name="Start", default=1)
    frame_end: IntProperty(name="End", default=250)

    def execute(self, context):
        obj = context.active_object
        if obj is None or not obj.axdeform.bound:
            return report(self, {"ERROR"}, "the active object is not bound to a curve")
        if self.frame_end < self.frame_start:
            return report(self, {"ERROR"}, f"frames {self.frame_start}..{self.frame_end} run backwards")
        scene = context.scene
        here = scene.frame_current
        obj.axdeform.live = True
        existing = obj.modifiers.get(MODIFIER)
        if existing is not None:
            obj.modifiers.remove(existing)
        count = self.frame_end - self.frame_start + 1
        n = len(obj.data.vertices)
        frames = np.empty((count, n, 3), dtype=np.float32)
        wm = context.window_manager
        wm.progress_begin(0, count)
        try:
            for k, f in enumerate(range(self.frame_start, self.frame_end + 1)):
                scene.frame_set(f)
                binding.update(obj, context.evaluated_depsgraph_get())
                frames[k] = binding.mesh_positions(obj.data)
                wm.progress_update(k + 1)
            path = bpy.path.abspath(self.filepath)
            axdeform.write_pc2(path, frames, start_frame=float(self.frame_start))
        except (ValueError, RuntimeError, OSError) as e:
            return report(self, {"ERROR"}, f"bake failed: {e}")
        finally:
            wm.progress_end()
            scene.frame_set(here)
        # The cache plays over the rest, with the extension or without it.
        obj.axdeform.live = False
        binding.set_mesh_positions(obj.data, binding.rest_positions(obj))
        obj.data.update()
        mod = obj.modifiers.new(MODIFIER, "MESH_CACHE")
        mod.cache_format = "PC2"
        mod.filepath = self.filepath
        # Blender's Mesh Cache plays sample k at scene frame frame_start + k.
        mod.frame_start = float(self.frame_start)
        mod.deform_mode = "OVERWRITE"
        return report(self, {"INFO"}, f"baked frames {self.frame_start}..{self.frame_end} to {self.filepath}")


CLASSES = [AXDEFORM_OT_bake]
