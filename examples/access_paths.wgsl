// What the deform pass's memory traffic costs through each of the paths WGSL offers, with no
// math (`examples/access_paths.rs`). Each invocation moves one quad's worth: six 16-byte reads
// (four vertices' bindings) and three 16-byte writes (their positions).

struct Params {
    quads: u32,
    // log2 of the texture width, in texels.
    width_log2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> words: array<vec4<u32>>;
@group(0) @binding(2) var texels: texture_2d<u32>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;
@group(0) @binding(4) var out_texels: texture_storage_2d<rgba32float, write>;

fn texel(i: u32) -> vec2<u32> {
    return vec2<u32>(i & ((1u << params.width_log2) - 1u), i >> params.width_log2);
}

fn quad(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wid.y * nwg.x + wid.x) * 64u + lid;
}

// The three positions written from what was read (so no read is dropped).
fn store(q: u32, sum: vec4<u32>) {
    let f = bitcast<vec4<f32>>(sum);
    out[3u * q] = f;
    out[3u * q + 1u] = f.yzwx;
    out[3u * q + 2u] = f.zwxy;
}

@compute @workgroup_size(64)
fn storage_reads(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let q = quad(wid, nwg, lid);
    if q >= params.quads {
        return;
    }
    var sum = vec4<u32>(0u);
    for (var i = 0u; i < 6u; i++) {
        sum += words[6u * q + i];
    }
    store(q, sum);
}

// A compact binding (t, u, v as f32: 12 bytes a vertex, the curve per chunk range, w and the
// influence weight only for the few vertices that have them): three 16-byte reads a quad.
@compute @workgroup_size(64)
fn compact_reads(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let q = quad(wid, nwg, lid);
    if q >= params.quads {
        return;
    }
    var sum = vec4<u32>(0u);
    for (var i = 0u; i < 3u; i++) {
        sum += words[3u * q + i];
    }
    store(q, sum);
}

@compute @workgroup_size(64)
fn texture_reads(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let q = quad(wid, nwg, lid);
    if q >= params.quads {
        return;
    }
    var sum = vec4<u32>(0u);
    for (var i = 0u; i < 6u; i++) {
        sum += textureLoad(texels, texel(6u * q + i), 0);
    }
    store(q, sum);
}

@compute @workgroup_size(64)
fn storage_writes(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let q = quad(wid, nwg, lid);
    if q >= params.quads {
        return;
    }
    store(q, vec4<u32>(q));
}

@compute @workgroup_size(64)
fn texture_writes(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let q = quad(wid, nwg, lid);
    if q >= params.quads {
        return;
    }
    let f = vec4<f32>(f32(q));
    textureStore(out_texels, texel(3u * q), f);
    textureStore(out_texels, texel(3u * q + 1u), f.yzwx);
    textureStore(out_texels, texel(3u * q + 2u), f.zwxy);
}
