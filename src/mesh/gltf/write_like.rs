//! glTF out, the input's own document kept: every member as read, only the posed attributes
//! replaced ([`write_glb_like`]).

use std::io::Write;

use glam::DVec3;

use super::write::{GlbData, f32s, unit_normals, write_glb_container};
use super::{GltfSource, Instance, uri};

/// A document being written back from a [`GltfSource`]: its JSON, the binary chunk with every
/// buffer and image gathered in it (views rebased), and for each merged primitive instance the
/// mesh entry that now holds it (a mesh drawn by several nodes is copied, one a node).
pub(super) struct LikeSource {
    pub(super) doc: serde_json::Value,
    pub(super) glb: GlbData,
    pub(super) meshes: Vec<serde_json::Value>,
    pub(super) nodes: Vec<serde_json::Value>,
    /// Per `source.instances`: the index in `meshes`.
    pub(super) targets: Vec<usize>,
}

fn invalid(m: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidData, m)
}

impl LikeSource {
    pub(super) fn new(source: &GltfSource) -> std::io::Result<Self> {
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
        // Images given by URI (a data URI, or a file inside the input's folder: the reader
        // resolved each by the folder rule) go into the binary chunk too: a .glb travels alone,
        // and the format wants its images in buffer views, with their type read from their bytes.
        if let Some(images) = doc.get_mut("images").and_then(Value::as_array_mut) {
            for (k, image) in images.iter_mut().enumerate() {
                let Some(resolved) = source.images.get(k).and_then(Option::as_ref) else { continue };
                let (bytes, stated) = match resolved {
                    uri::Resolved::Data { mime, bytes } => (bytes.clone(), mime.clone()),
                    uri::Resolved::File(file) => (
                        uri::read_inside(&source.folder, file).map_err(|e| invalid(format!("images[{k}]: {e}")))?,
                        None,
                    ),
                };
                let stated = stated.or_else(|| image.get("mimeType").and_then(Value::as_str).map(str::to_owned));
                let mime = uri::image_mime(&bytes).map(str::to_owned).or(stated).ok_or_else(|| {
                    invalid(format!("images[{k}]: its bytes are no PNG, JPEG, WebP or KTX2 and it states no mimeType"))
                })?;
                let view = glb.view(&bytes, None);
                let o = image.as_object_mut().ok_or_else(|| invalid(format!("images[{k}] is not an object")))?;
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
    pub(super) fn attributes(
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

    /// An instance's `TANGENT` (when its primitive has a float VEC4 one) turned by each vertex's
    /// rotation (world space, merged mesh order), in its node's space again, as a new accessor;
    /// the handedness w kept. None where the primitive has none this can read (then the
    /// document's own stays).
    pub(super) fn turned_tangents(
        &mut self,
        source: &GltfSource,
        inst: &Instance,
        rotations: &[glam::DQuat],
    ) -> Option<usize> {
        let attributes = &source.json["meshes"][inst.mesh]["primitives"][inst.primitive]["attributes"];
        let accessor = attributes.get("TANGENT")?.as_u64()? as usize;
        let tangents = read_vec4s(source, accessor, inst.count)?;
        let linear = glam::DMat3::from_mat4(inst.world);
        let back = linear.inverse();
        let turned: Vec<[f32; 4]> = tangents
            .iter()
            .zip(&rotations[inst.first..inst.first + inst.count])
            .map(|(t, q)| {
                let local = DVec3::new(t[0].into(), t[1].into(), t[2].into());
                let d = (back * (*q * (linear * local))).normalize_or(local);
                [d.x as f32, d.y as f32, d.z as f32, t[3]]
            })
            .collect();
        Some(self.glb.vec4(&turned))
    }

    pub(super) fn primitive(&mut self, k: usize, inst: &Instance) -> &mut serde_json::Value {
        &mut self.meshes[self.targets[k]]["primitives"][inst.primitive]
    }

    pub(super) fn finish(
        mut self,
        out: &mut impl Write,
        extra_animation: Option<serde_json::Value>,
    ) -> std::io::Result<()> {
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

/// Accessor `index` of the source as `count` float VEC4s (tightly packed or strided, in bounds,
/// not sparse); None where it is anything else.
fn read_vec4s(source: &GltfSource, index: usize, count: usize) -> Option<Vec<[f32; 4]>> {
    use serde_json::Value;
    let a = source.json.get("accessors")?.get(index)?;
    let float_vec4 = a.get("componentType")?.as_u64()? == 5126 && a.get("type")?.as_str()? == "VEC4";
    if !float_vec4 || a.get("sparse").is_some() || a.get("count")?.as_u64()? as usize != count {
        return None;
    }
    let view = source.json.get("bufferViews")?.get(a.get("bufferView")?.as_u64()? as usize)?;
    let bytes = source.buffers.get(view.get("buffer").and_then(Value::as_u64).unwrap_or(0) as usize)?;
    let start = view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize
        + a.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
    let stride = view.get("byteStride").and_then(Value::as_u64).unwrap_or(16) as usize;
    let end = start.checked_add(stride.checked_mul(count.checked_sub(1)?)?)?.checked_add(16)?;
    let length = view.get("byteLength").and_then(Value::as_u64)? as usize
        + view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
    if stride < 16 || end > bytes.len() || end > length {
        return None;
    }
    Some(
        (0..count)
            .map(|i| {
                let at = start + i * stride;
                std::array::from_fn(|c| {
                    f32::from_le_bytes(bytes[at + 4 * c..at + 4 * c + 4].try_into().expect("4 bytes"))
                })
            })
            .collect(),
    )
}

/// World-space positions and normals of one instance in its node's space (normals by the
/// transpose of the node's linear part: the inverse of how they were carried to world space).
pub(super) fn to_node_space(inst: &Instance, positions: &[DVec3], normals: &[DVec3]) -> (Vec<[f32; 3]>, Vec<DVec3>) {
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
    write_glb_like_turned(out, source, positions, normals, colors, None)
}

/// [`write_glb_like`], with each primitive's `TANGENT` turned by its vertices' `rotations`
/// (world space, one a vertex: [`crate::BoundScene::vertex_rotations`]) so that normal maps
/// follow the bend; without them `TANGENT` is the input's.
pub fn write_glb_like_turned(
    out: &mut impl Write,
    source: &GltfSource,
    positions: &[DVec3],
    normals: &[DVec3],
    colors: Option<&[[f32; 3]]>,
    rotations: Option<&[glam::DQuat]>,
) -> std::io::Result<()> {
    let n = source.vertex_count();
    let colors_len = colors.map_or(n, <[_]>::len);
    let rotations_len = rotations.map_or(n, <[_]>::len);
    super::check_lengths(
        n,
        &[
            ("positions", positions.len()),
            ("normals", normals.len()),
            ("colours", colors_len),
            ("rotations", rotations_len),
        ],
    )?;
    let mut like = LikeSource::new(source)?;
    for (k, inst) in source.instances.iter().enumerate() {
        let (position, normal, color) = like.attributes(inst, positions, normals, colors);
        let tangent = rotations.and_then(|r| like.turned_tangents(source, inst, r));
        let attributes = &mut like.primitive(k, inst)["attributes"];
        attributes["POSITION"] = serde_json::json!(position);
        attributes["NORMAL"] = serde_json::json!(normal);
        if let Some(c) = color {
            attributes["COLOR_0"] = serde_json::json!(c);
        }
        if let Some(t) = tangent {
            attributes["TANGENT"] = serde_json::json!(t);
        }
    }
    like.finish(out, None)
}
