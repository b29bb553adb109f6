//! Binary little-endian PLY out (positions, normals, optional colours, triangles) and PLY in for
//! the files axdeform writes and other common vertex/face PLYs (ascii, binary little- or
//! big-endian).

use std::io::{BufRead, Write};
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
    super::gltf::check_mesh(mesh)?;
    let n = mesh.positions.len();
    super::gltf::check_lengths(n, &[("colours", colors.map_or(n, <[_]>::len))])?;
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
    /// The value of `b` (exactly `size()` bytes) in the file's byte order.
    fn read(self, b: &[u8], big_endian: bool) -> f64 {
        let mut w = [0u8; 8];
        w[..b.len()].copy_from_slice(b);
        if big_endian {
            w[..b.len()].reverse();
        }
        match self {
            Self::I8 => w[0] as i8 as f64,
            Self::U8 => w[0] as f64,
            Self::I16 => i16::from_le_bytes([w[0], w[1]]) as f64,
            Self::U16 => u16::from_le_bytes([w[0], w[1]]) as f64,
            Self::I32 => i32::from_le_bytes([w[0], w[1], w[2], w[3]]) as f64,
            Self::U32 => u32::from_le_bytes([w[0], w[1], w[2], w[3]]) as f64,
            Self::F32 => f32::from_le_bytes([w[0], w[1], w[2], w[3]]) as f64,
            Self::F64 => f64::from_le_bytes(w),
        }
    }
}

struct Element {
    name: String,
    count: usize,
    /// (name, scalar, list count type)
    props: Vec<(String, Scalar, Option<Scalar>)>,
}

/// How the body is stored.
#[derive(Clone, Copy, PartialEq)]
enum Format {
    Ascii,
    Binary { big_endian: bool },
}

/// Reads a PLY file with `vertex` (x, y, z) and `face` (vertex_indices) elements: ascii or
/// binary, either byte order. Every count the header or a list gives is checked against what
/// the rest of the file can hold before anything is reserved, so a hostile count is a one-line
/// error naming the element and its index, never an allocation failure.
pub fn read_ply(path: &Path) -> Result<Mesh, Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    read_ply_from(path, std::io::BufReader::new(file))
}

/// [`read_ply`] on bytes already in memory (`path` only names the source in errors; the fuzz
/// targets use this).
pub fn parse_ply(path: &Path, bytes: &[u8]) -> Result<Mesh, Error> {
    read_ply_from(path, std::io::BufReader::new(bytes))
}

fn read_ply_from(path: &Path, mut r: impl BufRead) -> Result<Mesh, Error> {
    let bad = |place: &str, message: String| Error::Mesh { file: path.to_owned(), place: place.to_owned(), message };
    let mut line = String::new();
    let mut elements: Vec<Element> = Vec::new();
    let mut format = Format::Ascii;
    let mut lineno = 0;
    loop {
        line.clear();
        lineno += 1;
        let read = match r.read_line(&mut line) {
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::InvalidData => {
                return Err(bad(&format!("line {lineno}"), "the header is not text".into()));
            }
            Err(e) => return Err(Error::io(path, e)),
        };
        if read == 0 {
            return Err(bad(&format!("line {lineno}"), "header ends before end_header".into()));
        }
        let words: Vec<&str> = line.split_ascii_whitespace().collect();
        let place = format!("line {lineno}");
        match words.as_slice() {
            ["ply"] if lineno == 1 => {}
            _ if lineno == 1 => return Err(bad(&place, "not a PLY file (no `ply` magic)".into())),
            ["format", "ascii", _] => format = Format::Ascii,
            ["format", "binary_little_endian", _] => format = Format::Binary { big_endian: false },
            ["format", "binary_big_endian", _] => format = Format::Binary { big_endian: true },
            ["format", other, ..] => return Err(bad(&place, format!("unsupported PLY format `{other}`"))),
            ["comment", ..] | ["obj_info", ..] => {}
            ["element", name, count] => {
                let count: usize = count.parse().map_err(|_| bad(&place, format!("bad element count `{count}`")))?;
                if *name == "vertex" && count > super::vertex_limit() {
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
    let mut rest = Vec::new();
    r.read_to_end(&mut rest).map_err(|e| Error::io(path, e))?;
    // Bounds first: an element of `count` items takes at least `count` times its smallest item
    // (binary: the fixed properties' sizes plus each list's count; ascii: a number and a
    // separator, two bytes, per property; the file's last number may lack its separator), and
    // all elements share the body.
    let room = rest.len() as u128 + u128::from(format == Format::Ascii);
    let mut least = 0u128;
    for (ei, e) in elements.iter().enumerate() {
        let item: u128 = match format {
            Format::Binary { .. } => {
                e.props.iter().map(|(_, ty, list)| list.map_or(ty.size(), Scalar::size) as u128).sum()
            }
            Format::Ascii => 2 * e.props.len() as u128,
        };
        least += item * e.count as u128;
        if least > room {
            return Err(bad(
                &format!("element `{}` (header element {ei})", e.name),
                format!("declares {} items but the {} bytes after the header cannot hold them", e.count, rest.len()),
            ));
        }
    }
    let mut positions = Vec::new();
    let vertices = elements.iter().find(|e| e.name == "vertex").map_or(0, |e| e.count);
    super::reserve(&mut positions, vertices, "vertices").map_err(|e| bad("element `vertex`", e))?;
    let mut triangles = Vec::new();
    let mut words = match format {
        Format::Binary { .. } => None,
        Format::Ascii => {
            Some(std::str::from_utf8(&rest).map_err(|_| bad("body", "not text".into()))?.split_ascii_whitespace())
        }
    };
    let mut at = 0usize;
    let mut next = |ty: Scalar, what: &str| -> Result<f64, Error> {
        if let Some(w) = words.as_mut() {
            let s = w.next().ok_or_else(|| bad(what, "file ends inside this element".into()))?;
            s.parse().map_err(|_| bad(what, format!("`{s}` is not a number")))
        } else {
            let n = ty.size();
            if at + n > rest.len() {
                return Err(bad(what, "file ends inside this element".into()));
            }
            let v = ty.read(&rest[at..at + n], format == Format::Binary { big_endian: true });
            at += n;
            Ok(v)
        }
    };
    let body = rest.len();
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
                        let n = next(*ct, &what)?;
                        // A list of n entries takes at least n bytes whatever the format: a
                        // count past the body (or not a whole number) is refused, not reserved.
                        if !(n >= 0.0 && n.fract() == 0.0 && n <= body as f64) {
                            return Err(bad(
                                &what,
                                format!(
                                    "list `{name}` claims {n} entries; the file holds {body} bytes after its header"
                                ),
                            ));
                        }
                        let n = n as usize;
                        let mut idx = Vec::with_capacity(n.min(16));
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
