"""`maturin build --release -m python/Cargo.toml` writes one abi3 wheel that loads on CPython 3.11,
3.12 and 3.13 (Blender 4.2–5.0 embed 3.11, 5.1+ 3.13): each interpreter found gets a fresh venv
with the wheel, and poses the rod."""

import glob
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

from conftest import REPO

POSE = (
    "import sys, axdeform; "
    "m = axdeform.Mesh.load(sys.argv[1]); r = axdeform.Rig.load(sys.argv[2]); "
    "p = axdeform.Engine('cpu').pose(axdeform.Scene(m, r)); "
    "print(sys.version_info[:2], p.shape, p.dtype)"
)


def the_wheel() -> pathlib.Path | None:
    wheels = sorted(glob.glob(str(REPO / "target" / "wheels" / "axdeform-*-cp311-abi3-*.whl")), key=os.path.getmtime)
    return pathlib.Path(wheels[-1]) if wheels else None


def interpreter(version: str) -> str | None:
    """A CPython `version` that runs: a pyenv install of it, else `python3.X` on the PATH (a
    pyenv shim there fails for versions pyenv does not select)."""
    candidates = sorted(glob.glob(os.path.expanduser(f"~/.pyenv/versions/{version}.*/bin/python")))
    candidates += [p for p in [shutil.which(f"python{version}")] if p]
    for c in candidates:
        if subprocess.run([c, "-c", "pass"], capture_output=True).returncode == 0:
            return c
    return None


@pytest.mark.parametrize("version", ["3.11", "3.12", "3.13"])
def test_the_abi3_wheel_loads_on_each_cpython(version, tmp_path):
    wheel = the_wheel()
    if wheel is None:
        if os.environ.get("AXDEFORM_REQUIRE_WHEEL") == "1":
            pytest.fail("no abi3 wheel in target/wheels: run maturin build --release -m python/Cargo.toml")
        pytest.skip("SKIPPED: no abi3 wheel in target/wheels (maturin build --release -m python/Cargo.toml)")
    python = sys.executable if sys.version.startswith(version + ".") else interpreter(version)
    if python is None:
        pytest.skip(f"SKIPPED: no CPython {version} on this machine")
    venv = tmp_path / "venv"
    subprocess.run([python, "-m", "venv", str(venv)], check=True)
    pip = venv / "bin" / "pip"
    subprocess.run([str(pip), "install", "-q", str(wheel)], check=True)
    done = subprocess.run(
        [str(venv / "bin" / "python"), "-c", POSE, str(REPO / "examples/rod/rod.obj"), str(REPO / "examples/rod/twist.json")],
        capture_output=True, text=True,
    )
    assert done.returncode == 0, done.stderr
    assert f"({version.replace('.', ', ')})" in done.stdout and "(482, 3) float32" in done.stdout, done.stdout
