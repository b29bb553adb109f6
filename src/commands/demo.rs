//! `axdeform demo`: the thesis's deformation experiments (§3.7) as embedded scenes, each bound,
//! posed on the chosen backend and written as a mesh and a report, with a summary table.

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::DVec3;

use super::Backend;
use super::report::Report;
use crate::detect::Detector;
use crate::error::Error;
use crate::mesh::{self, Mesh};
use crate::pose::parse_rig;
use crate::posing::{open_backend, pose_on};
use crate::scene::BoundScene;
use crate::scenes::{Scene, detection_scenes};
use crate::shapes;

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

/// The embedded scenes: the thesis's deformations (§3.7), then its self-intersection
/// experiments (§4.6) from [`crate::scenes`].
#[must_use]
pub fn scenes() -> Vec<Scene> {
    let mut leaf = shapes::ribbon(0.0, 4.0, 1.0, 120, 13);
    for p in &mut leaf.positions {
        // A leaf outline: width grows from the stem and closes at the tip.
        let s = p.x / 4.0;
        p.y *= (std::f64::consts::PI * s).sin().powf(0.7) * 1.2;
    }
    let fish =
        shapes::tube_with(0.0, 4.0, 80, 24, |s| 0.05 + 0.55 * (std::f64::consts::PI * s.powf(0.7)).sin().powf(0.8));
    let mut octopus = shapes::tube_with(0.0, 1.6, 30, 24, |s| 0.05 + 0.6 * (std::f64::consts::PI * s).sin().sqrt());
    for angle in [0.0f64, 90.0, 180.0, 270.0] {
        let arm = shapes::tube_with(0.0, 2.4, 50, 12, |s| 0.18 * (1.0 - s) + 0.03);
        let a = angle.to_radians();
        // Arms hang from the head's lower end, splayed outwards and back along −X; each ring of
        // the arm tube is laid in the plane perpendicular to the arm's axis.
        let start = DVec3::new(0.1, 0.35 * a.cos(), 0.35 * a.sin());
        let dir = DVec3::new(-0.2, 0.95 * a.cos(), 0.95 * a.sin());
        let along = dir.normalize();
        let e1 = (DVec3::X - along * along.x).normalize();
        let e2 = along.cross(e1);
        octopus.append(&arm, |p| start + dir * p.x + e1 * p.y + e2 * p.z);
    }
    // A flat bar (an octagonal section twice as wide in z as thick in y), so that the
    // handles' turns show; it bends in the XY plane, its easy way.
    let mut bar = shapes::tube(0.0, 4.0, 0.12, 160, 8);
    for p in &mut bar.positions {
        p.z *= 2.0;
    }
    let mut list = vec![
        Scene {
            name: "s_ribbon",
            figure: "Fig 7",
            mesh: shapes::ribbon(0.0, 4.0, 0.6, 160, 9),
            rig_json: S_RIBBON.to_owned(),
            intersecting: false,
        },
        Scene {
            name: "butterfly_ribbon",
            figure: "Fig 8",
            mesh: shapes::ribbon(0.0, 4.0, 0.6, 200, 9),
            rig_json: BUTTERFLY.to_owned(),
            intersecting: false,
        },
        Scene {
            name: "twisted_ribbon",
            figure: "Fig 9",
            mesh: shapes::ribbon(0.0, 4.0, 0.6, 160, 9),
            rig_json: TWISTED.to_owned(),
            intersecting: false,
        },
        Scene { name: "leaf", figure: "Fig 10", mesh: leaf, rig_json: LEAF.to_owned(), intersecting: false },
        Scene { name: "fish", figure: "Fig 11", mesh: fish, rig_json: FISH.to_owned(), intersecting: false },
        Scene { name: "octopus", figure: "Fig 12", mesh: octopus, rig_json: OCTOPUS.to_owned(), intersecting: false },
        Scene {
            name: "twisted_ring",
            figure: "§3.6.2",
            mesh: shapes::torus(2.0, 0.35, 192, 16),
            rig_json: RING.to_owned(),
            intersecting: false,
        },
        Scene {
            name: "bar_handles",
            figure: "§3.6.1",
            mesh: bar,
            rig_json: BAR_HANDLES.to_owned(),
            intersecting: false,
        },
    ];
    let wanted = ["u_rod_tight", "s_rod_fold", "ring_ends", "hand"];
    list.extend(detection_scenes().into_iter().filter(|s| wanted.contains(&s.name)));
    list
}

const S_RIBBON: &str = r#"{"version":1,"curves":[{"name":"axis",
  "through_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
  "pose":{"through_points":[[0,0,0],[0.9,0,0.9],[2,0,0],[3.1,0,-0.9],[4,0,0]]}}]}"#;

// Fig 8 from LCF handles (thesis §3.6.1): the straight ribbon's frames are grabbed at five
// points, moved and turned (wings up and down, turned ±90°), and the curve and every frame
// between follow; cubic interpolation keeps the turn smooth across the handles.
const BUTTERFLY: &str = r#"{"version":1,"curves":[{"name":"axis",
  "through_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
  "frames":{"method":"rotation_minimizing"},
  "twist":{"interpolation":"cubic"},
  "handles":[{"t":0,"position":[0,0,0],"twist_degrees":0},
             {"t":0.25,"position":[0.8,0.9,0.4],"twist_degrees":90},
             {"t":0.5,"position":[2,0,0],"twist_degrees":0},
             {"t":0.75,"position":[3.2,-0.9,0.4],"twist_degrees":-90},
             {"t":1,"position":[4,0,0],"twist_degrees":0}]}]}"#;

// Three handles bend and turn a flat bar: the root held, the middle lifted and its frame
// turned towards x, the tip swung down and turned 150°.
const BAR_HANDLES: &str = r#"{"version":1,"curves":[{"name":"bar",
  "control_points":[[0,0,0],[0.5,0,0],[1,0,0],[1.5,0,0],[2,0,0],[2.5,0,0],[3,0,0],[3.5,0,0],[4,0,0]],
  "handles":[{"t":0,"position":[0,0,0],"tangent":[1,0,0],"twist_degrees":0},
             {"t":0.5,"position":[1.9,0.5,0],"tangent":[1,-0.15,0],"x":[0,1,1]},
             {"t":1,"position":[3.7,-0.4,0],"tangent":[1,-0.9,0],"twist_degrees":150}]}]}"#;

const TWISTED: &str = r#"{"version":1,"curves":[{"name":"axis",
  "control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
  "twist":{"interpolation":"cosine","keys":[{"t":0,"degrees":0},{"t":0.5,"degrees":180},{"t":1,"degrees":0}]}}]}"#;

const LEAF: &str = r#"{"version":1,"curves":[{"name":"stem",
  "through_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
  "pose":{"through_points":[[0,0,0],[1,0,0.6],[2,0,0],[3,0,-0.6],[3.8,0,0.2]]},
  "twist":{"interpolation":"cosine","keys":[{"t":0.2,"degrees":0},{"t":1,"degrees":120}]},
  "scale":{"interpolation":"cosine","keys":[{"t":0,"value":1},{"t":1,"value":0.7}]}}]}"#;

const FISH: &str = r#"{"version":1,"curves":[{"name":"spine",
  "through_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
  "pose":{"through_points":[[0,0,0],[1,0,0],[2,0.1,0],[2.9,0.5,0],[3.6,1.2,0]]},
  "twist":{"interpolation":"cosine","keys":[{"t":0.5,"degrees":0},{"t":1,"degrees":45}]}}],
  "animation":{"fps":24,"keyframes":[
    {"time":0,"curves":{"spine":{"pose":{"through_points":[[0,0,0],[1,0,0],[2,0,0.2],[3,0,0.5],[3.9,0,0.9]]}}}},
    {"time":0.5,"curves":{"spine":{"pose":{"through_points":[[0,0,0],[1,0,0],[2,0,-0.2],[3,0,-0.5],[3.9,0,-0.9]]}}}},
    {"time":1,"curves":{"spine":{"pose":{"through_points":[[0,0,0],[1,0,0],[2,0,0.2],[3,0,0.5],[3.9,0,0.9]]}}}}]}}"#;

// The arms are separate tubes pushed into the head, so the surface intersects itself at every
// joint by construction (the oracle agrees), and the head's rim near an arm binds to the arm.
// The scene shows the hierarchy, not detection: its global test is off (README, "Detection").
const OCTOPUS: &str = r#"{"version":1,"curves":[
  {"name":"body","through_points":[[-0.3,0,0],[0.5,0,0],[1.2,0,0],[1.8,0,0]],
   "pose":{"through_points":[[-0.3,0,0],[0.5,0.05,0],[1.2,0.2,0],[1.7,0.45,0]]}},
  {"name":"arm0","through_points":[[0.1,0.35,0],[-0.1,1.3,0],[-0.3,2.3,0],[-0.38,2.63,0]],
   "pose":{"through_points":[[0.1,0.35,0],[-0.4,1.1,0],[-1.2,1.4,0],[-1.6,0.9,0]]},"parent":{"curve":"body"},"frames":{"up":[1,0,0]}},
  {"name":"arm1","through_points":[[0.1,0,0.35],[-0.1,0,1.3],[-0.3,0,2.3],[-0.38,0,2.63]],
   "pose":{"through_points":[[0.1,0,0.35],[-0.5,0,1.2],[-1.3,0,1.5],[-1.9,0,1.1]]},"parent":{"curve":"body"},"frames":{"up":[1,0,0]}},
  {"name":"arm2","through_points":[[0.1,-0.35,0],[-0.1,-1.3,0],[-0.3,-2.3,0],[-0.38,-2.63,0]],
   "pose":{"through_points":[[0.1,-0.35,0],[-0.3,-1.3,0],[-0.8,-2.1,0.4],[-1.1,-2.4,1.0]]},"parent":{"curve":"body"},"frames":{"up":[1,0,0]},
   "twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":90}]}},
  {"name":"arm3","through_points":[[0.1,0,-0.35],[-0.1,0,-1.3],[-0.3,0,-2.3],[-0.38,0,-2.63]],
   "parent":{"curve":"body"},"frames":{"up":[1,0,0]}}]}"#;

const RING: &str = r#"{"version":1,"curves":[{"name":"ring","closed":true,
  "through_points":[[2,0,0],[1.414,0,1.414],[0,0,2],[-1.414,0,1.414],[-2,0,0],[-1.414,0,-1.414],[0,0,-2],[1.414,0,-1.414]],
  "pose":{"through_points":[[2.2,0,0],[1.414,0.5,1.414],[0,0,1.8],[-1.414,-0.5,1.414],[-2.2,0,0],[-1.414,0.5,-1.414],[0,0,-1.8],[1.414,-0.5,-1.414]]},
  "twist":{"interpolation":"cubic","keys":[{"t":0,"degrees":0},{"t":0.5,"degrees":180}]}}]}"#;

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
        let scene = BoundScene::bind(rig, s.mesh.positions.clone())?;
        let detector = Detector::of_scene(&scene, &s.mesh.triangles);
        let mut timings = std::collections::BTreeMap::new();
        let mut notes = opening.clone();
        let done =
            pose_on(backend, ctx.as_ref(), &scene, &s.mesh.triangles, Some(&detector), &mut timings, &mut notes)?;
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
                Err(e @ Error::Gpu(_)) if backend == Backend::Auto => {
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
