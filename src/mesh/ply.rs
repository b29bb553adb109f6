//! Binary little-endian PLY out (positions, normals, optional colours, triangles) and PLY in for
//! the files axdeform writes and other common vertex/face PLYs (ascii or binary little-endian).

use std::io::{BufRead, Read, Write};
use std::path::Path;

use glam::DVec3;

use super::Mesh;
use crate::error::Error;

/// Writes a binary little-endian PLY.
pub fn write_ply(
    out: &mut impl Write,
    mesh: &Mesh,
    normals: &[DVec3],
    colors: Option<&[[f32; 3]]>,
) -> std::io::Result<()> {
    let with_normals = normals.len() == mesh.positions.len();
    writeln!(out, "ply\nformat binary_little_endian 1.0\ncomment written by axdeform")?;
    writeln!(out, "element vertex {}", mesh.positions.len())?;
    writeln!(out, "property float x\nproperty float y\nproperty float z")?;
    if with_normals {
        writeln!(out, "property float nx\nproperty float ny\nproperty float nz")?;
    }
    if colors.is_some() {
        writeln!(out, "property uchar red\nproperty uchar green\nproperty uchar blue")?;
    }
    writeln!(out, "element face {}\nproperty list uchar int vertex_indices\nend_header", mesh.triangles.len())?;
    let mut buf = Vec::with_capacity(mesh.positions.len() * 27);
    for (i, p) in mesh.positions.iter().enumerate() {
        for v in [p.x, p.y, p.z] {
            buf.extend_from_slice(&(v as f32).to_le_bytes());
        }
        if with_normals {
            for v in [normals[i].x, normals[i].y, normals[i].z] {
                buf.extend_from_slice(&(v as f32).to_le_bytes());
            }
        }
        if let Some(c) = colors {
            for v in c[i] {
                buf.push((v.clamp(0.0, 1.0) * 255.0).round() as u8);
            }
        }
    }
    out.write_all(&buf)?;
    buf.clear();
    for t in &mesh.triangles {
        buf.push(3);
        for &i in t {
            buf.extend_from_slice(&(i as i32).to_le_bytes());
        }
    }
    out.write_all(&buf)
}

#[derive(Clone, Copy, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }
    fn read(self, b: &[u8]) -> f64 {
        match self {
            Self::I8 => b[0] as i8 as f64,
            Self::U8 => b[0] as f64,
            Self::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Self::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Self::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Self::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Self::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Self::F64 => f64::from_le_bytes(b[..8].try_into().expect("8 bytes")),
        }
    }
}

struct Element {
    name: String,
    count: usize,
    /// (name, scalar, list count type)
    props: Vec<(String, Scalar, Option<Scalar>)>,
}

/// Reads a PLY file with `vertex` (x, y, z) and `face` (vertex_indices) elements.
pub fn read_ply(path: &Path) -> Result<Mesh, Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut r = std::io::BufReader::new(file);
    let bad = |place: &str, message: String| Error::Mesh { file: path.to_owned(), place: place.to_owned(), message };
    let mut line = String::new();
    let mut elements: Vec<Element> = Vec::new();
    let mut binary = false;
    let mut lineno = 0;
    loop {
        line.clear();
        lineno += 1;
        if r.read_line(&mut line).map_err(|e| Error::io(path, e))? == 0 {
            return Err(bad(&format!("line {lineno}"), "header ends before end_header".into()));
        }
        let words: Vec<&str> = line.split_ascii_whitespace().collect();
        let place = format!("line {lineno}");
        match words.as_slice() {
            ["ply"] if lineno == 1 => {}
            _ if lineno == 1 => return Err(bad(&place, "not a PLY file (no `ply` magic)".into())),
            ["format", "ascii", _] => binary = false,
            ["format", "binary_little_endian", _] => binary = true,
            ["format", other, ..] => return Err(bad(&place, format!("unsupported PLY format `{other}`"))),
            ["comment", ..] | ["obj_info", ..] => {}
            ["element", name, count] => {
                let count: usize = count.parse().map_err(|_| bad(&place, format!("bad element count `{count}`")))?;
                if *name == "vertex" && count > super::vertex_capacity().min(u32::MAX as usize) {
                    return Err(bad(&place, super::too_large(count)));
                }
                elements.push(Element { name: (*name).to_owned(), count, props: Vec::new() });
            }
            ["property", "list", ct, it, name] => {
                let (Some(ct), Some(it)) = (Scalar::parse(ct), Scalar::parse(it)) else {
                    return Err(bad(&place, "unknown property type".into()));
                };
                let Some(e) = elements.last_mut() else { return Err(bad(&place, "property before element".into())) };
                e.props.push(((*name).to_owned(), it, Some(ct)));
            }
            ["property", ty, name] => {
                let Some(ty) = Scalar::parse(ty) else {
                    return Err(bad(&place, format!("unknown property type `{ty}`")));
                };
                let Some(e) = elements.last_mut() else { return Err(bad(&place, "property before element".into())) };
                e.props.push(((*name).to_owned(), ty, None));
            }
            ["end_header"] => break,
            _ => return Err(bad(&place, format!("unexpected header line `{}`", line.trim()))),
        }
    }
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let mut rest = Vec::new();
    r.read_to_end(&mut rest).map_err(|e| Error::io(path, e))?;
    let mut words = if binary {
        None
    } else {
        Some(std::str::from_utf8(&rest).map_err(|_| bad("body", "not text".into()))?.split_ascii_whitespace())
    };
    let mut at = 0usize;
    let mut next = |ty: Scalar, what: &str| -> Result<f64, Error> {
        if let Some(w) = words.as_mut() {
            let s = w.next().ok_or_else(|| bad("body", format!("file ends inside {what}")))?;
            s.parse().map_err(|_| bad("body", format!("`{s}` in {what} is not a number")))
        } else {
            let n = ty.size();
            if at + n > rest.len() {
                return Err(bad("body", format!("file ends inside {what}")));
            }
            let v = ty.read(&rest[at..at + n]);
            at += n;
            Ok(v)
        }
    };
    for e in &elements {
        for i in 0..e.count {
            let what = format!("{} {i}", e.name);
            let mut xyz = [0.0; 3];
            for (name, ty, list) in &e.props {
                match list {
                    None => {
                        let v = next(*ty, &what)?;
                        if e.name == "vertex" {
                            match name.as_str() {
                                "x" => xyz[0] = v,
                                "y" => xyz[1] = v,
                                "z" => xyz[2] = v,
                                _ => {}
                            }
                        }
                    }
                    Some(ct) => {
                        let n = next(*ct, &what)? as usize;
                        let mut idx = Vec::with_capacity(n);
                        for _ in 0..n {
                            idx.push(next(*ty, &what)?);
                        }
                        if e.name == "face" && (name == "vertex_indices" || name == "vertex_index") {
                            if n < 3 {
                                return Err(bad(&what, format!("face has {n} vertices, needs at least 3")));
                            }
                            for k in 1..n - 1 {
                                triangles.push([idx[0] as i64, idx[k] as i64, idx[k + 1] as i64]);
                            }
                        }
                    }
                }
            }
            if e.name == "vertex" {
                if xyz.iter().any(|v| !v.is_finite()) {
                    return Err(bad(&what, "coordinate is not finite".into()));
                }
                positions.push(DVec3::from_array(xyz));
            }
        }
    }
    if positions.is_empty() {
        return Err(bad("whole file", "no vertices".into()));
    }
    let n = positions.len() as i64;
    let mut tris = Vec::with_capacity(triangles.len());
    for (i, t) in triangles.iter().enumerate() {
        if t.iter().any(|&c| c < 0 || c >= n) {
            return Err(bad(&format!("face {i}"), format!("refers to a vertex outside 0..{n}")));
        }
        tris.push([t[0] as u32, t[1] as u32, t[2] as u32]);
    }
    Ok(Mesh { positions, triangles: tris })
}
