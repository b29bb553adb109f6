"""Arrays in: every dtype and memory order the contract takes gives the same mesh, and every
bad argument raises `axdeform.InputError` (a `ValueError`) naming it; bad files raise the
command line's one line."""

import json

import numpy as np
import pytest

import axdeform
from conftest import EXAMPLES, gpu_engine

TRI = np.array([[0, 1, 2], [0, 2, 3]])
QUAD = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float64)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("order", ["C", "F"])
@pytest.mark.parametrize("itype", [np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32, np.uint64])
def test_positions_and_triangles_of_every_dtype_and_order(dtype, order, itype):
    m = axdeform.Mesh(np.array(QUAD, dtype=dtype, order=order), np.array(TRI, dtype=itype, order=order))
    assert (m.vertex_count, m.face_count) == (4, 2)
    assert np.array_equal(m.positions, QUAD) and np.array_equal(m.triangles, TRI)
    assert m.positions.dtype == np.float64 and m.triangles.dtype == np.uint32


def test_strided_views_and_lists_are_taken():
    wide = np.zeros((4, 6))
    wide[:, ::2] = QUAD
    m = axdeform.Mesh(wide[:, ::2], TRI[:, :])
    assert np.array_equal(m.positions, QUAD)
    m = axdeform.Mesh(QUAD.tolist(), TRI.tolist())
    assert np.array_equal(m.positions, QUAD)


@pytest.mark.parametrize(
    "positions,triangles,message",
    [
        (np.zeros((4, 2)), TRI, "positions: expected an array of shape (n, 3), got shape (4, 2)"),
        (np.zeros(12), TRI, "positions: expected an array of shape (n, 3), got shape (12,)"),
        (QUAD.astype(np.int32), TRI, "positions: dtype int32 is not float32 or float64"),
        (QUAD.astype(np.float16), TRI, "positions: dtype float16 is not float32 or float64"),
        (np.where(np.arange(12).reshape(4, 3) == 4, np.nan, QUAD), TRI, "positions[1] is not finite"),
        (np.where(np.arange(12).reshape(4, 3) == 0, np.inf, QUAD), TRI, "positions[0] is not finite"),
        (np.zeros((0, 3)), np.zeros((0, 3), dtype=int), "positions: a mesh needs at least one vertex"),
        (QUAD, TRI[:, :2], "triangles: expected an array of shape (n, 3), got shape (2, 2)"),
        (QUAD, TRI.astype(np.float64), "triangles: dtype float64 is not an integer type"),
        (QUAD, np.array([[0, 1, 4]]), "triangles[0, 2] = 4 is out of range for 4 vertices"),
        (QUAD, np.array([[0, 1, 2], [-1, 2, 3]]), "triangles[1, 0] = -1 is out of range for 4 vertices"),
        (QUAD, np.array([[0, 1, 2]], dtype=np.uint64) + np.uint64(2**40), "triangles[0, 0] = 1099511627776 is out of range"),
    ],
)
def test_bad_arrays_raise_input_error_naming_the_argument(positions, triangles, message):
    with pytest.raises(axdeform.InputError) as e:
        axdeform.Mesh(positions, triangles)
    assert message in str(e.value)
    assert isinstance(e.value, ValueError)


def test_bad_files_raise_the_command_lines_one_line(tmp_path):
    obj = tmp_path / "bad.obj"
    obj.write_text("v 0 0 0\nv 1 zero 0\n")
    with pytest.raises(axdeform.InputError, match=r"bad\.obj: line 2: `zero` is not a number"):
        axdeform.Mesh.load(obj)
    rig = tmp_path / "bad.json"
    rig.write_text('{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],'
                   '"twist":{"keys":[{"t":0.5,"degrees":0},{"t":0.2,"degrees":1}]}}]}')
    with pytest.raises(axdeform.InputError, match=r"bad\.json: curves\[0\]\.twist\.keys\[1\]\.t: keys must be sorted by t"):
        axdeform.Rig.load(rig)
    with pytest.raises(axdeform.InputError, match=r"missing\.obj"):
        axdeform.Mesh.load(tmp_path / "missing.obj")
    with pytest.raises(axdeform.InputError, match=r"<json>: line 1 column"):
        axdeform.Rig.from_json("{not json")
    with pytest.raises(axdeform.InputError, match=r"<dict>: curves\[0\]\.name: missing required key"):
        axdeform.Rig.from_dict({"version": 1, "curves": [{"control_points": [[0, 0, 0], [1, 0, 0]]}]})


def test_bad_calls_raise_input_error_naming_the_argument():
    rig = axdeform.Rig.load(EXAMPLES / "rod" / "twist.json")
    with pytest.raises(axdeform.InputError, match="backend: `metal` is not"):
        axdeform.Engine("metal")
    with pytest.raises(axdeform.InputError, match="curve: the rig has no curve `tail`"):
        rig.set_handle("tail", 0.5, position=(0, 0, 0))
    with pytest.raises(axdeform.InputError, match=r"t: 1.5 is outside \[0, 1\]"):
        rig.set_handle("rod", 1.5)
    with pytest.raises(axdeform.InputError, match="position: expected three numbers, got 2"):
        rig.set_handle("rod", 0.5, position=(0, 1))
    with pytest.raises(axdeform.InputError, match="tangent: .* is not finite"):
        rig.set_handle("rod", 0.5, tangent=(np.nan, 1, 0))
    with pytest.raises(axdeform.InputError, match="x, twist_degrees: give one"):
        rig.set_handle("rod", 0.5, x=(0, 0, 1), twist_degrees=10)
    with pytest.raises(axdeform.InputError, match=r"curves\[0\]\.handles\[0\]\.reach"):
        rig.set_handle("rod", 0.5, position=(1.5, 0.2, 0), reach=(0.6, 0.9))
    assert rig.handles("rod") == [], "a refused handle leaves the rig as it was"
    with pytest.raises(axdeform.InputError, match=r"t = 2 is outside \[0, 1\]"):
        axdeform.lcf(rig, "rod", [0.5, 2.0])
    with pytest.raises(axdeform.InputError, match="curve: the rig has no curve `x`"):
        axdeform.lcf(rig, "x", [0.5])
    scene = axdeform.Scene(axdeform.Mesh.load(EXAMPLES / "rod" / "rod.obj"), rig)
    engine = axdeform.Engine("cpu")
    with pytest.raises(axdeform.InputError, match="nothing posed yet: call pose first"):
        engine.normals(scene)
    with pytest.raises(axdeform.InputError, match="nothing posed yet"):
        engine.detect(scene)
    other = axdeform.Rig.from_dict({"version": 1, "curves": [
        {"name": "a", "control_points": [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]]},
        {"name": "b", "control_points": [[0, 1, 0], [1, 1, 0], [2, 1, 0], [3, 1, 0]]}]})
    with pytest.raises(axdeform.InputError, match="rest tables for a rig of 2 curves"):
        engine.pose(scene, rig=other)


def test_gpu_without_an_adapter_is_a_gpu_error(monkeypatch):
    """WGPU_ADAPTER_NAME names an adapter no machine has: "gpu" finds none."""
    monkeypatch.setenv("WGPU_ADAPTER_NAME", "no such adapter anywhere")
    with pytest.raises(axdeform.GpuError, match="no GPU adapter"):
        axdeform.Engine("gpu")
    auto = axdeform.Engine("auto")
    assert auto.backend == "cpu-fast" and auto.adapter == "cpu-fast"
    assert any("no adapter" in n or "no GPU adapter" in n for n in auto.notes), auto.notes


def test_auto_takes_the_fast_cpu_backend_over_a_software_adapter(monkeypatch):
    """A software adapter (lavapipe) shares the CPU's cores: "auto" poses on cpu-fast there and
    says so, unless WGPU_ADAPTER_NAME names the adapter."""
    gpu = gpu_engine()
    if gpu is None or "llvmpipe" not in gpu.adapter.lower():
        pytest.skip("SKIPPED: needs a software adapter (lavapipe)")
    monkeypatch.delenv("WGPU_ADAPTER_NAME", raising=False)
    auto = axdeform.Engine("auto")
    assert auto.backend == "cpu-fast"
    assert any("software" in n and "cpu-fast" in n for n in auto.notes), auto.notes
    monkeypatch.setenv("WGPU_ADAPTER_NAME", "llvmpipe")
    assert axdeform.Engine("auto").backend == "gpu"
    assert issubclass(axdeform.GpuError, RuntimeError)


def test_rigs_round_trip_through_json_and_dicts(tmp_path):
    rig = axdeform.Rig.load(EXAMPLES / "fish" / "swim.json")
    again = axdeform.Rig.from_json(rig.to_json())
    assert again.to_json() == rig.to_json()
    assert axdeform.Rig.from_dict(rig.to_dict()).to_dict() == rig.to_dict()
    assert rig.curve_names == ["spine"] and rig.fps == 24 and rig.duration == pytest.approx(1.0)
    assert json.loads(rig.to_json())["version"] == 1


ROD = {"version": 1, "curves": [{"name": "rod", "control_points": [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]]}]}


def test_set_handle_moves_the_lcf_and_replaces_the_handle_at_its_t():
    rig = axdeform.Rig.from_dict(ROD)
    rig.set_handle("rod", 1.0, position=(2.4, 1.2, 0.6), tangent=(0.2, 1, 0.3), twist_degrees=120, scale=0.6)
    f = axdeform.lcf(rig, "rod", [1.0])
    assert np.allclose(f["origin"][0], [2.4, 1.2, 0.6], atol=1e-9)
    lz = np.array([0.2, 1, 0.3]) / np.linalg.norm([0.2, 1, 0.3])
    assert np.allclose(f["lz"][0], lz, atol=1e-9)
    assert f["theta"][0] == pytest.approx(120) and f["scale"][0] == pytest.approx(0.6)
    rig.set_handle("rod", 1.0, position=(2.0, 1.0, 0.5))
    assert len(rig.handles("rod")) == 1 and rig.handles("rod")[0]["position"] == [2.0, 1.0, 0.5]
    rig.set_handle("rod", 0.5, twist_degrees=30)
    assert [h["t"] for h in rig.handles("rod")] == [0.5, 1.0]
    # The same rig through a file gives the same pose on the command line's loader.
    assert axdeform.Rig.from_json(rig.to_json()).to_json() == rig.to_json()


def test_point_caches_round_trip_and_refuse_bad_arrays(tmp_path):
    frames = np.random.default_rng(3).random((4, 10, 3)).astype(np.float32)
    path = tmp_path / "x.pc2"
    axdeform.write_pc2(path, frames, start_frame=7)
    start, back = axdeform.read_pc2(path)
    assert start == 7.0 and np.array_equal(back, frames)
    assert path.read_bytes()[:12] == b"POINTCACHE2\0" and len(path.read_bytes()) == 32 + frames.nbytes
    with pytest.raises(axdeform.InputError, match=r"frames: expected an array of shape \(k, n, 3\), got shape \(10, 3\)"):
        axdeform.write_pc2(tmp_path / "y.pc2", frames[0])
    with pytest.raises(axdeform.InputError, match=r"frames\[5\] is not finite"):
        bad = frames.copy()
        bad[0, 5, 1] = np.nan
        axdeform.write_pc2(tmp_path / "y.pc2", bad)
    assert not (tmp_path / "y.pc2").exists(), "nothing written"


def test_control_points_are_the_librarys_curve(tmp_path):
    rig = axdeform.Rig.load(EXAMPLES / "fish" / "swim.json")
    rest = rig.control_points("spine")
    assert rest.shape[1] == 3 and rest.shape[0] >= 5, "through points: the interpolated curve's control points"
    assert not np.allclose(rig.control_points("spine", pose=True), rest)
