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

// `across`: twice the signed areas p's projection along `axis` makes with each edge of abc.
fn across(p: vec3<f32>, axis: u32, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec3<f32> {
    let u = (axis + 1u) % 3u;
    let w = (axis + 2u) % 3u;
    let qa = vec2<f32>(a[u] - p[u], a[w] - p[w]);
    let qb = vec2<f32>(b[u] - p[u], b[w] - p[w]);
    let qc = vec2<f32>(c[u] - p[u], c[w] - p[w]);
    return vec3<f32>(qa.x * qb.y - qa.y * qb.x, qb.x * qc.y - qb.y * qc.x, qc.x * qa.y - qc.y * qa.x);
}

// `hit_sign`: 1 or −1 (the sign of the face normal along the axis) where p's projection lies
// strictly inside abc's, else 0.
fn projected_facing(p: vec3<f32>, axis: u32, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> f32 {
    let e = across(p, axis, a, b, c);
    if e.x > 0.0 && e.y > 0.0 && e.z > 0.0 {
        return 1.0;
    }
    if e.x < 0.0 && e.y < 0.0 && e.z < 0.0 {
        return -1.0;
    }
    return 0.0;
}

// `axis_ray_crossing`: the ray from p along sign·e_axis through the interior of triangle abc?
// +1 leaving through its front, −1 entering, 0 missing (strict at edges).
fn axis_ray_crossing(p: vec3<f32>, axis: u32, sign: f32, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> i32 {
    let facing = projected_facing(p, axis, a, b, c);
    if facing == 0.0 {
        return 0;
    }
    let e = across(p, axis, a, b, c);
    let at = (e.y * a[axis] + e.z * b[axis] + e.x * c[axis]) / (e.x + e.y + e.z);
    if (at - p[axis]) * sign <= 0.0 {
        return 0;
    }
    return select(-1, 1, facing * sign > 0.0);
}

// `solid_angle`: triangle abc's solid angle at p over 4π (van Oosterom–Strackee), and the
// signed volume it is the angle of (positive where p lies behind the face).
fn solid_angle(p: vec3<f32>, a0: vec3<f32>, b0: vec3<f32>, c0: vec3<f32>) -> vec2<f32> {
    let a = a0 - p;
    let b = b0 - p;
    let c = c0 - p;
    let la = length(a);
    let lb = length(b);
    let lc = length(c);
    let volume = dot(a, cross(b, c));
    let den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
    return vec2<f32>(2.0 * atan2(volume, den) / (4.0 * PI), volume);
}
