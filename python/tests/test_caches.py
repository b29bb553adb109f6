"""The command line's point caches read back by real readers: the USD layer through Pixar's
usd-core (`pxr.Usd`), whose points at each time code are the PLY frames' numbers exactly, with
its stage metadata (frames, fps, up axis, metres per unit) as stated."""

import os

import numpy as np
import pytest

from conftest import EXAMPLES, read_ply_positions, run_cli

try:
    from pxr import Usd, UsdGeom
except ImportError:  # pragma: no cover - CI installs usd-core
    Usd = None


def require_usd():
    if Usd is None:
        if os.environ.get("AXDEFORM_REQUIRE_USD") == "1":
            pytest.fail("AXDEFORM_REQUIRE_USD=1 but usd-core (pxr) is not installed")
        pytest.skip("SKIPPED: usd-core (pxr) is not installed: pip install usd-core")


@pytest.mark.parametrize("frames", [None, "10..17"])
def test_the_usd_layer_reads_back_through_usd_core_as_the_ply_frames(tmp_path, frames):
    require_usd()
    out, usda = tmp_path / "frames", tmp_path / "fish.usda"
    args = ["animate", "--mesh", str(EXAMPLES / "fish" / "fish.obj"), "--rig", str(EXAMPLES / "fish" / "swim.json"),
            "--out-dir", str(out), "--backend", "cpu", "--usd", str(usda)]
    if frames:
        args += ["--frames", frames]
    run_cli(*args)
    first, last = (0, 24) if frames is None else map(int, frames.split(".."))
    stage = Usd.Stage.Open(str(usda))
    assert stage is not None
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (first, last)
    assert stage.GetTimeCodesPerSecond() == 24 and stage.GetFramesPerSecond() == 24
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    mesh = UsdGeom.Mesh(stage.GetDefaultPrim())
    assert mesh, "the default prim is a Mesh"
    counts = np.array(mesh.GetFaceVertexCountsAttr().Get())
    indices = np.array(mesh.GetFaceVertexIndicesAttr().Get())
    assert np.all(counts == 3) and indices.size == 3 * counts.size
    times = mesh.GetPointsAttr().GetTimeSamples()
    assert times == list(map(float, range(first, last + 1)))
    assert mesh.GetNormalsInterpolation() == UsdGeom.Tokens.vertex
    for frame in range(first, last + 1):
        points = np.array(mesh.GetPointsAttr().Get(frame), dtype=np.float32)
        ply = read_ply_positions(out / f"frame_{frame:04d}.ply").astype(np.float32)
        assert np.array_equal(points, ply), f"frame {frame}"
        normals = np.array(mesh.GetNormalsAttr().Get(frame))
        assert normals.shape == points.shape and np.allclose(np.linalg.norm(normals, axis=1), 1, atol=1e-5)
        extent = np.array(mesh.GetExtentAttr().Get(frame))
        assert np.array_equal(extent, [points.min(axis=0), points.max(axis=0)])
