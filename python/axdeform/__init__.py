"""axdeform: axial deformation of triangle meshes along B-spline curves whose local coordinate
frames (LCFs) you control directly, on the GPU (wgpu) or the f64 CPU reference, with
self-intersection detection.

    import axdeform
    mesh = axdeform.Mesh.load("rod.obj")
    rig = axdeform.Rig.load("twist.json")
    scene = axdeform.Scene(mesh, rig)          # binds once
    engine = axdeform.Engine("auto")           # "gpu" | "cpu" | "auto"
    posed = engine.pose(scene)                 # (n, 3) float32, mesh order

Every call is the Rust library's (the same path as the `axdeform` command line); the GIL is
released while binding, posing and detecting. The guide: docs/python.md in the repository.
"""

from ._axdeform import (
    Detection,
    Engine,
    GpuError,
    InputError,
    Mesh,
    Rig,
    Scene,
    __version__,
    lcf,
    read_pc2,
    write_pc2,
)

__all__ = [
    "Detection",
    "Engine",
    "GpuError",
    "InputError",
    "Mesh",
    "Rig",
    "Scene",
    "lcf",
    "read_pc2",
    "write_pc2",
    "__version__",
]
