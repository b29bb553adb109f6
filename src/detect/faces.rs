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

/// The signed projected area terms of triangle t seen along `axis` from p (twice the areas of
/// the sub-triangles p makes with each edge, in the plane across the axis): p's projection is
/// inside the face's exactly when all three have one sign, which is then the sign of the face
/// normal's component along the axis.
fn across(p: DVec3, axis: usize, t: &[DVec3; 3]) -> [f64; 3] {
    let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
    let q = t.map(|c| (c[u] - p[u], c[w] - p[w]));
    let edge = |a: (f64, f64), b: (f64, f64)| a.0 * b.1 - a.1 * b.0;
    [edge(q[0], q[1]), edge(q[1], q[2]), edge(q[2], q[0])]
}

/// Whether the projection is strictly inside (strict: a ray through an edge meets neither face,
/// as in the WGSL twin), and the sign of the face normal along the axis.
fn hit_sign(e: [f64; 3]) -> Option<f64> {
    if e.iter().all(|&x| x > 0.0) {
        Some(1.0)
    } else if e.iter().all(|&x| x < 0.0) {
        Some(-1.0)
    } else {
        None
    }
}

/// Does the ray from `p` along `sign`·e_`axis` pass through the interior of triangle t, and which
/// way: +1 where it leaves through the face's front (its normal along the ray), −1 where it
/// enters, 0 where it misses (or only touches an edge: strict, as its WGSL twin).
#[must_use]
pub fn axis_ray_crossing(p: DVec3, axis: usize, sign: f64, t: &[DVec3; 3]) -> i32 {
    let e = across(p, axis, t);
    let Some(facing) = hit_sign(e) else { return 0 };
    // Where the ray meets the face's plane, along the axis (barycentric mix of the corners).
    let total = e[0] + e[1] + e[2];
    let at = (e[1] * t[0][axis] + e[2] * t[1][axis] + e[0] * t[2][axis]) / total;
    if (at - p[axis]) * sign <= 0.0 {
        return 0;
    }
    if facing * sign > 0.0 { 1 } else { -1 }
}

/// The solid angle of triangle t at p over 4π (van Oosterom–Strackee) and the signed volume it
/// is the angle of, (t₀ − p)·((t₁ − p) × (t₂ − p)): positive where p lies behind the face.
fn solid_angle(p: DVec3, t: &[DVec3; 3]) -> (f64, f64) {
    let [a, b, c] = t.map(|q| q - p);
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let volume = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    (2.0 * volume.atan2(den) / (4.0 * std::f64::consts::PI), volume)
}

/// The share of a vertex's own faces in its inside test, seen from `p` just off the vertex: the
/// signed crossings of the rays from p along +`axis` and −`axis` with them, and the sum of their
/// solid angles at p over 4π. Which side of a face p lies on decides both the crossing (the ray
/// meets the face's plane ahead of p or behind it) and the angle's sign, and both are read off
/// one signed volume, so the two never disagree however close p is to the face: across a face's
/// plane the crossing jumps by one exactly where the angle jumps by a whole turn.
#[must_use]
pub fn own_faces_share(p: DVec3, axis: usize, own: impl IntoIterator<Item = [DVec3; 3]>) -> (i32, i32, f64) {
    let (mut plus, mut minus, mut angles) = (0, 0, 0.0);
    for t in own {
        let (angle, volume) = solid_angle(p, &t);
        angles += angle;
        if let Some(facing) = hit_sign(across(p, axis, &t)) {
            // The plane is met at (volume / normal's component along the axis) along +axis.
            let value = if facing > 0.0 { 1 } else { -1 };
            if volume * facing > 0.0 {
                plus += value;
            } else if volume * facing < 0.0 {
                minus -= value;
            }
        }
    }
    (plus, minus, angles)
}

/// Whether vertex `v` of a closed, outward-oriented surface lies inside another part of it, `own`
/// its faces (those touching it, by index): the winding number at a point p just off the vertex
/// (shifted across a ray axis by [`RAY_SHIFT`] of `edge`, the mean edge) with its own faces'
/// solid angles taken out. The winding number at p is the signed count of faces a ray from p
/// crosses, along +axis and −axis alike — the other faces' through `bvh` (over every face) up to
/// `far` along the axis, its own by [`own_faces_share`]; the two counts differing means a ray
/// grazed an edge, and the next axis is tried (the outward one first, `normal`: the vertex
/// normal). What is left, w, is the solid angles of every other face at p: the same decision
/// (|w| > 1) as [`winding_number`] at the vertex, however its own faces fold around it, at the
/// cost of the faces near two rays and its own. Where no axis gives one count, the solid angles
/// over every face decide.
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn inside_other_part(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    bvh: &Bvh,
    v: u32,
    own: &[u32],
    normal: DVec3,
    far: f64,
    edge: f64,
) -> bool {
    // The vertex's own faces with the vertex first (the order the GPU's ring gives them in).
    let own_faces: Vec<[DVec3; 3]> = own
        .iter()
        .map(|&f| {
            let t = triangles[f as usize];
            let c = t.iter().position(|&x| x == v).unwrap_or(0);
            [t[c], t[(c + 1) % 3], t[(c + 2) % 3]].map(|i| positions[i as usize])
        })
        .collect();
    let count = |p: DVec3, axis: usize, sign: f64| {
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
    let (first, _) = outward_axis(normal);
    for axis in [first, (first + 1) % 3, (first + 2) % 3] {
        // Off the vertex across the axis by under a thousandth of an edge (`RAY_SHIFT`): on a
        // regular mesh an axis through a vertex runs through other vertices and edges exactly,
        // where the strict test would miss both faces of an edge.
        let mut p = positions[v as usize];
        p[(axis + 1) % 3] += RAY_SHIFT[0] * edge;
        p[(axis + 2) % 3] += RAY_SHIFT[1] * edge;
        let (own_plus, own_minus, own_angles) = own_faces_share(p, axis, own_faces.iter().copied());
        let (plus, minus) = (count(p, axis, 1.0) + own_plus, count(p, axis, -1.0) + own_minus);
        if plus == minus {
            return (f64::from(plus) - own_angles).abs() > 1.0;
        }
    }
    winding_number(positions, triangles, positions[v as usize], v).abs() > 1.0
}

/// Generalized winding number of the closed surface at `p` (solid angles over 4π, van
/// Oosterom–Strackee), leaving out the faces that touch vertex `skip` (those through p).
#[must_use]
pub fn winding_number(positions: &[DVec3], triangles: &[[u32; 3]], p: DVec3, skip: u32) -> f64 {
    triangles.iter().filter(|f| !f.contains(&skip)).map(|f| solid_angle(p, &tri(positions, *f)).0).sum()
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
            let own: Vec<u32> = (0..triangles.len() as u32).filter(|&f| triangles[f as usize].contains(&v)).collect();
            let by_ray = inside_other_part(&positions, &triangles, &bvh, v, &own, normal(v), 10.0, 1.0);
            let by_angles = winding_number(&positions, &triangles, positions[v as usize], v).abs() > 1.0;
            assert_eq!(by_ray, by_angles, "vertex {v}");
            assert_eq!(by_ray, v == 4, "vertex {v}");
        }
    }
}

#[cfg(test)]
mod own_faces_tests {
    use super::*;

    /// A big outward tetrahedron around a small octahedron whose top corner is pushed down
    /// through it (below its centre): the four faces around that corner now face inwards, so
    /// the octahedron folds at its middle square, and each corner there has a folded
    /// neighbourhood (its own faces lie on both sides of any plane through it).
    fn folded_scene() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut positions = vec![
            DVec3::new(-10.0, -10.0, -10.0),
            DVec3::new(20.0, -10.0, -10.0),
            DVec3::new(-10.0, 20.0, -10.0),
            DVec3::new(-10.0, -10.0, 20.0),
        ];
        let mut triangles = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        // Octahedron: ±x, ±y, then top (pushed down) and bottom.
        let o = positions.len() as u32;
        positions.extend([
            DVec3::new(1.0, 0.05, 0.02),
            DVec3::new(-1.0, -0.03, 0.01),
            DVec3::new(0.04, 1.0, -0.02),
            DVec3::new(-0.02, -1.0, 0.03),
            DVec3::new(0.1, 0.07, -0.4),
            DVec3::new(0.02, -0.05, -1.0),
        ]);
        let (px, nx, py, ny, top, bottom) = (o, o + 1, o + 2, o + 3, o + 4, o + 5);
        for [a, b] in [[px, py], [py, nx], [nx, ny], [ny, px]] {
            triangles.push([a, b, top]);
            triangles.push([b, a, bottom]);
        }
        (positions, triangles)
    }

    /// The identity the inside test stands on: at a point just off a vertex, the faces' signed
    /// ray count (its own faces' share by `own_faces_share`) less its own faces' solid angles is
    /// the other faces' winding number at the vertex — on folded neighbourhoods too, from
    /// either side, along every axis; and the two rays' counts agree.
    #[test]
    fn the_count_just_off_a_vertex_less_its_own_angles_is_the_winding_number_at_it() {
        let (positions, triangles) = folded_scene();
        let mut folded_inside = 0;
        for v in 4..positions.len() as u32 {
            let own: Vec<[DVec3; 3]> = triangles
                .iter()
                .filter(|f| f.contains(&v))
                .map(|t| {
                    let c = t.iter().position(|&x| x == v).unwrap();
                    [t[c], t[(c + 1) % 3], t[(c + 2) % 3]].map(|i| positions[i as usize])
                })
                .collect();
            let at_vertex = winding_number(&positions, &triangles, positions[v as usize], v);
            for axis in 0..3 {
                for shift in [[3e-5, 7e-6], [-2e-5, 1.3e-5], [1.1e-5, -2.9e-5]] {
                    let mut p = positions[v as usize];
                    p[(axis + 1) % 3] += shift[0];
                    p[(axis + 2) % 3] += shift[1];
                    let others = |sign: f64| -> i32 {
                        triangles
                            .iter()
                            .filter(|f| !f.contains(&v))
                            .map(|f| axis_ray_crossing(p, axis, sign, &tri(&positions, *f)))
                            .sum()
                    };
                    let (own_plus, own_minus, own_angles) = own_faces_share(p, axis, own.iter().copied());
                    let (plus, minus) = (others(1.0) + own_plus, others(-1.0) + own_minus);
                    assert_eq!(plus, minus, "vertex {v}, axis {axis}, shift {shift:?}");
                    let w = f64::from(plus) - own_angles;
                    assert!((w - at_vertex).abs() < 1e-3, "vertex {v}, axis {axis}: {w} against {at_vertex}");
                }
            }
            folded_inside += usize::from(at_vertex.abs() > 1.0);
        }
        // Both answers occur, some close to the threshold: the corners at +x and +y (where the
        // folded top's faces take the count down to 0.03) are not inside, the other four are
        // (1.03 at −x and −y, 1.7 at the top, 1.1 at the bottom).
        assert_eq!(folded_inside, 4);
    }

    /// On that scene the inside test's answer is the solid angles' at every vertex, through the
    /// BVH, with the rays' own shift.
    #[test]
    fn the_inside_test_matches_the_solid_angles_on_a_folded_surface() {
        let (positions, triangles) = folded_scene();
        let bvh = Bvh::new(&positions, &triangles, (0..triangles.len() as u32).collect());
        for v in 0..positions.len() as u32 {
            let own: Vec<u32> = (0..triangles.len() as u32).filter(|&f| triangles[f as usize].contains(&v)).collect();
            let normal = own.iter().fold(DVec3::ZERO, |n, &f| {
                let [a, b, c] = tri(&positions, triangles[f as usize]);
                n + (b - a).cross(c - a)
            });
            let by_rays = inside_other_part(&positions, &triangles, &bvh, v, &own, normal, 40.0, 1.0);
            let by_angles = winding_number(&positions, &triangles, positions[v as usize], v).abs() > 1.0;
            assert_eq!(by_rays, by_angles, "vertex {v}");
        }
    }
}
