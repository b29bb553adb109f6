"""The module is the command line's engine: the same files give the same positions (within 1e-6
of the bounding-box diagonal on the CPU, 1e-5 on the GPU), the same flagged vertices, and a
baked animation equal to posing frame by frame."""

import json

import numpy as np
import pytest

import axdeform
from conftest import EXAMPLES, diagonal, read_obj_positions, read_ply_positions, run_cli, tolerance

CASES = [
    ("rod/rod.obj", "rod/twist.json"),
    ("rod/rod.obj", "rod/handles.json"),
    ("fish/fish.obj", "fish/swim.json"),
    ("fish/fish.obj", "fish/tail_drag.json"),
]


@pytest.mark.parametrize("mesh,rig", CASES)
def test_positions_equal_axdeform_deform(engine, tmp_path, mesh, rig):
    out = tmp_path / "posed.obj"
    run_cli("deform", "--mesh", str(EXAMPLES / mesh), "--rig", str(EXAMPLES / rig), "--out", str(out), "--backend", "cpu")
    expected = read_obj_positions(out)
    scene = axdeform.Scene(axdeform.Mesh.load(EXAMPLES / mesh), axdeform.Rig.load(EXAMPLES / rig))
    posed = engine.pose(scene)
    assert posed.shape == expected.shape and posed.dtype == np.float32
    assert posed.flags.owndata and posed.flags.c_contiguous
    off = float(np.abs(posed.astype(np.float64) - expected).max()) / diagonal(expected)
    assert off <= tolerance(engine), f"{engine.backend}: {off:.3g} of the diagonal"


def test_detect_flags_exactly_what_the_report_lists(engine, tmp_path, tight_u):
    mesh = EXAMPLES / "rod" / "rod.obj"
    report = tmp_path / "report.json"
    backend = engine.backend
    run_cli("deform", "--mesh", str(mesh), "--rig", str(tight_u), "--out", str(tmp_path / "u.ply"),
            "--detect", "--report", str(report), "--backend", backend)
    listed = json.loads(report.read_text())["detection"]
    scene = axdeform.Scene(axdeform.Mesh.load(mesh), axdeform.Rig.load(tight_u))
    engine.pose(scene)
    found = engine.detect(scene)
    assert len(found.flagged) > 0, "the tight U's legs pass through each other"
    assert found.flagged.tolist() == listed["flagged_vertices"]
    assert found.folds.tolist() == listed["fold_vertices"]
    assert found.crossing_pairs == listed["crossing_face_pairs"]
    assert found.flagged.dtype == np.int64 and np.all(np.diff(found.flagged) > 0)


def test_a_clean_pose_flags_nothing(engine):
    scene = axdeform.Scene(axdeform.Mesh.load(EXAMPLES / "rod" / "rod.obj"), axdeform.Rig.load(EXAMPLES / "rod" / "twist.json"))
    engine.pose(scene)
    found = engine.detect(scene)
    assert found.flagged.size == 0 and found.crossing_pairs == 0


def test_pose_frames_equals_posing_frame_by_frame(engine):
    rig = axdeform.Rig.load(EXAMPLES / "fish" / "swim.json")
    scene = axdeform.Scene(axdeform.Mesh.load(EXAMPLES / "fish" / "fish.obj"), rig)
    times = np.linspace(0.0, rig.duration, 7)
    baked = engine.pose_frames(scene, times)
    assert baked.shape == (7, scene.vertex_count, 3) and baked.dtype == np.float32
    for k, t in enumerate(times):
        assert np.array_equal(baked[k], engine.pose(scene, time=float(t))), f"frame {k} at {t} s"
    assert not np.array_equal(baked[0], baked[3]), "the fish swims"


def test_animate_frames_equal_pose_at_their_times(engine, tmp_path):
    """`axdeform animate` writes frame k at time k / fps (float32 PLY): the module's pose at
    that time is it."""
    mesh, rig_path = EXAMPLES / "fish" / "fish.obj", EXAMPLES / "fish" / "swim.json"
    run_cli("animate", "--mesh", str(mesh), "--rig", str(rig_path), "--out-dir", str(tmp_path), "--backend", "cpu")
    rig = axdeform.Rig.load(rig_path)
    scene = axdeform.Scene(axdeform.Mesh.load(mesh), rig)
    for k in (0, 12, 24):
        expected = read_ply_positions(tmp_path / f"frame_{k:04d}.ply")
        posed = engine.pose(scene, time=k / rig.fps)
        off = float(np.abs(posed - expected).max()) / diagonal(expected)
        assert off <= tolerance(engine), f"frame {k}: {off:.3g}"


def test_detection_colours_are_red_where_flagged_and_orange_where_only_folded(engine, tight_u):
    scene = axdeform.Scene(axdeform.Mesh.load(EXAMPLES / "rod" / "rod.obj"), axdeform.Rig.load(tight_u))
    engine.pose(scene)
    found = engine.detect(scene)
    colors = found.colors()
    assert colors.shape == (scene.vertex_count, 3) and colors.dtype == np.float32
    red = np.flatnonzero(np.all(np.isclose(colors, [0.9, 0.05, 0.05]), axis=1))
    orange = np.flatnonzero(np.all(np.isclose(colors, [1.0, 0.55, 0.0]), axis=1))
    assert np.array_equal(red, found.flagged)
    assert np.array_equal(orange, np.setdiff1d(found.folds, found.flagged))


def test_pose_into_a_kept_array_gives_what_a_new_one_does(engine):
    """`out=`: the engine writes the caller's array (returned again), frame after frame, and
    refuses one of the wrong shape, type or layout with the reason."""
    scene = axdeform.Scene(axdeform.Mesh.load(EXAMPLES / "fish" / "fish.obj"), axdeform.Rig.load(EXAMPLES / "fish" / "swim.json"))
    n = scene.vertex_count
    kept = np.full((n, 3), np.nan, np.float32)
    for t in (0.0, 0.5, 1.0):
        fresh = engine.pose(scene, time=t)
        again = engine.pose(scene, time=t, out=kept)
        assert again is kept
        assert np.array_equal(kept, fresh), f"{engine.backend} at t = {t}"
    for bad, why in [(np.zeros((n, 3), np.float64), "float32"), (np.zeros((n + 1, 3), np.float32), "shape"),
                     (np.zeros((3, n), np.float32).T, "C-contiguous"), ([[0, 0, 0]] * n, "float32")]:
        with pytest.raises(axdeform.InputError, match=why):
            engine.pose(scene, out=bad)
    frozen = np.zeros((n, 3), np.float32)
    frozen.flags.writeable = False
    with pytest.raises(axdeform.InputError, match="cannot be written"):
        engine.pose(scene, out=frozen)


def test_timings_say_where_a_pose_went(engine):
    scene = axdeform.Scene(axdeform.Mesh.load(EXAMPLES / "rod" / "rod.obj"), axdeform.Rig.load(EXAMPLES / "rod" / "twist.json"))
    engine.pose(scene)
    engine.normals(scene)
    t = engine.timings(scene)
    assert {"deform", "readback", "normals"} <= set(t), t
    assert all(v >= 0 for v in t.values()), t
