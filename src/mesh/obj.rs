//! Wavefront OBJ in and out.
//!
//! Reading keeps the file's vertex order and every face (polygons fan-triangulated), which the
//! output contract needs (docs/design.md §4). tobj renumbers vertices in first-use order per object,
//! so the reader here walks the file itself and reports the line of every defect; the test suite
//! cross-checks its triangles against tobj's.

use std::io::{BufRead, Write};
use std::path::Path;

use glam::DVec3;

use super::Mesh;
use crate::error::Error;

/// The most vertices or triangles a mesh may have: indices are u32 on the GPU.
pub const MAX_ELEMENTS: usize = u32::MAX as usize;

/// Reads an OBJ file.
pub fn read_obj(path: &Path) -> Result<Mesh, Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    read_obj_from(path, std::io::BufReader::new(file))
}

/// Reads OBJ text from any reader; `path` names the source in errors.
pub fn read_obj_from(path: &Path, reader: impl BufRead) -> Result<Mesh, Error> {
    let err =
        |line: usize, message: String| Error::Mesh { file: path.to_owned(), place: format!("line {line}"), message };
    let mut positions: Vec<DVec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    // Faces are checked once all vertices are known (OBJ may reference forward); keep the line of
    // each face's first triangle for errors.
    let mut pending: Vec<(usize, [i64; 3])> = Vec::new();
    let mut corners: Vec<i64> = Vec::new();
    let cap = super::vertex_limit();
    for (i, line) in reader.split(b'\n').enumerate() {
        let lineno = i + 1;
        let raw = line.map_err(|e| Error::io(path, e))?;
        let Ok(text) = std::str::from_utf8(&raw) else {
            return Err(err(lineno, "not UTF-8 text".into()));
        };
        let text = text.split('#').next().unwrap_or("").trim();
        let mut words = text.split_ascii_whitespace();
        match words.next() {
            Some("v") => {
                let mut c = [0.0f64; 3];
                for (axis, slot) in c.iter_mut().enumerate() {
                    let Some(w) = words.next() else {
                        return Err(err(lineno, format!("vertex has {axis} coordinates, needs 3")));
                    };
                    let v: f64 = w.parse().map_err(|_| err(lineno, format!("`{w}` is not a number")))?;
                    if !v.is_finite() {
                        return Err(err(lineno, format!("coordinate `{w}` is not finite")));
                    }
                    *slot = v;
                }
                // On 32-bit targets (wasm32) the bound is usize::MAX: the check is moot there.
                #[allow(clippy::absurd_extreme_comparisons)]
                if positions.len() >= MAX_ELEMENTS {
                    return Err(err(lineno, format!("more than {MAX_ELEMENTS} vertices")));
                }
                if positions.len() >= cap {
                    return Err(err(lineno, super::too_large(positions.len() + 1)));
                }
                positions.push(DVec3::from_array(c));
            }
            Some("f") => {
                corners.clear();
                for w in words {
                    let first = w.split('/').next().unwrap_or("");
                    let idx: i64 = first.parse().map_err(|_| err(lineno, format!("`{w}` is not a vertex index")))?;
                    let resolved = match idx {
                        0 => return Err(err(lineno, "vertex index 0 (OBJ indices start at 1)".into())),
                        i if i < 0 => positions.len() as i64 + i,
                        i => i - 1,
                    };
                    corners.push(resolved);
                }
                if corners.len() < 3 {
                    return Err(err(lineno, format!("face has {} vertices, needs at least 3", corners.len())));
                }
                for k in 1..corners.len() - 1 {
                    pending.push((lineno, [corners[0], corners[k], corners[k + 1]]));
                }
                #[allow(clippy::absurd_extreme_comparisons)]
                if pending.len() > MAX_ELEMENTS {
                    return Err(err(lineno, format!("more than {MAX_ELEMENTS} triangles")));
                }
            }
            _ => {}
        }
    }
    if positions.is_empty() {
        return Err(Error::Mesh { file: path.to_owned(), place: "whole file".into(), message: "no vertices".into() });
    }
    triangles.reserve(pending.len());
    let n = positions.len() as i64;
    for (lineno, tri) in pending {
        for &c in &tri {
            if c < 0 || c >= n {
                let shown = if c < 0 { c - n } else { c + 1 };
                return Err(err(lineno, format!("face refers to vertex {shown}, but the file has {n} vertices")));
            }
        }
        triangles.push([tri[0] as u32, tri[1] as u32, tri[2] as u32]);
    }
    Ok(Mesh { positions, triangles })
}

/// Writes OBJ, with `v x y z r g b` colours when given (docs/design.md §4) and vertex normals.
pub fn write_obj(
    out: &mut impl Write,
    mesh: &Mesh,
    normals: &[DVec3],
    colors: Option<&[[f32; 3]]>,
) -> std::io::Result<()> {
    super::gltf::check_mesh(mesh)?;
    let n = mesh.positions.len();
    super::gltf::check_lengths(n, &[("normals", normals.len()), ("colours", colors.map_or(n, <[_]>::len))])?;
    writeln!(out, "# written by axdeform {}", env!("CARGO_PKG_VERSION"))?;
    for (i, p) in mesh.positions.iter().enumerate() {
        match colors {
            Some(c) => {
                let c = c[i];
                writeln!(out, "v {} {} {} {} {} {}", p.x, p.y, p.z, c[0], c[1], c[2])?;
            }
            None => writeln!(out, "v {} {} {}", p.x, p.y, p.z)?,
        }
    }
    for n in normals {
        writeln!(out, "vn {} {} {}", n.x as f32, n.y as f32, n.z as f32)?;
    }
    let with_normals = normals.len() == mesh.positions.len();
    for t in &mesh.triangles {
        let (a, b, c) = (t[0] + 1, t[1] + 1, t[2] + 1);
        if with_normals {
            writeln!(out, "f {a}//{a} {b}//{b} {c}//{c}")?;
        } else {
            writeln!(out, "f {a} {b} {c}")?;
        }
    }
    Ok(())
}
