// The posed surface's area-weighted vertex normals (docs/design.md §8); CPU twin `Mesh::vertex_normals`
// in src/mesh/mod.rs. Each vertex sums (b − p) × (c − p) over the faces around it — twice the
// face's area along its normal, the same vector from any of its corners — and normalizes the sum
// (zero where the faces around a vertex have no area). The faces around every vertex are
// uploaded once, when the engine is given the mesh's triangles, as fans (`vertex_fans` in
// src/gpu/engine/layout.rs): `fans`, indexed by `offsets` (CSR), holds chains of neighbours in
// which each consecutive two are the other corners of one face in winding order — an interior
// vertex's is one closed chain, so each neighbour's position is read once, not twice (on a CPU
// rasterizer these gathers are the pass's cost); FAN_BREAK starts another chain.

@group(0) @binding(0) var<uniform> params: NormalsParams;
// The engine's positions buffer, whole: 3 × f32 a vertex, mesh order.
@group(0) @binding(1) var<storage, read> positions: array<f32>;
@group(0) @binding(2) var<storage, read> offsets: array<u32>;
@group(0) @binding(3) var<storage, read> fans: array<u32>;
// 3 × f32 a vertex, mesh order (the positions' layout).
@group(0) @binding(4) var<storage, read_write> normals: array<f32>;


fn position(i: u32) -> vec3<f32> {
    return vec3<f32>(positions[3u * i], positions[3u * i + 1u], positions[3u * i + 2u]);
}

@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let v = invocation_index(wid, nwg, lid);
    if v >= params.vertex_count {
        return;
    }
    let p = position(v);
    var sum = vec3<f32>(0.0);
    var previous = vec3<f32>(0.0);
    var chained = false;
    for (var k = offsets[v]; k < offsets[v + 1u]; k++) {
        let n = fans[k];
        if n == FAN_BREAK {
            chained = false;
            continue;
        }
        let here = position(n) - p;
        if chained {
            sum += cross(previous, here);
        }
        previous = here;
        chained = true;
    }
    let len = length(sum);
    var n = vec3<f32>(0.0);
    if len > 0.0 {
        n = sum / len;
    }
    normals[3u * v] = n.x;
    normals[3u * v + 1u] = n.y;
    normals[3u * v + 2u] = n.z;
}
