// The region of a pose, per vertex: twin of `Detector::finish_with`'s flagged set before the
// exact pass (src/detect/mod.rs). Overlap flags at the rest's contact zone do not count (what
// the mesh does at rest is not the pose's); the flagged set is the counted overlaps grown by one
// face ring (`surface::dilate`; the winding criterion) or the overlaps themselves (the thesis
// criterion); with `exact: "candidates"` a vertex within one ring of a seed (a fold or a counted
// overlap) is marked near, and the faces touching a near vertex are the exact pass's candidates
// (`surface::candidate_faces`). Bit meanings: REGION_* in src/constants.rs.
//
// Three phases (PHASE): 0 counts the seeds and the raw overlaps (an atomic a vertex that has one:
// none on a clean pose); 1 writes the region, dispatched indirectly only when the pose has a
// seed (wgsl/detect_args.wgsl); 2 clears it, dispatched only when a pose without a seed follows
// one with. A run of clean poses costs a read of the flags a vertex. It reads the faces around each vertex the
// normals pass uses (`ring`, CSR by `offsets`: the other two corners of each face) and writes
// `region`, so no vertex reads what another writes.

override PHASE: u32 = 0u;

@group(0) @binding(0) var<uniform> params: FaceParams;
@group(0) @binding(1) var<storage, read> flags: array<u32>;
@group(0) @binding(2) var<storage, read> offsets: array<u32>;
@group(0) @binding(3) var<storage, read> ring: array<vec2<u32>>;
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

fn is_seed(v: u32) -> bool {
    return (flags[v] & FLAG_FOLD) != 0u || counted_overlap(v);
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
    let own = flags[v];
    let candidates = params.exact_mode == EXACT_CANDIDATES;
    var flagged = counted_overlap(v);
    var near = is_seed(v);
    let need_flagged = params.dilate == 1u;
    for (var k = offsets[v]; k < offsets[v + 1u]; k++) {
        let done_flagged = flagged || !need_flagged;
        let done_near = near || !candidates;
        if done_flagged && done_near {
            break;
        }
        let corners = ring[k];
        if !done_flagged {
            flagged = counted_overlap(corners.x) || counted_overlap(corners.y);
        }
        if !done_near {
            near = is_seed(corners.x) || is_seed(corners.y);
        }
    }
    var out = own & FLAG_FOLD;
    if flagged {
        out |= REGION_FLAGGED;
    }
    if near && candidates {
        out |= REGION_NEAR;
    }
    region[v] = out;
}
