// The exact face pass on the GPU, part one: the hashed grid of the faces (wgsl/shared/
// face_grid.wgsl), built per pose; part two, the pairs, is wgsl/detect_pairs.wgsl (a stage of its
// own, so it reads the grid as plain memory). Dispatched indirectly (wgsl/detect_args.wgsl), in
// phases (PHASE):
//
// 0. clear the grid's bucket heads;
// 1. per face: tested when `exact: "all"`, or when a corner is near a seed (REGION_NEAR); a
//    tested face joins the tested list, and joins its cell's chain (`lists[f]` = the next face
//    + 1, FACE_TESTED set when tested) — on a closed mesh every face joins, for the inside test;
//
// `lists`: the chains' next pointers (one a face), then the tested faces (in the order they
// joined).

override PHASE: u32 = 0u;

@group(0) @binding(0) var<uniform> params: FaceParams;
@group(0) @binding(1) var<storage, read> positions: array<f32>;
@group(0) @binding(2) var<storage, read> mesh: array<u32>;
@group(0) @binding(3) var<storage, read_write> region: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> state: array<atomic<u32>>;
@group(0) @binding(5) var<storage, read_write> heads: array<atomic<u32>>;
@group(0) @binding(6) var<storage, read_write> lists: array<u32>;
// Each inserted face's box, written at insertion: lo and its level's bits, then hi (what a chain
// entry is checked against, instead of its three corners).
@group(0) @binding(7) var<storage, read_write> boxes: array<vec4<f32>>;

fn is_near(v: u32) -> bool {
    return (atomicLoad(&region[v]) & REGION_NEAR) != 0u;
}

@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = invocation_index(wid, nwg, lid);
    if PHASE == 0u {
        if i <= params.heads_mask {
            atomicStore(&heads[i], 0u);
        }
        return;
    }
    if PHASE == 1u {
        if i >= params.face_count {
            return;
        }
        let f = face_corners(i);
        let tested = params.exact_mode == EXACT_ALL || is_near(f.x) || is_near(f.y) || is_near(f.z);
        // A closed mesh's grid holds every face: the inside test casts rays through it.
        if !tested && params.closed == 0u {
            return;
        }
        if tested {
            let slot = atomicAdd(&state[STATE_TESTED], 1u);
            lists[params.face_count + slot] = i;
        }
        let b = face_box(f);
        let level = face_level(b);
        boxes[2u * i] = vec4<f32>(b.lo, bitcast<f32>(level));
        boxes[2u * i + 1u] = vec4<f32>(b.hi, 0.0);
        atomicOr(&state[STATE_LEVELS], 1u << level);
        let next = atomicExchange(&heads[cell_hash(home_cell(b, level), level)], i + 1u);
        lists[i] = next | select(0u, FACE_TESTED, tested);
        return;
    }
}
