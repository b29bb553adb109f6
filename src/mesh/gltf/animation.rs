//! glTF out, a baked animation: the rest mesh with one morph target per frame and one animation
//! that turns them on at their times, for a mesh of our own ([`write_animation_glb`]) or the
//! input's own document ([`write_animation_glb_like`]).

use std::io::Write;

use glam::DVec3;

use super::write::{GlbData, f32s, unit_normals};
use super::write_like::{LikeSource, to_node_space};
use super::{BakedFrame, GltfSource};
use crate::mesh::Mesh;

/// Every array of a baked animation holds one entry a vertex of the mesh (`vertices`).
fn check_frames(vertices: usize, rest: &Mesh, rest_normals: &[DVec3], frames: &[BakedFrame]) -> std::io::Result<()> {
    super::check_lengths(vertices, &[("rest positions", rest.positions.len()), ("rest normals", rest_normals.len())])?;
    for (k, f) in frames.iter().enumerate() {
        let (positions, normals) = (format!("positions in frame {k}"), format!("normals in frame {k}"));
        super::check_lengths(vertices, &[(&positions, f.positions.len()), (&normals, f.normals.len())])?;
    }
    Ok(())
}

/// [`write_animation_glb`] for a mesh read from glTF: the same document ([`super::write_glb_like`]) at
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
    check_frames(source.vertex_count(), rest, rest_normals, frames)?;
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
    // Points and lines sharing a mesh with posed triangles are carried through untouched, but
    // glTF wants every primitive of a mesh to hold as many targets: theirs are the frames' count
    // of nothing (an accessor without a buffer view is zeros).
    let posed: std::collections::BTreeSet<(usize, usize)> =
        source.instances.iter().zip(&like.targets).map(|(inst, &m)| (m, inst.primitive)).collect();
    let touched: std::collections::BTreeSet<usize> = like.targets.iter().copied().collect();
    for &m in &touched {
        let count = like.meshes[m]["primitives"].as_array().map_or(0, Vec::len);
        for p in (0..count).filter(|&p| !posed.contains(&(m, p))) {
            let primitive = &like.meshes[m]["primitives"][p];
            let vertices = primitive["attributes"]["POSITION"]
                .as_u64()
                .and_then(|a| like.glb.accessors.get(a as usize))
                .and_then(|a| a["count"].as_u64())
                .unwrap_or(0);
            let have = primitive.get("targets").and_then(Value::as_array).map_or(0, Vec::len);
            let want = before[m] + k;
            let zero = like.glb.accessor(
                json!({"componentType": 5126, "count": vertices, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0]}),
            );
            let primitive = &mut like.meshes[m]["primitives"][p];
            let list = primitive
                .as_object_mut()
                .expect("a primitive is an object")
                .entry("targets")
                .or_insert_with(|| json!([]));
            if let Some(l) = list.as_array_mut() {
                l.extend((have..want).map(|_| json!({"POSITION": zero})));
            }
        }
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
    super::check_mesh(rest)?;
    check_frames(rest.positions.len(), rest, rest_normals, frames)?;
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
