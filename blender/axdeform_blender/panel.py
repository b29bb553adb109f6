"""The sidebar panel "axdeform" in the 3D viewport (N): bind, the handles, the frame method,
twist and scale keys, solve and falloff, slide and length, detection and its counts, bake."""

import bpy


class AXDEFORM_PT_panel(bpy.types.Panel):
    bl_idname = "AXDEFORM_PT_panel"
    bl_label = "axdeform"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "axdeform"

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "MESH"

    def draw(self, context):
        layout = self.layout
        obj = context.active_object
        s = obj.axdeform
        if not s.bound:
            layout.label(text="Bind to a curve (NURBS or Poly, one spline):")
            for c in (o for o in context.scene.objects if o.type == "CURVE"):
                layout.operator("axdeform.bind", text=f"Bind to {c.name}").curve = c.name
            layout.operator("axdeform.import_rig")
            return
        layout.label(text=f"Bound to {s.curve.name if s.curve else '(missing curve)'}")
        if s.error:
            layout.label(text=s.error, icon="ERROR")
        row = layout.row()
        row.prop(s, "live")
        row.operator("axdeform.unbind")
        box = layout.box()
        box.label(text="Handles")
        for h in s.handles:
            r = box.row()
            r.prop(h, "t")
            r.prop(h, "use_position", text="P")
            r.prop(h, "use_tangent", text="T")
            r.prop(h, "use_x", text="X")
            r.prop(h, "use_reach", text="Reach")
            if h.use_reach:
                box.prop(h, "reach")
        r = box.row()
        r.operator("axdeform.add_handle")
        r.operator("axdeform.remove_handle")
        box = layout.box()
        box.prop(s, "method")
        if s.method == "normal_projection":
            box.prop(s, "up")
        box.prop(s, "solve")
        box.prop(s, "falloff")
        box.prop(s, "slide")
        box.prop(s, "length")
        for label, keys, interp in (("Twist keys", "twist_keys", "twist_interpolation"), ("Scale keys", "scale_keys", "scale_interpolation")):
            b = layout.box()
            b.label(text=label)
            b.prop(s, interp)
            for k in getattr(s, keys):
                r = b.row()
                r.prop(k, "t")
                r.prop(k, "value")
        box = layout.box()
        box.prop(s, "detect")
        if s.detect:
            box.label(text=f"{s.flagged_count} vertices self-intersecting (red), {s.fold_count} folded (orange)")
        layout.operator("axdeform.bake")
        row = layout.row()
        row.operator("axdeform.export_rig")
        row.operator("axdeform.import_rig")


CLASSES = [AXDEFORM_PT_panel]
