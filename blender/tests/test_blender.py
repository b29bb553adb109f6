"""The Blender extension inside bpy 5.0.1 (Blender as a Python module, headless): a rod bound to a
NURBS curve follows the curve, its handle Empties and the frame exactly as `axdeform deform`
poses the exported rig; a bake's PC2 frames are the live poses and Blender's Mesh Cache plays
them; unbind restores the rest; a saved and reopened file still deforms; refusals change
nothing; the detection colours are the command line's flags.

Run with the bpy venv's Python: `python -m pytest blender/tests` (`.ci/run` does)."""

import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

BLENDER = pathlib.Path(__file__).resolve().parents[1]
REPO = BLENDER.parent
sys.path.insert(0, str(BLENDER))

import bpy  # noqa: E402

import axdeform  # noqa: E402
import axdeform_blender  # noqa: E402
from axdeform_blender import binding  # noqa: E402

ROD = REPO / "examples" / "rod" / "rod.obj"


def cli() -> pathlib.Path:
    path = pathlib.Path(os.environ.get("AXDEFORM_BIN", REPO / "target" / "release" / "axdeform"))
    if not path.exists():
        pytest.fail(f"no axdeform binary at {path}: cargo build --release, or set AXDEFORM_BIN")
    return path


def deform(rig: pathlib.Path, out: pathlib.Path, *extra: str) -> subprocess.CompletedProcess:
    done = subprocess.run([str(cli()), "deform", "--mesh", str(ROD), "--rig", str(rig), "--out", str(out), *extra],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done


def obj_positions(path: pathlib.Path) -> np.ndarray:
    return np.array([l.split()[1:4] for l in path.read_text().splitlines() if l.startswith("v ")], dtype=np.float64)


def diagonal(p: np.ndarray) -> float:
    return float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))


@pytest.fixture
def blank():
    """An empty scene with the extension registered (and unregistered after)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    axdeform_blender.register()
    yield bpy.context.scene
    axdeform_blender.unregister()


def add_rod(name="rod"):
    m = axdeform.Mesh.load(ROD)
    me = bpy.data.meshes.new(name)
    me.from_pydata(m.positions.tolist(), [], m.triangles.tolist())
    me.update()
    obj = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    return obj


def add_nurbs(points, name="axis", order=4, weights=None, cyclic=False):
    cu = bpy.data.curves.new(name, "CURVE")
    cu.dimensions = "3D"
    sp = cu.splines.new("NURBS")
    sp.points.add(len(points) - 1)
    for i, (p, q) in enumerate(zip(sp.points, points)):
        p.co = (*q, 1.0 if weights is None else weights[i])
    sp.order_u = order
    sp.use_endpoint_u = True
    sp.use_cyclic_u = cyclic
    obj = bpy.data.objects.new(name, cu)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def positions(obj, evaluated=True):
    """The mesh's positions as Blender evaluates them (what a render and exporters read)."""
    bpy.context.view_layer.update()
    data = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data if evaluated else obj.data
    co = np.empty(3 * len(data.vertices), dtype=np.float32)
    data.vertices.foreach_get("co", co)
    return co.reshape(-1, 3)


def bound_rod():
    rod = add_rod()
    axis = add_nurbs([(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0)])
    assert bpy.ops.axdeform.bind(curve="axis") == {"FINISHED"}, bpy.context.window_manager.axdeform_report
    return rod, axis


def matches_cli(rod, tmp_path, name="rig.json", tolerance=1e-5):
    rig = tmp_path / name
    assert bpy.ops.axdeform.export_rig(filepath=str(rig)) == {"FINISHED"}
    out = tmp_path / (name + ".obj")
    deform(rig, out, "--backend", "cpu")
    want = obj_positions(out)
    off = float(np.abs(positions(rod).astype(np.float64) - want).max()) / diagonal(want)
    assert off <= tolerance, f"{off:.3g} of the diagonal from axdeform deform"
    return want


def test_a_rod_follows_its_nurbs_curve_handles_and_frame_as_axdeform_deform_poses_the_exported_rig(blank, tmp_path):
    rod, axis = bound_rod()
    rest = positions(rod).copy()
    assert np.allclose(rest, axdeform.Mesh.load(ROD).positions, atol=1e-6), "bound at rest: nothing moves"
    assert bpy.ops.axdeform.add_handle(t=1.0) == {"FINISHED"}
    empty = rod.axdeform.handles[0].empty
    assert empty.name == "rod.handle.0"
    lcf = axdeform.lcf(axdeform.Rig.from_dict(binding.rig_of(rod)), "axis", [1.0])
    m = np.array(empty.matrix_world)
    assert np.allclose(m[:3, 3], lcf["origin"][0], atol=1e-5) and np.allclose(m[:3, 0], lcf["lx"][0], atol=1e-5)
    assert np.allclose(m[:3, 2], lcf["lz"][0], atol=1e-5), "the Empty's local axes are the LCF's"
    # Move and turn the handle, edit a curve point, and animate the Empty over the frames.
    empty.location = (2.5, 1.0, 0.5)
    empty.rotation_euler = (0.3, -0.4, 0.2)
    empty.keyframe_insert("location", frame=1)
    empty.location = (2.0, 1.5, 1.0)
    empty.keyframe_insert("location", frame=11)
    axis.data.splines[0].points[1].co = (1, 0.3, 0, 1)
    axis.data.update_tag()
    moved = []
    for frame in (1, 6, 11):
        bpy.context.scene.frame_set(frame)
        want = matches_cli(rod, tmp_path, f"frame{frame}.json")
        moved.append(want)
    assert not np.allclose(moved[0], moved[2]), "the animated handle moves the rod"
    assert np.abs(moved[0] - rest).max() > 0.5


def test_a_baked_animation_is_the_live_poses_and_the_mesh_cache_plays_it(blank, tmp_path):
    rod, _ = bound_rod()
    bpy.ops.axdeform.add_handle(t=1.0)
    empty = rod.axdeform.handles[0].empty
    for frame, z in ((1, 0.0), (5, 1.2), (9, -0.8)):
        empty.location = (3.0, 0.5, z)
        empty.keyframe_insert("location", frame=frame)
    live = []
    for frame in range(1, 10):
        bpy.context.scene.frame_set(frame)
        live.append(positions(rod).copy())
    pc2 = tmp_path / "rod.pc2"
    assert bpy.ops.axdeform.bake(filepath=str(pc2), frame_start=1, frame_end=9) == {"FINISHED"}
    start, samples = axdeform.read_pc2(pc2)
    assert start == 1.0 and samples.shape == (9, len(live[0]), 3)
    for k, frame in enumerate(range(1, 10)):
        assert np.array_equal(samples[k], live[k]), f"PC2 sample {k} is the live pose of frame {frame}"
    mod = rod.modifiers["axdeform cache"]
    assert mod.type == "MESH_CACHE" and mod.cache_format == "PC2" and not rod.axdeform.live
    # The cache plays without the extension's handlers: unregister, then play the frames.
    axdeform_blender.unregister()
    try:
        for k, frame in enumerate(range(1, 10)):
            bpy.context.scene.frame_set(frame)
            assert np.allclose(positions(rod), samples[k], atol=1e-6), f"the Mesh Cache plays frame {frame}"
        assert np.allclose(positions(rod, evaluated=False), binding.rest_positions(rod)), "under the cache the mesh is at rest"
    finally:
        axdeform_blender.register()


def test_unbind_restores_the_rest_exactly_and_a_reopened_file_still_deforms(blank, tmp_path):
    rod = add_rod()
    rest = positions(rod, evaluated=False).copy()
    add_nurbs([(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0)])
    assert bpy.ops.axdeform.bind(curve="axis") == {"FINISHED"}
    bpy.ops.axdeform.add_handle(t=0.5)
    rod.axdeform.handles[0].empty.location = (1.5, 0.8, 0.3)
    bpy.context.view_layer.update()
    assert np.abs(positions(rod) - rest).max() > 0.3
    path = tmp_path / "bound.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    rod = bpy.data.objects["rod"]
    assert rod.axdeform.bound and binding.REST in rod.data.attributes
    rod.axdeform.handles[0].empty.location = (1.5, -0.6, 0.0)
    bpy.context.view_layer.update()
    bpy.context.view_layer.objects.active = rod
    matches_cli(rod, tmp_path, "reopened.json")
    assert bpy.ops.axdeform.unbind() == {"FINISHED"}
    assert np.array_equal(positions(rod, evaluated=False), rest), "the rest positions come back exactly"
    assert not rod.axdeform.bound and binding.REST not in rod.data.attributes and "rod.handle.0" not in bpy.data.objects


@pytest.mark.parametrize(
    "case,want",
    [
        ("weights", "NURBS weights other than 1"),
        ("two splines", "has 2 splines"),
        ("no vertices", "has no vertices"),
        ("bezier", "BEZIER spline cannot be an axdeform curve"),
        ("no endpoint", "needs Endpoint on"),
    ],
)
def test_refusals_leave_a_message_and_the_mesh_untouched(blank, case, want):
    rod = add_rod()
    if case == "weights":
        add_nurbs([(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0)], weights=[1, 2, 1, 1])
    elif case == "two splines":
        axis = add_nurbs([(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0)])
        sp = axis.data.splines.new("POLY")
        sp.points.add(1)
    elif case == "no vertices":
        add_nurbs([(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0)])
        empty = bpy.data.objects.new("empty_mesh", bpy.data.meshes.new("empty_mesh"))
        bpy.context.scene.collection.objects.link(empty)
        bpy.context.view_layer.objects.active = empty
    elif case == "bezier":
        cu = bpy.data.curves.new("axis", "CURVE")
        cu.splines.new("BEZIER").bezier_points.add(3)
        bpy.context.scene.collection.objects.link(bpy.data.objects.new("axis", cu))
    elif case == "no endpoint":
        add_nurbs([(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 0)]).data.splines[0].use_endpoint_u = False
    target = bpy.context.view_layer.objects.active
    before = positions(target, evaluated=False).copy()
    # An operator that reports an error is cancelled; called from Python, Blender raises it.
    with pytest.raises(RuntimeError, match=want):
        bpy.ops.axdeform.bind(curve="axis")
    assert want in bpy.context.window_manager.axdeform_report, bpy.context.window_manager.axdeform_report
    assert not target.axdeform.bound and binding.REST not in target.data.attributes
    assert np.array_equal(positions(target, evaluated=False), before)
    del rod


def test_the_detection_colours_are_the_command_lines_flags(blank, tmp_path):
    rod = add_rod()
    axis = add_nurbs([(0, 0, 0), (0.5, 0, 0), (1, 0, 0), (1.5, 0, 0), (2, 0, 0), (2.5, 0, 0), (3, 0, 0)])
    assert bpy.ops.axdeform.bind(curve="axis") == {"FINISHED"}
    # Bent into a U whose legs pass through each other (the rod's radius is 0.25).
    for p, q in zip(axis.data.splines[0].points,
                    [(0, 0, 0), (0.8, 0, 0), (1.3, 0, 0), (1.55, 0, 0.16), (1.3, 0, 0.32), (0.8, 0, 0.32), (0, 0, 0.32)]):
        p.co = (*q, 1.0)
    axis.data.update_tag()
    rod.axdeform.detect = True
    bpy.context.view_layer.update()
    rig = tmp_path / "u.json"
    assert bpy.ops.axdeform.export_rig(filepath=str(rig)) == {"FINISHED"}
    report = tmp_path / "report.json"
    deform(rig, tmp_path / "u.ply", "--detect", "--report", str(report), "--backend", binding.engine().backend)
    listed = json.loads(report.read_text())["detection"]
    assert listed["flagged_vertices"], "the U's legs cross"
    attr = rod.data.color_attributes["axdeform_flags"]
    rgba = np.empty(4 * len(rod.data.vertices), dtype=np.float32)
    attr.data.foreach_get("color", rgba)
    rgb = rgba.reshape(-1, 4)[:, :3]
    red = np.flatnonzero(np.all(np.isclose(rgb, [0.9, 0.05, 0.05]), axis=1)).tolist()
    orange = np.flatnonzero(np.all(np.isclose(rgb, [1.0, 0.55, 0.0]), axis=1)).tolist()
    assert red == listed["flagged_vertices"]
    assert orange == sorted(set(listed["fold_vertices"]) - set(listed["flagged_vertices"]))
    assert rod.axdeform.flagged_count == len(red) and rod.axdeform.fold_count == len(listed["fold_vertices"])


def test_the_extension_zip_installs_with_blenders_own_installer(tmp_path):
    """`bash blender/build.sh`'s zip goes in through Blender's extension installer (which checks
    the manifest and its wheel) and registers its operators; in a process of its own, with a home
    folder of its own."""
    zips = sorted((REPO / "target" / "blender").glob("axdeform-*.zip"))
    if not zips:
        if os.environ.get("AXDEFORM_REQUIRE_BLENDER_ZIP") == "1":
            pytest.fail("no target/blender/axdeform-*.zip: run bash blender/build.sh")
        pytest.skip("SKIPPED: no target/blender/axdeform-*.zip (bash blender/build.sh)")
    script = (
        "import bpy, addon_utils\n"
        "bpy.ops.wm.read_factory_settings(use_empty=True)\n"
        f"r = bpy.ops.extensions.package_install_files(filepath={str(zips[-1])!r}, repo='user_default', enable_on_install=True)\n"
        "print('installed', r, [m.__name__ for m in addon_utils.modules() if m.__name__.endswith('.axdeform')])\n"
        "print('bind' in dir(bpy.ops.axdeform), 'bake' in dir(bpy.ops.axdeform))\n"
    )
    env = {**os.environ, "HOME": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "installed {'FINISHED'} ['bl_ext.user_default.axdeform']" in done.stdout, done.stdout + done.stderr
    assert "True True" in done.stdout
