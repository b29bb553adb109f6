//! The passes over the mesh's faces that finish detection after the per-vertex pass, on the CPU
//! (their GPU twins: `wgsl/detect_region.wgsl`, `wgsl/detect_faces.wgsl`): one face ring of
//! dilation, the exact triangle pass on candidate faces, and the mesh-density condition (eq 34).
//!
//! - **Dilation.** A tenth to a third of the vertices of truly crossing faces lie just outside the
//!   other part, where no inside test can see them (measured on the thesis's scenes); every vertex sharing a
//!   face with an overlap vertex is flagged too.
//! - **Exact pass.** Faces within two rings of an overlap or fold vertex ([`candidate_faces`]; or
//!   every face, `detect.exact: "all"`) are tested against each other exactly
//!   ([`super::faces`]); the vertices of crossing faces are flagged. This is what
//!   finds tight folds at mesh resolution, where the swallowed material is the vertex's own
//!   arc-length neighbourhood and the winding count (correctly) stays 1.
//! - **Density (eq 34).** The thesis's spheres around the vertices' reference points only detect
//!   what they touch: an edge longer than the sum of its two ends' radii, |p_i − p_j| > r_i + r_j,
//!   leaves a gap. Vertices on the curve itself (r ≈ 0: cap centres, a ribbon's mid-line) have no
//!   sphere and are left out — the curve they sit on is inside every section there.

use glam::DVec3;
use rayon::prelude::*;

use crate::bind::Binding;
use crate::frames::FrameTable;

/// Faces around each vertex (CSR).
#[derive(Clone, Debug, Default)]
pub struct Adjacency {
    offsets: Vec<u32>,
    faces: Vec<u32>,
}

impl Adjacency {
    /// Builds from the faces of a mesh with `vertices` vertices.
    #[must_use]
    pub fn new(vertices: usize, triangles: &[[u32; 3]]) -> Self {
        let mut count = vec![0u32; vertices + 1];
        for f in triangles {
            for &v in f {
                count[v as usize + 1] += 1;
            }
        }
        for i in 0..vertices {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut faces = vec![0u32; count[vertices] as usize];
        for (fi, f) in triangles.iter().enumerate() {
            for &v in f {
                faces[fill[v as usize] as usize] = fi as u32;
                fill[v as usize] += 1;
            }
        }
        Self { offsets: count, faces }
    }

    /// Where each vertex's faces start in the CSR (one more than the vertices: the last is the
    /// total).
    #[must_use]
    pub fn offsets(&self) -> &[u32] {
        &self.offsets
    }

    /// The faces around vertex `v`.
    #[must_use]
    pub fn of(&self, v: u32) -> &[u32] {
        &self.faces[self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize]
    }

    /// Faces touching any vertex of `marked` (sorted, unique).
    #[must_use]
    pub fn faces_around(&self, marked: &[u32]) -> Vec<u32> {
        let mut f: Vec<u32> = marked.iter().flat_map(|&v| self.of(v).iter().copied()).collect();
        f.sort_unstable();
        f.dedup();
        f
    }
}

fn vertices_of(triangles: &[[u32; 3]], faces: &[u32]) -> Vec<u32> {
    let mut v: Vec<u32> = faces.iter().flat_map(|&f| triangles[f as usize]).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Vertices sharing a face with `marked`, `marked` included (sorted).
#[must_use]
pub fn dilate(adjacency: &Adjacency, triangles: &[[u32; 3]], marked: &[u32]) -> Vec<u32> {
    let mut v = vertices_of(triangles, &adjacency.faces_around(marked));
    v.extend_from_slice(marked);
    v.sort_unstable();
    v.dedup();
    v
}

/// The exact pass's candidate faces: those within two rings of `seeds` (sorted).
#[must_use]
pub fn candidate_faces(adjacency: &Adjacency, triangles: &[[u32; 3]], seeds: &[u32]) -> Vec<u32> {
    if seeds.is_empty() {
        return Vec::new();
    }
    let ring1 = vertices_of(triangles, &adjacency.faces_around(seeds));
    adjacency.faces_around(&ring1)
}

/// The vertices of the faces in `pairs` (sorted, unique).
#[must_use]
pub fn vertices_of_pairs(triangles: &[[u32; 3]], pairs: &[(u32, u32)]) -> Vec<u32> {
    let faces: Vec<u32> = pairs.iter().flat_map(|&(a, b)| [a, b]).collect();
    vertices_of(triangles, &faces)
}

/// Where the mesh is too coarse for eq 34.
#[derive(Clone, Debug, PartialEq)]
pub struct DensityWarning {
    /// Edges with |p_i − p_j| > r_i + r_j.
    pub edges: usize,
    /// Largest |p_i − p_j| / (r_i + r_j) among them.
    pub worst_ratio: f64,
    /// Per curve: the t range the offending edges' vertices are bound to.
    pub regions: Vec<(u32, f64, f64)>,
}

impl DensityWarning {
    /// One line for the report and the terminal, naming the curves by `names`.
    #[must_use]
    pub fn message(&self, names: &[String]) -> String {
        let regions: Vec<String> =
            self.regions.iter().map(|&(c, a, b)| format!("`{}` t ∈ [{a:.3}, {b:.3}]", names[c as usize])).collect();
        format!(
            "mesh density (eq 34): {} edges are longer than the sum of their ends' radii (worst {:.2}×), so overlaps narrower than an edge may be missed; refine the mesh at {}",
            self.edges,
            self.worst_ratio,
            regions.join(", ")
        )
    }
}

/// Checks eq 34 on the posed mesh; None when every edge satisfies it.
#[must_use]
pub fn density_warning(
    bindings: &[Binding],
    tables: &[FrameTable],
    positions: &[DVec3],
    triangles: &[[u32; 3]],
) -> Option<DensityWarning> {
    let radius: Vec<f64> = bindings
        .par_iter()
        .zip(positions.par_iter())
        .map(|(b, &p)| (p - tables[b.curve as usize].lcf_at(b.t).origin).length())
        .collect();
    let largest = radius.iter().copied().fold(0.0, f64::max);
    let on_axis = 1e-3 * largest;
    let radius = &radius;
    let bad: Vec<(u32, u32, f64)> = triangles
        .par_iter()
        .flat_map_iter(|f| {
            (0..3).filter_map(move |e| {
                // Each interior edge is seen from both faces: named low end first, deduplicated.
                let (i, j) = (f[e].min(f[(e + 1) % 3]), f[e].max(f[(e + 1) % 3]));
                let (ri, rj) = (radius[i as usize], radius[j as usize]);
                if ri < on_axis || rj < on_axis {
                    return None;
                }
                let d = (positions[i as usize] - positions[j as usize]).length();
                (d > (ri + rj) * (1.0 + 1e-9)).then_some((i, j, d / (ri + rj)))
            })
        })
        .collect();
    if bad.is_empty() {
        return None;
    }
    let mut edges: Vec<(u32, u32)> = bad.iter().map(|&(i, j, _)| (i, j)).collect();
    edges.sort_unstable();
    edges.dedup();
    let worst_ratio = bad.iter().map(|b| b.2).fold(0.0, f64::max);
    let mut regions: Vec<(u32, f64, f64)> = Vec::new();
    for c in 0..tables.len() as u32 {
        let ts: Vec<f64> = edges
            .iter()
            .flat_map(|&(i, j)| [i, j])
            .filter(|&v| bindings[v as usize].curve == c)
            .map(|v| bindings[v as usize].t)
            .collect();
        if let (Some(lo), Some(hi)) = (ts.iter().copied().reduce(f64::min), ts.iter().copied().reduce(f64::max)) {
            regions.push((c, lo, hi));
        }
    }
    Some(DensityWarning { edges: edges.len(), worst_ratio, regions })
}
