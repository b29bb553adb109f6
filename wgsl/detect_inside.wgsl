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
//    atomics gave, made a few decisions on lavapipe differ between identical runs): the winding
//    number at a point just off it, counted along a ray each way from there (the faces not
//    touching it through the grid, `ray_count`; its own by `own_faces_share`), less its own
//    faces' solid angles there: the other faces' winding number w at the vertex, however its
//    own faces fold around it. |w| > 1 flags it. The first axis whose two counts agree decides
//    (the one its normal leans on most first); where none does, the solid angles over every
//    face. The rays' faces come from the grid, which holds every face of a closed mesh
//    (wgsl/detect_faces.wgsl): at each occupied level the cells around the ray, 3 × 3 across,
//    out to `params.far`.

override PHASE: u32 = 0u;

@group(0) @binding(0) var<uniform> params: FaceParams;
@group(0) @binding(1) var<storage, read> positions: array<f32>;
@group(0) @binding(2) var<storage, read> mesh: array<u32>;
@group(0) @binding(3) var<storage, read> offsets: array<u32>;
// The faces around each vertex as fans (`layout::vertex_fans`): consecutive entries b, c are the
// face (v, b, c), FAN_BREAK between chains.
@group(0) @binding(4) var<storage, read> fans: array<u32>;
@group(0) @binding(5) var<storage, read_write> region: array<atomic<u32>>;
@group(0) @binding(6) var<storage, read_write> state: array<atomic<u32>>;
@group(0) @binding(7) var<storage, read_write> lists: array<u32>;
@group(0) @binding(8) var<storage, read> heads: array<u32>;

fn is_marked(v: u32) -> bool {
    return (atomicLoad(&region[v]) & (REGION_CROSSING | REGION_OVERLAP | REGION_FOLD)) != 0u;
}

// Where the rays of vertex v's test start, for rays along `axis`: off the vertex across the
// axis (`RAY_SHIFT` in src/detect/faces.rs) — on a regular mesh an axis through a vertex runs
// through other vertices and edges exactly.
fn ray_start(at: vec3<f32>, axis: u32) -> vec3<f32> {
    var p = at;
    // (In mean edges: the cell is GRID_CELL of them.)
    let edge = params.cell / GRID_CELL;
    p[(axis + 1u) % 3u] += RAY_SHIFT_U * edge;
    p[(axis + 2u) % 3u] += RAY_SHIFT_W * edge;
    return p;
}

// Signed crossings of the ray from p along sign·e_axis with the faces in the grid not touching
// vertex v.
fn ray_count(v: u32, p: vec3<f32>, axis: u32, sign: f32) -> i32 {
    let levels = atomicLoad(&state[STATE_LEVELS]);
    var count = 0;
    var end = p;
    // To the side of the box that holds every posed vertex: past it no face can meet the ray.
    let lo = vec3<f32>(params.reach_lo_x, params.reach_lo_y, params.reach_lo_z);
    let hi = vec3<f32>(params.reach_hi_x, params.reach_hi_y, params.reach_hi_z);
    end[axis] = select(min(lo[axis], p[axis]), max(hi[axis], p[axis]), sign > 0.0);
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

// `own_faces_share`: over the faces around vertex v (its ring, v first), the signed crossings of
// the rays from p along +axis (x) and −axis (y) with them, and their solid angles at p over 4π
// (z); which side of a face p lies on is read once, off the signed volume both use.
struct OwnShare {
    plus: i32,
    minus: i32,
    angles: f32,
}

fn own_faces_share(v: u32, p: vec3<f32>, axis: u32) -> OwnShare {
    var share = OwnShare(0, 0, 0.0);
    let at = vertex_position(v);
    for (var k = offsets[v]; k + 1u < offsets[v + 1u]; k++) {
        let corners = vec2<u32>(fans[k], fans[k + 1u]);
        if corners.x == FAN_BREAK || corners.y == FAN_BREAK {
            continue;
        }
        let b = vertex_position(corners.x);
        let c = vertex_position(corners.y);
        let angle = solid_angle(p, at, b, c);
        share.angles += angle.x;
        let facing = projected_facing(p, axis, at, b, c);
        // The plane is met at (volume / the normal's component along the axis) along +axis.
        let value = select(-1, 1, facing > 0.0);
        if angle.y * facing > 0.0 {
            share.plus += value;
        } else if angle.y * facing < 0.0 {
            share.minus -= value;
        }
    }
    return share;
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
        total += solid_angle(p, vertex_position(c.x), vertex_position(c.y), vertex_position(c.z)).x;
    }
    return total;
}

@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = invocation_index(wid, nwg, lid);
    if verdict_reached() {
        return;
    }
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
            let u = fans[k];
            if u != FAN_BREAK && is_marked(u) {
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
    for (var k = offsets[v]; k + 1u < offsets[v + 1u]; k++) {
        let corners = vec2<u32>(fans[k], fans[k + 1u]);
        if corners.x != FAN_BREAK && corners.y != FAN_BREAK {
            n += cross(vertex_position(corners.x) - p, vertex_position(corners.y) - p);
        }
    }
    // `outward_axis`.
    let a = abs(n);
    var first = 2u;
    if a.x >= a.y && a.x >= a.z {
        first = 0u;
    } else if a.y >= a.z {
        first = 1u;
    }
    // The winding number at a point p just off the vertex is the signed count of the faces a
    // ray from p crosses, along +axis and −axis alike (the two differing: a ray grazed an edge,
    // try the next axis); less its own faces' solid angles at p it is w, the other faces'
    // winding number at the vertex, and |w| > 1 is inside. Where no axis gives one count, the
    // solid angles over every face decide.
    var decided = false;
    var inside = false;
    for (var k = 0u; k < 3u && !decided; k++) {
        let axis = (first + k) % 3u;
        let q = ray_start(p, axis);
        let own = own_faces_share(v, q, axis);
        let plus = ray_count(v, q, axis, 1.0) + own.plus;
        let minus = ray_count(v, q, axis, -1.0) + own.minus;
        if plus == minus {
            inside = abs(f32(plus) - own.angles) > 1.0;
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
