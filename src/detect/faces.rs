//! Exact face tests shared by the detector's last pass and the test suite's oracle: a bounding
//! volume hierarchy over triangles, and triangle–triangle intersection with the rules for faces
//! that share mesh vertices (docs/design.md §6).
//!
//! Two faces that share an edge never count (they meet along it by construction). Two faces that
//! share one vertex count only when they cross away from it: generically their intersection then
//! ends on an edge opposite the shared vertex, so only those two edges are tested.

use glam::DVec3;
use rayon::prelude::*;

/// Axis-aligned box.
#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: DVec3,
    hi: DVec3,
}

impl Aabb {
    fn of(points: &[DVec3]) -> Self {
        let mut b = Self { lo: DVec3::splat(f64::INFINITY), hi: DVec3::splat(f64::NEG_INFINITY) };
        for &p in points {
            b.lo = b.lo.min(p);
            b.hi = b.hi.max(p);
        }
        b
    }

    fn union(self, o: Self) -> Self {
        Self { lo: self.lo.min(o.lo), hi: self.hi.max(o.hi) }
    }

    fn overlaps(&self, o: &Self) -> bool {
        self.lo.cmple(o.hi).all() && o.lo.cmple(self.hi).all()
    }
}

enum Node {
    Leaf { bounds: Aabb, items: Vec<u32> },
    Split { bounds: Aabb, left: Box<Node>, right: Box<Node> },
}

/// A BVH over a set of triangles (median split on the longest axis, up to 8 per leaf).
pub struct Bvh {
    root: Option<Node>,
}

const LEAF: usize = 8;

impl Bvh {
    /// Builds over the faces `items` of `triangles`.
    #[must_use]
    pub fn new(positions: &[DVec3], triangles: &[[u32; 3]], items: Vec<u32>) -> Self {
        if items.is_empty() {
            return Self { root: None };
        }
        let boxes: Vec<(Aabb, DVec3)> = items
            .iter()
            .map(|&f| {
                let b = Aabb::of(&tri(positions, triangles[f as usize]));
                (b, (b.lo + b.hi) * 0.5)
            })
            .collect();
        let mut order: Vec<usize> = (0..items.len()).collect();
        let root = build(&boxes, &items, &mut order);
        Self { root: Some(root) }
    }

    /// Calls `f` with every face whose box overlaps `query`'s box.
    fn visit(&self, query: &Aabb, f: &mut impl FnMut(u32)) {
        let mut stack: Vec<&Node> = self.root.iter().collect();
        while let Some(node) = stack.pop() {
            match node {
                Node::Leaf { bounds, items } => {
                    if bounds.overlaps(query) {
                        items.iter().for_each(|&i| f(i));
                    }
                }
                Node::Split { bounds, left, right } => {
                    if bounds.overlaps(query) {
                        stack.push(left);
                        stack.push(right);
                    }
                }
            }
        }
    }
}

fn build(boxes: &[(Aabb, DVec3)], items: &[u32], order: &mut [usize]) -> Node {
    let bounds = order.iter().map(|&i| boxes[i].0).reduce(Aabb::union).expect("non-empty");
    if order.len() <= LEAF {
        return Node::Leaf { bounds, items: order.iter().map(|&i| items[i]).collect() };
    }
    let extent = bounds.hi - bounds.lo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| boxes[a].1[axis].total_cmp(&boxes[b].1[axis]));
    let (l, r) = order.split_at_mut(mid);
    Node::Split { bounds, left: Box::new(build(boxes, items, l)), right: Box::new(build(boxes, items, r)) }
}

fn tri(positions: &[DVec3], f: [u32; 3]) -> [DVec3; 3] {
    [positions[f[0] as usize], positions[f[1] as usize], positions[f[2] as usize]]
}

/// Does segment p0–p1 pass through the interior of triangle t (not coplanar with it)?
#[must_use]
pub fn segment_crosses_triangle(p0: DVec3, p1: DVec3, t: &[DVec3; 3]) -> bool {
    let n = (t[1] - t[0]).cross(t[2] - t[0]);
    let (d0, d1) = (n.dot(p0 - t[0]), n.dot(p1 - t[0]));
    if (d0 > 0.0 && d1 > 0.0) || (d0 < 0.0 && d1 < 0.0) || d0 == d1 {
        return false;
    }
    let x = p0 + (p1 - p0) * (d0 / (d0 - d1));
    // Inside when x is on the inner side of all three edges (strictly: touching is not crossing).
    let s0 = (t[1] - t[0]).cross(x - t[0]).dot(n);
    let s1 = (t[2] - t[1]).cross(x - t[1]).dot(n);
    let s2 = (t[0] - t[2]).cross(x - t[2]).dot(n);
    (s0 > 0.0 && s1 > 0.0 && s2 > 0.0) || (s0 < 0.0 && s1 < 0.0 && s2 < 0.0)
}

/// Do faces `a` and `b` of the mesh cross, under the shared-vertex rules of the module docs?
#[must_use]
pub fn faces_cross(positions: &[DVec3], a: [u32; 3], b: [u32; 3]) -> bool {
    let shared: Vec<u32> = a.iter().copied().filter(|v| b.contains(v)).collect();
    let (ta, tb) = (tri(positions, a), tri(positions, b));
    match shared.len() {
        0 => {
            (0..3).any(|e| segment_crosses_triangle(ta[e], ta[(e + 1) % 3], &tb))
                || (0..3).any(|e| segment_crosses_triangle(tb[e], tb[(e + 1) % 3], &ta))
        }
        1 => {
            let opposite = |f: [u32; 3], t: &[DVec3; 3]| {
                let i = f.iter().position(|&v| v == shared[0]).expect("shared");
                (t[(i + 1) % 3], t[(i + 2) % 3])
            };
            let (a0, a1) = opposite(a, &ta);
            let (b0, b1) = opposite(b, &tb);
            segment_crosses_triangle(a0, a1, &tb) || segment_crosses_triangle(b0, b1, &ta)
        }
        _ => false,
    }
}

/// Every crossing pair among the faces `items` (each pair once, as (lower, higher) face index).
#[must_use]
pub fn crossing_pairs(positions: &[DVec3], triangles: &[[u32; 3]], items: &[u32]) -> Vec<(u32, u32)> {
    let bvh = Bvh::new(positions, triangles, items.to_vec());
    let mut pairs: Vec<(u32, u32)> = items
        .par_iter()
        .flat_map_iter(|&f| {
            let fa = triangles[f as usize];
            let query = Aabb::of(&tri(positions, fa));
            let mut found = Vec::new();
            bvh.visit(&query, &mut |g| {
                if g > f && faces_cross(positions, fa, triangles[g as usize]) {
                    found.push((f, g));
                }
            });
            found
        })
        .collect();
    pairs.sort_unstable();
    pairs
}

/// The least share of a vertex normal an axis other than the outward one needs for the inside
/// test to cast its rays along it (`AXIS_LEAN` in `src/constants.rs`).
pub const AXIS_LEAN: f64 = crate::constants::AXIS_LEAN as f64;

/// How far the inside test's rays start off their vertex across their axis, in mean edges
/// (`RAY_SHIFT_U`, `RAY_SHIFT_W` in `src/constants.rs`).
pub const RAY_SHIFT: [f64; 2] = [crate::constants::RAY_SHIFT_U as f64, crate::constants::RAY_SHIFT_W as f64];

/// The outward axis of a vertex of a closed surface: the axis its normal `n` leans on most, and
/// the sign it has there (+1 or −1). A ray along it leaves the vertex's own part.
#[must_use]
pub fn outward_axis(n: DVec3) -> (usize, f64) {
    let a = n.abs();
    let axis = if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    };
    (axis, if n[axis] < 0.0 { -1.0 } else { 1.0 })
}

/// Does the ray from `p` along `sign`·e_`axis` pass through the interior of triangle t, and which
/// way: +1 where it leaves through the face's front (its normal along the ray), −1 where it
/// enters, 0 where it misses (or only touches an edge: strict, as its WGSL twin).
#[must_use]
pub fn axis_ray_crossing(p: DVec3, axis: usize, sign: f64, t: &[DVec3; 3]) -> i32 {
    let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
    // The triangle's corners in the plane across the ray, relative to p.
    let q = t.map(|c| (c[u] - p[u], c[w] - p[w]));
    let edge = |a: (f64, f64), b: (f64, f64)| a.0 * b.1 - a.1 * b.0;
    let (e0, e1, e2) = (edge(q[0], q[1]), edge(q[1], q[2]), edge(q[2], q[0]));
    if !((e0 > 0.0 && e1 > 0.0 && e2 > 0.0) || (e0 < 0.0 && e1 < 0.0 && e2 < 0.0)) {
        return 0;
    }
    // Where the ray meets the face's plane, along the axis (barycentric mix of the corners).
    let total = e0 + e1 + e2;
    let at = (e1 * t[0][axis] + e2 * t[1][axis] + e0 * t[2][axis]) / total;
    if (at - p[axis]) * sign <= 0.0 {
        return 0;
    }
    let n = (t[1] - t[0]).cross(t[2] - t[0]);
    if n[axis] * sign > 0.0 { 1 } else { -1 }
}

/// Whether vertex `v` of a closed, outward-oriented surface lies inside another part of it: the
/// signed crossings of the ray from it along its outward axis (`normal`: its vertex normal) with
/// the faces not touching it, through `bvh` (over every face) up to `far` along the axis, the
/// ray shifted off the vertex by [`RAY_SHIFT`] of `edge` (the mean edge). The
/// count plus the vertex's own half is the winding number at it: the same decision as the solid
/// angles of [`winding_number`] (|w| > 1), at the cost of the faces near the ray.
#[must_use]
pub fn inside_other_part(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    bvh: &Bvh,
    v: u32,
    normal: DVec3,
    far: f64,
    edge: f64,
) -> bool {
    let count = |axis: usize, sign: f64| {
        // Off the vertex across the axis by a thousandth of an edge (`RAY_SHIFT`): on a regular
        // mesh an axis through a vertex runs through other vertices and edges exactly, where the
        // strict test would miss both faces of an edge. The faces around the vertex are left
        // out by index, so the shift cannot make them count.
        let mut p = positions[v as usize];
        p[(axis + 1) % 3] += RAY_SHIFT[0] * edge;
        p[(axis + 2) % 3] += RAY_SHIFT[1] * edge;
        let mut end = p;
        end[axis] = if sign > 0.0 { far.max(p[axis]) } else { (-far).min(p[axis]) };
        let query = Aabb { lo: p.min(end), hi: p.max(end) };
        let mut count = 0;
        bvh.visit(&query, &mut |f| {
            let face = triangles[f as usize];
            if !face.contains(&v) {
                count += axis_ray_crossing(p, axis, sign, &tri(positions, face));
            }
        });
        count
    };
    // Leaving its own part one way and entering it the other, the counts differ by its own
    // surface, once: then the vertex lies on one sheet, its winding number is the outward count
    // plus a half, and |w| > 1 is inside. The outward axis first, then the others the normal
    // leans on by a quarter at least (a ray grazing the surface may meet the vertex's own
    // neighbours); where none straddles one sheet (a folded surface around the vertex) the solid
    // angles decide.
    let (first, _) = outward_axis(normal);
    let steep = |axis: usize| normal[axis].abs() >= AXIS_LEAN * normal.length();
    for axis in [first, (first + 1) % 3, (first + 2) % 3].into_iter().filter(|&a| a == first || steep(a)) {
        let (plus, minus) = (count(axis, 1.0), count(axis, -1.0));
        let out = match minus - plus {
            1 => plus,
            -1 => minus,
            _ => continue,
        };
        return out >= 1 || out <= -2;
    }
    winding_number(positions, triangles, positions[v as usize], v).abs() > 1.0
}

/// Generalized winding number of the closed surface at `p` (solid angles over 4π, van
/// Oosterom–Strackee), leaving out the faces that touch vertex `skip` (those through p).
#[must_use]
pub fn winding_number(positions: &[DVec3], triangles: &[[u32; 3]], p: DVec3, skip: u32) -> f64 {
    let mut total = 0.0;
    for f in triangles {
        if f.contains(&skip) {
            continue;
        }
        let [a, b, c] = tri(positions, *f).map(|q| q - p);
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let num = a.dot(b.cross(c));
        let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        total += 2.0 * num.atan2(den);
    }
    total / (4.0 * std::f64::consts::PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_triangles_are_found_and_touching_ones_are_not() {
        let p = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
            // A triangle piercing the first one through its interior.
            DVec3::new(0.5, 0.5, -1.0),
            DVec3::new(0.5, 0.5, 1.0),
            DVec3::new(0.6, 0.4, 1.0),
            // One lying above it.
            DVec3::new(0.5, 0.5, 0.5),
            DVec3::new(0.5, 0.6, 1.0),
            DVec3::new(0.6, 0.4, 1.0),
        ];
        assert!(faces_cross(&p, [0, 1, 2], [3, 4, 5]));
        assert!(!faces_cross(&p, [0, 1, 2], [6, 7, 8]));
        // Sharing an edge never counts; sharing a vertex counts only when crossing past it.
        assert!(!faces_cross(&p, [0, 1, 2], [0, 1, 4]));
        assert!(!faces_cross(&p, [0, 1, 2], [0, 4, 5]));
        let q = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::new(1.0, 1.0, -1.0),
            DVec3::new(0.2, 0.2, 1.0),
        ];
        assert!(faces_cross(&q, [0, 1, 2], [0, 3, 4]), "folds through the shared vertex's face");
        let pairs = crossing_pairs(&p, &[[0, 1, 2], [3, 4, 5], [6, 7, 8]], &[0, 1, 2]);
        assert_eq!(pairs, vec![(0, 1)]);
    }

    #[test]
    fn winding_number_of_a_tetrahedron() {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        // Outward orientation.
        let t = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let inside = DVec3::splat(0.1);
        let mut q = p.clone();
        q.push(inside);
        assert!((winding_number(&q, &t, inside, u32::MAX) - 1.0).abs() < 1e-12);
        assert!(winding_number(&q, &t, DVec3::splat(2.0), u32::MAX).abs() < 1e-12);
    }
}

#[cfg(test)]
mod ray_tests {
    use super::*;

    /// Two outward tetrahedra, the small one with a corner pushed into the big one: that corner
    /// is inside another part (signed ray count 1, winding number 1.5), the others and the big
    /// one's corners are not; the ray count agrees with the solid angles.
    #[test]
    fn a_corner_pushed_into_another_part_is_inside_it() {
        let big = [DVec3::ZERO, DVec3::X * 2.0, DVec3::Y * 2.0, DVec3::Z * 2.0];
        let small =
            [DVec3::splat(0.3), DVec3::new(1.5, 0.3, 0.3), DVec3::new(0.3, 1.5, 0.3), DVec3::new(0.3, 0.3, -1.0)];
        let positions: Vec<DVec3> = big.iter().chain(&small).copied().collect();
        let tet = |o: u32| [[o, o + 2, o + 1], [o, o + 1, o + 3], [o, o + 3, o + 2], [o + 1, o + 2, o + 3]];
        let mut triangles: Vec<[u32; 3]> = tet(0).to_vec();
        // The small one has its fourth corner below the plane of its others: flip it so it is
        // outward too.
        triangles.extend(tet(4).iter().map(|&[a, b, c]| [a, c, b]));
        let bvh = Bvh::new(&positions, &triangles, (0..triangles.len() as u32).collect());
        let normal = |v: u32| {
            triangles.iter().filter(|f| f.contains(&v)).fold(DVec3::ZERO, |n, f| {
                n + (positions[f[1] as usize] - positions[f[0] as usize])
                    .cross(positions[f[2] as usize] - positions[f[0] as usize])
            })
        };
        for v in 0..8u32 {
            let by_ray = inside_other_part(&positions, &triangles, &bvh, v, normal(v), 10.0, 1.0);
            let by_angles = winding_number(&positions, &triangles, positions[v as usize], v).abs() > 1.0;
            assert_eq!(by_ray, by_angles, "vertex {v}");
            assert_eq!(by_ray, v == 4, "vertex {v}");
        }
    }
}
