//! glTF in: the document checked, its buffers loaded (the folder rule of [`super::uri`]), every
//! triangle primitive of the scene merged in world space.

use std::path::Path;

use glam::{DMat4, DVec3};

use super::{GltfSource, Instance, uri};
use crate::error::Error;
use crate::mesh::{self, Mesh};

/// Reads a `.gltf` or `.glb` file.
pub fn read_gltf(path: &Path) -> Result<Mesh, Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_gltf(path, &bytes)
}

/// [`read_gltf`] keeping what a glTF written back needs ([`super::write_glb_like`]).
pub fn read_gltf_source(path: &Path) -> Result<(Mesh, GltfSource), Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_gltf_source(path, &bytes)
}

/// [`read_gltf`] on bytes in memory; `path` names the file in errors and is where external
/// buffers are looked for (beside it).
pub fn parse_gltf(path: &Path, bytes: &[u8]) -> Result<Mesh, Error> {
    Ok(parse_gltf_source(path, bytes)?.0)
}

/// [`parse_gltf`] with the [`GltfSource`].
pub fn parse_gltf_source(path: &Path, bytes: &[u8]) -> Result<(Mesh, GltfSource), Error> {
    let bad = |place: &str, message: String| Error::Mesh { file: path.to_owned(), place: place.to_owned(), message };
    let gltf =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| bad(container_place(bytes), e.to_string()))?;
    validate(&gltf, &bad)?;
    let buffers = load_buffers(path, &gltf, &bad)?;
    let images = resolve_images(path, &gltf, &bad)?;
    let document = &gltf.document;
    // Roots: the default scene's, else the first scene's, else every node no other node lists.
    let roots: Vec<gltf::Node<'_>> = match document.default_scene().or_else(|| document.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => {
            let children: std::collections::BTreeSet<usize> =
                document.nodes().flat_map(|n| n.children().map(|c| c.index()).collect::<Vec<_>>()).collect();
            document.nodes().filter(|n| !children.contains(&n.index())).collect()
        }
    };
    let mut mesh = Mesh::default();
    let mut instances = Vec::new();
    let mut stack: Vec<(gltf::Node<'_>, DMat4, usize)> = roots.into_iter().map(|n| (n, DMat4::IDENTITY, 0)).collect();
    stack.reverse();
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > 64 {
            return Err(bad(&format!("nodes[{}]", node.index()), "nodes nest more than 64 deep".into()));
        }
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        if let Some(m) = node.mesh() {
            let place = format!("nodes[{}]", node.index());
            // A skinned mesh's vertices follow its joints, and glTF ignores its node's transform:
            // deforming its bind pose here would not be what a player shows.
            if node.skin().is_some() {
                return Err(bad(
                    &format!("{place}.skin"),
                    format!(
                        "mesh {} is skinned: axdeform deforms unskinned meshes (export it without its skin)",
                        m.index()
                    ),
                ));
            }
            // A transform that flattens the mesh cannot be undone to write the posed mesh back.
            if let Some(why) = singular(&world) {
                return Err(bad(
                    &place,
                    format!("its world transform is singular ({why}): mesh {} would collapse", m.index()),
                ));
            }
            for primitive in m.primitives() {
                // Points and lines are no surface: not deformed, carried through untouched.
                if !is_surface(primitive.mode()) {
                    continue;
                }
                let first = mesh.positions.len();
                append_primitive(&mut mesh, &primitive, m.index(), &world, &buffers, &bad)?;
                instances.push(Instance {
                    node: node.index(),
                    mesh: m.index(),
                    primitive: primitive.index(),
                    first,
                    count: mesh.positions.len() - first,
                    world,
                });
            }
        }
        let children: Vec<_> = node.children().collect();
        for child in children.into_iter().rev() {
            stack.push((child, world, depth + 1));
        }
    }
    if mesh.positions.is_empty() {
        return Err(bad("whole file", "no triangle mesh in the scene (points and lines alone are no surface)".into()));
    }
    if mesh.positions.len() > mesh::vertex_limit() {
        return Err(bad("whole file", mesh::too_large(mesh.positions.len())));
    }
    // The document as written, every member kept (extensions and extras the reader ignores).
    let text: std::borrow::Cow<'_, [u8]> = if bytes.starts_with(b"glTF") {
        gltf::binary::Glb::from_slice(bytes).map_err(|e| bad("GLB container", e.to_string()))?.json
    } else {
        std::borrow::Cow::Borrowed(bytes)
    };
    let json: serde_json::Value =
        serde_json::from_slice(&text).map_err(|e| bad("JSON document", format!("cannot keep the document: {e}")))?;
    Ok((mesh, GltfSource { json, buffers, instances, images, folder: folder_of(path) }))
}

/// Extensions a file may require that this reader handles itself.
pub const HANDLED_EXTENSIONS: &[&str] = &["KHR_mesh_quantization"];

/// The glTF crate's checks of the document (indices in range, required fields), less its
/// refusal of required extensions this reader handles.
fn validate(gltf: &gltf::Gltf, bad: &impl Fn(&str, String) -> Error) -> Result<(), Error> {
    use gltf::json::validation::Validate;
    let root = gltf.document.as_json();
    let mut first: Option<String> = None;
    root.validate(root, gltf::json::Path::new, &mut |path, error| {
        let path = path().to_string();
        let handled = path.starts_with("extensionsRequired")
            && root
                .extensions_required
                .iter()
                .any(|e| HANDLED_EXTENSIONS.contains(&e.as_str()) && path.contains(e.as_str()));
        if !handled && first.is_none() {
            first = Some(format!("{path}: {error}"));
        }
    });
    match first {
        Some(m) => Err(bad("JSON document", format!("invalid glTF: {m}"))),
        None => Ok(()),
    }
}

/// Where a container-level error is: the GLB header and chunks, or the JSON document.
fn container_place(bytes: &[u8]) -> &'static str {
    if bytes.starts_with(b"glTF") { "GLB container" } else { "JSON document" }
}

/// Every buffer's bytes: the GLB binary chunk, a `data:` URI, or a file inside the file's folder
/// ([`uri`]'s rule: anything else is refused, naming the URI).
fn load_buffers(path: &Path, gltf: &gltf::Gltf, bad: &impl Fn(&str, String) -> Error) -> Result<Vec<Vec<u8>>, Error> {
    let folder = folder_of(path);
    let mut out = Vec::new();
    for buffer in gltf.document.buffers() {
        let place = format!("buffers[{}]", buffer.index());
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => gltf
                .blob
                .clone()
                .ok_or_else(|| bad(&place, "refers to the GLB binary chunk, which is missing".into()))?,
            gltf::buffer::Source::Uri(text) => {
                let uri_place = format!("{place}.uri");
                match uri::resolve(&folder, text).map_err(|e| bad(&uri_place, e))? {
                    uri::Resolved::Data { bytes, .. } => bytes,
                    uri::Resolved::File(file) => uri::read_inside(&folder, &file)
                        .map_err(|e| bad(&uri_place, format!("{text:?}: external buffer {e}")))?,
                }
            }
        };
        if data.len() < buffer.length() {
            return Err(bad(
                &format!("{place}.byteLength"),
                format!("says {} bytes but the data holds {}", buffer.length(), data.len()),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// Every image's URI under [`uri`]'s rule, checked as the document is read (a hostile file is
/// refused before anything is written); `None` for images in buffer views. The files themselves
/// are read only when a document is written back (and checked again then).
fn resolve_images(
    path: &Path,
    gltf: &gltf::Gltf,
    bad: &impl Fn(&str, String) -> Error,
) -> Result<Vec<Option<uri::Resolved>>, Error> {
    let folder = folder_of(path);
    gltf.document
        .images()
        .map(|image| match image.source() {
            gltf::image::Source::View { .. } => Ok(None),
            gltf::image::Source::Uri { uri: text, .. } => {
                let place = format!("images[{}].uri", image.index());
                let resolved = uri::resolve(&folder, text).map_err(|e| bad(&place, e))?;
                // An image file that is there must not lead out through a link either (one
                // that is missing matters only to a writer that embeds it, which says so).
                if let uri::Resolved::File(file) = &resolved
                    && file.exists()
                {
                    uri::real_inside(&folder, file).map_err(|e| bad(&place, format!("{text:?}: {e}")))?;
                }
                Ok(Some(resolved))
            }
        })
        .collect()
}

/// The folder a file's relative URIs resolve against.
fn folder_of(path: &Path) -> std::path::PathBuf {
    path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_owned()
}

/// Bytes of one component of `data_type`.
fn component_size(data_type: gltf::accessor::DataType) -> usize {
    use gltf::accessor::DataType;
    match data_type {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

/// One component at `bytes[at..]`: floats as they are; integers as integers, or mapped to
/// [0, 1] / [−1, 1] when `normalized` (glTF's dequantization, KHR_mesh_quantization's too).
fn component(bytes: &[u8], at: usize, data_type: gltf::accessor::DataType, normalized: bool) -> f64 {
    use gltf::accessor::DataType;
    let b = |n: usize| &bytes[at..at + n];
    match data_type {
        DataType::F32 => f64::from(f32::from_le_bytes(b(4).try_into().expect("4 bytes"))),
        DataType::U32 => f64::from(u32::from_le_bytes(b(4).try_into().expect("4 bytes"))),
        DataType::U8 => {
            let v = f64::from(bytes[at]);
            if normalized { v / 255.0 } else { v }
        }
        DataType::I8 => {
            let v = f64::from(bytes[at] as i8);
            if normalized { (v / 127.0).max(-1.0) } else { v }
        }
        DataType::U16 => {
            let v = f64::from(u16::from_le_bytes(b(2).try_into().expect("2 bytes")));
            if normalized { v / 65535.0 } else { v }
        }
        DataType::I16 => {
            let v = f64::from(i16::from_le_bytes(b(2).try_into().expect("2 bytes")));
            if normalized { (v / 32767.0).max(-1.0) } else { v }
        }
    }
}

/// The bytes of buffer view `view`, checked to lie inside its buffer.
fn view_bytes<'b>(
    view: &gltf::buffer::View<'_>,
    buffers: &'b [Vec<u8>],
    bad: &impl Fn(&str, String) -> Error,
) -> Result<&'b [u8], Error> {
    let buffer = &buffers[view.buffer().index()];
    let end = view.offset() as u64 + view.length() as u64;
    if end > buffer.len() as u64 {
        return Err(bad(
            &format!("bufferViews[{}]", view.index()),
            format!("runs to byte {end} of a {}-byte buffer", buffer.len()),
        ));
    }
    Ok(&buffer[view.offset()..end as usize])
}

/// Every element of `accessor` as `dims` f64 components each (dequantized where normalized),
/// its sparse substitutions applied; every byte checked to lie inside its view and buffer first,
/// so a hostile file is an error naming the accessor, never a panic.
fn read_accessor(
    accessor: &gltf::Accessor<'_>,
    buffers: &[Vec<u8>],
    place: &str,
    bad: &impl Fn(&str, String) -> Error,
) -> Result<Vec<f64>, Error> {
    let dims = accessor.dimensions().multiplicity();
    let (count, data_type, normalized) = (accessor.count(), accessor.data_type(), accessor.normalized());
    let size = component_size(data_type);
    let element = size * dims;
    // Indices run to about six a vertex on a closed mesh: eight a vertex is the most taken.
    let most = mesh::vertex_limit().saturating_mul(8);
    if count > most {
        return Err(bad(place, format!("{count} elements are more than the {most} this reader takes")));
    }
    let mut out = Vec::new();
    mesh::reserve(&mut out, count * dims, "accessor components").map_err(|e| bad(place, e))?;
    out.resize(count * dims, 0.0);
    match accessor.view() {
        Some(view) => {
            let bytes = view_bytes(&view, buffers, bad)?;
            let stride = view.stride().unwrap_or(element);
            if count > 0 {
                let last = accessor.offset() as u64 + stride as u64 * (count as u64 - 1) + element as u64;
                if last > bytes.len() as u64 {
                    return Err(bad(
                        place,
                        format!("{count} elements run to byte {last} of a {}-byte buffer view", bytes.len()),
                    ));
                }
            }
            for i in 0..count {
                let at = accessor.offset() + i * stride;
                for c in 0..dims {
                    out[i * dims + c] = component(bytes, at + c * size, data_type, normalized);
                }
            }
        }
        None if accessor.sparse().is_none() => {
            return Err(bad(place, "an accessor without a buffer view or sparse values holds no data".into()));
        }
        None => {}
    }
    if let Some(sparse) = accessor.sparse() {
        let n = sparse.count();
        let indices = sparse.indices();
        let index_size = indices.index_type().size();
        let ibytes = view_bytes(&indices.view(), buffers, bad)?;
        let vbytes = view_bytes(&sparse.values().view(), buffers, bad)?;
        let (ioff, voff) = (indices.offset(), sparse.values().offset());
        if ioff as u64 + (n * index_size) as u64 > ibytes.len() as u64
            || voff as u64 + (n * element) as u64 > vbytes.len() as u64
        {
            return Err(bad(&format!("{place}.sparse"), format!("{n} substitutions run past their buffer views")));
        }
        let index_type = match indices.index_type() {
            gltf::accessor::sparse::IndexType::U8 => gltf::accessor::DataType::U8,
            gltf::accessor::sparse::IndexType::U16 => gltf::accessor::DataType::U16,
            gltf::accessor::sparse::IndexType::U32 => gltf::accessor::DataType::U32,
        };
        for k in 0..n {
            let target = component(ibytes, ioff + k * index_size, index_type, false) as usize;
            if target >= count {
                return Err(bad(
                    &format!("{place}.sparse.indices"),
                    format!("substitution {k} names element {target} of {count}"),
                ));
            }
            for c in 0..dims {
                out[target * dims + c] = component(vbytes, voff + k * element + c * size, data_type, normalized);
            }
        }
    }
    Ok(out)
}

/// Whether a primitive's mode draws a surface (triangles, strips, fans).
fn is_surface(mode: gltf::mesh::Mode) -> bool {
    use gltf::mesh::Mode;
    matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan)
}

/// Why a world transform cannot be inverted, if it cannot: a non-finite entry, or a linear part
/// whose volume is nothing beside its axes' lengths (a zero scale, two axes made one).
fn singular(world: &DMat4) -> Option<String> {
    if !world.is_finite() {
        return Some("a non-finite entry".into());
    }
    let linear = glam::DMat3::from_mat4(*world);
    let det = linear.determinant();
    let axes = linear.x_axis.length() * linear.y_axis.length() * linear.z_axis.length();
    (axes == 0.0 || det.abs() <= 1e-12 * axes).then(|| format!("determinant {det:e}"))
}

fn append_primitive(
    mesh: &mut Mesh,
    primitive: &gltf::Primitive<'_>,
    mesh_index: usize,
    world: &DMat4,
    buffers: &[Vec<u8>],
    bad: &impl Fn(&str, String) -> Error,
) -> Result<(), Error> {
    use gltf::mesh::Mode;
    let place = format!("meshes[{mesh_index}].primitives[{}]", primitive.index());
    let mode = primitive.mode();
    debug_assert!(is_surface(mode), "points and lines are skipped before");
    let Some(positions) = primitive.get(&gltf::Semantic::Positions) else {
        return Err(bad(&format!("{place}.attributes"), "no POSITION attribute".into()));
    };
    use gltf::accessor::{DataType, Dimensions};
    let position_place = format!("{place}.attributes.POSITION");
    // Float positions, or (KHR_mesh_quantization) 8- and 16-bit integers, normalized or not.
    let quantized = matches!(positions.data_type(), DataType::I8 | DataType::U8 | DataType::I16 | DataType::U16);
    if !(positions.data_type() == DataType::F32 || quantized) || positions.dimensions() != Dimensions::Vec3 {
        return Err(bad(
            &position_place,
            format!(
                "positions must be VEC3 of floats or (KHR_mesh_quantization) 8/16-bit integers, not {:?} {:?}",
                positions.data_type(),
                positions.dimensions()
            ),
        ));
    }
    let flat = read_accessor(&positions, buffers, &position_place, bad)?;
    let local: Vec<[f64; 3]> = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    if let Some(i) = local.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(bad(&position_place, format!("vertex {i} is not finite")));
    }
    let n = local.len() as u64;
    let order: Vec<u32> = match primitive.indices() {
        Some(indices) => {
            let ok = matches!(indices.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
                && indices.dimensions() == Dimensions::Scalar;
            if !ok {
                return Err(bad(
                    &format!("{place}.indices"),
                    format!(
                        "indices must be unsigned SCALAR, not {:?} {:?}",
                        indices.data_type(),
                        indices.dimensions()
                    ),
                ));
            }
            read_accessor(&indices, buffers, &format!("{place}.indices"), bad)?.into_iter().map(|v| v as u32).collect()
        }
        None => (0..n as u32).collect(),
    };
    if let Some(&i) = order.iter().find(|&&i| u64::from(i) >= n) {
        return Err(bad(&format!("{place}.indices"), format!("index {i} is past the primitive's {n} vertices")));
    }
    let triangles: Vec<[u32; 3]> = match mode {
        Mode::TriangleStrip => (2..order.len())
            .map(|k| {
                if k % 2 == 0 { [order[k - 2], order[k - 1], order[k]] } else { [order[k - 1], order[k - 2], order[k]] }
            })
            .collect(),
        Mode::TriangleFan => (2..order.len()).map(|k| [order[0], order[k - 1], order[k]]).collect(),
        _ => {
            if !order.len().is_multiple_of(3) {
                return Err(bad(
                    &format!("{place}.indices"),
                    format!("{} indices are no whole number of triangles", order.len()),
                ));
            }
            order.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()
        }
    };
    let base = mesh.positions.len() as u32;
    mesh.positions.extend(local.iter().map(|p| world.transform_point3(DVec3::from_array(*p))));
    // A mirroring transform (negative determinant) turns the faces inside out: their winding
    // flips back so normals and the inside test see the outside as outside.
    let mirrored = glam::DMat3::from_mat4(*world).determinant() < 0.0;
    mesh.triangles.extend(triangles.iter().map(|t| {
        let [a, b, c] = [t[0] + base, t[1] + base, t[2] + base];
        if mirrored { [a, c, b] } else { [a, b, c] }
    }));
    Ok(())
}
