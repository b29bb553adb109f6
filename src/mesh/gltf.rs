//! glTF 2.0 in (`.gltf` with external or embedded buffers, `.glb`) and `.glb` out (docs/design.md §4).
//!
//! In: every mesh primitive of the default scene (or of the first scene, or of every root node
//! when there is none) merged in world space with its nodes' transforms applied; triangles only
//! (strips and fans converted, points and lines refused); each primitive's vertices kept in their
//! order, primitive after primitive, so outputs map back. Every accessor is checked against its
//! buffer view and buffer before it is read, so a hostile file is an error naming its JSON path,
//! never a panic. Out: positions (with the `min` / `max` the specification requires), normals,
//! and colours when given, one mesh in one node.

use std::io::Write;
use std::path::Path;

use glam::{DMat4, DVec3};

use super::Mesh;
use crate::error::Error;

/// Reads a `.gltf` or `.glb` file.
pub fn read_gltf(path: &Path) -> Result<Mesh, Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_gltf(path, &bytes)
}

/// [`read_gltf`] keeping what a glTF written back needs ([`write_glb_like`]).
pub fn read_gltf_source(path: &Path) -> Result<(Mesh, GltfSource), Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_gltf_source(path, &bytes)
}

/// [`read_gltf`] on bytes in memory; `path` names the file in errors and is where external
/// buffers are looked for (beside it).
pub fn parse_gltf(path: &Path, bytes: &[u8]) -> Result<Mesh, Error> {
    Ok(parse_gltf_source(path, bytes)?.0)
}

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
    /// The folder relative URIs resolve against.
    pub folder: std::path::PathBuf,
}

/// [`parse_gltf`] with the [`GltfSource`].
pub fn parse_gltf_source(path: &Path, bytes: &[u8]) -> Result<(Mesh, GltfSource), Error> {
    let bad = |place: &str, message: String| Error::Mesh { file: path.to_owned(), place: place.to_owned(), message };
    let gltf =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| bad(container_place(bytes), e.to_string()))?;
    validate(&gltf, &bad)?;
    let buffers = load_buffers(path, &gltf, &bad)?;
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
            for primitive in m.primitives() {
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
        return Err(bad("whole file", "no triangle mesh in the scene".into()));
    }
    if mesh.positions.len() > super::vertex_capacity() {
        return Err(bad("whole file", super::too_large(mesh.positions.len())));
    }
    // The document as written, every member kept (extensions and extras the reader ignores).
    let text: std::borrow::Cow<'_, [u8]> = if bytes.starts_with(b"glTF") {
        gltf::binary::Glb::from_slice(bytes).map_err(|e| bad("GLB container", e.to_string()))?.json
    } else {
        std::borrow::Cow::Borrowed(bytes)
    };
    let json: serde_json::Value =
        serde_json::from_slice(&text).map_err(|e| bad("JSON document", format!("cannot keep the document: {e}")))?;
    let folder = path.parent().unwrap_or(Path::new(".")).to_owned();
    Ok((mesh, GltfSource { json, buffers, instances, folder }))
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

/// Every buffer's bytes: the GLB binary chunk, an embedded `data:` URI, or a file beside `path`.
fn load_buffers(path: &Path, gltf: &gltf::Gltf, bad: &impl Fn(&str, String) -> Error) -> Result<Vec<Vec<u8>>, Error> {
    use base64::Engine as _;
    let mut out = Vec::new();
    for buffer in gltf.document.buffers() {
        let place = format!("buffers[{}]", buffer.index());
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => gltf
                .blob
                .clone()
                .ok_or_else(|| bad(&place, "refers to the GLB binary chunk, which is missing".into()))?,
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                let (_, payload) = uri
                    .split_once(";base64,")
                    .ok_or_else(|| bad(&format!("{place}.uri"), "a data URI must be base64".into()))?;
                base64::engine::general_purpose::STANDARD
                    .decode(payload)
                    .map_err(|e| bad(&format!("{place}.uri"), format!("base64: {e}")))?
            }
            gltf::buffer::Source::Uri(uri) => {
                let file = path.parent().unwrap_or(Path::new(".")).join(uri);
                std::fs::read(&file)
                    .map_err(|e| bad(&format!("{place}.uri"), format!("external buffer {}: {e}", file.display())))?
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
    if count > super::vertex_capacity() * 3 {
        return Err(bad(place, format!("{count} elements are more than this reader takes")));
    }
    let mut out = vec![0.0; count * dims];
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
    if matches!(mode, Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip) {
        return Err(bad(&format!("{place}.mode"), format!("{mode:?} are not a surface: triangles only")));
    }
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

/// The binary chunk of a `.glb` being written, with the buffer views and accessors over it.
#[derive(Default)]
struct GlbData {
    bin: Vec<u8>,
    views: Vec<serde_json::Value>,
    accessors: Vec<serde_json::Value>,
}

/// `target` of a buffer view holding vertex attributes, and one holding indices.
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

impl GlbData {
    /// Appends `bytes` 4-byte aligned as a buffer view; its index.
    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut view = serde_json::json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()});
        if let Some(t) = target {
            view["target"] = serde_json::json!(t);
        }
        self.views.push(view);
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }

    fn accessor(&mut self, accessor: serde_json::Value) -> usize {
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    /// A float VEC3 attribute; with `bounds` its `min` / `max` (which positions, and position
    /// morph targets, must carry).
    fn vec3(&mut self, data: &[[f32; 3]], bounds: bool) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|p| p.map(f32::to_le_bytes)).flatten().collect();
        let view = self.view(&bytes, Some(ARRAY_BUFFER));
        let mut a = serde_json::json!({"bufferView": view, "componentType": 5126, "count": data.len(), "type": "VEC3"});
        if bounds {
            let (lo, hi) = data.iter().fold(([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]), |(lo, hi), p| {
                (
                    [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
                    [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
                )
            });
            a["min"] = serde_json::json!(lo);
            a["max"] = serde_json::json!(hi);
        }
        self.accessor(a)
    }

    /// Float scalars (animation times and weights: no view target); with `bounds` their range.
    fn scalars(&mut self, data: &[f32], bounds: bool) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, None);
        let mut a =
            serde_json::json!({"bufferView": view, "componentType": 5126, "count": data.len(), "type": "SCALAR"});
        if bounds {
            a["min"] = serde_json::json!([data.iter().copied().fold(f32::INFINITY, f32::min)]);
            a["max"] = serde_json::json!([data.iter().copied().fold(f32::NEG_INFINITY, f32::max)]);
        }
        self.accessor(a)
    }

    /// The triangles as u32 indices.
    fn indices(&mut self, triangles: &[[u32; 3]]) -> usize {
        let bytes: Vec<u8> = triangles.iter().flatten().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        self.accessor(serde_json::json!({"bufferView": view, "componentType": 5125, "count": triangles.len() * 3, "type": "SCALAR"}))
    }

    /// The document around one mesh `mesh` in one node (`extra` adds top-level members), in a
    /// GLB container.
    fn write(mut self, out: &mut impl Write, mesh: serde_json::Value, extra: serde_json::Value) -> std::io::Result<()> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut json = serde_json::json!({
            "asset": {"version": "2.0", "generator": "axdeform"},
            "scene": 0,
            "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0, "name": "axdeform"}],
            "meshes": [mesh],
            "accessors": self.accessors,
            "bufferViews": self.views,
            "buffers": [{"byteLength": self.bin.len()}],
        });
        if let serde_json::Value::Object(members) = extra {
            json.as_object_mut().expect("a document is an object").extend(members);
        }
        write_glb_container(out, &json, &self.bin)
    }
}

fn f32s(v: &[DVec3]) -> Vec<[f32; 3]> {
    v.iter().map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect()
}

/// Normals as the format wants them: unit length, +Z for a vertex on no face of any area.
fn unit_normals(v: &[DVec3]) -> Vec<DVec3> {
    v.iter()
        .map(|u| {
            let u = u.normalize_or_zero();
            if u == DVec3::ZERO { DVec3::Z } else { u }
        })
        .collect()
}

/// Writes a binary glTF (`.glb`): one mesh of `mesh`'s triangles with positions (and their
/// bounds), unit normals (a vertex on no face of any area gets +Z, as the format wants unit
/// vectors) and, when given, `COLOR_0` as linear RGB floats.
pub fn write_glb(
    out: &mut impl Write,
    mesh: &Mesh,
    normals: &[DVec3],
    colors: Option<&[[f32; 3]]>,
) -> std::io::Result<()> {
    let mut glb = GlbData::default();
    let position = glb.vec3(&f32s(&mesh.positions), true);
    let normal = glb.vec3(&f32s(&unit_normals(normals)), false);
    let mut attributes = serde_json::json!({"POSITION": position, "NORMAL": normal});
    if let Some(c) = colors {
        attributes["COLOR_0"] = serde_json::json!(glb.vec3(c, false));
    }
    let indices = glb.indices(&mesh.triangles);
    let primitive = serde_json::json!({"attributes": attributes, "indices": indices, "mode": 4});
    glb.write(out, serde_json::json!({"primitives": [primitive]}), serde_json::json!({}))
}

/// A document being written back from a [`GltfSource`]: its JSON, the binary chunk with every
/// buffer and image gathered in it (views rebased), and for each merged primitive instance the
/// mesh entry that now holds it (a mesh drawn by several nodes is copied, one a node).
struct LikeSource {
    doc: serde_json::Value,
    glb: GlbData,
    meshes: Vec<serde_json::Value>,
    nodes: Vec<serde_json::Value>,
    /// Per `source.instances`: the index in `meshes`.
    targets: Vec<usize>,
}

fn invalid(m: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidData, m)
}

impl LikeSource {
    fn new(source: &GltfSource) -> std::io::Result<Self> {
        use serde_json::{Value, json};
        let mut doc = source.json.clone();
        let mut glb = GlbData::default();
        // Every buffer, 4-byte aligned, one after the other; the views rebased onto them.
        let mut offsets = Vec::with_capacity(source.buffers.len());
        for b in &source.buffers {
            while !glb.bin.len().is_multiple_of(4) {
                glb.bin.push(0);
            }
            offsets.push(glb.bin.len());
            glb.bin.extend_from_slice(b);
        }
        let mut views: Vec<Value> = doc.get("bufferViews").and_then(Value::as_array).cloned().unwrap_or_default();
        for v in &mut views {
            let b = v.get("buffer").and_then(Value::as_u64).unwrap_or(0) as usize;
            let off = v.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
            let base = *offsets.get(b).ok_or_else(|| invalid(format!("a buffer view names buffer {b}")))?;
            v["buffer"] = json!(0);
            v["byteOffset"] = json!(base + off);
        }
        glb.views = views;
        glb.accessors = doc.get("accessors").and_then(Value::as_array).cloned().unwrap_or_default();
        // Images given by URI (a file beside the input, or a data URI) go into the binary chunk
        // too: a .glb travels alone, and the format wants its images in buffer views.
        if let Some(images) = doc.get_mut("images").and_then(Value::as_array_mut) {
            for image in images {
                let Some(uri) = image.get("uri").and_then(Value::as_str).map(str::to_owned) else { continue };
                let (bytes, mime) = if let Some(data) = uri.strip_prefix("data:") {
                    use base64::Engine as _;
                    let (head, payload) = data
                        .split_once(";base64,")
                        .ok_or_else(|| invalid("an image's data URI is not base64".into()))?;
                    let bytes = base64::engine::general_purpose::STANDARD
                        .decode(payload)
                        .map_err(|e| invalid(format!("an image's data URI: {e}")))?;
                    (bytes, head.to_owned())
                } else {
                    let file = source.folder.join(&uri);
                    let bytes = std::fs::read(&file).map_err(|e| invalid(format!("image {}: {e}", file.display())))?;
                    let mime = if uri.to_ascii_lowercase().ends_with(".png") { "image/png" } else { "image/jpeg" };
                    (bytes, mime.to_owned())
                };
                let view = glb.view(&bytes, None);
                let o = image.as_object_mut().ok_or_else(|| invalid("an image is not an object".into()))?;
                o.remove("uri");
                o.insert("bufferView".into(), json!(view));
                o.insert("mimeType".into(), json!(mime));
            }
        }
        let mut meshes: Vec<Value> = doc.get("meshes").and_then(Value::as_array).cloned().unwrap_or_default();
        let mut nodes: Vec<Value> = doc.get("nodes").and_then(Value::as_array).cloned().unwrap_or_default();
        let mut mesh_of_node: std::collections::BTreeMap<usize, usize> = std::collections::BTreeMap::new();
        let mut claimed: std::collections::BTreeSet<usize> = std::collections::BTreeSet::new();
        let mut targets = Vec::with_capacity(source.instances.len());
        for inst in &source.instances {
            let target = match mesh_of_node.get(&inst.node) {
                Some(&m) => m,
                None => {
                    let m = if claimed.insert(inst.mesh) {
                        inst.mesh
                    } else {
                        let copy = meshes
                            .get(inst.mesh)
                            .cloned()
                            .ok_or_else(|| invalid("a node names a missing mesh".into()))?;
                        meshes.push(copy);
                        meshes.len() - 1
                    };
                    nodes[inst.node]["mesh"] = json!(m);
                    mesh_of_node.insert(inst.node, m);
                    m
                }
            };
            targets.push(target);
        }
        Ok(Self { doc, glb, meshes, nodes, targets })
    }

    /// An instance's positions and normals (world space, merged mesh order) in its node's space,
    /// as new accessors: (POSITION, NORMAL), and `COLOR_0` when given.
    fn attributes(
        &mut self,
        inst: &Instance,
        positions: &[DVec3],
        normals: &[DVec3],
        colors: Option<&[[f32; 3]]>,
    ) -> (usize, usize, Option<usize>) {
        let range = inst.first..inst.first + inst.count;
        let (local, local_normals) = to_node_space(inst, &positions[range.clone()], &normals[range.clone()]);
        let position = self.glb.vec3(&local, true);
        let normal = self.glb.vec3(&f32s(&unit_normals(&local_normals)), false);
        let color = colors.map(|c| self.glb.vec3(&c[range], false));
        (position, normal, color)
    }

    fn primitive(&mut self, k: usize, inst: &Instance) -> &mut serde_json::Value {
        &mut self.meshes[self.targets[k]]["primitives"][inst.primitive]
    }

    fn finish(mut self, out: &mut impl Write, extra_animation: Option<serde_json::Value>) -> std::io::Result<()> {
        use serde_json::Value;
        while !self.glb.bin.len().is_multiple_of(4) {
            self.glb.bin.push(0);
        }
        let o = self.doc.as_object_mut().ok_or_else(|| invalid("the document is not an object".into()))?;
        o.insert("meshes".into(), Value::Array(self.meshes));
        o.insert("nodes".into(), Value::Array(self.nodes));
        o.insert("accessors".into(), Value::Array(self.glb.accessors));
        o.insert("bufferViews".into(), Value::Array(self.glb.views));
        o.insert("buffers".into(), serde_json::json!([{"byteLength": self.glb.bin.len()}]));
        if let Some(a) = extra_animation {
            let list = o.entry("animations").or_insert_with(|| Value::Array(Vec::new()));
            if let Some(l) = list.as_array_mut() {
                l.push(a);
            }
        }
        write_glb_container(out, &self.doc, &self.glb.bin)
    }
}

/// World-space positions and normals of one instance in its node's space (normals by the
/// transpose of the node's linear part: the inverse of how they were carried to world space).
fn to_node_space(inst: &Instance, positions: &[DVec3], normals: &[DVec3]) -> (Vec<[f32; 3]>, Vec<DVec3>) {
    let inverse = inst.world.inverse();
    let linear = glam::DMat3::from_mat4(inst.world).transpose();
    let local = positions
        .iter()
        .map(|p| {
            let q = inverse.transform_point3(*p);
            [q.x as f32, q.y as f32, q.z as f32]
        })
        .collect();
    (local, normals.iter().map(|n| linear * *n).collect())
}

/// Writes a posed mesh back as the glTF it was read from (`source`), as one `.glb`: every member
/// of the document kept — nodes with their names and hierarchy, meshes and all their
/// primitives, UVs and every other attribute, materials, textures, images, skins, animations,
/// extensions — with only each primitive's `POSITION` and `NORMAL` replaced by the posed ones
/// (in its node's space again) and, with `colors`, `COLOR_0` set. Buffers are gathered into
/// the one binary chunk, images too; a mesh drawn by several nodes is written once per node
/// (each is posed in its own place).
pub fn write_glb_like(
    out: &mut impl Write,
    source: &GltfSource,
    positions: &[DVec3],
    normals: &[DVec3],
    colors: Option<&[[f32; 3]]>,
) -> std::io::Result<()> {
    let mut like = LikeSource::new(source)?;
    for (k, inst) in source.instances.iter().enumerate() {
        let (position, normal, color) = like.attributes(inst, positions, normals, colors);
        let attributes = &mut like.primitive(k, inst)["attributes"];
        attributes["POSITION"] = serde_json::json!(position);
        attributes["NORMAL"] = serde_json::json!(normal);
        if let Some(c) = color {
            attributes["COLOR_0"] = serde_json::json!(c);
        }
    }
    like.finish(out, None)
}

/// [`write_animation_glb`] for a mesh read from glTF: the same document ([`write_glb_like`]) at
/// rest, each primitive given one morph target per frame (position and normal deltas in its
/// node's space) after any it had, and one more animation whose `weights` channels (one a node
/// that draws a mesh) turn frame k's targets on alone at its time (STEP).
pub fn write_animation_glb_like(
    out: &mut impl Write,
    source: &GltfSource,
    rest: &Mesh,
    rest_normals: &[DVec3],
    frames: &[BakedFrame],
) -> std::io::Result<()> {
    use serde_json::{Value, json};
    let mut like = LikeSource::new(source)?;
    let k = frames.len();
    // Targets the meshes had already: their weights stay 0 in the new animation.
    let own = |like: &LikeSource, m: usize| -> usize {
        like.meshes[m]["primitives"].as_array().map_or(0, |ps| {
            ps.iter().map(|p| p.get("targets").and_then(Value::as_array).map_or(0, Vec::len)).max().unwrap_or(0)
        })
    };
    let before: Vec<usize> = (0..like.meshes.len()).map(|m| own(&like, m)).collect();
    for (i, inst) in source.instances.iter().enumerate() {
        let (position, normal, _) = like.attributes(inst, &rest.positions, rest_normals, None);
        let range = inst.first..inst.first + inst.count;
        let (base, base_normals) = to_node_space(inst, &rest.positions[range.clone()], &rest_normals[range.clone()]);
        let base_normals = unit_normals(&base_normals);
        let mut targets = Vec::with_capacity(k);
        for f in frames {
            let (posed, posed_normals) = to_node_space(inst, &f.positions[range.clone()], &f.normals[range.clone()]);
            let dp: Vec<[f32; 3]> =
                posed.iter().zip(&base).map(|(p, b)| [p[0] - b[0], p[1] - b[1], p[2] - b[2]]).collect();
            let dn: Vec<DVec3> = unit_normals(&posed_normals).iter().zip(&base_normals).map(|(p, b)| *p - *b).collect();
            targets.push(json!({"POSITION": like.glb.vec3(&dp, true), "NORMAL": like.glb.vec3(&f32s(&dn), false)}));
        }
        let p = like.primitive(i, inst);
        p["attributes"]["POSITION"] = json!(position);
        p["attributes"]["NORMAL"] = json!(normal);
        let list = p.as_object_mut().expect("a primitive is an object").entry("targets").or_insert_with(|| json!([]));
        if let Some(l) = list.as_array_mut() {
            l.extend(targets);
        }
    }
    if k == 0 {
        return like.finish(out, None);
    }
    // Per mesh: weights of its own targets (0) then of the frames'; one sampler a count.
    let times: Vec<f32> = frames.iter().map(|f| f.time as f32).collect();
    let input = like.glb.scalars(&times, true);
    let mut samplers: Vec<Value> = Vec::new();
    let mut sampler_of: std::collections::BTreeMap<usize, usize> = std::collections::BTreeMap::new();
    let mut channels: Vec<Value> = Vec::new();
    let drawn: std::collections::BTreeMap<usize, usize> =
        source.instances.iter().zip(&like.targets).map(|(inst, &m)| (inst.node, m)).collect();
    for (&node, &m) in &drawn {
        let extra = before.get(m).copied().unwrap_or(0);
        let total = extra + k;
        let mesh = &mut like.meshes[m];
        mesh["weights"] = json!(vec![0.0; total]);
        let sampler = match sampler_of.get(&extra) {
            Some(&s) => s,
            None => {
                let weights: Vec<f32> =
                    (0..k).flat_map(|f| (0..total).map(move |w| if w == extra + f { 1.0 } else { 0.0 })).collect();
                let output = like.glb.scalars(&weights, false);
                samplers.push(json!({"input": input, "output": output, "interpolation": "STEP"}));
                sampler_of.insert(extra, samplers.len() - 1);
                samplers.len() - 1
            }
        };
        channels.push(json!({"sampler": sampler, "target": {"node": node, "path": "weights"}}));
    }
    like.finish(out, Some(json!({"name": "axdeform", "samplers": samplers, "channels": channels})))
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

/// Writes an animation as one `.glb`: the rest mesh with one morph target per frame (position and
/// normal deltas from the rest) and one animation whose `weights` track turns on frame k's target
/// alone at its time, with STEP interpolation — every frame exactly as posed, none blended. The
/// file grows with vertices × frames × 24 bytes.
pub fn write_animation_glb(
    out: &mut impl Write,
    rest: &Mesh,
    rest_normals: &[DVec3],
    frames: &[BakedFrame],
) -> std::io::Result<()> {
    let mut glb = GlbData::default();
    let base_normals = unit_normals(rest_normals);
    let position = glb.vec3(&f32s(&rest.positions), true);
    let normal = glb.vec3(&f32s(&base_normals), false);
    let targets: Vec<serde_json::Value> = frames
        .iter()
        .map(|frame| {
            let dp: Vec<DVec3> = frame.positions.iter().zip(&rest.positions).map(|(p, r)| *p - *r).collect();
            let dn: Vec<DVec3> = unit_normals(&frame.normals).iter().zip(&base_normals).map(|(p, r)| *p - *r).collect();
            serde_json::json!({"POSITION": glb.vec3(&f32s(&dp), true), "NORMAL": glb.vec3(&f32s(&dn), false)})
        })
        .collect();
    let indices = glb.indices(&rest.triangles);
    let k = frames.len();
    let mesh = serde_json::json!({
        "primitives": [{"attributes": {"POSITION": position, "NORMAL": normal}, "indices": indices, "mode": 4, "targets": targets}],
        "weights": vec![0.0; k],
    });
    if k == 0 {
        return glb.write(out, mesh, serde_json::json!({}));
    }
    // Keyframe times, and frame k's weights: its own target on, the others off.
    let times: Vec<f32> = frames.iter().map(|f| f.time as f32).collect();
    let input = glb.scalars(&times, true);
    let weights: Vec<f32> = (0..k * k).map(|i| if i / k == i % k { 1.0 } else { 0.0 }).collect();
    let output = glb.scalars(&weights, false);
    let animation = serde_json::json!({"animations": [{
        "name": "axdeform",
        "samplers": [{"input": input, "output": output, "interpolation": "STEP"}],
        "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}],
    }]});
    glb.write(out, mesh, animation)
}

/// The whole length of a GLB of a `json`-byte JSON chunk and a `bin`-byte binary chunk (both
/// padded already). The container's lengths are 32-bit: past 4 GiB a GLB cannot be written, and
/// cutting the lengths would write a silently corrupt file, so that is an error.
fn container_length(json: usize, bin: usize) -> std::io::Result<u32> {
    let total = 12u64 + 8 + json as u64 + 8 + bin as u64;
    u32::try_from(total).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("a .glb holds at most 4 GiB; this one would be {total} bytes (an animation: keep fewer frames with --glb-every)"),
        )
    })
}

/// The GLB container: header, JSON chunk (space-padded), BIN chunk (zero-padded).
fn write_glb_container(out: &mut impl Write, json: &serde_json::Value, bin: &[u8]) -> std::io::Result<()> {
    let mut text = serde_json::to_vec(json).expect("a glTF document serializes");
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let total = container_length(text.len(), bin.len())?;
    out.write_all(b"glTF")?;
    out.write_all(&2u32.to_le_bytes())?;
    out.write_all(&total.to_le_bytes())?;
    out.write_all(&(text.len() as u32).to_le_bytes())?;
    out.write_all(b"JSON")?;
    out.write_all(&text)?;
    out.write_all(&(bin.len() as u32).to_le_bytes())?;
    out.write_all(b"BIN\0")?;
    out.write_all(bin)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn container_length_refuses_past_4_gib() {
        assert_eq!(container_length(100, 200).unwrap(), 12 + 8 + 100 + 8 + 200);
        let most = u32::MAX as usize - 28;
        assert_eq!(container_length(0, most).unwrap(), u32::MAX);
        let err = container_length(4, most).unwrap_err();
        assert_eq!(err.kind(), std::io::ErrorKind::InvalidInput);
        assert!(err.to_string().contains("at most 4 GiB"), "{err}");
    }
}
