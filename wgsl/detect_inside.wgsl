// On a closed mesh, the one ring around crossing faces tested for being inside the surface:
// twin of the ring test at the end of `Detector::finish_with` (src/detect/mod.rs), with
// `winding_number` of src/detect/faces.rs. A vertex pushed through a face of another part at
// mesh resolution can sit inside it with every face around it crossing only its own neighbours.
// Two phases (PHASE), dispatched indirectly (wgsl/detect_args.wgsl):
//
// 0. per vertex: not flagged, and sharing a face with a vertex of a crossing face: onto the ring
//    list (in `lists` after the next pointers and the tested faces);
// 1. one workgroup a ring vertex: the generalized winding number of the posed surface at it
//    (solid angles over 4π, van Oosterom–Strackee, the faces touching it left out), summed over
//    the faces by the workgroup's invocations; |w| > 1 flags it.

override PHASE: u32 = 0u;

@group(0) @binding(0) var<uniform> params: FaceParams;
@group(0) @binding(1) var<storage, read> positions: array<f32>;
@group(0) @binding(2) var<storage, read> mesh: array<u32>;
@group(0) @binding(3) var<storage, read> offsets: array<u32>;
@group(0) @binding(4) var<storage, read> ring: array<vec2<u32>>;
@group(0) @binding(5) var<storage, read_write> region: array<atomic<u32>>;
@group(0) @binding(6) var<storage, read_write> state: array<atomic<u32>>;
@group(0) @binding(7) var<storage, read_write> lists: array<u32>;

var<workgroup> partial: array<f32, WG_SIZE>;
var<workgroup> ring_count: u32;

fn is_crossing(v: u32) -> bool {
    return (atomicLoad(&region[v]) & REGION_CROSSING) != 0u;
}

@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let ring_start = 2u * params.face_count;
    if PHASE == 0u {
        let v = invocation_index(wid, nwg, lid);
        if v >= params.vertex_count || (atomicLoad(&region[v]) & REGION_FLAGGED) != 0u {
            return;
        }
        for (var k = offsets[v]; k < offsets[v + 1u]; k++) {
            let corners = ring[k];
            if is_crossing(corners.x) || is_crossing(corners.y) {
                lists[ring_start + atomicAdd(&state[STATE_RING], 1u)] = v;
                return;
            }
        }
        return;
    }
    // PHASE 1: workgroup `w` sums the winding number at ring vertex `w`.
    let w = wid.y * nwg.x + wid.x;
    if lid == 0u {
        ring_count = atomicLoad(&state[STATE_RING]);
    }
    if w >= workgroupUniformLoad(&ring_count) {
        return;
    }
    let v = lists[ring_start + w];
    let p = vertex_position(v);
    var total = 0.0;
    for (var f = lid; f < params.face_count; f += WG_SIZE) {
        let c = face_corners(f);
        if c.x == v || c.y == v || c.z == v {
            continue;
        }
        let a = vertex_position(c.x) - p;
        let b = vertex_position(c.y) - p;
        let d = vertex_position(c.z) - p;
        let la = length(a);
        let lb = length(b);
        let ld = length(d);
        let num = dot(a, cross(b, d));
        let den = la * lb * ld + dot(a, b) * ld + dot(b, d) * la + dot(d, a) * lb;
        total += 2.0 * atan2(num, den);
    }
    partial[lid] = total;
    workgroupBarrier();
    for (var half = WG_SIZE / 2u; half > 0u; half /= 2u) {
        if lid < half {
            partial[lid] += partial[lid + half];
        }
        workgroupBarrier();
    }
    if lid == 0u && abs(partial[0] / (4.0 * PI)) > 1.0 {
        atomicOr(&region[v], REGION_FLAGGED);
    }
}
