//! `axdeform deform`: one rest mesh, one rig, one posed output mesh.

use std::path::PathBuf;
use std::time::Instant;

use super::report::Report;
use super::{Backend, require_file};
use crate::detect::Detector;
use crate::error::Error;
use crate::mesh::{self, Mesh};
use crate::pose::hierarchy;
use crate::pose::load_rig;
pub use crate::posing::{Posed, open_backend, pose_on};
use crate::posing::{picture_context, run_with_fallback};
use crate::scene::BoundScene;

/// Arguments of `deform`.
#[derive(Clone, Debug)]
pub struct DeformArgs {
    /// The rest mesh (OBJ, PLY, glTF).
    pub mesh: PathBuf,
    /// The rig file.
    pub rig: PathBuf,
    /// The posed mesh (OBJ, PLY or GLB by extension).
    pub out: PathBuf,
    /// Which path poses.
    pub backend: Backend,
    /// Write the run's report here.
    pub report: Option<PathBuf>,
    /// Render the posed mesh to this PNG too.
    pub png: Option<PathBuf>,
    /// Run detection: colour flagged vertices red, fold-only vertices orange, and report them.
    pub detect: bool,
    /// Stop the pose at the contact ([`crate::prevent`]; also on with `detect.prevent`).
    pub prevent: bool,
}

pub use crate::render::{FLAGGED, FOLD};

/// What a deform run produced.
pub struct DeformOutcome {
    /// The posed mesh.
    pub mesh: Mesh,
    /// The run's report.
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
    let (rest, source) = mesh::read_mesh_with_source(&args.mesh)?;
    let rig = load_rig(&args.rig)?;
    timings.insert("read".to_owned(), ms(clock));

    let prevent = args.prevent || rig.detect.prevent;
    if args.prevent {
        crate::prevent::check_flag(&rig, &args.rig)?;
    }
    let clock = Instant::now();
    let mut scene = BoundScene::bind(rig, rest.positions.clone())?;
    timings.insert("bind".to_owned(), ms(clock));

    let mut notes = Vec::new();
    if prevent {
        // The requested pose must be one (handles met) before anything is weighed against it.
        scene.pose(&scene.rig)?;
    }
    let ctx = open_backend(args.backend, &mut notes)?;
    let clock = std::time::Instant::now();
    let detector = (args.detect || prevent).then(|| Detector::of_scene(&scene, &rest.triangles)).transpose()?;
    if detector.is_some() {
        // Once per rest state: sections, adjacency, and what already crosses at rest.
        timings.insert("detect_setup".to_owned(), clock.elapsed().as_secs_f64() * 1e3);
    }
    let mut prevented = None;
    if prevent {
        // From the rest (clean by definition: detection counts what the pose adds) towards the
        // requested pose, on the backend that poses.
        let clock = Instant::now();
        let from = crate::prevent::rest_pose(&scene.rig, &scene.rest_tables);
        let (pose, done) = run_with_fallback(
            args.backend,
            ctx.as_ref(),
            &mut notes,
            // Prevention's host path is the reference (its detection runs there whatever poses).
            Backend::Cpu,
            |ctx| {
                crate::prevent::Preventer::gpu(ctx, &scene, &rest.triangles)?.stop_at_contact(&scene, &from, &scene.rig)
            },
            || crate::prevent::Preventer::cpu(&scene, &rest.triangles)?.stop_at_contact(&scene, &from, &scene.rig),
        )
        .map_err(|e| match e {
            // A pose on the way that cannot be built names the rig file and the place.
            Error::Pose { place, message } | Error::Invalid { place, message } => {
                Error::Rig { file: args.rig.clone(), place: format!("{place} (prevent)"), message }
            }
            other => other,
        })?;
        timings.insert("prevent".to_owned(), ms(clock));
        if !done.requested_clean {
            notes.push(format!(
                "prevent: the requested pose runs into itself; stopped at fraction {} of the way from the rest ({} steps)",
                done.fraction, done.steps
            ));
            scene.rig = pose;
        }
        prevented = Some(done);
    }
    // Frame warnings read the posed tables on the CPU whichever backend runs the pose: O(K) per
    // curve, a fraction of a millisecond, and the CPU path builds its own tables again (timed).
    let (posed, tables) = scene.pose(&scene.rig)?;
    notes.extend(hierarchy::frame_warnings(&scene.rig, &posed, &tables));
    // The picture needs wgpu's render pipeline whatever the backend: open it before any work.
    let picture = match &args.png {
        Some(_) => Some(picture_context(ctx.as_ref())?),
        None => None,
    };
    let (scene, triangles, detector) =
        (std::sync::Arc::new(scene), rest.triangles.clone().into(), detector.map(std::sync::Arc::new));
    let done = pose_on(args.backend, ctx.as_ref(), &scene, &triangles, detector.as_ref(), &mut timings, &mut notes)?;
    let normals = done.normals;
    let out_mesh = Mesh { positions: done.positions, triangles: rest.triangles.clone() };
    if let Some(vertex) = out_mesh.positions.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFinite { backend: done.backend, vertex });
    }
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
    report.prevent = prevented;
    // All outputs or none: each is written to a temporary file, and they are renamed together.
    let mut outputs = crate::output::Outputs::new();
    // A glTF's tangents turn with the mesh (normal maps follow the bend): only a glTF output
    // keeps them.
    let rotations = (source.is_some() && mesh::is_gltf_output(&args.out)).then(|| scene.vertex_rotations(&tables));
    mesh::stage_mesh_like(
        &mut outputs,
        &args.out,
        &out_mesh,
        &normals,
        colors.as_deref(),
        source.as_ref(),
        rotations.as_deref(),
    )?;
    if let (Some(png), Some(ctx)) = (&args.png, &picture) {
        crate::render::stage_scene_png(&mut outputs, ctx, &scene, &scene.rig, &out_mesh, colors.as_deref(), None, png)?;
    }
    if let Some(path) = &args.report {
        report.stage(&mut outputs, path)?;
    }
    outputs.commit()?;
    Ok(DeformOutcome { mesh: out_mesh, report })
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}
