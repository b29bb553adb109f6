//! The exact self-intersection oracle that scores the fast detector (docs/design.md §6): slow, exact,
//! independent of curves and frames — it sees only the posed triangles.
//!
//! A vertex truly lies in a self-intersecting region when
//! - it is a vertex of a face that crosses another face (BVH + triangle–triangle, faces sharing
//!   an edge never count, faces sharing a vertex only when they cross past it), or
//! - the mesh is closed (every edge shared by exactly two faces) and the vertex lies inside the
//!   surface's other parts: its generalized winding number, over the faces not touching it, is
//!   above 1 in magnitude (a surface point sees about ½ of its own shell; inside another part,
//!   about 1½; both negative on a mesh whose faces all point inwards, so the test is
//!   orientation-free for any consistently oriented closed mesh).

use glam::DVec3;
use rayon::prelude::*;

use super::faces;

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
    let all: Vec<u32> = (0..triangles.len() as u32).collect();
    let pairs = faces::crossing_pairs(positions, triangles, &all);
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
