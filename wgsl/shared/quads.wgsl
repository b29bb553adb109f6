// Four consecutive vertices per invocation, for the full-mesh per-vertex passes (deform and its
// memory floor). Lavapipe loads and stores storage memory lane by lane, one loop per load or
// store instruction, whatever its width: four vertices' 96 bytes of bindings are six `vec4`
// loads (one vertex alone: three 8-byte pairs, or six scalars as a struct), their 48 bytes of
// positions three `vec4` stores (alone: three scalar stores). That halved the memory floor
// (14.3 → 7.1 ms on 1 M vertices). Buffers are padded to whole quads (`GpuEngine`). Expects the
// including stage to declare `bindings: array<vec4<u32>>` over the bindings buffer.

struct Quad {
    b0: Binding,
    b1: Binding,
    b2: Binding,
    b3: Binding,
}

fn load_quad(q: u32) -> Quad {
    let a = bindings[6u * q];
    let b = bindings[6u * q + 1u];
    let c = bindings[6u * q + 2u];
    let d = bindings[6u * q + 3u];
    let e = bindings[6u * q + 4u];
    let f = bindings[6u * q + 5u];
    return Quad(
        Binding(a.x, bitcast<f32>(a.y), bitcast<f32>(a.z), bitcast<f32>(a.w), bitcast<f32>(b.x), bitcast<f32>(b.y)),
        Binding(b.z, bitcast<f32>(b.w), bitcast<f32>(c.x), bitcast<f32>(c.y), bitcast<f32>(c.z), bitcast<f32>(c.w)),
        Binding(d.x, bitcast<f32>(d.y), bitcast<f32>(d.z), bitcast<f32>(d.w), bitcast<f32>(e.x), bitcast<f32>(e.y)),
        Binding(e.z, bitcast<f32>(e.w), bitcast<f32>(f.x), bitcast<f32>(f.y), bitcast<f32>(f.z), bitcast<f32>(f.w)),
    );
}

// The compact binding (`COMPACT_BINDINGS` in deform.wgsl): t, u, v as three f32 a vertex, four
// vertices in three `vec4`s, the curve the chunk's one (in the parameters), w = 0 and weight 1
// (vertices past an end or in an influence zone are the listed pass's). Half the bytes.
fn load_quad_compact(q: u32, curve: u32) -> Quad {
    let a = bitcast<vec4<f32>>(bindings[3u * q]);
    let b = bitcast<vec4<f32>>(bindings[3u * q + 1u]);
    let c = bitcast<vec4<f32>>(bindings[3u * q + 2u]);
    return Quad(
        Binding(curve, a.x, a.y, a.z, 0.0, 1.0),
        Binding(curve, a.w, b.x, b.y, 0.0, 1.0),
        Binding(curve, b.z, b.w, c.x, 0.0, 1.0),
        Binding(curve, c.y, c.z, c.w, 0.0, 1.0),
    );
}

// Four positions, tightly packed (12 bytes each), as the three `vec4`s they fill.
fn store_quad(q: u32, p0: vec3<f32>, p1: vec3<f32>, p2: vec3<f32>, p3: vec3<f32>) {
    deformed[3u * q] = vec4<f32>(p0, p1.x);
    deformed[3u * q + 1u] = vec4<f32>(p1.yz, p2.xy);
    deformed[3u * q + 2u] = vec4<f32>(p2.z, p3);
}
