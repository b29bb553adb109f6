// Triangle–triangle crossing of two mesh faces, twin of `faces_cross` in src/detect/faces.rs
// (read its module docs for the rules): faces sharing an edge never count; faces sharing one
// vertex count only when an edge opposite it passes through the other face. f32 here, f64
// there, on the same f32 positions: they can differ only where a point lies within rounding of
// a face's plane or edge.
//
// Reads `positions` (3 f32 a vertex) and `mesh` (3 u32 a face from index 0), which the stage
// declares.

fn vertex_position(v: u32) -> vec3<f32> {
    return vec3<f32>(positions[3u * v], positions[3u * v + 1u], positions[3u * v + 2u]);
}

fn face_corners(f: u32) -> vec3<u32> {
    return vec3<u32>(mesh[3u * f], mesh[3u * f + 1u], mesh[3u * f + 2u]);
}

// `segment_crosses_triangle`: does segment p0–p1 pass through the interior of triangle abc?
fn segment_crosses(p0: vec3<f32>, p1: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> bool {
    let n = cross(b - a, c - a);
    let d0 = dot(n, p0 - a);
    let d1 = dot(n, p1 - a);
    if (d0 > 0.0 && d1 > 0.0) || (d0 < 0.0 && d1 < 0.0) || d0 == d1 {
        return false;
    }
    // Written as the CPU twin writes it: in exactly symmetric contacts (a point on an edge's
    // line) the same rounding gives the same zero.
    let x = p0 + (p1 - p0) * (d0 / (d0 - d1));
    let s0 = dot(cross(b - a, x - a), n);
    let s1 = dot(cross(c - b, x - b), n);
    let s2 = dot(cross(a - c, x - c), n);
    return (s0 > 0.0 && s1 > 0.0 && s2 > 0.0) || (s0 < 0.0 && s1 < 0.0 && s2 < 0.0);
}

// Any edge of triangle (a0, a1, a2) through triangle (b0, b1, b2)?
fn edges_cross(a0: vec3<f32>, a1: vec3<f32>, a2: vec3<f32>, b0: vec3<f32>, b1: vec3<f32>, b2: vec3<f32>) -> bool {
    return segment_crosses(a0, a1, b0, b1, b2) || segment_crosses(a1, a2, b0, b1, b2)
        || segment_crosses(a2, a0, b0, b1, b2);
}

// Corner k (0, 1, 2) of a triangle, without indexing a local array (which a software adapter
// keeps in memory).
fn corner(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>, k: u32) -> vec3<f32> {
    return select(select(c, b, k == 1u), a, k == 0u);
}

// `faces_cross`.
fn faces_cross(fa: vec3<u32>, fb: vec3<u32>) -> bool {
    var shared_count = 0u;
    var ia = 0u;
    var ib = 0u;
    for (var i = 0u; i < 3u; i++) {
        for (var j = 0u; j < 3u; j++) {
            if fa[i] == fb[j] {
                shared_count++;
                ia = i;
                ib = j;
            }
        }
    }
    // Faces sharing an edge never count: decided before a corner is loaded.
    if shared_count >= 2u {
        return false;
    }
    let a0 = vertex_position(fa.x);
    let a1 = vertex_position(fa.y);
    let a2 = vertex_position(fa.z);
    let b0 = vertex_position(fb.x);
    let b1 = vertex_position(fb.y);
    let b2 = vertex_position(fb.z);
    if shared_count == 0u {
        return edges_cross(a0, a1, a2, b0, b1, b2) || edges_cross(b0, b1, b2, a0, a1, a2);
    }
    return segment_crosses(corner(a0, a1, a2, (ia + 1u) % 3u), corner(a0, a1, a2, (ia + 2u) % 3u), b0, b1, b2)
        || segment_crosses(corner(b0, b1, b2, (ib + 1u) % 3u), corner(b0, b1, b2, (ib + 2u) % 3u), a0, a1, a2);
}

// `axis_ray_crossing`: the ray from p along sign·e_axis through the interior of triangle abc?
// +1 leaving through its front, −1 entering, 0 missing (or only touching an edge).
fn axis_ray_crossing(p: vec3<f32>, axis: u32, sign: f32, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> i32 {
    let u = (axis + 1u) % 3u;
    let w = (axis + 2u) % 3u;
    let qa = vec2<f32>(a[u] - p[u], a[w] - p[w]);
    let qb = vec2<f32>(b[u] - p[u], b[w] - p[w]);
    let qc = vec2<f32>(c[u] - p[u], c[w] - p[w]);
    let e0 = qa.x * qb.y - qa.y * qb.x;
    let e1 = qb.x * qc.y - qb.y * qc.x;
    let e2 = qc.x * qa.y - qc.y * qa.x;
    if !((e0 > 0.0 && e1 > 0.0 && e2 > 0.0) || (e0 < 0.0 && e1 < 0.0 && e2 < 0.0)) {
        return 0;
    }
    let at = (e1 * a[axis] + e2 * b[axis] + e0 * c[axis]) / (e0 + e1 + e2);
    if (at - p[axis]) * sign <= 0.0 {
        return 0;
    }
    let n = cross(b - a, c - a);
    if n[axis] * sign > 0.0 {
        return 1;
    }
    return -1;
}
