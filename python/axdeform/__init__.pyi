"""axdeform: axial deformation of triangle meshes along B-spline curves whose local coordinate
frames (LCFs) you control directly, on the GPU (wgpu) or the f64 CPU reference, with
self-intersection detection. Every call is the Rust library's; the GIL is released while
binding, posing and detecting."""

import os
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

__version__: str
"""The package's version (the Rust crate's)."""

_Vec3 = Sequence[float] | npt.NDArray[np.floating[Any]]
_Path = str | os.PathLike[str]

class InputError(ValueError):
    """Bad input: a file (its one line names the file and the place, as the command line's
    does), a rig that breaks a rule (the JSON path), or an argument (its name: shape, dtype,
    NaN, an index out of range)."""

class GpuError(RuntimeError):
    """The GPU failed: "gpu" found no adapter, the device was lost, or the job does not fit it."""

class Mesh:
    """A triangle mesh: positions (n, 3) and triangles (m, 3), as the engine holds them.

    `Mesh(positions, triangles)`: positions as float32 or float64, any memory order (C or
    Fortran), triangles of any integer type; each is copied once and checked (shape, dtype,
    NaN, an index out of range: `InputError` naming the argument). `Mesh.load(path)` reads OBJ,
    PLY, glTF or GLB (a glTF's triangle primitives merged in world space)."""

    def __init__(self, positions: npt.ArrayLike, triangles: npt.ArrayLike) -> None:
        """Copies and checks `positions` (n, 3) float32/float64 and `triangles` (m, 3) integers."""
    @staticmethod
    def load(path: _Path) -> Mesh:
        """Reads a mesh file (OBJ, PLY, glTF, GLB). A bad file raises `InputError` with the
        command line's one line: the file and the place."""
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """The positions, a new (n, 3) float64 array."""
    @property
    def triangles(self) -> npt.NDArray[np.uint32]:
        """The triangles, a new (m, 3) uint32 array (counter-clockwise seen from outside)."""
    @property
    def vertex_count(self) -> int:
        """The number of vertices."""
    @property
    def face_count(self) -> int:
        """The number of triangles."""
    def __len__(self) -> int:
        """The number of vertices."""

class Rig:
    """A rig: the axial curves, their poses, frames, twist and scale keys, LCF handles,
    hierarchy, detection settings and animation (the rig file of docs/rig.md).

    `Rig.load(path)`, `Rig.from_json(text)` and `Rig.from_dict(d)` check it as the command line
    does (every error names the JSON path, `InputError`) and solve its handles; `to_json()`
    writes a rig file `axdeform deform` reads back to the same rig. `set_handle` moves an LCF
    directly."""

    @staticmethod
    def load(path: _Path) -> Rig:
        """Reads a rig file (JSON, version 1) and solves its handles."""
    @staticmethod
    def from_json(text: str, name: str = "<json>") -> Rig:
        """A rig from the text of a rig file; `name` names it in errors."""
    @staticmethod
    def from_dict(d: dict[str, Any]) -> Rig:
        """A rig from a dict shaped as the rig file (what `json.load` gives)."""
    def to_json(self) -> str:
        """The rig as the text of a rig file, every field written (what `axdeform deform` reads)."""
    def to_dict(self) -> dict[str, Any]:
        """The rig as a dict shaped as the rig file."""
    @property
    def curve_names(self) -> list[str]:
        """The curves' names, in the rig's order."""
    @property
    def duration(self) -> float:
        """The animation's length in seconds (0 without one)."""
    @property
    def fps(self) -> float | None:
        """The animation's frames per second (None without one)."""
    def set_handle(
        self,
        curve: str,
        t: float,
        *,
        position: _Vec3 | None = None,
        tangent: _Vec3 | None = None,
        x: _Vec3 | None = None,
        twist_degrees: float | None = None,
        scale: float | None = None,
        reach: tuple[float, float] | None = None,
    ) -> None:
        """Sets the LCF handle of `curve` at parameter `t`: replaces the handle at that t, or
        adds one (kept in order of t). Keyword arguments left out are not constrained:
        `position` (where c(t) must be), `tangent` (where lz(t) must point), `x` (where lx(t)
        must point, projected onto the normal plane) or `twist_degrees` (θ(t)), `scale` (s(t))
        and `reach` ((a, b): only that part of the curve may move). The rig is checked and the
        handle solved at once: a handle that cannot be met raises `InputError` and leaves the
        rig as it was."""
    def control_points(self, curve: str, pose: bool = False) -> npt.NDArray[np.float64]:
        """The distinct control points of `curve`'s rest curve (or, with `pose=True`, of its
        pose before handles), a new (m, 3) float64 array: for `through_points` curves, those of
        the curve the library interpolated through them."""
    def handles(self, curve: str) -> list[dict[str, Any]]:
        """The handles of `curve`, each a dict as the rig file writes it."""
    def copy(self) -> Rig:
        """A copy of this rig."""

class Scene:
    """A rig bound to a mesh: every vertex's axial coordinates (curve, t, u, v, w), computed
    once on the CPU with the GIL released. Pose it with an `Engine` as often as you like."""

    def __init__(self, mesh: Mesh, rig: Rig) -> None:
        """Binds `mesh`'s vertices to `rig`'s rest curves (closest point, spatial index and Newton)."""
    @property
    def vertex_count(self) -> int:
        """The number of vertices."""
    @property
    def rig(self) -> Rig:
        """A copy of the rig the scene was bound with (its pose is what `Engine.pose(scene)` poses)."""
    def axial_coordinates(self) -> dict[str, npt.NDArray[Any]]:
        """Every vertex's axial coordinates, a dict of arrays: `curve` (n,) uint32, and `t`,
        `u`, `v`, `w`, `weight` (n,) float64 (eq 5: the offset along the rest lx, ly, lz at t;
        w ≠ 0 only past an open curve's ends; weight the influence zone's)."""

class Detection:
    """Detection on a pose (the report's `detection`): vertices in self-intersecting regions
    and fold vertices, as sorted int64 arrays, and the counts."""

    @property
    def flagged(self) -> npt.NDArray[np.int64]:
        """Sorted vertices in self-intersecting regions (red): corners of faces that cross and,
        on a closed mesh, vertices inside another part — what the pose adds to the rest."""
    @property
    def folds(self) -> npt.NDArray[np.int64]:
        """Sorted vertices where the fold condition κ·(o·N) ≥ 1 holds (orange)."""
    @property
    def overlaps(self) -> npt.NDArray[np.int64]:
        """Sorted vertices whose axial winding count is ≥ 2 (the per-vertex overlap test)."""
    @property
    def unconfirmed(self) -> npt.NDArray[np.int64]:
        """Sorted overlap vertices the exact passes did not confirm."""
    @property
    def crossing_pairs(self) -> int:
        """Face pairs that cross in the pose and not at rest."""
    @property
    def rest_crossing_faces(self) -> int | None:
        """Face pairs that cross at rest already (None where the pose needed no count of them)."""
    @property
    def near(self) -> int:
        """Vertices near a contact (seeds of the exact face pass)."""
    def colors(self) -> npt.NDArray[np.float32]:
        """Per-vertex colours, a new (n, 3) float32 array of linear RGB: vertices in
        self-intersecting regions red, fold-only vertices orange, the rest the plain surface —
        the colours of the command line's outputs."""

class Engine:
    """The backend that poses: `Engine("auto")` takes a hardware GPU adapter when one opens,
    else the fast CPU backend (a software adapter such as lavapipe runs slower on the same
    cores; `WGPU_ADAPTER_NAME` naming one makes "auto" take it) and says why in `notes`;
    `Engine("gpu")` must have an adapter (`GpuError` otherwise); `Engine("cpu-fast")` is the
    fast CPU backend (f32, vectorised); `Engine("cpu")` is the f64 CPU reference.

    Threads: the GIL is released while posing, reading back and detecting, and one engine may
    be shared by threads. Each scene's state on an engine (its uploaded buffers, its last pose)
    has a lock of its own: poses of one scene from several threads take turns and each gets
    exactly what one thread would, while different scenes pose at once. `normals` and `detect`
    describe the scene's last pose on this engine, whichever thread made it."""

    def __init__(self, backend: Literal["auto", "gpu", "cpu-fast", "cpu"] = "auto") -> None:
        """Opens the backend (a GPU device for "gpu", and for "auto" where a hardware one opens)."""
    @property
    def backend(self) -> Literal["gpu", "cpu-fast", "cpu"]:
        """`"gpu"`, `"cpu-fast"` or `"cpu"`: what this engine poses on."""
    @property
    def adapter(self) -> str:
        """The GPU adapter's name, or the CPU backend's (`"cpu-fast"`, `"cpu"`)."""
    @property
    def notes(self) -> list[str]:
        """What opening the backend noticed: under "auto", which backend it took and why."""
    def pose(
        self,
        scene: Scene,
        rig: Rig | None = None,
        time: float | None = None,
        out: npt.NDArray[np.float32] | None = None,
    ) -> npt.NDArray[np.float32]:
        """Poses `scene` and returns its deformed positions: an (n, 3) float32 array in mesh
        order, which the engine writes in place — a new one, or `out` (a C-contiguous (n, 3)
        float32 array, returned again: no allocation a frame). The scene's own rig by default,
        or `rig` (a rig with the same curves), at animation time `time` (seconds) where given."""
    def timings(self, scene: Scene) -> dict[str, float]:
        """Milliseconds per stage of this scene's calls on this engine, each the last call's
        (`upload`, `frames`, `deform`, `readback`, `normals`, `detect`, ...)."""
    def pose_frames(self, scene: Scene, times: Sequence[float] | npt.ArrayLike, rig: Rig | None = None) -> npt.NDArray[np.float32]:
        """The scene's animation baked: one pose per time (seconds), as one (k, n, 3) float32
        array (frame, vertex, xyz), each frame exactly what `pose(scene, time=t)` gives."""
    def normals(self, scene: Scene) -> npt.NDArray[np.float32]:
        """The area-weighted vertex normals of the scene's last pose on this engine: a new
        (n, 3) float32 array of unit vectors (zero where a vertex is on no face of any area)."""
    def detect(self, scene: Scene) -> Detection:
        """Self-intersection detection on the scene's last pose on this engine (the rig's
        `detect` settings; what the pose adds to the rest), on the backend that posed it."""

def lcf(rig: Rig, curve: str, t: Sequence[float], rest: bool = False) -> dict[str, npt.NDArray[np.float64]]:
    """The LCFs of curve `curve` of `rig` at parameters `t`: posed (handles and hierarchy
    solved, twist and scale applied), or the rest frames with `rest=True`. A dict: `origin`,
    `lx`, `ly`, `lz` as (k, 3) float64 arrays, and `theta` (degrees), `scale` and `arc_length`
    as (k,)."""

def write_pc2(path: _Path, frames: npt.ArrayLike, start_frame: float = 0.0) -> None:
    """Writes `frames` — a (k, n, 3) array of positions, k samples of n vertices — as a PC2
    point cache (the command line's writer: Blender's Mesh Cache, 3ds Max and Houdini read it),
    the first sample at frame `start_frame`. All or nothing: a failed write leaves no file."""

def read_pc2(path: _Path) -> tuple[float, npt.NDArray[np.float32]]:
    """Reads a PC2 point cache: (start frame, samples as a (k, n, 3) float32 array)."""
