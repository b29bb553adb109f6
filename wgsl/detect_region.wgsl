// The region of a pose, per vertex: twin of `Detector::seeds` and the start of
// `Detector::finish_with` (src/detect/mod.rs). Overlap flags at the rest's contact zone do not
// count (what the mesh does at rest is not the pose's), nor near flags of vertices near at rest.
// Under the winding criterion a counted overlap is marked (REGION_OVERLAP) for the inside test to
// confirm, and the exact passes flag; under the thesis criterion the flagged set is the counted
// overlaps themselves. With `exact: "candidates"` a vertex within one ring of a seed (a fold, a
// counted overlap, a near vertex) is marked near, and the faces touching a near vertex are the
// exact pass's candidates (`surface::candidate_faces`). Bit meanings: REGION_* in
// src/constants.rs.
//
// Three phases (PHASE): 0 counts the seeds and the raw overlaps (an atomic a vertex that has one:
// none on a clean pose); 1 writes the region, dispatched indirectly only when the pose has a
// seed (wgsl/detect_args.wgsl); 2 clears it, dispatched only when a pose without a seed follows
// one with. A run of clean poses costs a read of the flags a vertex. It reads the neighbours of
// each vertex in the fans the normals pass uses (`fans`, CSR by `offsets`: chains of the other
// corners of its faces, `layout::vertex_fans`; the welded faces' own fans where a seam splits
// vertices) and writes `region`, so no vertex reads what another writes.

override PHASE: u32 = 0u;

@group(0) @binding(0) var<uniform> params: FaceParams;
@group(0) @binding(1) var<storage, read> flags: array<u32>;
@group(0) @binding(2) var<storage, read> offsets: array<u32>;
@group(0) @binding(3) var<storage, read> fans: array<u32>;
@group(0) @binding(4) var<storage, read> mesh: array<u32>;
@group(0) @binding(5) var<storage, read_write> state: array<atomic<u32>>;
@group(0) @binding(6) var<storage, read_write> region: array<u32>;
// The same flags as whole quads (the buffer holds whole quads: `wgsl/shared/quads.wgsl`), for the
// seed count's one load an invocation.
@group(0) @binding(7) var<storage, read> flag_quads: array<vec4<u32>>;

fn in_rest_zone(v: u32) -> bool {
    return ((mesh[params.vertex_zone + (v >> 5u)] >> (v & 31u)) & 1u) != 0u;
}

// An overlap the pose makes (not one of the rest's contact zone).
fn counted_overlap(v: u32) -> bool {
    return (flags[v] & FLAG_OVERLAP) != 0u && !in_rest_zone(v);
}

fn near_at_rest(v: u32) -> bool {
    return ((mesh[params.near_zone + (v >> 5u)] >> (v & 31u)) & 1u) != 0u;
}

fn is_seed(v: u32) -> bool {
    let f = flags[v];
    return (f & FLAG_FOLD) != 0u || counted_overlap(v) || ((f & FLAG_NEAR) != 0u && !near_at_rest(v));
}

@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let v = invocation_index(wid, nwg, lid);
    if PHASE == 0u {
        // A quad of vertices an invocation, one load; only a vertex that has something adds (no
        // barrier: a clean pose does no atomics).
        if 4u * v >= params.vertex_count || all(flag_quads[v] == vec4<u32>(0u)) {
            return;
        }
        for (var j = 4u * v; j < min(4u * v + 4u, params.vertex_count); j++) {
            if is_seed(j) {
                atomicAdd(&state[STATE_SEEDS], 1u);
            }
            if (flags[j] & FLAG_OVERLAP) != 0u {
                atomicAdd(&state[STATE_OVERLAPS], 1u);
            }
            if counted_overlap(j) {
                atomicAdd(&state[STATE_COUNTED], 1u);
            }
        }
        return;
    }
    if PHASE == 2u {
        // A pose without a seed after one with: the region cleared (four vertices an invocation).
        for (var j = 4u * v; j < min(4u * v + 4u, params.vertex_count); j++) {
            region[j] = 0u;
        }
        return;
    }
    if v >= params.vertex_count {
        return;
    }
    let candidates = params.exact_mode == EXACT_CANDIDATES;
    var near = is_seed(v);
    for (var k = offsets[v]; k < offsets[v + 1u] && candidates && !near; k++) {
        let u = fans[k];
        near = u != FAN_BREAK && is_seed(u);
    }
    var out = flags[v] & FLAG_FOLD;
    if counted_overlap(v) {
        out |= select(REGION_FLAGGED, REGION_OVERLAP, params.winding == 1u);
    }
    if near && candidates {
        out |= REGION_NEAR;
    }
    region[v] = out;
}
