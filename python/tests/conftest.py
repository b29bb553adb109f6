"""Shared fixtures: the repository, the `axdeform` command line the module is judged against,
and the engines (the GPU's skipped loudly without an adapter, failed with
AXDEFORM_REQUIRE_GPU=1, as the Rust suite does)."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import axdeform

REPO = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"


def cli_path() -> pathlib.Path:
    """The `axdeform` binary: AXDEFORM_BIN, else the release build of this checkout."""
    path = pathlib.Path(os.environ.get("AXDEFORM_BIN", REPO / "target" / "release" / "axdeform"))
    if not path.exists():
        pytest.fail(f"no axdeform binary at {path}: build it (cargo build --release) or set AXDEFORM_BIN")
    return path


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """Runs the command line; fails the test with its stderr where it exits non-zero."""
    done = subprocess.run([str(cli_path()), *args], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.fail(f"axdeform {' '.join(args)} exited {done.returncode}: {done.stderr}")
    return done


def read_obj_positions(path: pathlib.Path) -> np.ndarray:
    """The `v` lines of an OBJ axdeform wrote (x y z, then colours where it wrote them)."""
    rows = [line.split()[1:4] for line in path.read_text().splitlines() if line.startswith("v ")]
    return np.array(rows, dtype=np.float64)


def diagonal(points: np.ndarray) -> float:
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


def gpu_engine() -> axdeform.Engine | None:
    """A GPU engine, or None (said) where no adapter opens; with AXDEFORM_REQUIRE_GPU=1 a failure."""
    try:
        return axdeform.Engine("gpu")
    except axdeform.GpuError as e:
        if os.environ.get("AXDEFORM_REQUIRE_GPU") == "1":
            pytest.fail(f"AXDEFORM_REQUIRE_GPU=1 but no GPU adapter: {e}")
        return None


@pytest.fixture(scope="session", params=["cpu", "cpu-fast", "gpu"])
def engine(request) -> axdeform.Engine:
    """Each backend in turn: the f64 CPU reference, the fast CPU backend, then the GPU (lavapipe
    in CI)."""
    if request.param in ("cpu", "cpu-fast"):
        return axdeform.Engine(request.param)
    e = gpu_engine()
    if e is None:
        pytest.skip("SKIPPED: no GPU adapter (set AXDEFORM_REQUIRE_GPU=1 to make this a failure)")
    return e


def tolerance(engine: axdeform.Engine) -> float:
    """Of the bounding-box diagonal: the f64 reference against f64 files, f32 backends (the GPU,
    cpu-fast) against them."""
    return 1e-6 if engine.backend == "cpu" else 1e-5


@pytest.fixture
def tight_u(tmp_path) -> pathlib.Path:
    """examples/rod/tighten.json's last keyframe as the rig's own pose: the rod bent into a U
    whose legs pass through each other (a rig file in tmp_path)."""
    rig = json.loads((EXAMPLES / "rod" / "tighten.json").read_text())
    last = rig.pop("animation")["keyframes"][-1]["curves"]["rod"]["pose"]
    rig["curves"][0]["pose"] = last
    path = tmp_path / "tight_u.json"
    path.write_text(json.dumps(rig))
    return path


def read_ply_positions(path):
    """x y z of a binary little-endian PLY axdeform wrote (float32 or float64 properties)."""
    data = path.read_bytes()
    head, body = data.split(b"end_header\n", 1)
    lines = head.decode().splitlines()
    count = next(int(l.split()[2]) for l in lines if l.startswith("element vertex"))
    props = []
    in_vertex = False
    for l in lines:
        if l.startswith("element"):
            in_vertex = l.startswith("element vertex")
        elif l.startswith("property") and in_vertex:
            props.append(l.split()[1])
    sizes = {"float": "<f4", "float32": "<f4", "double": "<f8", "float64": "<f8", "uchar": "u1", "uint8": "u1"}
    dtype = np.dtype([(f"p{i}", sizes[p]) for i, p in enumerate(props)])
    rows = np.frombuffer(body[: count * dtype.itemsize], dtype=dtype)
    return np.stack([rows["p0"], rows["p1"], rows["p2"]], axis=1).astype(np.float64)
