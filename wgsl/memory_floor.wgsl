// The deform pass's memory traffic without its math, for benchmarks only
// (`GpuEngine::encode_memory_floor`): each vertex reads its 24-byte binding and writes 12 bytes
// of position, as the deform pass does. Its time is the floor lavapipe puts under any per-vertex
// pass of this shape; the deform stage is reported against it (BENCHMARKS.md).

@group(0) @binding(0) var<uniform> params: DeformParams;
@group(0) @binding(1) var<storage, read> bindings: array<vec2<u32>>;
@group(0) @binding(2) var<storage, read_write> deformed: array<f32>;

const WG_SIZE: u32 = 64u;

@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = per_vertex_index(wid, nwg, lid);
    if i >= params.vertex_count {
        return;
    }
    let b = load_binding(i);
    // Every field used, so none of the loads is dropped.
    deformed[3u * i] = b.u + b.t;
    deformed[3u * i + 1u] = b.v + bitcast<f32>(b.curve);
    deformed[3u * i + 2u] = b.w * b.weight;
}
