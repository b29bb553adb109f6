//! glTF 2.0 in (`.gltf` with external or embedded buffers, `.glb`) and out (docs/design.md §4).
//!
//! In ([`read_gltf`]): every mesh primitive of the default scene (or of the first scene, or of every
//! root node when there is none) merged in world space with its nodes' transforms applied;
//! triangles only (strips and fans converted; points and lines left out of the mesh and carried
//! through untouched; skinned meshes and singular node transforms refused); each primitive's vertices
//! kept in their order, primitive after primitive, so outputs map back. Every accessor is checked
//! against its buffer view and buffer before it is read, so a hostile file is an error naming its
//! JSON path, never a panic, and every URI obeys the folder rule of [`uri`]. Out: a mesh of our
//! own ([`write`]: positions with the `min` / `max` the specification requires, normals, colours
//! when given, one mesh in one node), the input's own document with the posed attributes
//! ([`write_glb_like`]), and baked animations as morph targets ([`write_animation_glb`],
//! [`write_animation_glb_like`]).

mod animation;
mod read;
pub mod uri;
mod write;
mod write_like;

use glam::{DMat4, DVec3};

use crate::mesh::Mesh;

pub use animation::{write_animation_glb, write_animation_glb_like};
pub use read::{HANDLED_EXTENSIONS, parse_gltf, parse_gltf_source, read_gltf, read_gltf_source};
pub use write::{glb_to_gltf, relative_uri, write_glb};
pub use write_like::{write_glb_like, write_glb_like_turned};

/// One primitive as merged into the mesh: which node drew which mesh's primitive, where its
/// vertices start in the merged mesh, how many, and the node's world transform.
#[derive(Clone, Debug)]
pub struct Instance {
    /// The node that draws it.
    pub node: usize,
    /// The mesh that node draws.
    pub mesh: usize,
    /// The primitive's index in that mesh.
    pub primitive: usize,
    /// Its first vertex in the merged mesh.
    pub first: usize,
    /// Its vertex count.
    pub count: usize,
    /// The node's world transform.
    pub world: DMat4,
}

/// The glTF a mesh was read from, kept so that a posed mesh can be written back as the same
/// document ([`write_glb_like`]): its JSON, its buffers' bytes, the primitives as merged, and
/// the folder its external files are in.
#[derive(Clone, Debug)]
pub struct GltfSource {
    /// The document as read.
    pub json: serde_json::Value,
    /// Every buffer's bytes.
    pub buffers: Vec<Vec<u8>>,
    /// The triangle primitives in merged order.
    pub instances: Vec<Instance>,
    /// Each image's URI as resolved by the folder rule ([`uri::resolve`]; `None`: the image is
    /// in a buffer view), index for index with the document's `images`.
    pub images: Vec<Option<uri::Resolved>>,
    /// The folder relative URIs resolve against.
    pub folder: std::path::PathBuf,
}

impl GltfSource {
    /// The vertices of the merged mesh its primitives make (what the writers' arrays must hold).
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.instances.iter().map(|i| i.first + i.count).max().unwrap_or(0)
    }
}

/// An `InvalidInput` error where any of `arrays` (a name and a length) does not hold
/// `vertices` entries: the writers index them by vertex, so a short one would panic.
pub(crate) fn check_lengths(vertices: usize, arrays: &[(&str, usize)]) -> std::io::Result<()> {
    match arrays.iter().find(|(_, len)| *len != vertices) {
        None => Ok(()),
        Some((what, len)) => Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{len} {what} for a mesh of {vertices} vertices"),
        )),
    }
}

/// An `InvalidInput` error for a mesh that breaks [`Mesh::check`]'s rules.
pub(crate) fn check_mesh(mesh: &Mesh) -> std::io::Result<()> {
    mesh.check().map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e.to_string()))
}

/// One frame of a baked animation: posed positions and their normals, one a vertex.
pub struct BakedFrame {
    /// Seconds from the animation's start.
    pub time: f64,
    /// Posed positions.
    pub positions: Vec<DVec3>,
    /// Their vertex normals.
    pub normals: Vec<DVec3>,
}
