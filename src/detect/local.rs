//! The **local fold** test (eq 31–32, docs/design.md §2). A vertex at posed offset o = p − c(t) from
//! its curve point folds when κ(t)·(o·N(t)) ≥ 1, N the principal normal: the axial map's Jacobian
//! along N is 1 − κ·(o·N), so at 1 the cross-section's material crosses the curve's centre of
//! curvature and turns inside out. The thesis's conservative form κ·|o| ≥ 1 flags every
//! direction at that distance. Folds are reported apart from overlaps (docs/design.md §4
//! `fold_vertices`). Twin of the fold bit the deform pass writes (`wgsl/deform.wgsl`).

use crate::bind::Binding;
use crate::frames::FrameTable;
use crate::rig::LocalCriterion;

/// |κ·(o·N) − 1| below this is too close to call: the f32 GPU and the f64 CPU may disagree there
/// (a relative 1e-4 covers f32 rounding of κ, N and o, ~1e-6 each, with room to spare).
pub const FOLD_MARGIN: f64 = 1e-4;

/// The fold measure of one vertex: κ·(o·N) (or κ·|o|); the vertex folds where it is ≥ 1.
#[must_use]
pub fn fold_measure(b: &Binding, tables: &[FrameTable], criterion: LocalCriterion) -> f64 {
    measure_at(b, &tables[b.curve as usize].lcf_at(b.t), criterion)
}

/// [`fold_measure`] from the vertex's LCF, already evaluated.
#[must_use]
pub fn measure_at(b: &Binding, lcf: &crate::frames::table::Lcf, criterion: LocalCriterion) -> f64 {
    let f = lcf.frame;
    // The offset of the deformed point from its curve point, before influence blending: the
    // blend moves material towards its rest place, it does not change the axial map's fold.
    let o = (f.x * b.u + f.y * b.v) * lcf.scale + f.z * b.w;
    match criterion {
        LocalCriterion::PrincipalNormal => lcf.curvature * o.dot(lcf.normal),
        LocalCriterion::Conservative => lcf.curvature * o.length(),
    }
}

/// A fold measure at or above this makes a vertex near a fold ([`super::FLAG_NEAR`]): it seeds
/// the exact pass's candidate faces (a coarse mesh's inner side crosses itself before the smooth
/// map folds; at first contact the crossing faces measured 0.84–0.999 on the test scenes).
pub const NEAR_FOLD: f64 = crate::constants::NEAR_FOLD as f64;

/// Indices of folded vertices, sorted.
#[must_use]
pub fn fold_vertices(bindings: &[Binding], tables: &[FrameTable], criterion: LocalCriterion) -> Vec<u32> {
    use rayon::prelude::*;
    bindings
        .par_iter()
        .enumerate()
        .filter(|(_, b)| fold_measure(b, tables, criterion) >= 1.0)
        .map(|(i, _)| i as u32)
        .collect()
}
