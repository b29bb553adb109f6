"""axdeform for Blender: bend a mesh along a curve by grabbing its local coordinate frames —
LCF handles as Empties — live and baked, with self-intersection detection (docs/blender.md).

It stands on the axdeform Python module (the wheel the extension carries): binding, posing and
detection are the Rust library's. `register()` / `unregister()` are the extension's entry
points; tests put `blender/` on `sys.path` and call them.
"""

from . import bake, binding, handles, ops, panel, props, rig_io

_modules = [ops, handles, bake, rig_io, panel]


def register():
    import bpy

    props.register()
    for m in _modules:
        for c in m.CLASSES:
            bpy.utils.register_class(c)
    binding.register()


def unregister():
    import bpy

    binding.unregister()
    for m in reversed(_modules):
        for c in reversed(m.CLASSES):
            bpy.utils.unregister_class(c)
    props.unregister()
