//! glTF out, a mesh of our own: one mesh in one node, in a GLB container ([`write_glb`]); the
//! binary chunk builder and the container the other writers share.

use std::io::Write;

use glam::DVec3;

use crate::mesh::Mesh;

/// The binary chunk of a `.glb` being written, with the buffer views and accessors over it.
#[derive(Default)]
pub(super) struct GlbData {
    pub(super) bin: Vec<u8>,
    pub(super) views: Vec<serde_json::Value>,
    pub(super) accessors: Vec<serde_json::Value>,
}

/// `target` of a buffer view holding vertex attributes, and one holding indices.
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

impl GlbData {
    /// Appends `bytes` 4-byte aligned as a buffer view; its index.
    pub(super) fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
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

    pub(super) fn accessor(&mut self, accessor: serde_json::Value) -> usize {
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    /// A float VEC3 attribute; with `bounds` its `min` / `max` (which positions, and position
    /// morph targets, must carry).
    pub(super) fn vec3(&mut self, data: &[[f32; 3]], bounds: bool) -> usize {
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

    /// Float VEC4s (tangents: a vertex attribute, no bounds).
    pub(super) fn vec4(&mut self, data: &[[f32; 4]]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|p| p.map(f32::to_le_bytes)).flatten().collect();
        let view = self.view(&bytes, Some(ARRAY_BUFFER));
        self.accessor(
            serde_json::json!({"bufferView": view, "componentType": 5126, "count": data.len(), "type": "VEC4"}),
        )
    }

    /// Float scalars (animation times and weights: no view target); with `bounds` their range.
    pub(super) fn scalars(&mut self, data: &[f32], bounds: bool) -> usize {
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
    pub(super) fn indices(&mut self, triangles: &[[u32; 3]]) -> usize {
        let bytes: Vec<u8> = triangles.iter().flatten().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        self.accessor(serde_json::json!({"bufferView": view, "componentType": 5125, "count": triangles.len() * 3, "type": "SCALAR"}))
    }

    /// The document around one mesh `mesh` in one node (`extra` adds top-level members), in a
    /// GLB container.
    pub(super) fn write(
        mut self,
        out: &mut impl Write,
        mesh: serde_json::Value,
        extra: serde_json::Value,
    ) -> std::io::Result<()> {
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

pub(super) fn f32s(v: &[DVec3]) -> Vec<[f32; 3]> {
    v.iter().map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect()
}

/// Normals as the format wants them: unit length, +Z for a vertex on no face of any area.
pub(super) fn unit_normals(v: &[DVec3]) -> Vec<DVec3> {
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
    super::check_mesh(mesh)?;
    let n = mesh.positions.len();
    super::check_lengths(n, &[("normals", normals.len()), ("colours", colors.map_or(n, <[_]>::len))])?;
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
pub(super) fn write_glb_container(out: &mut impl Write, json: &serde_json::Value, bin: &[u8]) -> std::io::Result<()> {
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

/// A `.glb` as a `.gltf` document and its one `.bin` buffer: the JSON chunk with `buffers[0].uri`
/// set to `bin_uri` (already a URI: percent-encoded where it needs to be), and the binary chunk.
/// Images the GLB held in buffer views stay there, in the `.bin`.
pub fn glb_to_gltf(glb: &[u8], bin_uri: &str) -> std::io::Result<(Vec<u8>, Vec<u8>)> {
    let bad = |m: &str| std::io::Error::new(std::io::ErrorKind::InvalidData, format!("not a GLB: {m}"));
    let word = |at: usize| -> std::io::Result<usize> {
        let b = glb.get(at..at + 4).ok_or_else(|| bad("it ends early"))?;
        Ok(u32::from_le_bytes(b.try_into().expect("4 bytes")) as usize)
    };
    if glb.get(..4) != Some(b"glTF".as_slice()) {
        return Err(bad("no glTF magic"));
    }
    let json_len = word(12)?;
    let text = glb.get(20..20 + json_len).ok_or_else(|| bad("its JSON chunk runs past its end"))?;
    let mut doc: serde_json::Value = serde_json::from_slice(text).map_err(|e| bad(&e.to_string()))?;
    let bin_at = 20 + json_len;
    let bin = if glb.len() > bin_at {
        let len = word(bin_at)?;
        glb.get(bin_at + 8..bin_at + 8 + len).ok_or_else(|| bad("its binary chunk runs past its end"))?.to_vec()
    } else {
        Vec::new()
    };
    if let Some(buffer) = doc.get_mut("buffers").and_then(|b| b.get_mut(0)) {
        buffer["uri"] = serde_json::json!(bin_uri);
    }
    let mut json = serde_json::to_vec_pretty(&doc).map_err(std::io::Error::other)?;
    json.push(b'\n');
    Ok((json, bin))
}

/// `name` as a relative URI: every byte but the unreserved ones percent-encoded.
#[must_use]
pub fn relative_uri(name: &str) -> String {
    name.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_uris_are_percent_encoded() {
        assert_eq!(relative_uri("my mesh.bin"), "my%20mesh.bin");
        assert_eq!(relative_uri("a%b/c.bin"), "a%25b%2Fc.bin");
        assert_eq!(relative_uri("ok-name_1.bin"), "ok-name_1.bin");
    }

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
