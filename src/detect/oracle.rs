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
//!   orientation-free for any consistently oriented closed mesh). The solid angles cost every
//!   face per vertex, so the same number is first read off two rays along the vertex normal's
//!   main axis: the winding numbers of the regions on the two sides of its own sheet (signed
//!   crossings out, over the oracle's own grid of the faces' projections), one apart, with the
//!   vertex's a mix of the two — above 1 exactly when neither is 0. A ray that passes within
//!   1e-9 of an edge or meets a face at the vertex, or counts not one apart, leaves it to the
//!   solid angles.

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
    /// Vertices inside another part that are not vertices of crossing faces (closed meshes only).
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

/// Faces seen along one axis: a uniform grid over their projections onto the plane across it
/// (CSR: cell c holds `faces[offsets[c]..offsets[c + 1]]`), for the escape test of [`truth`].
struct AxisGrid {
    axis: usize,
    lo: [f64; 2],
    cell: f64,
    dims: [usize; 2],
    offsets: Vec<u32>,
    faces: Vec<u32>,
}

impl AxisGrid {
    /// The grid of every face across `axis`, each face in every cell its projected box (grown by
    /// `slack`) meets.
    fn new(positions: &[DVec3], triangles: &[[u32; 3]], axis: usize, slack: f64) -> Self {
        let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
        let boxes: Vec<([f64; 2], [f64; 2])> = triangles
            .iter()
            .map(|t| {
                let c = t.map(|i| positions[i as usize]);
                let lo = [c[0][u].min(c[1][u]).min(c[2][u]) - slack, c[0][w].min(c[1][w]).min(c[2][w]) - slack];
                let hi = [c[0][u].max(c[1][u]).max(c[2][u]) + slack, c[0][w].max(c[1][w]).max(c[2][w]) + slack];
                (lo, hi)
            })
            .collect();
        let lo = boxes.iter().fold([f64::INFINITY; 2], |m, (l, _)| [m[0].min(l[0]), m[1].min(l[1])]);
        let hi = boxes.iter().fold([f64::NEG_INFINITY; 2], |m, (_, h)| [m[0].max(h[0]), m[1].max(h[1])]);
        // Cells about a face's projected size; no more cells than four a face.
        let mean = boxes.iter().map(|(l, h)| (h[0] - l[0]).max(h[1] - l[1])).sum::<f64>() / boxes.len().max(1) as f64;
        let span = [(hi[0] - lo[0]).max(0.0), (hi[1] - lo[1]).max(0.0)];
        let mut cell = mean.max(1e-300);
        while (span[0] / cell + 1.0) * (span[1] / cell + 1.0) > 4.0 * triangles.len().max(1) as f64 {
            cell *= 1.5;
        }
        let dims = [(span[0] / cell) as usize + 1, (span[1] / cell) as usize + 1];
        let range = |(l, h): &([f64; 2], [f64; 2])| {
            let at = |x: f64, k: usize| (((x - lo[k]) / cell) as usize).min(dims[k] - 1);
            (at(l[0], 0)..=at(h[0], 0), at(l[1], 1)..=at(h[1], 1))
        };
        let mut offsets = vec![0u32; dims[0] * dims[1] + 1];
        for b in &boxes {
            let (xs, ys) = range(b);
            for x in xs {
                for y in ys.clone() {
                    offsets[x * dims[1] + y + 1] += 1;
                }
            }
        }
        for c in 1..offsets.len() {
            offsets[c] += offsets[c - 1];
        }
        let mut fill = offsets.clone();
        let mut faces = vec![0u32; *offsets.last().unwrap_or(&0) as usize];
        for (f, b) in boxes.iter().enumerate() {
            let (xs, ys) = range(b);
            for x in xs {
                for y in ys.clone() {
                    let c = x * dims[1] + y;
                    faces[fill[c] as usize] = f as u32;
                    fill[c] += 1;
                }
            }
        }
        Self { axis, lo, cell, dims, offsets, faces }
    }

    /// The faces whose projected boxes meet the cell of point `p`.
    fn at(&self, p: DVec3) -> &[u32] {
        let (u, w) = ((self.axis + 1) % 3, (self.axis + 2) % 3);
        let (x, y) = ((p[u] - self.lo[0]) / self.cell, (p[w] - self.lo[1]) / self.cell);
        if x < 0.0 || y < 0.0 || x >= self.dims[0] as f64 || y >= self.dims[1] as f64 {
            return &[];
        }
        let c = x as usize * self.dims[1] + y as usize;
        &self.faces[self.offsets[c] as usize..self.offsets[c + 1] as usize]
    }
}

/// The winding number of the region the ray from (next to) vertex `v` along `sign`·e_axis starts into:
/// the signed crossings of the faces not touching `v` on its way out (+1 where a face's normal
/// points along the ray). `None` where the count is not well decided: a face passes within
/// `slack` of the ray (through an edge or a corner, edge-on) or meets it within a few shifts of
/// the vertex (another sheet touching it).
fn ray_winding(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    grid: &AxisGrid,
    v: u32,
    sign: f64,
    (slack, shift): (f64, f64),
) -> Option<i32> {
    let (axis, u, w) = (grid.axis, (grid.axis + 1) % 3, (grid.axis + 2) % 3);
    // Off the vertex across the axis by `shift` times two unrelated fractions: on a regular mesh
    // an axis through a vertex runs through other vertices exactly. The faces around the vertex
    // are left out by index, so the shift cannot make them count.
    let mut p = positions[v as usize];
    p[u] += 7.31e-4 * shift;
    p[w] += 4.13e-4 * shift;
    let mut count = 0;
    for &f in grid.at(p) {
        let t = triangles[f as usize];
        if t.contains(&v) {
            continue;
        }
        let c = t.map(|i| positions[i as usize]);
        if c.iter().all(|q| (q[axis] - p[axis]) * sign < -slack) {
            continue;
        }
        // The ray's point against each projected edge (signed distance, positive inside).
        let q = c.map(|q| glam::DVec2::new(q[u] - p[u], q[w] - p[w]));
        let area = (q[1] - q[0]).perp_dot(q[2] - q[0]);
        if area.abs() <= slack * slack {
            return None;
        }
        let distances = [0, 1, 2].map(|i| {
            let (a, b) = (q[i], q[(i + 1) % 3]);
            (b - a).perp_dot(-a) / (b - a).length().max(1e-300) * area.signum()
        });
        if distances.iter().any(|&d| d < -slack) {
            continue;
        }
        if distances.iter().any(|&d| d <= slack) {
            return None;
        }
        // Where the ray meets the face's plane (barycentric weights from the sub-areas).
        let weights = [0, 1, 2].map(|i| q[(i + 1) % 3].perp_dot(q[(i + 2) % 3]) / area);
        let at = weights[0] * c[0][axis] + weights[1] * c[1][axis] + weights[2] * c[2][axis];
        // A sheet meeting the ray about as near as the shift may pass between the vertex and its
        // shifted start: the count would be the other side's.
        let ahead = (at - p[axis]) * sign;
        if ahead.abs() <= slack.max(4e-3 * shift) {
            return None;
        }
        if ahead > 0.0 {
            let n = (c[1] - c[0]).cross(c[2] - c[0]);
            count += if n[axis] * sign > 0.0 { 1 } else { -1 };
        }
    }
    Some(count)
}

/// What the oracle's rays read on one posed closed mesh: its faces by axis, each vertex's
/// normal (area-weighted), and the tolerances (`slack`: 1e-9 of the largest coordinate; the
/// rays' shift off their vertex, in mean edges).
struct InsideRays<'a> {
    positions: &'a [DVec3],
    triangles: &'a [[u32; 3]],
    grids: Vec<AxisGrid>,
    normals: Vec<DVec3>,
    tolerances: (f64, f64),
}

impl<'a> InsideRays<'a> {
    fn new(positions: &'a [DVec3], triangles: &'a [[u32; 3]]) -> Self {
        let mut normals = vec![DVec3::ZERO; positions.len()];
        for t in triangles {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            t.iter().for_each(|&i| normals[i as usize] += (b - a).cross(c - a));
        }
        let scale = positions.iter().fold(0.0f64, |m, p| m.max(p.abs().max_element())).max(1e-300);
        let slack = 1e-9 * scale;
        let grids = (0..3).map(|axis| AxisGrid::new(positions, triangles, axis, slack)).collect();
        Self { positions, triangles, grids, normals, tolerances: (slack, super::mean_edge(positions, triangles)) }
    }

    /// Whether vertex `v` lies inside another part, where two rays decide it: the regions on
    /// the two sides of its own sheet along its normal's main axis have winding numbers `a` and
    /// `b` one apart, and the vertex's winding number is a mix of the two, above 1 in magnitude
    /// exactly when neither is 0 (`a` = 0 alone settles it: outside). `None` where a ray is not
    /// well decided or the two are not one apart (a folded surface around the vertex).
    fn decide(&self, v: u32) -> Option<bool> {
        let normal = self.normals[v as usize];
        let axis = (0..3).max_by(|&a, &b| normal[a].abs().total_cmp(&normal[b].abs())).unwrap_or(0);
        let out = if normal[axis] < 0.0 { -1.0 } else { 1.0 };
        let ray = |sign: f64| ray_winding(self.positions, self.triangles, &self.grids[axis], v, sign, self.tolerances);
        let outward = ray(out);
        if outward == Some(0) {
            return Some(false);
        }
        match (outward, ray(-out)) {
            (Some(a), Some(b)) if (a - b).abs() == 1 => Some(a != 0 && b != 0),
            _ => None,
        }
    }

    /// [`InsideRays::decide`], the solid angles where the rays do not decide.
    fn inside(&self, v: u32) -> bool {
        self.decide(v).unwrap_or_else(|| {
            faces::winding_number(self.positions, self.triangles, self.positions[v as usize], v).abs() > 1.0
        })
    }
}

/// Labels every vertex of a posed mesh.
///
/// The inside test's solid angles cost every face per vertex, so the vertices not already of
/// crossing faces are decided by two rays where those are well decided
/// (`InsideRays::decide`), by the solid angles where not.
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
        let mut used = vec![false; positions.len()];
        triangles.iter().flatten().for_each(|&i| used[i as usize] = true);
        let rays = InsideRays::new(positions, triangles);
        let within: Vec<bool> =
            (0..positions.len()).into_par_iter().map(|i| used[i] && !marked[i] && rays.inside(i as u32)).collect();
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

    /// The rays decide every vertex as the solid angles do: on the posed closed scenes (the
    /// demo's and the sweep's tightest fine stadium), every vertex the rays settle — inside or out — has the
    /// winding number's answer.
    #[test]
    fn the_oracles_rays_give_the_solid_angles_answer() {
        use crate::scene::BoundScene;
        let mut scenes = crate::scenes::detection_scenes();
        scenes.extend(
            crate::scenes::fold_sweep()
                .into_iter()
                .filter(|s| s.label == "stadium 0.40r fine rotation_minimizing")
                .map(|s| s.scene),
        );
        let (mut settled, mut inside) = (0, 0);
        for s in scenes {
            if !is_closed(&s.mesh.triangles) {
                continue;
            }
            let rig = crate::rig::parse_rig(std::path::Path::new("scene.json"), &s.rig_json).unwrap();
            let scene = BoundScene::bind(rig, s.mesh.positions.clone()).unwrap();
            let (_, tables) = scene.pose(&scene.rig).unwrap();
            let positions = scene.deform_cpu(&tables);
            let triangles = &s.mesh.triangles;
            let rays = InsideRays::new(&positions, triangles);
            let results: Vec<(bool, bool)> = (0..positions.len() as u32)
                .into_par_iter()
                .filter_map(|v| {
                    let by_rays = rays.decide(v)?;
                    let w = faces::winding_number(&positions, triangles, positions[v as usize], v);
                    Some((by_rays, w.abs() > 1.0))
                })
                .collect();
            for (v, (rays, angles)) in results.iter().enumerate() {
                assert_eq!(rays, angles, "{}: vertex {v}", s.name);
            }
            settled += results.len();
            inside += results.iter().filter(|r| r.0).count();
        }
        assert!(settled > 20_000 && inside > 1_500, "{settled} settled, {inside} inside");
    }
}
