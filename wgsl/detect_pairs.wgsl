// The exact face pass on the GPU, part two (after wgsl/detect_faces.wgsl built the grid): twin of
// `crossing_pairs` in src/detect/faces.rs and of the pair filtering in `Detector::finish_with`
// (src/detect/mod.rs). Per tested face, dispatched indirectly over the tested list: every tested
// face in the grid whose box overlaps its own is tested exactly; a crossing pair whose faces are
// not both in the rest's contact zone is counted, kept (up to pairs_capacity) and its six corners
// marked crossing and flagged. Pairs within the zone are the rest's contact and only counted.
// Where only the verdict is asked (`verdict_only`), the pass stops once one new pair is counted.

@group(0) @binding(0) var<uniform> params: FaceParams;
@group(0) @binding(1) var<storage, read> positions: array<f32>;
@group(0) @binding(2) var<storage, read> mesh: array<u32>;
@group(0) @binding(3) var<storage, read_write> region: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> state: array<atomic<u32>>;
@group(0) @binding(5) var<storage, read> heads: array<u32>;
@group(0) @binding(6) var<storage, read> lists: array<u32>;
@group(0) @binding(7) var<storage, read_write> pairs: array<vec2<u32>>;
@group(0) @binding(8) var<storage, read> boxes: array<vec4<f32>>;

fn face_in_rest_zone(f: u32) -> bool {
    return ((mesh[params.face_zone + (f >> 5u)] >> (f & 31u)) & 1u) != 0u;
}

fn mark(v: u32) {
    atomicOr(&region[v], REGION_FLAGGED | REGION_CROSSING);
}

fn record(f: u32, g: u32, fa: vec3<u32>, fb: vec3<u32>) {
    if face_in_rest_zone(f) && face_in_rest_zone(g) {
        atomicAdd(&state[STATE_REST_PAIRS], 1u);
        return;
    }
    let n = atomicAdd(&state[STATE_PAIRS], 1u);
    if n < params.pairs_capacity {
        pairs[n] = vec2<u32>(min(f, g), max(f, g));
    }
    mark(fa.x);
    mark(fa.y);
    mark(fa.z);
    mark(fb.x);
    mark(fb.y);
    mark(fb.z);
}

@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = invocation_index(wid, nwg, lid);
    if i >= atomicLoad(&state[STATE_TESTED]) || verdict_reached() {
        return;
    }
    let f = lists[params.face_count + i];
    let fa = face_corners(f);
    let fb_box = face_box(fa);
    let own_level = face_level(fb_box);
    let levels = atomicLoad(&state[STATE_LEVELS]);
    for (var level = own_level; level < GRID_LEVELS; level++) {
        if ((levels >> level) & 1u) == 0u {
            continue;
        }
        let cells = cells_meeting(fb_box, level);
        for (var x = cells.lo.x; x <= cells.hi.x; x++) {
            if verdict_reached() {
                return;
            }
            for (var y = cells.lo.y; y <= cells.hi.y; y++) {
                for (var z = cells.lo.z; z <= cells.hi.z; z++) {
                    let cell = vec3<i32>(x, y, z);
                    var entry = heads[cell_hash(cell, level)];
                    while entry != 0u {
                        let g = entry - 1u;
                        let link = lists[g];
                        entry = link & ~FACE_TESTED;
                        if (link & FACE_TESTED) == 0u || g == f || (level == own_level && g < f) {
                            continue;
                        }
                        let lo = boxes[2u * g];
                        let g_box = FaceBox(lo.xyz, boxes[2u * g + 1u].xyz);
                        if !homed_in(g_box, bitcast<u32>(lo.w), level, cell) {
                            continue;
                        }
                        if !boxes_overlap(fb_box, g_box) {
                            continue;
                        }
                        let gb = face_corners(g);
                        if faces_cross(fa, gb) {
                            record(f, g, fa, gb);
                        }
                    }
                }
            }
        }
    }
}
