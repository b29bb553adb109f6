"""A mesh bound to a curve: its rest kept on the mesh, its pose rebuilt whenever what it depends
on changes (docs/blender.md).

What the .blend keeps, on the mesh object (`obj.axdeform`, `props.py`) and its data:

- the rest positions, as the mesh attribute `axdeform_rest` (the mesh's own space);
- the rest rig (the curve as it was at bind, in world space) as JSON, and the mesh's world
  matrix at bind;
- the curve object, the frame, twist, scale, slide and solve settings, and the handles (each an
  Empty).

What it does not keep: the bound `axdeform.Scene` (every vertex's axial coordinates), rebuilt
on first use after a file is opened. The pose is the rest rig with the curve's points as they
are now as its `pose`, each handle Empty's location, Z and X axes as its position, tangent and
x, and the panel's settings: the rig `axdeform deform` reads (`rig_of`, `rig_io.py` writes it).

Updates come from two handlers: after a depsgraph update (a curve point edited, an Empty moved,
a property changed, an undo) and after a frame change (animated curves and Empties, a render).
Each bound object is posed only when what its rig reads has changed since its last pose, so the
update its own write causes is a no-op. During a render the interface is locked
(`render.use_lock_interface`, set at bind), which is what makes writing mesh data from a frame
handler safe there.
"""

import json

import bpy
import numpy as np

import axdeform

from . import curve_map

REST = "axdeform_rest"
FLAGS = "axdeform_flags"
SAMPLES = 1024

# Per bound object (by its bind id): the bound scene, and the inputs of its last pose.
_scenes = {}
_last_inputs = {}
# Per bound object: the array its poses are written into.
_buffers = {}
_engine = None


def engine():
    """The one engine of this Blender session: a hardware GPU when one opens, else the fast CPU
    backend (`auto`: lavapipe is passed over for it, as the engine's notes say)."""
    global _engine
    if _engine is None:
        _engine = axdeform.Engine("auto")
    return _engine


def forget():
    """Drops the bound scenes (a file was opened: they are rebuilt from what it keeps)."""
    _scenes.clear()
    _last_inputs.clear()
    _buffers.clear()


def mesh_positions(mesh):
    """The mesh's positions, (n, 3) float32 (through the `position` attribute: per-vertex RNA
    access, `vertices.foreach_get("co")`, costs some 60× more on a large mesh)."""
    n = len(mesh.vertices)
    co = np.empty(3 * n, dtype=np.float32)
    mesh.attributes["position"].data.foreach_get("vector", co)
    return co.reshape(n, 3)


def set_mesh_positions(mesh, positions):
    """Writes (n, 3) float32 positions into the mesh (the `position` attribute)."""
    mesh.attributes["position"].data.foreach_set("vector", np.ascontiguousarray(positions, dtype=np.float32).ravel())


def mesh_triangles(mesh):
    mesh.calc_loop_triangles()
    t = np.empty(3 * len(mesh.loop_triangles), dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", t)
    return t.reshape(-1, 3)


def rest_positions(obj):
    """The rest positions kept on the mesh (its own space), (n, 3) float32."""
    attr = obj.data.attributes[REST]
    co = np.empty(3 * len(obj.data.vertices), dtype=np.float32)
    attr.data.foreach_get("vector", co)
    return co.reshape(-1, 3)


def to_world(matrix, points):
    m = np.array(matrix, dtype=np.float64)
    return points.astype(np.float64) @ m[:3, :3].T + m[:3, 3]


def to_mesh_space(obj, world):
    """World positions (n, 3) float32 in `obj`'s own space (as they are where its matrix is the
    identity, the usual case)."""
    m = np.array(obj.matrix_world, dtype=np.float64)
    if np.array_equal(m, np.identity(4)):
        return world
    inverse = np.linalg.inv(m).astype(np.float32)
    return world @ inverse[:3, :3].T + inverse[:3, 3]


def bind_matrix(obj):
    return np.array(obj.axdeform.bind_matrix, dtype=np.float64).reshape(4, 4)


def bind(obj, curve_obj):
    """Binds `obj` (a mesh) to `curve_obj`: the curve as it stands is the rest. Raises
    `curve_map.CurveRefused` or `ValueError` with the reason; nothing is changed then."""
    if obj is None or obj.type != "MESH":
        raise ValueError("the active object must be a mesh")
    if len(obj.data.vertices) == 0:
        raise ValueError(f"mesh {obj.name!r} has no vertices")
    curve = curve_map.rig_curve(curve_obj)
    rest_rig = {"version": 1, "samples_per_curve": SAMPLES, "curves": [curve]}
    # Checked by the library before anything is written to the object.
    axdeform.Rig.from_dict(rest_rig)
    positions = mesh_positions(obj.data)
    matrix = np.array(obj.matrix_world, dtype=np.float64)
    if REST in obj.data.attributes:
        obj.data.attributes.remove(obj.data.attributes[REST])
    attr = obj.data.attributes.new(REST, "FLOAT_VECTOR", "POINT")
    attr.data.foreach_set("vector", positions.ravel())
    s = obj.axdeform
    s.curve = curve_obj
    s.rest_rig = json.dumps(rest_rig)
    s.bind_matrix = [v for row in matrix.tolist() for v in row]
    s.bind_id = f"{obj.name}:{curve_obj.name}:{id(positions)}"
    s.bound = True
    s.live = True
    scene_of(obj)
    bpy.context.scene.render.use_lock_interface = True
    update(obj, force=True)


def unbind(obj):
    """Restores the rest positions exactly and forgets the binding (its handle Empties too)."""
    s = obj.axdeform
    if REST in obj.data.attributes:
        set_mesh_positions(obj.data, rest_positions(obj))
        obj.data.attributes.remove(obj.data.attributes[REST])
    if FLAGS in obj.data.color_attributes:
        obj.data.color_attributes.remove(obj.data.color_attributes[FLAGS])
    for h in s.handles:
        if h.empty is not None:
            bpy.data.objects.remove(h.empty, do_unlink=True)
    s.handles.clear()
    _scenes.pop(s.bind_id, None)
    _last_inputs.pop(s.bind_id, None)
    s.bound = False
    s.curve = None
    s.rest_rig = ""
    s.bind_id = ""
    obj.data.update()


def rest_rig_of(obj):
    """The rest rig with the frame settings as they are now: the rest frames, which the vertices'
    (u, v, w) are measured in, follow the frame method and `up` (as `axdeform deform` binds)."""
    s = obj.axdeform
    rig = json.loads(s.rest_rig)
    rig["curves"][0]["frames"] = {"method": s.method, "up": list(s.up)}
    return rig


def scene_of(obj):
    """The bound scene of `obj`: bound again where this session has none (a file was opened) or
    the frame settings changed since."""
    s = obj.axdeform
    rest = rest_rig_of(obj)
    key = json.dumps(rest["curves"][0]["frames"], sort_keys=True)
    held = _scenes.get(s.bind_id)
    if held is None or held[0] != key:
        rig = axdeform.Rig.from_dict(rest)
        world = to_world(bind_matrix(obj), rest_positions(obj))
        held = (key, axdeform.Scene(axdeform.Mesh(world, mesh_triangles(obj.data)), rig))
        _scenes[s.bind_id] = held
    return held[1]


def _evaluated(o, depsgraph):
    return o.evaluated_get(depsgraph) if depsgraph is not None else o


def rig_of(obj, depsgraph=None):
    """The rig of `obj`'s pose as it stands: the rest rig with the curve's points now as its pose,
    the handle Empties as handles and the panel's settings (a dict shaped as the rig file)."""
    s = obj.axdeform
    rig = json.loads(s.rest_rig)
    curve = rig["curves"][0]
    if s.curve is not None:
        c = _evaluated(s.curve, depsgraph)
        spline = curve_map.spline_of(c)
        points = curve_map.world_points(c, spline)
        if len(points) != len(curve["control_points"]):
            raise curve_map.CurveRefused(
                f"curve {s.curve.name!r} has {len(points)} points; it had {len(curve['control_points'])} when bound"
            )
        curve["pose"] = {"control_points": points.tolist()}
    curve["frames"] = {"method": s.method, "up": list(s.up)}
    curve["twist"] = {"interpolation": s.twist_interpolation, "keys": [{"t": k.t, "degrees": k.value} for k in s.twist_keys]}
    curve["scale"] = {"interpolation": s.scale_interpolation, "keys": [{"t": k.t, "value": k.value} for k in s.scale_keys]}
    curve["edit"] = {"solve": s.solve, "falloff": s.falloff}
    curve["slide"] = s.slide
    curve["length"] = s.length
    handles = []
    for h in sorted(s.handles, key=lambda h: h.t):
        if h.empty is None:
            continue
        m = np.array(_evaluated(h.empty, depsgraph).matrix_world, dtype=np.float64)
        handle = {"t": h.t}
        if h.use_position:
            handle["position"] = m[:3, 3].tolist()
        if h.use_tangent:
            handle["tangent"] = m[:3, 2].tolist()
        if h.use_twist:
            handle["twist_degrees"] = h.twist
        elif h.use_x:
            handle["x"] = m[:3, 0].tolist()
        if h.use_scale:
            handle["scale"] = h.scale
        if h.use_reach:
            handle["reach"] = [h.reach[0], h.reach[1]]
        handles.append(handle)
    if handles:
        curve["handles"] = handles
    return rig


def _inputs(obj, depsgraph):
    """What a pose of `obj` reads, as a comparable value: its rig, the frame and its matrix."""
    return (json.dumps(rig_of(obj, depsgraph), sort_keys=True), tuple(map(tuple, obj.matrix_world)), obj.axdeform.detect)


def update(obj, depsgraph=None, force=False):
    """Poses `obj` where what its pose reads has changed (or `force`): writes the posed positions
    into the mesh (its own space) and, with detection on, the colours and counts."""
    s = obj.axdeform
    if not (s.bound and s.live):
        return False
    inputs = _inputs(obj, depsgraph)
    if not force and _last_inputs.get(s.bind_id) == inputs:
        return False
    scene = scene_of(obj)
    rig = axdeform.Rig.from_dict(json.loads(inputs[0]))
    eng = engine()
    # The engine writes into the object's own buffer, kept from frame to frame (no 12 MB
    # allocation a frame at 1 M vertices).
    buf = _buffers.get(s.bind_id)
    if buf is not None and buf.shape[0] != scene.vertex_count:
        buf = None
    world = eng.pose(scene, rig=rig, out=buf)
    _buffers[s.bind_id] = world
    set_mesh_positions(obj.data, to_mesh_space(obj, world))
    if s.detect:
        write_flags(obj, eng.detect(scene))
    elif FLAGS in obj.data.color_attributes:
        obj.data.color_attributes.remove(obj.data.color_attributes[FLAGS])
    obj.data.update()
    _last_inputs[s.bind_id] = inputs
    return True


def write_flags(obj, found):
    """The detection colours as the colour attribute `axdeform_flags` (red: self-intersecting,
    orange: folds, as every axdeform output), the counts on the object."""
    mesh = obj.data
    attr = mesh.color_attributes.get(FLAGS) or mesh.color_attributes.new(FLAGS, "FLOAT_COLOR", "POINT")
    rgb = found.colors()
    rgba = np.concatenate([rgb, np.ones((len(rgb), 1), np.float32)], axis=1)
    attr.data.foreach_set("color", rgba.ravel())
    obj.axdeform.flagged_count = int(found.flagged.size)
    obj.axdeform.fold_count = int(found.folds.size)


def bound_objects(scene):
    return [o for o in scene.objects if o.type == "MESH" and o.axdeform.bound and o.axdeform.live]


def _update_all(scene, depsgraph):
    """Poses every bound object whose inputs changed; True where any was written."""
    wrote = False
    for obj in bound_objects(scene):
        try:
            wrote |= update(obj, depsgraph)
        except (ValueError, RuntimeError) as e:
            # A pose that cannot be met keeps the last good one; the panel says why.
            if obj.axdeform.error != str(e):
                obj.axdeform.error = str(e)
        else:
            if obj.axdeform.error:
                obj.axdeform.error = ""
    return wrote


@bpy.app.handlers.persistent
def on_depsgraph_update(scene, depsgraph):
    _update_all(scene, depsgraph)


@bpy.app.handlers.persistent
def on_frame_change(scene, depsgraph):
    # The frame's evaluated meshes must be the new poses before anything reads them (a render
    # takes the depsgraph as this handler leaves it).
    if _update_all(scene, depsgraph):
        depsgraph.update()


@bpy.app.handlers.persistent
def on_load(*_):
    forget()


HANDLERS = [
    (bpy.app.handlers.depsgraph_update_post, on_depsgraph_update),
    (bpy.app.handlers.frame_change_post, on_frame_change),
    (bpy.app.handlers.load_post, on_load),
]


def register():
    for handlers, f in HANDLERS:
        if f not in handlers:
            handlers.append(f)


def unregister():
    for handlers, f in HANDLERS:
        if f in handlers:
            handlers.remove(f)
    forget()
