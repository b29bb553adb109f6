// The deform pass's memory traffic without its math, for benchmarks only
// (`GpuEngine::encode_memory_floor`): each invocation reads four vertices' bindings and writes
// their positions, as the deform pass does. Its time is the floor lavapipe puts under any pass
// of this shape; the deform stage is reported against it (BENCHMARKS.md).

@group(0) @binding(0) var<uniform> params: DeformParams;
@group(0) @binding(1) var<storage, read> bindings: array<vec4<u32>>;
@group(0) @binding(2) var<storage, read_write> deformed: array<vec4<f32>>;


@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let q = invocation_index(wid, nwg, lid);
    if 4u * q >= params.vertex_count {
        return;
    }
    let v = load_quad(q);
    store_quad(q, fields(v.b0), fields(v.b1), fields(v.b2), fields(v.b3));
}

// Every field of the binding used, so none of the loads is dropped.
fn fields(b: Binding) -> vec3<f32> {
    return vec3<f32>(b.u + b.t, b.v + bitcast<f32>(b.curve), b.w * b.weight);
}
