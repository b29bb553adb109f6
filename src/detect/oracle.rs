//! The exact self-intersection oracle that scores the fast detector (docs/design.md §6): slow, exact,
//! independent of curves and frames — it sees only the posed triangles.
//!
//! A vertex truly lies in a self-intersecting region when
//! - it is a vertex of a face that crosses another face, faces sharing an edge never counting and
//!   faces sharing a vertex only when they cross past it, or
//! - the mesh is closed (every edge shared by exactly two faces) and the vertex lies inside the
//!   surface's other parts: its generalized winding number, over the faces not touching it, is
//!   above 1 in magnitude (a surface point sees about ½ of its own shell; inside another part,
//!   about 1½; both negative on a mesh whose faces all point inwards, so the test is
//!   orientation-free for any consistently oriented closed mesh).

//!
//! The face test is the oracle's own, not the detector's: Möller's interval test (1997) — each
//! triangle's vertices against the other's plane, then the two triangles' intervals on the line
//! where the planes meet — where the detector ([`super::faces`]) tests each edge against the
//! other triangle; and the candidate pairs come from a sweep over the faces' x extents, not the
//! detector's BVH. A bug in either formulation shows as a disagreement, which
//! `tests/detect_global.rs` counts on random triangles.

use glam::DVec3;
use rayon::prelude::*;

use super::faces;

/// Relative size below which a signed distance, an interval overlap or a cross product counts as
/// zero in [`triangles_cross`] (to the triangles' own scale).
const EPS: f64 = 1e-12;

/// Do triangles `a` and `b` cross (Möller's interval test)? `shared` is how many vertices they
/// share (0, 1 or 2, by index, as a mesh's faces do): sharing an edge never counts; sharing one
/// vertex counts only when the segment in which they meet has length beyond that vertex. Touching
/// (a vertex on the other's plane with no overlap, coplanar triangles) is not crossing.
#[must_use]
pub fn triangles_cross(a: &[DVec3; 3], b: &[DVec3; 3], shared: usize) -> bool {
    if shared >= 2 {
        return false;
    }
    let scale = a.iter().chain(b).fold(0.0f64, |m, p| m.max(p.abs().max_element())).max(1e-300);
    // Both triangles' planes; a degenerate triangle crosses nothing.
    let (na, nb) = ((a[1] - a[0]).cross(a[2] - a[0]), (b[1] - b[0]).cross(b[2] - b[0]));
    let size = |n: DVec3, t: &[DVec3; 3]| {
        let e = (t[1] - t[0]).length().max((t[2] - t[0]).length()).max((t[2] - t[1]).length());
        n.length() > EPS * e * e
    };
    if !size(na, a) || !size(nb, b) {
        return false;
    }
    let (ua, ub) = (na.normalize(), nb.normalize());
    let da: [f64; 3] = b.map(|p| ua.dot(p - a[0]));
    let db: [f64; 3] = a.map(|p| ub.dot(p - b[0]));
    let zero = EPS * scale;
    let flat = |d: &[f64; 3]| d.map(|x| if x.abs() <= zero { 0.0 } else { x });
    let (da, db) = (flat(&da), flat(&db));
    // Each must have vertices strictly on both sides of the other's plane: one that only
    // reaches it (vertices on it, the rest to one side) touches it, and touching is not crossing.
    let straddles = |d: &[f64; 3]| d.iter().any(|&x| x > 0.0) && d.iter().any(|&x| x < 0.0);
    if !straddles(&da) || !straddles(&db) {
        return false;
    }
    // The line where the planes meet, and each triangle's interval on it. Where the planes are
    // nearly parallel that line is ill-determined (a flat fan's neighbours, a nearly flat patch
    // bent by rounding): there the triangles cross only if they also overlap seen along the
    // normal, interiors against interiors.
    let direction = ua.cross(ub);
    if direction.length() <= NEAR_PARALLEL {
        return overlap_along(a, b, ua + if ua.dot(ub) < 0.0 { -ub } else { ub });
    }
    let (Some(ia), Some(ib)) = (interval(a, &db, direction), interval(b, &da, direction)) else { return false };
    let overlap = ia.1.min(ib.1) - ia.0.max(ib.0);
    let extent = (ia.1 - ia.0).max(ib.1 - ib.0).max(scale * EPS);
    if shared == 1 {
        // They meet at the shared vertex in any case: a crossing is a meeting segment of length.
        return overlap > 1e-9 * extent;
    }
    overlap > EPS * extent
}

/// Below this sine of the angle between the two planes, [`triangles_cross`] takes them as
/// parallel for its line of intersection (1e-3: the line's position then carries errors of 10³
/// times the coordinates' rounding, more than the triangles' sizes can absorb).
const NEAR_PARALLEL: f64 = 1e-3;

/// Whether triangles `a` and `b`, seen along `normal` (projected onto the plane across it), overlap
/// interior to interior: no separating axis among the six edge normals, with an overlap beyond
/// touching on every one (a shared vertex or edge alone is not an overlap).
fn overlap_along(a: &[DVec3; 3], b: &[DVec3; 3], normal: DVec3) -> bool {
    let n = normal.normalize_or_zero();
    if n == DVec3::ZERO {
        return false;
    }
    let (u, v) = n.any_orthonormal_pair();
    let flat = |t: &[DVec3; 3]| t.map(|p| glam::DVec2::new(u.dot(p), v.dot(p)));
    let (pa, pb) = (flat(a), flat(b));
    let extent = pa.iter().chain(&pb).fold(0.0f64, |m, p| m.max(p.abs().max_element())).max(1e-300);
    for t in [&pa, &pb] {
        for i in 0..3 {
            let e = t[(i + 1) % 3] - t[i];
            let axis = glam::DVec2::new(-e.y, e.x);
            let range = |q: &[glam::DVec2; 3]| {
                q.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(axis.dot(*p)), hi.max(axis.dot(*p)))
                })
            };
            let ((alo, ahi), (blo, bhi)) = (range(&pa), range(&pb));
            if ahi.min(bhi) - alo.max(blo) <= 1e-9 * extent * axis.length() {
                return false;
            }
        }
    }
    true
}

/// Triangle `t`'s interval on the line with `direction` through the plane of the other triangle,
/// given its vertices' signed distances `d` to that plane (not all of one sign, not all zero):
/// the points where its edges cross the plane (vertices on it included), projected on the line.
fn interval(t: &[DVec3; 3], d: &[f64; 3], direction: DVec3) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut take = |p: DVec3| {
        let x = direction.dot(p);
        lo = lo.min(x);
        hi = hi.max(x);
    };
    for i in 0..3 {
        let j = (i + 1) % 3;
        if d[i] == 0.0 {
            take(t[i]);
        }
        if (d[i] > 0.0 && d[j] < 0.0) || (d[i] < 0.0 && d[j] > 0.0) {
            take(t[i] + (t[j] - t[i]) * (d[i] / (d[i] - d[j])));
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Every crossing pair of faces of the mesh by [`triangles_cross`], each once as (lower, higher):
/// faces sorted by their x extent and swept, pairs whose boxes overlap tested.
#[must_use]
pub fn crossing_pairs(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let tri = |f: usize| triangles[f].map(|v| positions[v as usize]);
    let boxes: Vec<(DVec3, DVec3)> = (0..triangles.len())
        .map(|f| {
            let t = tri(f);
            (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]))
        })
        .collect();
    let mut order: Vec<usize> = (0..triangles.len()).collect();
    order.sort_by(|&i, &j| boxes[i].0.x.total_cmp(&boxes[j].0.x));
    let mut pairs: Vec<(u32, u32)> = (0..order.len())
        .into_par_iter()
        .flat_map_iter(|k| {
            let f = order[k];
            let (lo, hi) = boxes[f];
            let mut found = Vec::new();
            for &g in &order[k + 1..] {
                let (glo, ghi) = boxes[g];
                if glo.x > hi.x {
                    break;
                }
                if glo.y > hi.y || ghi.y < lo.y || glo.z > hi.z || ghi.z < lo.z {
                    continue;
                }
                let shared = triangles[f].iter().filter(|v| triangles[g].contains(v)).count();
                if triangles_cross(&tri(f), &tri(g), shared) {
                    found.push((f.min(g) as u32, f.max(g) as u32));
                }
            }
            found
        })
        .collect();
    pairs.sort_unstable();
    pairs
}

/// What the oracle found.
#[derive(Clone, Debug, PartialEq)]
pub struct Truth {
    /// Sorted vertices in self-intersecting regions.
    pub vertices: Vec<u32>,
    /// Crossing face pairs.
    pub crossing_pairs: usize,
    /// Vertices inside another part (closed meshes only).
    pub inside: usize,
    /// Whether the mesh is closed (and the inside test ran).
    pub closed: bool,
}

/// Whether every edge of the mesh is shared by exactly two faces.
#[must_use]
pub fn is_closed(triangles: &[[u32; 3]]) -> bool {
    let mut edges: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|f| (0..3).map(move |e| (f[e].min(f[(e + 1) % 3]), f[e].max(f[(e + 1) % 3]))))
        .collect();
    edges.sort_unstable();
    let mut i = 0;
    while i < edges.len() {
        let mut j = i;
        while j < edges.len() && edges[j] == edges[i] {
            j += 1;
        }
        if j - i != 2 {
            return false;
        }
        i = j;
    }
    !triangles.is_empty()
}

/// Labels every vertex of a posed mesh.
#[must_use]
pub fn truth(positions: &[DVec3], triangles: &[[u32; 3]]) -> Truth {
    let pairs = crossing_pairs(positions, triangles);
    let mut marked = vec![false; positions.len()];
    for &(a, b) in &pairs {
        for f in [a, b] {
            for &v in &triangles[f as usize] {
                marked[v as usize] = true;
            }
        }
    }
    let closed = is_closed(triangles);
    let mut inside = 0;
    if closed {
        let used: Vec<bool> = {
            let mut u = vec![false; positions.len()];
            triangles.iter().flatten().for_each(|&v| u[v as usize] = true);
            u
        };
        let within: Vec<bool> = (0..positions.len())
            .into_par_iter()
            .map(|i| used[i] && faces::winding_number(positions, triangles, positions[i], i as u32).abs() > 1.0)
            .collect();
        for (m, &w) in marked.iter_mut().zip(&within) {
            if w {
                inside += 1;
                *m = true;
            }
        }
    }
    let vertices = (0..positions.len() as u32).filter(|&i| marked[i as usize]).collect();
    Truth { vertices, crossing_pairs: pairs.len(), inside, closed }
}

/// Precision and recall of `flagged` against `truth` (1 where the denominator is empty).
#[must_use]
pub fn score(flagged: &[u32], truth: &[u32]) -> (f64, f64) {
    let hits = flagged.iter().filter(|v| truth.binary_search(v).is_ok()).count() as f64;
    let precision = if flagged.is_empty() { 1.0 } else { hits / flagged.len() as f64 };
    let recall = if truth.is_empty() { 1.0 } else { hits / truth.len() as f64 };
    (precision, recall)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    #[test]
    fn the_generated_closed_meshes_point_outwards_and_the_inside_test_ignores_orientation() {
        let torus = shapes::torus(2.0, 0.4, 64, 12);
        let tube = shapes::tube(0.0, 3.0, 0.4, 30, 12);
        let w = |m: &crate::mesh::Mesh, p: DVec3| faces::winding_number(&m.positions, &m.triangles, p, u32::MAX);
        assert!((w(&torus, DVec3::new(2.0, 0.0, 0.0)) - 1.0).abs() < 1e-6);
        assert!((w(&tube, DVec3::new(1.5, 0.0, 0.0)) - 1.0).abs() < 1e-6);
        // Two tori pushed into each other: the oracle finds the same inside set whichever way
        // the faces point.
        let mut pair = torus.clone();
        pair.append(&torus, |p| p + DVec3::new(0.5, 0.0, 0.0));
        let mut flipped = pair.clone();
        flipped.triangles.iter_mut().for_each(|f| f.swap(1, 2));
        let (a, b) = (truth(&pair.positions, &pair.triangles), truth(&flipped.positions, &flipped.triangles));
        assert!(a.inside > 50, "{}", a.inside);
        assert_eq!(a.vertices, b.vertices);
    }
}
