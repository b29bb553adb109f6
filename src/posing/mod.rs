//! Posing a bound scene on the backend the user chose: the one place that picks the GPU or the
//! CPU reference path and falls back from one to the other (docs/design.md §4: `auto` uses a GPU
//! adapter when one exists, else the CPU path, and says which). Every command — `deform`,
//! `demo`, `animate`, `bench` — runs its per-pose work through [`run_with_fallback`], so a GPU
//! that fails mid-run under `auto` is a note and a CPU result, never an error, in all of them.
//! A scene posed again and again on one backend is a [`Deformer`] (`deformer.rs`).

mod deformer;

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::DVec3;

pub use deformer::Deformer;

use crate::detect::{Detection, Detector};
use crate::error::Error;
use crate::gpu::{GpuContext, GpuEngine};
use crate::scene::BoundScene;

/// Which engine runs the per-pose stages.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    /// A GPU adapter when one opens, else the CPU path (and say which); falls back to the CPU
    /// path if the GPU fails mid-run, and says so.
    Auto,
    /// The GPU; exit 3 when there is no adapter.
    Gpu,
    /// The f64 CPU reference.
    Cpu,
}

/// Runs `gpu` on `ctx` when there is one, else `cpu`. Under [`Backend::Auto`] a GPU failure
/// (validation, out of memory, a lost device) or a job that does not fit the adapter
/// ([`Error::Unsupported`]) is noted and `cpu` runs instead; under [`Backend::Gpu`] it is the
/// answer. Every other error (bad input, a misuse of the engine, [`Error::Usage`]) is the answer
/// on every backend: a mistake is never hidden as a fallback. `cpu` must redo the whole job: what `gpu` did is dropped.
pub fn run_with_fallback<T>(
    backend: Backend,
    ctx: Option<&GpuContext>,
    notes: &mut Vec<String>,
    gpu: impl FnOnce(&GpuContext) -> Result<T, Error>,
    cpu: impl FnOnce() -> Result<T, Error>,
) -> Result<T, Error> {
    if let Some(ctx) = ctx {
        match gpu(ctx) {
            Ok(v) => return Ok(v),
            Err(e @ Error::Gpu(_)) if backend == Backend::Auto => {
                notes.push(format!("backend auto: GPU failed ({e}); using the CPU reference path"));
            }
            Err(e @ Error::Unsupported { .. }) if backend == Backend::Auto => {
                notes.push(format!("backend auto: the job does not fit the GPU ({e}); using the CPU reference path"));
            }
            Err(e) => return Err(e),
        }
    }
    cpu()
}

/// Fault injection for the test suite: with `AXDEFORM_TEST_LOSE_DEVICE=N` the device is
/// destroyed, as a driver reset would, at the N-th call in this process (1 = the first; any
/// other value: the first). Commands call it once per pose, after the engine is uploaded.
pub fn fault_point(ctx: &GpuContext) {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let Some(v) = std::env::var_os("AXDEFORM_TEST_LOSE_DEVICE") else { return };
    let at = v.to_str().and_then(|s| s.parse::<usize>().ok()).filter(|&n| n >= 1).unwrap_or(1);
    if CALLS.fetch_add(1, Ordering::SeqCst) + 1 == at {
        ctx.device.destroy();
    }
}

#[cfg(not(target_arch = "wasm32"))]
/// The context pictures are rendered with: the posing one, or one opened for the picture alone
/// (the CPU backend computes the pose; wgpu's render pipeline still draws it). No adapter at
/// all: exit 3, whatever the backend, saying why.
pub fn picture_context(ctx: Option<&GpuContext>) -> Result<GpuContext, Error> {
    match ctx {
        Some(c) => Ok(c.clone()),
        None => GpuContext::new().map_err(|e| {
            Error::NoAdapter(format!(
                "pictures (--png) need wgpu's render pipeline on a GPU adapter, with any backend: {e}"
            ))
        }),
    }
}

#[cfg(not(target_arch = "wasm32"))]
/// Opens the GPU a backend asks for: `gpu` must have one (exit 3 otherwise), `auto` takes one if
/// it opens and notes the fallback if not, `cpu` never opens one.
pub fn open_backend(backend: Backend, notes: &mut Vec<String>) -> Result<Option<GpuContext>, Error> {
    match backend {
        Backend::Cpu => Ok(None),
        Backend::Gpu => Ok(Some(GpuContext::new()?)),
        Backend::Auto => match GpuContext::new() {
            Ok(ctx) => {
                notes.push(format!("backend auto: using GPU adapter {}", ctx.adapter_name()));
                Ok(Some(ctx))
            }
            Err(e) => {
                notes.push(format!("backend auto: {e}; using the CPU reference path"));
                Ok(None)
            }
        },
    }
}

/// What the per-pose stages produced.
pub struct Posed {
    /// `cpu` or `gpu`: the path that posed.
    pub backend: String,
    /// The GPU adapter's name (None on the CPU path).
    pub adapter: Option<String>,
    /// Posed positions, mesh order.
    pub positions: Vec<DVec3>,
    /// The posed surface's area-weighted vertex normals, from the same path as the positions
    /// (the GPU's normals pass, or `Mesh::vertex_normals` on the CPU).
    pub normals: Vec<DVec3>,
    /// Detection, when a detector was given.
    pub detection: Option<Detection>,
}

/// Runs the per-pose stages of the scene's own rig (and detection when `detector` is given) on
/// `ctx` when given, else on the CPU: one [`Deformer`] posed once, its positions, normals and
/// detection read back (under `auto` a GPU failure anywhere redoes the pose on the CPU, noted).
pub fn pose_on(
    backend: Backend,
    ctx: Option<&GpuContext>,
    scene: &Arc<BoundScene>,
    triangles: &Arc<[[u32; 3]]>,
    detector: Option<&Arc<Detector>>,
    timings: &mut BTreeMap<String, f64>,
    notes: &mut Vec<String>,
) -> Result<Posed, Error> {
    let mut d = Deformer::new(backend, ctx, Arc::clone(scene), Arc::clone(triangles))?;
    if let Some(detector) = detector {
        d.set_detection(Arc::clone(detector));
    }
    d.pose(&scene.rig)?;
    let detection = if detector.is_some() { Some(d.detect()?) } else { None };
    let positions = d.positions()?;
    let normals = d.normals()?;
    // A fallback after the pose redid it on the CPU: the positions read are the CPU's, and so
    // is the detection if it came before (detect again where it did not).
    let detection = match detection {
        Some(_) if d.backend_name() == "cpu" && ctx.is_some() => Some(d.detect()?),
        other => other,
    };
    notes.extend(d.notes().iter().cloned());
    timings.extend(d.timings().iter().map(|(k, v)| (k.clone(), *v)));
    Ok(Posed { backend: d.backend_name().to_owned(), adapter: d.adapter(), positions, normals, detection })
}

/// Prepares `engine`'s detection ([`GpuEngine::prepare_detection`]): `None` when it runs whole on
/// the GPU, else why its face passes stay on the CPU (the flags are then finished there, with
/// [`Detector::finish`]); other failures are errors.
pub fn prepare_detection(engine: &mut GpuEngine, detector: &Detector) -> Result<Option<String>, Error> {
    match engine.prepare_detection(detector) {
        Ok(()) => Ok(None),
        Err(e @ Error::Unsupported { .. }) => Ok(Some(e.to_string())),
        Err(e) => Err(e),
    }
}
