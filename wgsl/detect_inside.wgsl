// On a closed mesh, the one ring around the crossing faces, the pose's overlaps and the folds
// tested for being inside another part: twin of the inside test at the end of `Detector::finish_with`
// (src/detect/mod.rs), with `inside_other_part` of src/detect/faces.rs. A vertex pushed through a
// face of another part at mesh resolution can sit inside it with every face around it crossing
// only its own neighbours, and material a fold swallows lies inside next to the overlaps; an
// overlap the per-vertex test found is flagged only where this confirms it. Two phases (PHASE),
// dispatched indirectly (wgsl/detect_args.wgsl):
//
// 0. per vertex: not flagged, and marked itself or sharing a face with a marked vertex (a
//    vertex of a crossing face, a counted overlap, a fold): on the ring (REGION_RING), counted;
// 1. per vertex on the ring, in vertex order (an earlier list of the ring, in the order the
//    atomics gave, made a few decisions on lavapipe differ between identical runs): the signed
//    crossings of rays from it along an axis with the faces not touching it (`ray_count`). On
//    the first axis — the one its normal leans on most, then the others it leans on by
//    AXIS_LEAN — whose two counts differ by the vertex's own sheet once, the outward count plus
//    a half is its winding number; where none does (a folded surface around it) the solid
//    angles over every face decide, as on the CPU. |w| > 1 flags it. The rays' faces come from
//    the grid, which holds every face of a closed mesh (wgsl/detect_faces.wgsl): at each
//    occupied level the cells around the ray, 3 × 3 across, out to `params.far`.

override PHASE: u32 = 0u;

@group(0) @binding(0) var<uniform> params: FaceParams;
@group(0) @binding(1) var<storage, read> positions: array<f32>;
@group(0) @binding(2) var<storage, read> mesh: array<u32>;
@group(0) @binding(3) var<storage, read> offsets: array<u32>;
@group(0) @binding(4) var<storage, read> ring: array<vec2<u32>>;
@group(0) @binding(5) var<storage, read_write> region: array<atomic<u32>>;
@group(0) @binding(6) var<storage, read_write> state: array<atomic<u32>>;
@group(0) @binding(7) var<storage, read_write> lists: array<u32>;
@group(0) @binding(8) var<storage, read> heads: array<u32>;

fn is_marked(v: u32) -> bool {
    return (atomicLoad(&region[v]) & (REGION_CROSSING | REGION_OVERLAP | REGION_FOLD)) != 0u;
}

// Signed crossings of the ray from vertex v (at p) along sign·e_axis with the faces in the grid
// not touching v.
fn ray_count(v: u32, at: vec3<f32>, axis: u32, sign: f32) -> i32 {
    // Off the vertex across the axis (`RAY_SHIFT` in src/detect/faces.rs): on a regular mesh an
    // axis through a vertex runs through other vertices and edges exactly.
    var p = at;
    // (In mean edges: the cell is GRID_CELL of them.)
    let edge = params.cell / GRID_CELL;
    p[(axis + 1u) % 3u] += RAY_SHIFT_U * edge;
    p[(axis + 2u) % 3u] += RAY_SHIFT_W * edge;
    let levels = atomicLoad(&state[STATE_LEVELS]);
    var count = 0;
    var end = p;
    end[axis] = select(-params.far, params.far, sign > 0.0);
    for (var level = 0u; level < GRID_LEVELS; level++) {
        if ((levels >> level) & 1u) == 0u {
            continue;
        }
        // The ray as a (thin) box: the cells whose faces can meet it.
        let cells = cells_meeting(FaceBox(min(p, end), max(p, end)), level);
        for (var x = cells.lo.x; x <= cells.hi.x; x++) {
            for (var y = cells.lo.y; y <= cells.hi.y; y++) {
                for (var z = cells.lo.z; z <= cells.hi.z; z++) {
                    let cell = vec3<i32>(x, y, z);
                    var entry = heads[cell_hash(cell, level)];
                    while entry != 0u {
                        let g = entry - 1u;
                        entry = lists[g] & ~FACE_TESTED;
                        let c = face_corners(g);
                        if c.x == v || c.y == v || c.z == v {
                            continue;
                        }
                        let g_box = face_box(c);
                        if !homed_in(g_box, face_level(g_box), level, cell) {
                            continue;
                        }
                        count += axis_ray_crossing(
                            p,
                            axis,
                            sign,
                            vertex_position(c.x),
                            vertex_position(c.y),
                            vertex_position(c.z),
                        );
                    }
                }
            }
        }
    }
    return count;
}

// `winding_number`: the generalized winding number at p (solid angles over 4π, van
// Oosterom–Strackee), the faces touching v left out.
fn solid_angles(v: u32, p: vec3<f32>) -> f32 {
    var total = 0.0;
    for (var f = 0u; f < params.face_count; f++) {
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
    return total / (4.0 * PI);
}

@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = invocation_index(wid, nwg, lid);
    if PHASE == 0u {
        let v = i;
        if v >= params.vertex_count {
            return;
        }
        let own = atomicLoad(&region[v]);
        if (own & REGION_FLAGGED) != 0u {
            return;
        }
        if is_marked(v) {
            atomicAdd(&state[STATE_RING], 1u);
            atomicOr(&region[v], REGION_RING);
            return;
        }
        for (var k = offsets[v]; k < offsets[v + 1u]; k++) {
            let corners = ring[k];
            if is_marked(corners.x) || is_marked(corners.y) {
                atomicAdd(&state[STATE_RING], 1u);
                atomicOr(&region[v], REGION_RING);
                return;
            }
        }
        return;
    }
    // PHASE 1: vertex i, when it is on the ring (in vertex order: the result never depends on
    // which ring vertices share a SIMD group).
    let v = i;
    if v >= params.vertex_count || (atomicLoad(&region[v]) & REGION_RING) == 0u {
        return;
    }
    let p = vertex_position(v);
    var n = vec3<f32>(0.0);
    for (var k = offsets[v]; k < offsets[v + 1u]; k++) {
        let corners = ring[k];
        n += cross(vertex_position(corners.x) - p, vertex_position(corners.y) - p);
    }
    // `outward_axis`.
    let a = abs(n);
    var first = 2u;
    if a.x >= a.y && a.x >= a.z {
        first = 0u;
    } else if a.y >= a.z {
        first = 1u;
    }
    // Leaving its own part one way and entering it the other, the counts differ by its own
    // surface once: then the vertex lies on one sheet, the outward count plus a half is its
    // winding number, and |w| > 1 is inside. The outward axis first, then the others the normal
    // leans on by AXIS_LEAN at least; where none straddles one sheet (a folded surface around it) the solid angles over every face
    // decide.
    var decided = false;
    var inside = false;
    for (var k = 0u; k < 3u && !decided; k++) {
        let axis = (first + k) % 3u;
        if k > 0u && a[axis] < AXIS_LEAN * length(n) {
            continue;
        }
        let plus = ray_count(v, p, axis, 1.0);
        let minus = ray_count(v, p, axis, -1.0);
        if minus - plus == 1 {
            inside = plus >= 1 || plus <= -2;
            decided = true;
        } else if plus - minus == 1 {
            inside = minus >= 1 || minus <= -2;
            decided = true;
        }
    }
    if !decided {
        inside = abs(solid_angles(v, p)) > 1.0;
    }
    if inside {
        atomicOr(&region[v], REGION_FLAGGED);
        atomicAdd(&state[STATE_INSIDE], 1u);
    }
}
