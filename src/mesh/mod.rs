//! Triangle meshes: reading, writing (atomically) and vertex normals.

pub mod gltf;
pub mod obj;
pub mod ply;

use std::io::Write;
use std::path::Path;

use glam::DVec3;

use crate::error::Error;

/// A triangle mesh in f64.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Faces, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// A checked mesh: every face's corners name one of the `positions`, every position is
    /// finite, and there are no more than [`vertex_limit`] of them. The error names the first
    /// face or position that breaks a rule (`mesh.triangles[7]`), as the library's entries that
    /// take a mesh report it ([`Mesh::check`]).
    pub fn new(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Result<Self, Error> {
        let mesh = Self { positions, triangles };
        mesh.check()?;
        Ok(mesh)
    }

    /// Whether this mesh keeps [`Mesh::new`]'s rules (its fields are public, so a mesh built or
    /// changed in code may not): every entry of the library that indexes positions by face
    /// calls this (or [`check_faces`]) first, so a bad value is an error naming it, not a panic.
    pub fn check(&self) -> Result<(), Error> {
        if self.positions.len() > vertex_limit() {
            return Err(Error::Invalid { place: "mesh.positions".into(), message: too_large(self.positions.len()) });
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::Invalid {
                place: format!("mesh.positions[{i}]"),
                message: format!("{} is not finite", self.positions[i]),
            });
        }
        check_faces(self.positions.len(), &self.triangles)
    }

    /// Appends `other` as a separate shell, each of its points moved by `place`.
    pub fn append(&mut self, other: &Mesh, place: impl Fn(DVec3) -> DVec3) {
        let base = self.positions.len() as u32;
        self.positions.extend(other.positions.iter().map(|&p| place(p)));
        self.triangles.extend(other.triangles.iter().map(|t| [t[0] + base, t[1] + base, t[2] + base]));
    }

    /// Length of the bounding-box diagonal (0 for an empty mesh).
    #[must_use]
    pub fn bbox_diagonal(&self) -> f64 {
        bbox_diagonal(&self.positions)
    }

    /// Area-weighted vertex normals (unit length; zero for vertices on no face of non-zero area).
    /// A face naming a vertex past the mesh's ([`Mesh::check`] refuses it) adds to none.
    #[must_use]
    pub fn vertex_normals(&self) -> Vec<DVec3> {
        let mut n = vec![DVec3::ZERO; self.positions.len()];
        let count = self.positions.len();
        for t in self.triangles.iter().filter(|t| t.iter().all(|&i| (i as usize) < count)) {
            let (a, b, c) =
                (self.positions[t[0] as usize], self.positions[t[1] as usize], self.positions[t[2] as usize]);
            let face = (b - a).cross(c - a);
            for &i in t {
                n[i as usize] += face;
            }
        }
        n.iter().map(|v| v.normalize_or_zero()).collect()
    }
}

/// Whether every face of `triangles` names vertices below `vertex_count` (the rule of
/// [`Mesh::check`] for faces given apart from their mesh); the error names the first that does
/// not, as `mesh.triangles[i]`.
pub fn check_faces(vertex_count: usize, triangles: &[[u32; 3]]) -> Result<(), Error> {
    use rayon::prelude::*;
    match triangles.par_iter().position_first(|t| t.iter().any(|&v| v as usize >= vertex_count)) {
        None => Ok(()),
        Some(i) => Err(Error::Invalid {
            place: format!("mesh.triangles[{i}]"),
            message: format!("face {:?} names a vertex past the mesh's {vertex_count}", triangles[i]),
        }),
    }
}

/// The most vertices a mesh may have: 2^28 (268,435,456), the same on every platform. Faces
/// index vertices with `u32` and the GPU's dispatches address them with 32-bit arithmetic (four
/// vertices an invocation, 64 an invocation group), which this leaves room for; a mesh that size
/// takes some 64 GiB through a whole run. `AXDEFORM_MAX_VERTICES` lowers it for a process (a
/// service that takes uploads sets what its machine holds); it never raises it. The readers
/// refuse a larger mesh by its count before they allocate, and reserve large buffers with
/// `try_reserve` ([`reserve`]), so a count the memory cannot hold is an error, not an abort.
pub const MAX_VERTICES: usize = 1 << 28;

/// [`MAX_VERTICES`], or the lower `AXDEFORM_MAX_VERTICES` where set.
#[must_use]
pub fn vertex_limit() -> usize {
    std::env::var("AXDEFORM_MAX_VERTICES")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .map_or(MAX_VERTICES, |v| v.min(MAX_VERTICES))
}

/// The message for a mesh of more than [`vertex_limit`] vertices.
#[must_use]
pub fn too_large(vertices: usize) -> String {
    format!(
        "mesh too large: {vertices} vertices are more than the {} a mesh may have (AXDEFORM_MAX_VERTICES lowers the limit)",
        vertex_limit()
    )
}

/// Reserves room for `additional` more elements in `v`, as an error where the memory cannot
/// hold them (a hostile count, or a machine short of memory) instead of an abort.
pub fn reserve<T>(v: &mut Vec<T>, additional: usize, what: &str) -> Result<(), String> {
    v.try_reserve(additional).map_err(|_| {
        format!("out of memory: cannot hold {additional} {what} ({} bytes each)", std::mem::size_of::<T>())
    })
}

/// For each vertex, the first vertex at exactly its position: the mesh welded by position, for
/// topology only (the vertices themselves stay). glTF splits a vertex wherever its UV or normal
/// changes, so a closed model read from glTF has seams of coincident vertices that only this
/// makes closed again.
#[must_use]
pub fn weld_by_position(positions: &[DVec3]) -> Vec<u32> {
    let mut first: std::collections::HashMap<[u64; 3], u32> = std::collections::HashMap::with_capacity(positions.len());
    positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            // −0.0 and 0.0 are one place.
            let key = [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits);
            *first.entry(key).or_insert(i as u32)
        })
        .collect()
}

/// Bounding box (lo, hi) of some points; None when there are none.
#[must_use]
pub fn bbox<'a>(points: impl IntoIterator<Item = &'a DVec3>) -> Option<(DVec3, DVec3)> {
    points.into_iter().fold(None, |b, p| Some(b.map_or((*p, *p), |(lo, hi): (DVec3, DVec3)| (lo.min(*p), hi.max(*p)))))
}

/// Bounding-box diagonal of a point set.
#[must_use]
pub fn bbox_diagonal(points: &[DVec3]) -> f64 {
    bbox(points).map_or(0.0, |(lo, hi)| (hi - lo).length())
}

/// Reads an OBJ or PLY mesh, by extension.
pub fn read_mesh(path: &Path) -> Result<Mesh, Error> {
    match extension(path).as_str() {
        "obj" => obj::read_obj(path),
        "ply" => ply::read_ply(path),
        "gltf" | "glb" => gltf::read_gltf(path),
        other => Err(Error::Usage {
            place: path.display().to_string(),
            message: format!("unknown mesh format `.{other}` (use .obj, .ply, .gltf or .glb)"),
        }),
    }
}

/// [`read_mesh`], with the glTF document kept when the file is one (so `.glb` outputs can be
/// written back as the same document, [`stage_mesh_with_normals`]).
pub fn read_mesh_with_source(path: &Path) -> Result<(Mesh, Option<gltf::GltfSource>), Error> {
    match extension(path).as_str() {
        "gltf" | "glb" => gltf::read_gltf_source(path).map(|(m, s)| (m, Some(s))),
        _ => read_mesh(path).map(|m| (m, None)),
    }
}

/// A mesh from bytes already read (the web page's files), by `name`'s extension: OBJ, PLY or
/// GLB, with the glTF document kept for a GLB. Errors name `name` and the place, as the file
/// readers' do.
pub fn parse_mesh_with_source(name: &Path, bytes: &[u8]) -> Result<(Mesh, Option<gltf::GltfSource>), Error> {
    match extension(name).as_str() {
        "obj" => obj::read_obj_from(name, std::io::BufReader::new(bytes)).map(|m| (m, None)),
        "ply" => ply::parse_ply(name, bytes).map(|m| (m, None)),
        "glb" => gltf::parse_gltf_source(name, bytes).map(|(m, s)| (m, Some(s))),
        other => Err(Error::Usage {
            place: name.display().to_string(),
            message: format!("unknown mesh format `.{other}` (use .obj, .ply or .glb)"),
        }),
    }
}

fn extension(path: &Path) -> String {
    path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase()
}

/// Checks that `path` names a mesh format axdeform can write, before any work is done.
pub fn check_output_path(path: &Path) -> Result<(), Error> {
    match extension(path).as_str() {
        "obj" | "ply" | "glb" | "gltf" => Ok(()),
        other => Err(Error::Usage {
            place: path.display().to_string(),
            message: format!("unknown output format `.{other}` (use .obj, .ply, .glb or .gltf)"),
        }),
    }
}

/// Writes a mesh as OBJ or PLY (by extension) with normals and optional colours. The file is
/// written beside its destination and renamed into place, so a failed run leaves nothing behind.
pub fn write_mesh(path: &Path, mesh: &Mesh, colors: Option<&[[f32; 3]]>) -> Result<(), Error> {
    let mut outputs = crate::output::Outputs::new();
    stage_mesh(&mut outputs, path, mesh, colors)?;
    outputs.commit()
}

/// [`write_mesh`] as one output of a run that writes several, all or none.
pub fn stage_mesh(
    outputs: &mut crate::output::Outputs,
    path: &Path,
    mesh: &Mesh,
    colors: Option<&[[f32; 3]]>,
) -> Result<(), Error> {
    stage_mesh_with_normals(outputs, path, mesh, &mesh.vertex_normals(), colors)
}

/// [`stage_mesh`] with the normals given (the posing path's own: the GPU's normals pass when
/// the GPU posed), one a vertex.
pub fn stage_mesh_with_normals(
    outputs: &mut crate::output::Outputs,
    path: &Path,
    mesh: &Mesh,
    normals: &[DVec3],
    colors: Option<&[[f32; 3]]>,
) -> Result<(), Error> {
    stage_mesh_like(outputs, path, mesh, normals, colors, None, None)
}

/// [`stage_mesh_with_normals`]; a `.glb` of a mesh read from glTF (`source`) is the same document
/// with the posed positions and normals ([`gltf::write_glb_like`]) and, given each vertex's
/// `rotations`, its tangents turned with them ([`gltf::write_glb_like_turned`]).
pub fn stage_mesh_like(
    outputs: &mut crate::output::Outputs,
    path: &Path,
    mesh: &Mesh,
    normals: &[DVec3],
    colors: Option<&[[f32; 3]]>,
    source: Option<&gltf::GltfSource>,
    rotations: Option<&[glam::DQuat]>,
) -> Result<(), Error> {
    check_output_path(path)?;
    mesh.check()?;
    for (what, len) in [("normals", normals.len()), ("colours", colors.map_or(mesh.positions.len(), <[_]>::len))] {
        if len != mesh.positions.len() {
            return Err(Error::Invalid {
                place: format!("{}: {what}", path.display()),
                message: format!("{len} {what} for a mesh of {} vertices", mesh.positions.len()),
            });
        }
    }
    let ext = extension(path);
    if ext == "gltf" {
        // JSON beside its buffer, `<stem>.bin` in the same folder: the GLB the same document
        // makes, split in two.
        let mut glb = Vec::new();
        write_glb_of(&mut glb, mesh, normals, colors, source, rotations).map_err(|e| Error::io(path, e))?;
        let stem = path.file_stem().map_or_else(|| "mesh".into(), |s| s.to_string_lossy().into_owned());
        let bin_path = path.with_file_name(format!("{stem}.bin"));
        let (json, bin) =
            gltf::glb_to_gltf(&glb, &gltf::relative_uri(&format!("{stem}.bin"))).map_err(|e| Error::io(path, e))?;
        outputs.stage(path, |w| w.write_all(&json))?;
        return outputs.stage(&bin_path, |w| w.write_all(&bin));
    }
    outputs.stage(path, |w| match (ext.as_str(), source) {
        ("obj", _) => obj::write_obj(w, mesh, normals, colors),
        ("glb", _) => write_glb_of(w, mesh, normals, colors, source, rotations),
        _ => ply::write_ply(w, mesh, normals, colors),
    })
}

/// A GLB of the posed mesh: the source's own document where the mesh was read from glTF (its
/// tangents turned by `rotations` where given), else a document of our own.
fn write_glb_of(
    w: &mut impl Write,
    mesh: &Mesh,
    normals: &[DVec3],
    colors: Option<&[[f32; 3]]>,
    source: Option<&gltf::GltfSource>,
    rotations: Option<&[glam::DQuat]>,
) -> std::io::Result<()> {
    match source {
        Some(s) => gltf::write_glb_like_turned(w, s, &mesh.positions, normals, colors, rotations),
        None => gltf::write_glb(w, mesh, normals, colors),
    }
}

/// Whether `path` names a glTF output (`.glb` or `.gltf`): the outputs that keep a glTF
/// source's document, and so its tangents.
#[must_use]
pub fn is_gltf_output(path: &Path) -> bool {
    matches!(extension(path).as_str(), "glb" | "gltf")
}

/// Writes through a temporary file in the destination folder, then renames it over `path`
/// (a run of one output; runs of several stage them all in one [`crate::output::Outputs`]).
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), Error> {
    let mut outputs = crate::output::Outputs::new();
    outputs.stage(path, write)?;
    outputs.commit()
}
