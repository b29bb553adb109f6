//! Posing a bound scene on the backend the user chose: the one place that picks the GPU or the
//! CPU reference path and falls back from one to the other (docs/design.md §4: `auto` uses a GPU
//! adapter when one exists, else the CPU path, and says which). Every command — `deform`,
//! `demo`, `animate`, `bench` — runs its per-pose work through [`run_with_fallback`], so a GPU
//! that fails mid-run under `auto` is a note and a CPU result, never an error, in all of them.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use glam::DVec3;

use crate::detect::{Detection, Detector};
use crate::error::Error;
use crate::gpu::{GpuContext, GpuEngine};
use crate::pose::hierarchy;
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

/// Runs the per-pose stages of the scene's own rig (and detection when `detector` is given): on
/// `ctx` when given, else on the CPU, through [`run_with_fallback`].
pub fn pose_on(
    backend: Backend,
    ctx: Option<&GpuContext>,
    scene: &BoundScene,
    triangles: &[[u32; 3]],
    detector: Option<&Detector>,
    timings: &mut BTreeMap<String, f64>,
    notes: &mut Vec<String>,
) -> Result<Posed, Error> {
    let mut gpu_notes = Vec::new();
    let mut gpu_timings = BTreeMap::new();
    let done = run_with_fallback(
        backend,
        ctx,
        notes,
        |ctx| pose_gpu(ctx, scene, triangles, detector, &mut gpu_timings, &mut gpu_notes),
        || pose_cpu(scene, triangles, detector, timings),
    )?;
    if done.backend == "gpu" {
        timings.extend(gpu_timings);
        notes.extend(gpu_notes);
    }
    Ok(done)
}

fn pose_cpu(
    scene: &BoundScene,
    triangles: &[[u32; 3]],
    detector: Option<&Detector>,
    timings: &mut BTreeMap<String, f64>,
) -> Result<Posed, Error> {
    let clock = Instant::now();
    let (_, tables) = scene.pose(&scene.rig)?;
    timings.insert("frames".to_owned(), ms(clock));
    let clock = Instant::now();
    // With detection the fold measure comes from the same LCF evaluation, as on the GPU.
    let (positions, measures) = match detector {
        Some(d) => {
            let (p, m) = crate::deform::cpu::deform_measuring(
                &scene.bindings,
                &scene.rest_positions,
                &tables,
                d.settings.local_criterion,
            );
            (p, Some(m))
        }
        None => (scene.deform_cpu(&tables), None),
    };
    timings.insert("deform".to_owned(), ms(clock));
    let detection = detector.map(|d| {
        let clock = Instant::now();
        let found = d.detect_cpu_measured(&scene.bindings, &tables, &positions, measures.as_deref());
        timings.insert("detect".to_owned(), ms(clock));
        found
    });
    let clock = Instant::now();
    let normals = cpu_normals(&positions, triangles);
    timings.insert("normals".to_owned(), ms(clock));
    Ok(Posed { backend: "cpu".to_owned(), adapter: None, positions, normals, detection })
}

fn pose_gpu(
    ctx: &GpuContext,
    scene: &BoundScene,
    triangles: &[[u32; 3]],
    detector: Option<&Detector>,
    timings: &mut BTreeMap<String, f64>,
    notes: &mut Vec<String>,
) -> Result<Posed, Error> {
    let clock = Instant::now();
    let mut engine = GpuEngine::new(ctx, scene)?;
    // Normals on the GPU where the mesh fits one storage binding (else from the CPU, said).
    let gpu_normals = match engine.set_faces(triangles) {
        Ok(()) => true,
        Err(e @ Error::Unsupported { .. }) => {
            notes.push(format!("{e}"));
            false
        }
        Err(e) => return Err(e),
    };
    // With detection the deform pass writes the fold bits as it goes.
    engine.set_detection(detector.is_some(), &scene.rig);
    fault_point(ctx);
    timings.insert("upload".to_owned(), ms(clock));
    let clock = Instant::now();
    let posed = hierarchy::resolve(&scene.rig, &scene.rest_tables)?;
    ctx.checked("frames", || {
        engine.upload_pose(&posed)?;
        engine.run(|e| engine.encode_frames(e))
    })?;
    timings.insert("frames".to_owned(), ms(clock));
    let clock = Instant::now();
    ctx.checked("deform", || engine.run(|e| engine.encode_deform(e)))?;
    timings.insert("deform".to_owned(), ms(clock));
    if gpu_normals {
        let clock = Instant::now();
        ctx.checked("normals", || engine.run(|e| engine.encode_normals(e)))?;
        timings.insert("normals".to_owned(), ms(clock));
    }
    // Detection whole on the GPU where the face pass fits the adapter (else the flags are
    // finished on the CPU, said).
    let mut on_gpu = false;
    if let Some(d) = detector {
        let clock = Instant::now();
        match prepare_detection(&mut engine, d)? {
            None => on_gpu = true,
            Some(why) => notes.push(why),
        }
        timings.insert("detect_prepare".to_owned(), ms(clock));
    }
    let mut flags = None;
    let mut detection = None;
    if let Some(d) = detector {
        let clock = Instant::now();
        // The broad phase reads the posed curves on the CPU (O(samples), the same lists the CPU
        // path uses); the rest runs on the GPU.
        let (_, tables) = scene.pose(&scene.rig)?;
        let broad = d.broad_phase(&tables);
        engine.upload_detection(&d.sections, &broad)?;
        ctx.checked("detect", || engine.run(|e| engine.encode_detect(e)))?;
        if on_gpu {
            detection = Some(engine.read_detection_of(d)?);
        } else {
            flags = Some(engine.read_flags()?);
        }
        timings.insert("detect".to_owned(), ms(clock));
    }
    let clock = Instant::now();
    let out = engine.read_positions()?;
    let positions: Vec<DVec3> = out.iter().map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect();
    let normals: Vec<DVec3> = if gpu_normals {
        engine.read_normals()?.iter().map(|n| DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64)).collect()
    } else {
        cpu_normals(&positions, triangles)
    };
    timings.insert("readback".to_owned(), ms(clock));
    if let (Some(d), Some(flags)) = (detector, flags) {
        let clock = Instant::now();
        detection = Some(d.finish(&flags, &positions));
        *timings.entry("detect".to_owned()).or_default() += ms(clock);
    }
    Ok(Posed { backend: "gpu".to_owned(), adapter: Some(ctx.adapter_name()), positions, normals, detection })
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

/// The CPU path's normals: the area-weighted vertex normals of the posed mesh.
fn cpu_normals(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<DVec3> {
    crate::mesh::Mesh { positions: positions.to_vec(), triangles: triangles.to_vec() }.vertex_normals()
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}
