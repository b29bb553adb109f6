//! `axdeform demo`: the thesis's deformation experiments (§3.7) as embedded scenes, each bound,
//! posed on the chosen backend and written as a mesh and a report, with a summary table.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::Backend;
use super::report::Report;
use crate::detect::Detector;
use crate::error::Error;
use crate::mesh::{self, Mesh};
use crate::pose::parse_rig;
use crate::posing::{open_backend, pose_on};
use crate::scene::BoundScene;
use crate::scenes::Scene;

/// A row of the closing table.
#[derive(Clone, Debug)]
pub struct DemoRow {
    /// The scene's name.
    pub name: &'static str,
    /// The thesis figure it recreates.
    pub figure: &'static str,
    /// Vertices of its mesh.
    pub vertices: usize,
    /// Vertices where the local fold test holds.
    pub folds: usize,
    /// Vertices in self-intersecting regions (None where the rig turns the global test off).
    pub flagged: Option<usize>,
    /// The path that posed it.
    pub backend: String,
    /// Milliseconds of its pose and detection.
    pub ms: f64,
}

/// The embedded scenes ([`crate::scenes::demo_scenes`]): the thesis's deformations, then its
/// self-intersection experiments.
#[must_use]
pub fn scenes() -> Vec<Scene> {
    crate::scenes::demo_scenes()
}

/// Runs every scene, writing `DIR/<scene>.ply`, `DIR/<scene>.json` and, where a GPU adapter
/// exists (lavapipe counts), `DIR/<scene>.png`.
pub fn run(out: &Path, backend: Backend) -> Result<Vec<DemoRow>, Error> {
    // Every scene's mesh, picture and report are staged and land together at the end.
    let mut outputs = crate::output::Outputs::new();
    outputs.make_folder(out)?;
    let mut opening = Vec::new();
    let ctx = open_backend(backend, &mut opening)?;
    // Pictures need wgpu's render pipeline even when the stages run on the CPU.
    let picture_ctx = match ctx {
        Some(_) => None,
        None => match crate::gpu::GpuContext::new() {
            Ok(c) => Some(c),
            Err(e) => {
                opening.push(format!("{e}: pictures (PNG) need wgpu's render pipeline and are skipped"));
                None
            }
        },
    };
    for n in &opening {
        eprintln!("axdeform: {n}");
    }
    let mut rows = Vec::new();
    let mut pictures = true;
    for s in scenes() {
        let clock = Instant::now();
        let rig = parse_rig(Path::new(&format!("<embedded scene {}>", s.name)), &s.rig_json)?;
        let scene = std::sync::Arc::new(BoundScene::bind(rig, s.mesh.positions.clone())?);
        let detector = std::sync::Arc::new(Detector::of_scene(&scene, &s.mesh.triangles)?);
        let mut timings = std::collections::BTreeMap::new();
        let mut notes = opening.clone();
        let triangles = s.mesh.triangles.clone().into();
        let done = pose_on(backend, ctx.as_ref(), &scene, &triangles, Some(&detector), &mut timings, &mut notes)?;
        let found = done.detection.clone().unwrap_or_default();
        let colors = super::report::detection_colors(done.positions.len(), &found);
        let (backend_name, adapter) = (done.backend, done.adapter);
        let normals = done.normals;
        let posed = Mesh { positions: done.positions, triangles: s.mesh.triangles.clone() };
        let mesh_path: PathBuf = out.join(format!("{}.ply", s.name));
        mesh::stage_mesh_with_normals(&mut outputs, &mesh_path, &posed, &normals, Some(&colors))?;
        if let Some(ctx) = ctx.as_ref().or(picture_ctx.as_ref()).filter(|_| pictures) {
            let clock = Instant::now();
            let png = out.join(format!("{}.png", s.name));
            match crate::render::stage_scene_png(
                &mut outputs,
                ctx,
                &scene,
                &scene.rig,
                &posed,
                Some(&colors),
                None,
                &png,
            ) {
                Ok(()) => {
                    timings.insert("render".to_owned(), clock.elapsed().as_secs_f64() * 1e3);
                }
                // Under `auto` a GPU that failed mid-run costs the pictures, not the run: the
                // meshes and reports come from the CPU path (said in each report).
                Err(e) if e.is_gpu_failure() && backend == Backend::Auto => {
                    eprintln!("axdeform: {e}: pictures (PNG) are skipped from scene {} on", s.name);
                    notes.push(format!("picture skipped: {e}"));
                    pictures = false;
                }
                Err(e) => return Err(e),
            }
        }
        let ms = clock.elapsed().as_secs_f64() * 1e3;
        timings.insert("total".to_owned(), ms);
        let mut report = Report::of_scene(&scene, backend_name.clone(), adapter, posed.triangles.len(), timings, notes);
        let (_, tables) = scene.pose(&scene.rig)?;
        let density = super::report::density_note(&scene, &tables, &posed);
        report.detection = Some(super::report::detection_json(&found, &scene.rig.detect, density.as_deref()));
        report.stage(&mut outputs, &out.join(format!("{}.json", s.name)))?;
        rows.push(DemoRow {
            name: s.name,
            figure: s.figure,
            vertices: posed.positions.len(),
            folds: found.folds.len(),
            flagged: scene.rig.detect.global.then_some(found.flagged.len()),
            backend: backend_name,
            ms,
        });
    }
    outputs.commit()?;
    Ok(rows)
}

/// The closing table.
#[must_use]
pub fn table(rows: &[DemoRow]) -> String {
    let mut t = format!(
        "{:<18} {:<7} {:>9} {:>8} {:>7} {:>8} {:>10}\n",
        "scene", "thesis", "vertices", "flagged", "folds", "backend", "time (ms)"
    );
    for r in rows {
        t += &format!(
            "{:<18} {:<7} {:>9} {:>8} {:>7} {:>8} {:>10.1}\n",
            r.name,
            r.figure,
            r.vertices,
            r.flagged.map_or("off".to_owned(), |n| n.to_string()),
            r.folds,
            r.backend,
            r.ms
        );
    }
    t += "flagged: vertices in self-intersecting regions (red; off: the scene's rig turns the global test off);\n";
    t += "folds: vertices where the local fold test holds (orange)\n";
    t
}
