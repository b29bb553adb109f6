//! `axdeform deform`: one rest mesh, one rig, one posed output mesh.

use std::path::PathBuf;
use std::time::Instant;

use glam::DVec3;

use super::report::Report;
use super::{Backend, require_file};
use crate::detect::{Detection, Detector};
use crate::error::Error;
use crate::frames::hierarchy;
use crate::gpu::{GpuContext, GpuEngine};
use crate::mesh::{self, Mesh};
use crate::rig::{GlobalCriterion, load_rig};
use crate::scene::BoundScene;

/// Arguments of `deform`.
#[derive(Clone, Debug)]
pub struct DeformArgs {
    pub mesh: PathBuf,
    pub rig: PathBuf,
    pub out: PathBuf,
    pub backend: Backend,
    pub report: Option<PathBuf>,
    /// Render the posed mesh to this PNG too.
    pub png: Option<PathBuf>,
    /// Run detection: colour flagged vertices red, fold-only vertices orange, and report them.
    pub detect: bool,
}

/// Colour of vertices where only the local fold condition holds (DESIGN.md §4).
pub const FOLD: [f32; 3] = [1.0, 0.55, 0.0];
/// Colour of vertices in self-intersecting regions (the thesis's figures).
pub const FLAGGED: [f32; 3] = [0.9, 0.05, 0.05];

/// What a deform run produced.
pub struct DeformOutcome {
    pub mesh: Mesh,
    pub report: Report,
}

/// Runs the whole job: read, bind, pose, deform, write. Nothing is written unless every step
/// before the writes succeeded.
pub fn run(args: &DeformArgs) -> Result<DeformOutcome, Error> {
    let mut timings = std::collections::BTreeMap::new();
    mesh::check_output_path(&args.out)?;
    require_file(&args.mesh)?;
    require_file(&args.rig)?;
    let clock = Instant::now();
    let rest = mesh::read_mesh(&args.mesh)?;
    let rig = load_rig(&args.rig)?;
    timings.insert("read".to_owned(), ms(clock));

    let clock = Instant::now();
    let scene = BoundScene::bind(rig, rest.positions.clone());
    timings.insert("bind".to_owned(), ms(clock));

    let mut notes = Vec::new();
    // Frame warnings read the posed tables on the CPU whichever backend runs the pose: O(K) per
    // curve, a fraction of a millisecond, and the CPU path builds its own tables again (timed).
    let (posed, tables) = scene.pose(&scene.rig)?;
    notes.extend(hierarchy::frame_warnings(&scene.rig, &posed, &tables));
    let ctx = open_backend(args.backend, &mut notes)?;
    let detector = args.detect.then(|| Detector::of_scene(&scene, &rest.triangles));
    let done = pose_on(args.backend, ctx.as_ref(), &scene, detector.as_ref(), &mut timings, &mut notes)?;
    let out_mesh = Mesh { positions: done.positions, triangles: rest.triangles.clone() };
    check_finite(&out_mesh.positions)?;
    let mut colors = None;
    let mut detection = None;
    if let Some(found) = &done.detection {
        colors = Some(super::report::detection_colors(out_mesh.positions.len(), found));
        let density = super::report::density_note(&scene, &tables, &out_mesh);
        if let Some(w) = &density {
            notes.push(w.clone());
        }
        detection = Some(super::report::detection_json(found, &scene.rig.detect, density.as_deref()));
    }
    let mut report = Report::of_scene(&scene, done.backend, done.adapter, out_mesh.triangles.len(), timings, notes);
    report.detection = detection;
    if let Some(png) = &args.png {
        // The picture needs the render pipeline: a GPU adapter (lavapipe counts) even when the
        // per-pose stages ran on the CPU.
        let owned;
        let ctx = match &ctx {
            Some(c) => c,
            None => {
                owned = GpuContext::new()?;
                &owned
            }
        };
        super::demo::render_scene(ctx, &scene, &out_mesh, colors.as_deref(), png)?;
    }
    mesh::write_mesh(&args.out, &out_mesh, colors.as_deref())?;
    if let Some(path) = &args.report {
        report.write(path)?;
    }
    Ok(DeformOutcome { mesh: out_mesh, report })
}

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
    pub backend: String,
    pub adapter: Option<String>,
    pub positions: Vec<DVec3>,
    /// Detection, when a detector was given.
    pub detection: Option<Detection>,
}

/// Runs the per-pose stages (and detection when `detector` is given): on `ctx` when given, else
/// on the CPU. Under `auto`, a GPU failure mid-run falls back to the CPU path and says so.
pub fn pose_on(
    backend: Backend,
    ctx: Option<&GpuContext>,
    scene: &BoundScene,
    detector: Option<&Detector>,
    timings: &mut std::collections::BTreeMap<String, f64>,
    notes: &mut Vec<String>,
) -> Result<Posed, Error> {
    if let Some(ctx) = ctx {
        match pose_gpu(ctx, scene, detector, timings, notes) {
            Ok((positions, detection)) => {
                return Ok(Posed {
                    backend: "gpu".to_owned(),
                    adapter: Some(ctx.adapter_name()),
                    positions,
                    detection,
                });
            }
            Err(e) if backend == Backend::Auto => {
                notes.push(format!("backend auto: GPU failed ({e}); using the CPU reference path"));
            }
            Err(e) => return Err(e),
        }
    }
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
    Ok(Posed { backend: "cpu".to_owned(), adapter: None, positions, detection })
}

fn pose_gpu(
    ctx: &GpuContext,
    scene: &BoundScene,
    detector: Option<&Detector>,
    timings: &mut std::collections::BTreeMap<String, f64>,
    notes: &mut Vec<String>,
) -> Result<(Vec<DVec3>, Option<Detection>), Error> {
    let clock = Instant::now();
    let mut engine = GpuEngine::new(ctx, &scene.rig, &scene.bindings, &scene.rest_positions)?;
    // With detection the deform pass writes the fold bits as it goes.
    engine.set_detection(detector.is_some(), &scene.rig);
    // Fault injection for the test suite: lose the device mid-run, as a driver reset would.
    if std::env::var_os("AXDEFORM_TEST_LOSE_DEVICE").is_some() {
        ctx.device.destroy();
    }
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
    let mut flags = None;
    let mut broad_tables = None;
    if let Some(d) = detector {
        let clock = Instant::now();
        // The broad phase reads the posed curves on the CPU (O(samples), the same lists the CPU
        // path uses); the per-vertex pass runs on the GPU.
        let (_, tables) = scene.pose(&scene.rig)?;
        let broad = d.broad_phase(&tables);
        engine.upload_detection(&d.sections, &broad, &d.work_list(&broad))?;
        ctx.checked("detect", || engine.run(|e| engine.encode_detect(e)))?;
        flags = Some(engine.read_flags()?);
        timings.insert("detect".to_owned(), ms(clock));
        broad_tables = Some((broad, tables));
    }
    let clock = Instant::now();
    let out = engine.read_positions()?;
    let positions: Vec<DVec3> = out.iter().map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect();
    timings.insert("readback".to_owned(), ms(clock));
    let detection = match (detector, flags, broad_tables) {
        (Some(d), Some(mut flags), Some((broad, tables))) => {
            let clock = Instant::now();
            if d.settings.global && d.settings.global_criterion == GlobalCriterion::Thesis {
                notes.push("detection: the thesis's global test runs on the CPU".to_owned());
                let cpu = d.per_vertex(&scene.bindings, &tables, &positions, &broad);
                for (f, c) in flags.iter_mut().zip(&cpu) {
                    *f |= c & crate::detect::FLAG_OVERLAP;
                }
            }
            let found = d.finish(&flags, &positions);
            *timings.entry("detect".to_owned()).or_default() += ms(clock);
            Some(found)
        }
        _ => None,
    };
    Ok((positions, detection))
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

fn check_finite(p: &[DVec3]) -> Result<(), Error> {
    match p.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(Error::Gpu(format!("deformed vertex {i} is not finite"))),
        None => Ok(()),
    }
}
