//! Posing a bound scene on the backend the user chose: the one place that picks the GPU or the
//! CPU reference path and falls back from one to the other (docs/design.md §4: `auto` uses a GPU
//! adapter when one exists, else the CPU path, and says which). Every command — `deform`,
//! `demo`, `animate`, `bench` — runs its per-pose work through [`run_with_fallback`], so a GPU
//! that fails mid-run under `auto` is a note and a CPU result, never an error, in all of them.
//! A scene posed again and again on one backend is a [`Deformer`] (`deformer.rs`).

mod deformer;

use std::collections::BTreeMap;
use std::sync::Arc;
#[cfg(feature = "fault-injection")]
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
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// A hardware GPU adapter when one opens, else the fast CPU backend (a software adapter such
    /// as lavapipe runs on the same cores, slower: it is taken only where `WGPU_ADAPTER_NAME`
    /// names it), and say which; falls back to the fast CPU backend if the GPU fails mid-run,
    /// and says so.
    Auto,
    /// The GPU; exit 3 when there is no adapter.
    Gpu,
    /// The f64 CPU reference, which judges the other backends.
    Cpu,
    /// The fast CPU backend (`crate::fast`): the GPU's f32 arithmetic on the CPU's vector units.
    CpuFast,
}

impl Backend {
    /// The name the command line and the reports use (`auto`, `gpu`, `cpu`, `cpu-fast`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Gpu => "gpu",
            Self::Cpu => "cpu",
            Self::CpuFast => "cpu-fast",
        }
    }

    /// The host path this backend poses on without a GPU: the fast CPU backend for `auto` and
    /// `cpu-fast`, the reference for `cpu` (and `gpu`, which never runs on the host).
    #[must_use]
    pub fn host(self) -> Self {
        match self {
            Self::Auto | Self::CpuFast => Self::CpuFast,
            Self::Gpu | Self::Cpu => Self::Cpu,
        }
    }

    /// How notes name the path: `the CPU reference path`, `the fast CPU backend (cpu-fast)`, …
    #[must_use]
    pub fn describe(self) -> &'static str {
        match self {
            Self::Auto => "the automatic choice",
            Self::Gpu => "the GPU",
            Self::Cpu => "the CPU reference path",
            Self::CpuFast => "the fast CPU backend (cpu-fast)",
        }
    }

    /// The backend named so, if any.
    #[must_use]
    pub fn parse(name: &str) -> Option<Self> {
        [Self::Auto, Self::Gpu, Self::Cpu, Self::CpuFast].into_iter().find(|b| b.name() == name)
    }
}

/// Runs `gpu` on `ctx` when there is one, else `cpu`, the host path `host` names (the CPU
/// reference or the fast CPU backend: what the caller's `cpu` runs, for the note). Under
/// [`Backend::Auto`] a GPU failure (validation, out of memory, a lost device) or a job that does
/// not fit the adapter ([`Error::Unsupported`]) is noted and `cpu` runs instead; under
/// [`Backend::Gpu`] it is the answer. Every other error (bad input, a misuse of the engine,
/// [`Error::Usage`]) is the answer on every backend: a mistake is never hidden as a fallback.
/// `cpu` must redo the whole job: what `gpu` did is dropped.
pub fn run_with_fallback<T>(
    backend: Backend,
    ctx: Option<&GpuContext>,
    notes: &mut Vec<String>,
    host: Backend,
    gpu: impl FnOnce(&GpuContext) -> Result<T, Error>,
    cpu: impl FnOnce() -> Result<T, Error>,
) -> Result<T, Error> {
    if let Some(ctx) = ctx {
        let host = host.describe();
        match gpu(ctx) {
            Ok(v) => return Ok(v),
            Err(e) if e.is_gpu_failure() && backend == Backend::Auto => {
                notes.push(format!("backend auto: GPU failed ({e}); using {host}"));
            }
            Err(e @ Error::Unsupported { .. }) if backend == Backend::Auto => {
                notes.push(format!("backend auto: the job does not fit the GPU ({e}); using {host}"));
            }
            Err(e) => return Err(e),
        }
    }
    cpu()
}

/// Fault injection for the test suite, built only with the cargo feature `fault-injection`
/// (the README's test command enables it; a default build has no hook, and this is a no-op):
/// with `AXDEFORM_TEST_LOSE_DEVICE=N` the device is destroyed, as a driver reset would, at the
/// N-th call in this process (1 = the first; any other value: the first). Commands call it
/// once per pose, after the engine is uploaded.
#[cfg(not(feature = "fault-injection"))]
pub fn fault_point(_ctx: &GpuContext) {}

/// Fault injection for the test suite (the cargo feature `fault-injection` is on): with
/// `AXDEFORM_TEST_LOSE_DEVICE=N` the device is destroyed, as a driver reset would, at the N-th
/// call in this process (1 = the first; any other value: the first). Commands call it once per
/// pose, after the engine is uploaded.
#[cfg(feature = "fault-injection")]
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
/// Opens the GPU a backend asks for: `gpu` must have one (exit 3 otherwise); `auto` takes a
/// hardware adapter if one opens, and otherwise — no adapter, or only a software one such as
/// lavapipe, which shares the CPU's cores and loses to the fast CPU backend on them — goes to
/// the fast CPU backend and says why (`WGPU_ADAPTER_NAME` naming the software adapter makes
/// `auto` take it); `cpu` and `cpu-fast` never open one.
pub fn open_backend(backend: Backend, notes: &mut Vec<String>) -> Result<Option<GpuContext>, Error> {
    match backend {
        Backend::Cpu | Backend::CpuFast => Ok(None),
        Backend::Gpu => Ok(Some(GpuContext::new()?)),
        Backend::Auto => match GpuContext::new() {
            Ok(ctx) if is_software(&ctx.info) && std::env::var_os("WGPU_ADAPTER_NAME").is_none() => {
                notes.push(format!(
                    "backend auto: the GPU adapter {} is software, on the CPU's own cores; using the fast CPU backend (cpu-fast), faster there (WGPU_ADAPTER_NAME naming the adapter makes auto take it)",
                    ctx.adapter_name()
                ));
                Ok(None)
            }
            Ok(ctx) => {
                notes.push(format!("backend auto: using GPU adapter {}", ctx.adapter_name()));
                Ok(Some(ctx))
            }
            Err(e) => {
                notes.push(format!("backend auto: {e}; using {}", Backend::CpuFast.describe()));
                Ok(None)
            }
        },
    }
}

/// Whether an adapter is software (lavapipe, SwiftShader, WARP): wgpu says so by its device type.
#[must_use]
pub fn is_software(info: &wgpu::AdapterInfo) -> bool {
    info.device_type == wgpu::DeviceType::Cpu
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
        Some(_) if d.backend_name() != "gpu" && ctx.is_some() => Some(d.detect()?),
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
