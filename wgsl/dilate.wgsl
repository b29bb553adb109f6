// Dilation of the overlap flags by one face ring, on the GPU: twin of `surface::dilate` in
// src/detect/surface.rs (without the rest's contact zone, which only the CPU finish knows). A
// vertex's region is the fold bit of its flags, and the overlap bit where it or any vertex of a
// face around it overlaps: what the viewer draws live. It reads `flags` (written by the deform
// and overlap passes) and the faces around each vertex the normals pass uses (`ring`, CSR by
// `offsets`), and writes `region`, so no vertex reads what another writes.

@group(0) @binding(0) var<uniform> params: NormalsParams;
@group(0) @binding(1) var<storage, read> flags: array<u32>;
@group(0) @binding(2) var<storage, read> offsets: array<u32>;
@group(0) @binding(3) var<storage, read> ring: array<vec2<u32>>;
@group(0) @binding(4) var<storage, read_write> region: array<u32>;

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
    let own = flags[v];
    var overlap = own & FLAG_OVERLAP;
    for (var k = offsets[v]; k < offsets[v + 1u] && overlap == 0u; k++) {
        let corners = ring[k];
        overlap = (flags[corners.x] | flags[corners.y]) & FLAG_OVERLAP;
    }
    region[v] = (own & FLAG_FOLD) | overlap;
}
