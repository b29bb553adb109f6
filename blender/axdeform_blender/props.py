"""What the .blend keeps of a binding (`obj.axdeform` on a mesh object): the rest rig, the curve,
the frame, twist, scale, slide and solve settings, the handles and the detection toggle.
Changing any of them poses the mesh again (the depsgraph handler in `binding.py`)."""

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)


def _is_curve(_self, obj):
    return obj.type == "CURVE"


class AXDEFORM_PG_key(bpy.types.PropertyGroup):
    """A twist (degrees) or scale key at parameter t."""

    t: FloatProperty(name="t", min=0.0, max=1.0, default=0.0, description="Where on the curve (0 to 1)")
    value: FloatProperty(name="Value", default=0.0, description="Twist in degrees, or scale")


class AXDEFORM_PG_handle(bpy.types.PropertyGroup):
    """An LCF handle: the Empty that holds it and what it constrains at parameter t."""

    empty: PointerProperty(name="Empty", type=bpy.types.Object, description="Its location, Z and X axes are the LCF's")
    t: FloatProperty(name="t", min=0.0, max=1.0, default=0.5, description="Where on the curve the handle's LCF is")
    use_position: BoolProperty(name="Position", default=True, description="The curve passes through the Empty")
    use_tangent: BoolProperty(name="Tangent", default=True, description="The curve's tangent is the Empty's Z axis")
    use_x: BoolProperty(name="X", default=True, description="The LCF's x axis is the Empty's X axis")
    use_twist: BoolProperty(name="Twist", default=False, description="Set the twist here instead of the x axis")
    twist: FloatProperty(name="Twist", default=0.0, description="θ at the handle, degrees")
    use_scale: BoolProperty(name="Scale", default=False, description="Set the cross-section's scale here")
    scale: FloatProperty(name="Scale", default=1.0, min=0.0)
    use_reach: BoolProperty(name="Reach", default=False, description="Only this part of the curve moves for the handle")
    reach: FloatVectorProperty(name="Reach", size=2, min=0.0, max=1.0, default=(0.0, 1.0))


METHODS = [
    ("normal_projection", "Normal projection", "ly is the up vector projected onto the normal plane (thesis eq 9)"),
    ("rotation_minimizing", "Rotation minimizing", "Frames carried along without turning about the tangent"),
    ("frenet", "Frenet", "The principal normal frame (thesis eq 6)"),
]
INTERPOLATIONS = [
    ("cosine", "Cosine", "Eased between keys (thesis eq 16)"),
    ("linear", "Linear", "Straight between keys (eq 14)"),
    ("cubic", "Cubic", "A smooth spline through every key"),
]


class AXDEFORM_PG_object(bpy.types.PropertyGroup):
    """A mesh object's axdeform binding."""

    bound: BoolProperty(name="Bound", default=False)
    live: BoolProperty(name="Live", default=True, description="Pose the mesh as its inputs change (off once baked)")
    curve: PointerProperty(name="Curve", type=bpy.types.Object, poll=_is_curve)
    rest_rig: StringProperty(name="Rest rig", description="The curve as bound, a rig file's JSON")
    bind_matrix: FloatVectorProperty(name="Bind matrix", size=16)
    bind_id: StringProperty(name="Bind id")
    method: EnumProperty(name="Frames", items=METHODS, default="normal_projection")
    up: FloatVectorProperty(name="Up", size=3, default=(0.0, 0.0, 1.0), description="Normal projection's up vector")
    twist_keys: CollectionProperty(type=AXDEFORM_PG_key)
    twist_interpolation: EnumProperty(name="Twist", items=INTERPOLATIONS, default="cosine")
    scale_keys: CollectionProperty(type=AXDEFORM_PG_key)
    scale_interpolation: EnumProperty(name="Scale", items=INTERPOLATIONS, default="cosine")
    solve: EnumProperty(
        name="Solve",
        items=[
            ("smooth", "Smooth", "The change fades over the falloff: one bump per lift"),
            ("least_change", "Least change", "The least change of the control points (the thesis's rule)"),
        ],
        default="smooth",
    )
    falloff: FloatProperty(name="Falloff", min=0.001, max=4.0, default=0.25, description="Parameter length a handle's change fades over")
    slide: FloatProperty(name="Slide", default=0.0, description="Moves the mesh along the curve, a fraction of its length")
    length: EnumProperty(
        name="Length",
        items=[("stretch", "Stretch", "The mesh stretches with the curve"), ("keep", "Keep", "The mesh keeps its length")],
        default="stretch",
    )
    handles: CollectionProperty(type=AXDEFORM_PG_handle)
    detect: BoolProperty(name="Detect", default=False, description="Colour where the surface runs into itself (axdeform_flags)")
    flagged_count: IntProperty(name="Flagged")
    fold_count: IntProperty(name="Folds")
    error: StringProperty(name="Error", description="Why the last pose could not be met (the last good one stays)")


CLASSES = [AXDEFORM_PG_key, AXDEFORM_PG_handle, AXDEFORM_PG_object]


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.Object.axdeform = PointerProperty(type=AXDEFORM_PG_object)
    bpy.types.WindowManager.axdeform_report = StringProperty(name="Last report")


def unregister():
    del bpy.types.WindowManager.axdeform_report
    del bpy.types.Object.axdeform
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
