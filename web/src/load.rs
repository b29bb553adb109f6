//! What the page shows: a mesh and a rig bound into a scene, from the embedded scenes or from
//! the user's files, with everything on the GPU it needs (the engine, the renderer). Every
//! error is the engine's own one line, naming the file and the place; nothing is replaced
//! until the whole scene has loaded.

use std::path::Path;

use axdeform::detect::Detector;
use axdeform::error::Error;
use axdeform::gpu::{GpuContext, GpuEngine};
use axdeform::mesh::gltf::GltfSource;
use axdeform::rig::Rig;
use axdeform::scene::BoundScene;
use axdeform::view::camera::{Camera, Rect, framing_box};
use axdeform::view::draw::{self, Renderer};
use axdeform::view::edit::Edit;
use axdeform::view::interact::Pointer;
use axdeform::wgpu;
use glam::DVec3;

/// The embedded scenes the page offers, by the demo's names.
pub const SCENES: [&str; 4] = ["fish", "bar_handles", "octopus", "u_rod_tight"];

/// A scene on the page.
pub struct Loaded {
    /// What the page says it is (the scene's or the files' names).
    pub title: String,
    pub scene: BoundScene,
    pub triangles: Vec<[u32; 3]>,
    /// The rig file as opened, for the download that keeps what it had.
    pub original: serde_json::Value,
    pub opened: Rig,
    /// The glTF document a GLB mesh came with (the posed GLB keeps it).
    pub source: Option<GltfSource>,
    pub edit: Edit,
    pub pointer: Pointer,
    pub engine: GpuEngine,
    pub renderer: Renderer,
    /// Rest mesh and posed curves: what F frames.
    pub bounds: (DVec3, DVec3),
    /// Built when detection is first turned on.
    pub detector: Option<Detector>,
    /// Whether the detection's face passes run on the GPU (else the CPU finishes the flags).
    pub whole_detection: bool,
}

/// One of [`SCENES`], generated as `axdeform demo` makes it.
pub fn embedded(
    ctx: &GpuContext,
    format: wgpu::TextureFormat,
    name: &str,
    view: Rect,
    scale: f64,
) -> Result<Loaded, Error> {
    let scene = axdeform::scenes::demo_scenes().into_iter().find(|s| s.name == name).ok_or_else(|| Error::Usage {
        place: format!("scene {name:?}"),
        message: format!("no such embedded scene (there are {})", SCENES.join(", ")),
    })?;
    let rig_name = format!("{name}.json");
    let (rig, original) = axdeform::view::save::parse_rig_document(Path::new(&rig_name), &scene.rig_json)?;
    build(ctx, format, name.to_owned(), scene.mesh, None, rig, original, view, scale)
}

/// The bench's rod with about `vertices` vertices and its rig at frame 0 (`axdeform bench`'s
/// scene): what the page's frame time is measured on.
pub fn tube(
    ctx: &GpuContext,
    format: wgpu::TextureFormat,
    vertices: usize,
    view: Rect,
    scale: f64,
) -> Result<Loaded, Error> {
    let mesh = axdeform::scenes::bench_tube(vertices);
    let (rig, original) =
        axdeform::view::save::parse_rig_document(Path::new("tube.json"), &axdeform::scenes::bench_rig_json(0))?;
    build(ctx, format, format!("tube ({} vertices)", mesh.positions.len()), mesh, None, rig, original, view, scale)
}

/// The user's mesh (OBJ, PLY or GLB by `mesh_name`'s extension) and rig JSON.
pub fn from_files(
    ctx: &GpuContext,
    format: wgpu::TextureFormat,
    mesh_name: &str,
    mesh_bytes: &[u8],
    rig_name: &str,
    rig_text: &str,
    view: Rect,
    scale: f64,
) -> Result<Loaded, Error> {
    let (mesh, source) = axdeform::mesh::parse_mesh_with_source(Path::new(mesh_name), mesh_bytes)?;
    let (rig, original) = axdeform::view::save::parse_rig_document(Path::new(rig_name), rig_text)?;
    build(ctx, format, format!("{mesh_name} + {rig_name}"), mesh, source, rig, original, view, scale)
}

fn build(
    ctx: &GpuContext,
    format: wgpu::TextureFormat,
    title: String,
    mesh: axdeform::mesh::Mesh,
    source: Option<GltfSource>,
    rig: Rig,
    original: serde_json::Value,
    view: Rect,
    scale: f64,
) -> Result<Loaded, Error> {
    let scene = BoundScene::bind(rig.clone(), mesh.positions)?;
    let edit = Edit::new(&scene)?;
    let bounds = framing_box(&scene.rest_positions, &edit.tables);
    let (engine, renderer) = draw::engine_and_renderer(ctx, format, &scene, &mesh.triangles)?;
    let camera = Camera::framing(bounds.0, bounds.1, view);
    let pointer = Pointer::new(camera, draw::gizmo_size((bounds.1 - bounds.0).length()), scale);
    Ok(Loaded {
        title,
        scene,
        triangles: mesh.triangles,
        original,
        opened: rig,
        source,
        edit,
        pointer,
        engine,
        renderer,
        bounds,
        detector: None,
        whole_detection: false,
    })
}
