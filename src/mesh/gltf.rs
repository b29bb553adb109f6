//! glTF 2.0 in (`.gltf` with external or embedded buffers, `.glb`) and `.glb` out (DESIGN.md §4).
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

/// [`read_gltf`] on bytes in memory; `path` names the file in errors and is where external
/// buffers are looked for (beside it).
pub fn parse_gltf(path: &Path, bytes: &[u8]) -> Result<Mesh, Error> {
    let bad = |place: &str, message: String| Error::Mesh { file: path.to_owned(), place: place.to_owned(), message };
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| bad(container_place(bytes), e.to_string()))?;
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
                append_primitive(&mut mesh, &primitive, m.index(), &world, &buffers, &bad)?;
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
    Ok(mesh)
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

/// Checks that every element of `accessor` lies inside its view and its buffer.
fn check_accessor(
    accessor: &gltf::Accessor<'_>,
    buffers: &[Vec<u8>],
    place: &str,
    bad: &impl Fn(&str, String) -> Error,
) -> Result<(), Error> {
    if accessor.sparse().is_some() {
        return Err(bad(place, "sparse accessors are not supported".into()));
    }
    let Some(view) = accessor.view() else {
        return Err(bad(place, "an accessor without a buffer view holds no data".into()));
    };
    let buffer = &buffers[view.buffer().index()];
    let view_end = view.offset() as u64 + view.length() as u64;
    if view_end > buffer.len() as u64 {
        return Err(bad(
            &format!("bufferViews[{}]", view.index()),
            format!("runs to byte {view_end} of a {}-byte buffer", buffer.len()),
        ));
    }
    let size = accessor.size() as u64;
    let stride = view.stride().map_or(size, |s| s as u64);
    if accessor.count() > 0 {
        let last = accessor.offset() as u64 + stride * (accessor.count() as u64 - 1) + size;
        if last > view.length() as u64 {
            return Err(bad(
                place,
                format!("{} elements run to byte {last} of a {}-byte buffer view", accessor.count(), view.length()),
            ));
        }
    }
    Ok(())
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
    if positions.data_type() != DataType::F32 || positions.dimensions() != Dimensions::Vec3 {
        return Err(bad(
            &position_place,
            format!("positions must be float VEC3, not {:?} {:?}", positions.data_type(), positions.dimensions()),
        ));
    }
    check_accessor(&positions, buffers, &position_place, bad)?;
    if let Some(indices) = primitive.indices() {
        let ok = matches!(indices.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
            && indices.dimensions() == Dimensions::Scalar;
        if !ok {
            return Err(bad(
                &format!("{place}.indices"),
                format!("indices must be unsigned SCALAR, not {:?} {:?}", indices.data_type(), indices.dimensions()),
            ));
        }
        check_accessor(&indices, buffers, &format!("{place}.indices"), bad)?;
    }
    let reader = primitive.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let local: Vec<[f32; 3]> = reader
        .read_positions()
        .ok_or_else(|| bad(&format!("{place}.attributes.POSITION"), "positions must be float VEC3".into()))?
        .collect();
    if let Some(i) = local.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(bad(&format!("{place}.attributes.POSITION"), format!("vertex {i} is not finite")));
    }
    let n = local.len() as u64;
    let order: Vec<u32> = match reader.read_indices() {
        Some(ix) => ix.into_u32().collect(),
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
    mesh.positions
        .extend(local.iter().map(|p| world.transform_point3(DVec3::new(p[0].into(), p[1].into(), p[2].into()))));
    mesh.triangles.extend(triangles.iter().map(|t| [t[0] + base, t[1] + base, t[2] + base]));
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

/// One frame of a baked animation: posed positions and their normals, one a vertex.
pub struct BakedFrame {
    pub time: f64,
    pub positions: Vec<DVec3>,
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

/// The GLB container: header, JSON chunk (space-padded), BIN chunk (zero-padded).
fn write_glb_container(out: &mut impl Write, json: &serde_json::Value, bin: &[u8]) -> std::io::Result<()> {
    let mut text = serde_json::to_vec(json).expect("a glTF document serializes");
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let total = 12 + 8 + text.len() + 8 + bin.len();
    out.write_all(b"glTF")?;
    out.write_all(&2u32.to_le_bytes())?;
    out.write_all(&(total as u32).to_le_bytes())?;
    out.write_all(&(text.len() as u32).to_le_bytes())?;
    out.write_all(b"JSON")?;
    out.write_all(&text)?;
    out.write_all(&(bin.len() as u32).to_le_bytes())?;
    out.write_all(b"BIN\0")?;
    out.write_all(bin)
}
