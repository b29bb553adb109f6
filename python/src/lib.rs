//! axdeform for Python (`docs/python.md`): the extension module `axdeform._axdeform`, which the
//! package `axdeform` re-exports. Bindings only — every call is the Rust library's, the same
//! path the command line takes; nothing here computes geometry:
//!
//! - numpy in: positions (n, 3) float32 or float64 in any memory order and triangles (m, 3) of any
//!   integer type, each copied once into the engine's own arrays, checked as they go (shape,
//!   dtype, NaN, index range: `InputError` naming the argument);
//! - numpy out: a pose is a new (n, 3) float32 array that the engine writes into in place (from
//!   the GPU, the mapped read-back is its one copy);
//! - the GIL is released while binding, posing, reading back and detecting, so a Python thread
//!   pool poses several scenes at once; one `Engine` may be shared by threads: each scene's
//!   engine state is behind a lock of its own, so poses of one scene are serialised and come out
//!   exactly as one thread's would.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, RwLock};

use axdeform::glam::DVec3;
use axdeform::gpu::GpuContext;
use axdeform::rig::{Handle, Turn};
use axdeform::{Backend, BoundScene, Deformer, Error};
use numpy::ndarray::ArrayView2;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

pyo3::create_exception!(
    axdeform,
    InputError,
    PyValueError,
    "Bad input: a file (its one line names the file and the place, as the command line's does), \
     a rig that breaks a rule (the JSON path), or an argument (its name: shape, dtype, NaN, an \
     index out of range)."
);
pyo3::create_exception!(
    axdeform,
    GpuError,
    PyRuntimeError,
    "The GPU failed: \"gpu\" found no adapter, the device was lost, or the job does not fit it."
);

/// The library's error as the Python exception a user can act on.
fn py_err(e: Error) -> PyErr {
    match e {
        e if e.is_gpu_failure() => GpuError::new_err(e.to_string()),
        Error::NoAdapter(_) | Error::Unsupported { .. } => GpuError::new_err(e.to_string()),
        Error::NonFinite { .. } | Error::NoWindow(_) => PyRuntimeError::new_err(e.to_string()),
        other => InputError::new_err(other.to_string()),
    }
}

fn input(message: String) -> PyErr {
    InputError::new_err(message)
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// `value` as a numpy array (lists and tuples through `numpy.asarray`; arrays as they are).
fn ndarray<'py>(value: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyUntypedArray>> {
    if let Ok(a) = value.cast::<PyUntypedArray>() {
        return Ok(a.clone());
    }
    let np = value.py().import("numpy")?;
    Ok(np.call_method1("asarray", (value,))?.cast_into::<PyUntypedArray>()?)
}

/// `(n, 3)`, or an error naming `name` and the shape it has.
fn rows_of_three(a: &Bound<'_, PyUntypedArray>, name: &str) -> PyResult<usize> {
    match a.shape() {
        [n, 3] => Ok(*n),
        shape => Err(input(format!("{name}: expected an array of shape (n, 3), got shape {}", py_shape(shape)))),
    }
}

/// A shape as Python writes it: `(4, 2)`, `(12,)`.
fn py_shape(shape: &[usize]) -> String {
    let parts: Vec<String> = shape.iter().map(usize::to_string).collect();
    if parts.len() == 1 { format!("({},)", parts[0]) } else { format!("({})", parts.join(", ")) }
}

fn dtype_name(a: &Bound<'_, PyUntypedArray>) -> String {
    a.dtype().str().map(|s| s.to_string()).unwrap_or_else(|_| "?".into())
}

/// Positions (n, 3) of float32 or float64, any memory order, copied once into f64 vectors;
/// every coordinate finite.
fn positions_from(value: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<DVec3>> {
    let a = ndarray(value)?;
    rows_of_three(&a, name)?;
    fn collect<T: Copy + Into<f64>>(v: ArrayView2<'_, T>, name: &str) -> PyResult<Vec<DVec3>> {
        let mut out = Vec::with_capacity(v.nrows());
        for (i, row) in v.rows().into_iter().enumerate() {
            let p = DVec3::new(row[0].into(), row[1].into(), row[2].into());
            if !p.is_finite() {
                return Err(input(format!("{name}[{i}] is not finite: ({}, {}, {})", p.x, p.y, p.z)));
            }
            out.push(p);
        }
        Ok(out)
    }
    if let Ok(f) = a.cast::<PyArray2<f64>>() {
        return collect(f.readonly().as_array(), name);
    }
    if let Ok(f) = a.cast::<PyArray2<f32>>() {
        return collect(f.readonly().as_array(), name);
    }
    Err(input(format!("{name}: dtype {} is not float32 or float64", dtype_name(&a))))
}

/// Triangles (m, 3) of any integer type, copied once; every index in [0, vertices).
fn triangles_from(value: &Bound<'_, PyAny>, name: &str, vertices: usize) -> PyResult<Vec<[u32; 3]>> {
    let a = ndarray(value)?;
    rows_of_three(&a, name)?;
    fn collect<T: Copy + Into<i128>>(v: ArrayView2<'_, T>, name: &str, vertices: usize) -> PyResult<Vec<[u32; 3]>> {
        let mut out = Vec::with_capacity(v.nrows());
        for (f, row) in v.rows().into_iter().enumerate() {
            let mut tri = [0u32; 3];
            for k in 0..3 {
                let i: i128 = row[k].into();
                if i < 0 || i >= vertices as i128 {
                    return Err(input(format!("{name}[{f}, {k}] = {i} is out of range for {vertices} vertices")));
                }
                tri[k] = i as u32;
            }
            out.push(tri);
        }
        Ok(out)
    }
    macro_rules! each_integer {
        ($($t:ty),*) => {$(
            if let Ok(ints) = a.cast::<PyArray2<$t>>() {
                return collect(ints.readonly().as_array(), name, vertices);
            }
        )*};
    }
    each_integer!(i64, i32, u32, u64, i16, u16, i8, u8);
    Err(input(format!("{name}: dtype {} is not an integer type", dtype_name(&a))))
}

/// Three finite numbers (a tuple, list or array), or an error naming `name`.
fn vec3_from(value: &Bound<'_, PyAny>, name: &str) -> PyResult<DVec3> {
    let v: Vec<f64> = value.extract().map_err(|_| {
        input(format!("{name}: expected three numbers, got {}", value.repr().map_or("?".into(), |r| r.to_string())))
    })?;
    match v.as_slice() {
        [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => Ok(DVec3::new(*x, *y, *z)),
        [_, _, _] => Err(input(format!("{name}: ({}, {}, {}) is not finite", v[0], v[1], v[2]))),
        _ => Err(input(format!("{name}: expected three numbers, got {}", v.len()))),
    }
}

fn f32_rows<'py>(py: Python<'py>, v: &[DVec3]) -> Bound<'py, PyArray2<f32>> {
    let out = PyArray2::<f32>::zeros(py, [v.len(), 3], false);
    {
        let mut rw = out.readwrite();
        let slice = rw.as_slice_mut().expect("a new array is contiguous");
        for (o, p) in bytemuck::cast_slice_mut::<f32, [f32; 3]>(slice).iter_mut().zip(v) {
            *o = p.as_vec3().to_array();
        }
    }
    out
}

fn f64_rows<'py>(py: Python<'py>, v: impl ExactSizeIterator<Item = DVec3>) -> Bound<'py, PyArray2<f64>> {
    let out = PyArray2::<f64>::zeros(py, [v.len(), 3], false);
    {
        let mut rw = out.readwrite();
        let slice = rw.as_slice_mut().expect("a new array is contiguous");
        for (o, p) in bytemuck::cast_slice_mut::<f64, [f64; 3]>(slice).iter_mut().zip(v) {
            *o = p.to_array();
        }
    }
    out
}

/// A triangle mesh: positions (n, 3) and triangles (m, 3), as the engine holds them.
///
/// `Mesh(positions, triangles)`: positions as float32 or float64, any memory order (C or
/// Fortran), triangles of any integer type; each is copied once and checked (shape, dtype, NaN,
/// an index out of range: `InputError` naming the argument). `Mesh.load(path)` reads OBJ, PLY,
/// glTF or GLB (a glTF's triangle primitives merged in world space).
#[pyclass(module = "axdeform", frozen)]
struct Mesh {
    inner: Arc<axdeform::mesh::Mesh>,
}

#[pymethods]
impl Mesh {
    #[new]
    fn new(positions: &Bound<'_, PyAny>, triangles: &Bound<'_, PyAny>) -> PyResult<Self> {
        let positions = positions_from(positions, "positions")?;
        let triangles = triangles_from(triangles, "triangles", positions.len())?;
        if positions.is_empty() {
            return Err(input("positions: a mesh needs at least one vertex".into()));
        }
        Ok(Self { inner: Arc::new(axdeform::mesh::Mesh { positions, triangles }) })
    }

    /// Reads a mesh file (OBJ, PLY, glTF, GLB). A bad file raises `InputError` with the command
    /// line's one line: the file and the place.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let mesh = py.detach(|| axdeform::mesh::read_mesh(&path)).map_err(py_err)?;
        Ok(Self { inner: Arc::new(mesh) })
    }

    /// The positions, a new (n, 3) float64 array.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        f64_rows(py, self.inner.positions.iter().copied())
    }

    /// The triangles, a new (m, 3) uint32 array (counter-clockwise seen from outside).
    #[getter]
    fn triangles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u32>> {
        let flat: Vec<u32> = self.inner.triangles.iter().flatten().copied().collect();
        PyArray1::from_vec(py, flat).reshape([self.inner.triangles.len(), 3]).expect("m × 3 values")
    }

    /// The number of vertices.
    #[getter]
    fn vertex_count(&self) -> usize {
        self.inner.positions.len()
    }

    /// The number of triangles.
    #[getter]
    fn face_count(&self) -> usize {
        self.inner.triangles.len()
    }

    fn __len__(&self) -> usize {
        self.inner.positions.len()
    }

    fn __repr__(&self) -> String {
        format!("axdeform.Mesh({} vertices, {} triangles)", self.inner.positions.len(), self.inner.triangles.len())
    }
}

/// A rig: the axial curves, their poses, frames, twist and scale keys, LCF handles, hierarchy,
/// detection settings and animation (the rig file of `docs/rig.md`).
///
/// `Rig.load(path)`, `Rig.from_json(text)` and `Rig.from_dict(d)` check it as the command line
/// does (every error names the JSON path, `InputError`) and solve its handles; `to_json()` writes
/// a rig file `axdeform deform` reads back to the same rig. `set_handle` moves an LCF directly.
#[pyclass(module = "axdeform", frozen)]
struct Rig {
    inner: RwLock<axdeform::rig::Rig>,
}

impl Rig {
    fn value(&self) -> axdeform::rig::Rig {
        self.inner.read().unwrap_or_else(PoisonError::into_inner).clone()
    }

    fn wrap(rig: axdeform::rig::Rig) -> Self {
        Self { inner: RwLock::new(rig) }
    }
}

#[pymethods]
impl Rig {
    /// Reads a rig file (JSON, version 1) and solves its handles.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let rig = py.detach(|| axdeform::pose::load_rig(&path)).map_err(py_err)?;
        Ok(Self::wrap(rig))
    }

    /// A rig from the text of a rig file; `name` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<json>"))]
    fn from_json(py: Python<'_>, text: &str, name: &str) -> PyResult<Self> {
        let rig = py.detach(|| axdeform::pose::parse_rig(Path::new(name), text)).map_err(py_err)?;
        Ok(Self::wrap(rig))
    }

    /// A rig from a dict shaped as the rig file (what `json.load` gives).
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text: String = py.import("json")?.call_method1("dumps", (d,))?.extract()?;
        Self::from_json(py, &text, "<dict>")
    }

    /// The rig as the text of a rig file, every field written (what `axdeform deform` reads).
    fn to_json(&self) -> String {
        self.value().to_json_string()
    }

    /// The rig as a dict shaped as the rig file.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?.call_method1("loads", (self.to_json(),))
    }

    /// The curves' names, in the rig's order.
    #[getter]
    fn curve_names(&self) -> Vec<String> {
        self.value().curves.iter().map(|c| c.name.clone()).collect()
    }

    /// The animation's length in seconds (0 without one).
    #[getter]
    fn duration(&self) -> f64 {
        self.value().duration()
    }

    /// The animation's frames per second (None without one).
    #[getter]
    fn fps(&self) -> Option<f64> {
        self.value().animation.map(|a| a.fps)
    }

    /// Sets the LCF handle of `curve` at parameter `t`: replaces the handle at that t, or adds
    /// one (kept in order of t). Keyword arguments left out are not constrained: `position`
    /// (where c(t) must be), `tangent` (where lz(t) must point), `x` (where lx(t) must point,
    /// projected onto the normal plane) or `twist_degrees` (θ(t)), `scale` (s(t)) and `reach`
    /// ((a, b): only that part of the curve may move). The rig is checked and the handle solved
    /// at once: a handle that cannot be met raises `InputError` and leaves the rig as it was.
    #[pyo3(signature = (curve, t, *, position = None, tangent = None, x = None, twist_degrees = None, scale = None, reach = None))]
    #[expect(clippy::too_many_arguments, reason = "Python's keyword arguments, one a constraint")]
    fn set_handle(
        &self,
        curve: &str,
        t: f64,
        position: Option<&Bound<'_, PyAny>>,
        tangent: Option<&Bound<'_, PyAny>>,
        x: Option<&Bound<'_, PyAny>>,
        twist_degrees: Option<f64>,
        scale: Option<f64>,
        reach: Option<(f64, f64)>,
    ) -> PyResult<()> {
        let mut rig = self.value();
        let Some(ci) = rig.curve_index(curve) else {
            let names: Vec<String> = rig.curves.iter().map(|c| format!("`{}`", c.name)).collect();
            return Err(input(format!("curve: the rig has no curve `{curve}` (it has {})", names.join(", "))));
        };
        if !(t.is_finite() && (0.0..=1.0).contains(&t)) {
            return Err(input(format!("t: {t} is outside [0, 1]")));
        }
        let mut h = Handle::at(t);
        if let Some(p) = position {
            h = h.position(vec3_from(p, "position")?);
        }
        if let Some(d) = tangent {
            h = h.tangent(vec3_from(d, "tangent")?);
        }
        match (x, twist_degrees) {
            (Some(_), Some(_)) => return Err(input("x, twist_degrees: give one (each sets the turn about lz)".into())),
            (Some(v), None) => h = h.x(vec3_from(v, "x")?),
            (None, Some(a)) => h.turn = Some(Turn::Twist(a.to_radians())),
            (None, None) => {}
        }
        if let Some(s) = scale {
            h = h.scale(s);
        }
        if let Some((a, b)) = reach {
            h = h.reach(a, b);
        }
        let handles = &mut rig.curves[ci].handles;
        match handles.iter().position(|k| k.t == t) {
            Some(k) => handles[k] = h,
            None => {
                let at = handles.partition_point(|k| k.t < t);
                handles.insert(at, h);
            }
        }
        // Checked and solved before it is kept: the rig stays as it was on an error.
        let rest = axdeform::pose::hierarchy::rest_tables(&rig);
        rig.validate().and_then(|()| axdeform::pose::hierarchy::resolve(&rig, &rest).map(|_| ())).map_err(py_err)?;
        *self.inner.write().unwrap_or_else(PoisonError::into_inner) = rig;
        Ok(())
    }

    /// The distinct control points of `curve`'s rest curve (or, with `pose=True`, of its pose
    /// before handles), a new (m, 3) float64 array: for `through_points` curves, those of the
    /// curve the library interpolated through them.
    #[pyo3(signature = (curve, pose = false))]
    fn control_points<'py>(&self, py: Python<'py>, curve: &str, pose: bool) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rig = self.value();
        let c = rig
            .curves
            .iter()
            .find(|c| c.name == curve)
            .ok_or_else(|| input(format!("curve: the rig has no curve `{curve}`")))?;
        let spline = if pose { &c.pose } else { &c.rest };
        Ok(f64_rows(py, spline.distinct_points().iter().copied()))
    }

    /// The handles of `curve`, each a dict as the rig file writes it.
    fn handles<'py>(&self, py: Python<'py>, curve: &str) -> PyResult<Bound<'py, PyList>> {
        let rig = self.value();
        let c = rig
            .curves
            .iter()
            .find(|c| c.name == curve)
            .ok_or_else(|| input(format!("curve: the rig has no curve `{curve}`")))?;
        let json = py.import("json")?;
        let list = PyList::empty(py);
        for h in &c.handles {
            list.append(json.call_method1("loads", (axdeform::rig::handle_json(h).to_string(),))?)?;
        }
        Ok(list)
    }

    /// A copy of this rig.
    fn copy(&self) -> Self {
        Self::wrap(self.value())
    }

    fn __repr__(&self) -> String {
        let rig = self.value();
        let names: Vec<&str> = rig.curves.iter().map(|c| c.name.as_str()).collect();
        format!("axdeform.Rig(curves={names:?})")
    }
}

/// A rig bound to a mesh: every vertex's axial coordinates (curve, t, u, v, w), computed once on
/// the CPU with the GIL released. Pose it with an `Engine` as often as you like.
#[pyclass(module = "axdeform", frozen)]
struct Scene {
    scene: Arc<BoundScene>,
    triangles: Arc<[[u32; 3]]>,
    /// Each engine's state for this scene (its GPU buffers, its last pose), by engine id: one
    /// lock a scene and engine, so two threads posing it take turns.
    deformers: Mutex<HashMap<u64, Arc<Mutex<Deformer>>>>,
}

#[pymethods]
impl Scene {
    #[new]
    fn new(py: Python<'_>, mesh: &Mesh, rig: &Rig) -> PyResult<Self> {
        let (mesh, rig) = (Arc::clone(&mesh.inner), rig.value());
        let scene = py.detach(|| BoundScene::bind(rig, mesh.positions.clone())).map_err(py_err)?;
        Ok(Self { scene: Arc::new(scene), triangles: mesh.triangles.clone().into(), deformers: Mutex::default() })
    }

    /// The number of vertices.
    #[getter]
    fn vertex_count(&self) -> usize {
        self.scene.rest_positions.len()
    }

    /// A copy of the rig the scene was bound with (its pose is what `Engine.pose(scene)` poses).
    #[getter]
    fn rig(&self) -> Rig {
        Rig::wrap(self.scene.rig.clone())
    }

    /// Every vertex's axial coordinates, a dict of arrays: `curve` (n,) uint32, and `t`, `u`,
    /// `v`, `w`, `weight` (n,) float64 (eq 5: the offset along the rest lx, ly, lz at t; w ≠ 0
    /// only past an open curve's ends; weight the influence zone's).
    fn axial_coordinates<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let b = &self.scene.bindings;
        let d = PyDict::new(py);
        d.set_item("curve", PyArray1::from_vec(py, b.iter().map(|b| b.curve).collect()))?;
        for (key, f) in [
            ("t", (|b: &axdeform::bind::Binding| b.t) as fn(&axdeform::bind::Binding) -> f64),
            ("u", |b| b.u),
            ("v", |b| b.v),
            ("w", |b| b.w),
            ("weight", |b| b.weight),
        ] {
            d.set_item(key, PyArray1::from_vec(py, b.iter().map(f).collect()))?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("axdeform.Scene({} vertices, {} curves)", self.scene.rest_positions.len(), self.scene.rig.curves.len())
    }
}

/// Detection on a pose (the report's `detection`): vertices in self-intersecting regions and
/// fold vertices, as sorted int64 arrays, and the counts.
#[pyclass(module = "axdeform", frozen)]
struct Detection {
    /// Sorted vertices in self-intersecting regions (red): corners of faces that cross and, on
    /// a closed mesh, vertices inside another part — what the pose adds to the rest.
    #[pyo3(get)]
    flagged: Py<PyArray1<i64>>,
    /// Sorted vertices where the fold condition κ·(o·N) ≥ 1 holds (orange).
    #[pyo3(get)]
    folds: Py<PyArray1<i64>>,
    /// Sorted vertices whose axial winding count is ≥ 2 (the per-vertex overlap test).
    #[pyo3(get)]
    overlaps: Py<PyArray1<i64>>,
    /// Sorted overlap vertices the exact passes did not confirm.
    #[pyo3(get)]
    unconfirmed: Py<PyArray1<i64>>,
    /// Face pairs that cross in the pose and not at rest.
    #[pyo3(get)]
    crossing_pairs: usize,
    /// Face pairs that cross at rest already (None where the pose needed no count of them).
    #[pyo3(get)]
    rest_crossing_faces: Option<usize>,
    /// Vertices near a contact (seeds of the exact face pass).
    #[pyo3(get)]
    near: usize,
    found: axdeform::detect::Detection,
    vertices: usize,
}

#[pymethods]
impl Detection {
    /// Per-vertex colours, a new (n, 3) float32 array of linear RGB: vertices in
    /// self-intersecting regions red, fold-only vertices orange, the rest the plain surface — the
    /// colours of the command line's outputs.
    fn colors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let flat: Vec<f32> = self.found.colors(self.vertices).into_iter().flatten().collect();
        PyArray1::from_vec(py, flat).reshape([self.vertices, 3]).expect("n × 3 values")
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "axdeform.Detection(flagged={}, folds={}, crossing_pairs={})",
            self.flagged.bind(py).len(),
            self.folds.bind(py).len(),
            self.crossing_pairs
        )
    }
}

fn ids<'py>(py: Python<'py>, v: &[u32]) -> Py<PyArray1<i64>> {
    PyArray1::from_vec(py, v.iter().map(|&i| i64::from(i)).collect()).unbind()
}

static ENGINES: AtomicU64 = AtomicU64::new(1);

/// The backend that poses: `Engine("auto")` takes a hardware GPU adapter when one opens, else
/// the fast CPU backend (a software adapter such as lavapipe is slower than it on the same
/// cores; `WGPU_ADAPTER_NAME` naming one makes `auto` take it), and says why in `notes`;
/// `Engine("gpu")` must have an adapter (`GpuError` otherwise); `Engine("cpu-fast")` is the fast
/// CPU backend (f32, the GPU's arithmetic on the CPU's vector units); `Engine("cpu")` is the
/// f64 CPU reference that judges the others.
///
/// Threads: the GIL is released while posing, reading back and detecting, and one engine may
/// be shared by threads. Each scene's state on an engine (its uploaded buffers, its last pose)
/// has a lock of its own: poses of one scene from several threads take turns and each gets
/// exactly what one thread would, while different scenes pose at once. `normals` and `detect`
/// describe the scene's last pose on this engine, whichever thread made it.
#[pyclass(module = "axdeform", frozen)]
struct Engine {
    id: u64,
    asked: Backend,
    ctx: Option<GpuContext>,
    /// What opening the backend noticed (`auto`'s choice and why).
    notes: Vec<String>,
}

impl Engine {
    /// This engine's state for `scene`, made (bindings and faces uploaded) on first use.
    fn deformer(&self, scene: &Scene) -> Result<Arc<Mutex<Deformer>>, Error> {
        let mut all = lock(&scene.deformers);
        if let Some(d) = all.get(&self.id) {
            return Ok(Arc::clone(d));
        }
        let d = Deformer::new(self.asked, self.ctx.as_ref(), Arc::clone(&scene.scene), Arc::clone(&scene.triangles))?;
        let d = Arc::new(Mutex::new(d));
        all.insert(self.id, Arc::clone(&d));
        Ok(d)
    }

    /// The rig to pose: `rig` or the scene's, at `time` where given.
    fn rig_at(scene: &Scene, rig: Option<&Rig>, time: Option<f64>) -> Result<axdeform::rig::Rig, Error> {
        let rig = rig.map_or_else(|| scene.scene.rig.clone(), Rig::value);
        match time {
            Some(t) => rig.at_time(t),
            None => Ok(rig),
        }
    }
}

#[pymethods]
impl Engine {
    #[new]
    #[pyo3(signature = (backend = "auto"))]
    fn new(py: Python<'_>, backend: &str) -> PyResult<Self> {
        let asked = Backend::parse(backend)
            .ok_or_else(|| input(format!("backend: `{backend}` is not \"auto\", \"gpu\", \"cpu-fast\" or \"cpu\"")))?;
        let mut notes = Vec::new();
        let ctx = py.detach(|| axdeform::posing::open_backend(asked, &mut notes)).map_err(py_err)?;
        Ok(Self { id: ENGINES.fetch_add(1, Ordering::Relaxed), asked, ctx, notes })
    }

    /// `"gpu"`, `"cpu-fast"` or `"cpu"`: what this engine poses on.
    #[getter]
    fn backend(&self) -> &'static str {
        match (&self.ctx, self.asked) {
            (Some(_), _) => "gpu",
            (None, Backend::Cpu) => "cpu",
            (None, _) => "cpu-fast",
        }
    }

    /// The GPU adapter's name, or the CPU backend's (`"cpu-fast"`, `"cpu"`).
    #[getter]
    fn adapter(&self) -> String {
        self.ctx.as_ref().map_or_else(|| self.backend().to_owned(), GpuContext::adapter_name)
    }

    /// What opening the backend noticed: under `"auto"`, which backend it took and why.
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    /// Poses `scene` and returns its deformed positions: an (n, 3) float32 array in mesh
    /// order, which the engine writes in place — a new one, or `out` (a C-contiguous (n, 3)
    /// float32 array, returned again; a caller posing frame after frame keeps one and pays no
    /// allocation). The scene's own rig by default, or `rig` (a rig with the same curves), at
    /// animation time `time` (seconds) where given.
    #[pyo3(signature = (scene, rig = None, time = None, out = None))]
    fn pose<'py>(
        &self,
        py: Python<'py>,
        scene: &Bound<'py, Scene>,
        rig: Option<&Bound<'py, Rig>>,
        time: Option<f64>,
        out: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let scene = scene.get();
        let rig = rig.map(|r| r.get());
        let n = scene.scene.rest_positions.len();
        let out = match out {
            Some(o) => {
                let Ok(o) = o.cast_into::<PyArray2<f32>>() else {
                    return Err(input(format!("out: a C-contiguous ({n}, 3) float32 numpy array is needed")));
                };
                if o.shape() != [n, 3] || !o.is_c_contiguous() {
                    return Err(input(format!(
                        "out: a C-contiguous ({n}, 3) float32 array is needed, not shape {:?}{}",
                        o.shape(),
                        if o.is_c_contiguous() { "" } else { " (not C-contiguous)" }
                    )));
                }
                o
            }
            None => PyArray2::<f32>::zeros(py, [n, 3], false),
        };
        {
            let mut rw = out.try_readwrite().map_err(|e| {
                input(format!("out: the array cannot be written ({e}): a writeable array no view shares"))
            })?;
            let rows = bytemuck::cast_slice_mut::<f32, [f32; 3]>(rw.as_slice_mut().expect("a new array is contiguous"));
            py.detach(|| -> Result<(), Error> {
                let posed = Self::rig_at(scene, rig, time)?;
                let d = self.deformer(scene)?;
                let mut d = lock(&d);
                d.pose(&posed)?;
                d.read_positions_into(rows)
            })
            .map_err(py_err)?;
        }
        Ok(out)
    }

    /// The scene's animation baked: one pose per time (seconds), as one (k, n, 3) float32 array
    /// (frame, vertex, xyz), each frame exactly what `pose(scene, time=t)` gives.
    #[pyo3(signature = (scene, times, rig = None))]
    fn pose_frames<'py>(
        &self,
        py: Python<'py>,
        scene: &Bound<'py, Scene>,
        times: Vec<f64>,
        rig: Option<&Bound<'py, Rig>>,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let scene = scene.get();
        let rig = rig.map(|r| r.get());
        let n = scene.scene.rest_positions.len();
        let out = PyArray3::<f32>::zeros(py, [times.len(), n, 3], false);
        {
            let mut rw = out.readwrite();
            let rows = bytemuck::cast_slice_mut::<f32, [f32; 3]>(rw.as_slice_mut().expect("a new array is contiguous"));
            py.detach(|| -> Result<(), Error> {
                let d = self.deformer(scene)?;
                let mut d = lock(&d);
                for (&t, frame) in times.iter().zip(rows.chunks_mut(n.max(1))) {
                    d.pose(&Self::rig_at(scene, rig, Some(t))?)?;
                    d.read_positions_into(frame)?;
                }
                Ok(())
            })
            .map_err(py_err)?;
        }
        Ok(out)
    }

    /// Milliseconds per stage of this scene's calls on this engine, each the last call's:
    /// `upload` (the scene laid out for the backend, once), `frames`, `deform`, `readback`,
    /// `normals`, `detect`, `detect_setup` — the command line report's `timings_ms`.
    fn timings(&self, py: Python<'_>, scene: &Bound<'_, Scene>) -> PyResult<std::collections::BTreeMap<String, f64>> {
        let scene = scene.get();
        py.detach(|| -> Result<_, Error> {
            let d = self.deformer(scene)?;
            let d = lock(&d);
            Ok(d.timings().clone())
        })
        .map_err(py_err)
    }

    /// The area-weighted vertex normals of the scene's last pose on this engine: a new (n, 3)
    /// float32 array of unit vectors (zero where a vertex is on no face of any area).
    fn normals<'py>(&self, py: Python<'py>, scene: &Bound<'py, Scene>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let scene = scene.get();
        let normals = py
            .detach(|| -> Result<Vec<DVec3>, Error> {
                let d = self.deformer(scene)?;
                let mut d = lock(&d);
                d.normals()
            })
            .map_err(py_err)?;
        Ok(f32_rows(py, &normals))
    }

    /// Self-intersection detection on the scene's last pose on this engine (the rig's `detect`
    /// settings; what the pose adds to the rest), on the backend that posed it.
    fn detect(&self, py: Python<'_>, scene: &Bound<'_, Scene>) -> PyResult<Detection> {
        let scene = scene.get();
        let found = py
            .detach(|| -> Result<axdeform::detect::Detection, Error> {
                let d = self.deformer(scene)?;
                let mut d = lock(&d);
                d.detect()
            })
            .map_err(py_err)?;
        Ok(Detection {
            flagged: ids(py, &found.flagged),
            folds: ids(py, &found.folds),
            overlaps: ids(py, &found.overlaps),
            unconfirmed: ids(py, &found.unconfirmed),
            crossing_pairs: found.crossing_faces,
            rest_crossing_faces: found.rest_crossing_faces,
            near: found.near,
            vertices: scene.scene.rest_positions.len(),
            found,
        })
    }

    fn __repr__(&self) -> String {
        format!("axdeform.Engine(backend={:?}, adapter={:?})", self.backend(), self.adapter())
    }
}

/// The LCFs of curve `curve` of `rig` at parameters `t`: posed (handles and hierarchy solved,
/// twist and scale applied), or the rest frames with `rest=True`. A dict: `origin`, `lx`, `ly`,
/// `lz` as (k, 3) float64 arrays, and `theta` (degrees), `scale` and `arc_length` as (k,).
#[pyfunction]
#[pyo3(signature = (rig, curve, t, rest = false))]
fn lcf<'py>(py: Python<'py>, rig: &Rig, curve: &str, t: Vec<f64>, rest: bool) -> PyResult<Bound<'py, PyDict>> {
    let value = rig.value();
    let ci = value.curve_index(curve).ok_or_else(|| input(format!("curve: the rig has no curve `{curve}`")))?;
    let frames = py.detach(|| axdeform::pose::lcfs(&value, ci, &t, rest)).map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("origin", f64_rows(py, frames.iter().map(|l| l.origin)))?;
    d.set_item("lx", f64_rows(py, frames.iter().map(|l| l.frame.x)))?;
    d.set_item("ly", f64_rows(py, frames.iter().map(|l| l.frame.y)))?;
    d.set_item("lz", f64_rows(py, frames.iter().map(|l| l.frame.z)))?;
    d.set_item("theta", PyArray1::from_vec(py, frames.iter().map(|l| l.theta.to_degrees()).collect()))?;
    d.set_item("scale", PyArray1::from_vec(py, frames.iter().map(|l| l.scale).collect()))?;
    d.set_item("arc_length", PyArray1::from_vec(py, frames.iter().map(|l| l.arc_length).collect()))?;
    Ok(d)
}

/// Writes `frames` — a (k, n, 3) array of positions, k samples of n vertices — as a PC2 point
/// cache (the command line's writer: Blender's Mesh Cache, 3ds Max and Houdini read it), the
/// first sample at frame `start_frame`. All or nothing: a failed write leaves no file.
#[pyfunction]
#[pyo3(signature = (path, frames, start_frame = 0.0))]
fn write_pc2(py: Python<'_>, path: PathBuf, frames: &Bound<'_, PyAny>, start_frame: f64) -> PyResult<()> {
    let a = ndarray(frames)?;
    let [k, n, 3] = *a.shape() else {
        return Err(input(format!("frames: expected an array of shape (k, n, 3), got shape {}", py_shape(a.shape()))));
    };
    let flat = a.call_method1("reshape", ((k * n, 3),))?;
    let positions = positions_from(&flat, "frames")?;
    if !start_frame.is_finite() {
        return Err(input(format!("start_frame: {start_frame} is not finite")));
    }
    py.detach(|| -> Result<(), Error> {
        let mut outputs = axdeform::output::Outputs::new();
        let staged = outputs.open(&path)?;
        let io = |e| Error::Io { file: path.clone(), source: e };
        let mut w = axdeform::cache::pc2::Pc2Writer::new(staged, n, start_frame, k as u32).map_err(io)?;
        for frame in positions.chunks(n.max(1)).take(k) {
            w.sample(frame).map_err(io)?;
        }
        w.finish().map_err(io)?.finish()?;
        outputs.commit()
    })
    .map_err(py_err)
}

/// Reads a PC2 point cache: (start frame, samples as a (k, n, 3) float32 array).
#[pyfunction]
fn read_pc2<'py>(py: Python<'py>, path: PathBuf) -> PyResult<(f32, Bound<'py, PyArray3<f32>>)> {
    let bytes = std::fs::read(&path).map_err(|e| input(format!("{}: {e}", path.display())))?;
    let pc2 = axdeform::cache::pc2::read(&bytes).map_err(|e| input(format!("{}: {e}", path.display())))?;
    let (k, n) = (pc2.samples.len(), pc2.vertices);
    let flat: Vec<f32> = pc2.samples.into_iter().flatten().flatten().collect();
    Ok((pc2.start_frame, PyArray1::from_vec(py, flat).reshape([k, n, 3])?))
}

#[pymodule]
fn _axdeform(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Mesh>()?;
    m.add_class::<Rig>()?;
    m.add_class::<Scene>()?;
    m.add_class::<Engine>()?;
    m.add_class::<Detection>()?;
    m.add_function(wrap_pyfunction!(lcf, m)?)?;
    m.add_function(wrap_pyfunction!(write_pc2, m)?)?;
    m.add_function(wrap_pyfunction!(read_pc2, m)?)?;
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("GpuError", m.py().get_type::<GpuError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
