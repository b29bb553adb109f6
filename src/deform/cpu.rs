//! CPU twin of `wgsl/deform.wgsl`: p = c(t) + s(t)·(u·lx + v·ly) + w·lz (thesis eq 4, 13),
//! blended with the rest position by the influence weight.

use glam::DVec3;
use rayon::prelude::*;

use crate::bind::Binding;
use crate::frames::FrameTable;

/// Deformed position of one bound vertex.
#[must_use]
pub fn deform_vertex(b: &Binding, rest: DVec3, tables: &[FrameTable]) -> DVec3 {
    place(b, rest, &tables[b.curve as usize].lcf_at(b.t))
}

/// The vertex at its LCF, blended with its rest position by the influence weight.
fn place(b: &Binding, rest: DVec3, lcf: &crate::frames::table::Lcf) -> DVec3 {
    let f = lcf.frame;
    let moved = lcf.origin + (f.x * b.u + f.y * b.v) * lcf.scale + f.z * b.w;
    rest + (moved - rest) * b.weight
}

/// Deforms every vertex in parallel.
#[must_use]
pub fn deform(bindings: &[Binding], rest: &[DVec3], tables: &[FrameTable]) -> Vec<DVec3> {
    bindings.par_iter().zip(rest.par_iter()).map(|(b, &p)| deform_vertex(b, p, tables)).collect()
}

/// Deforms every vertex and measures its fold (`crate::detect::fold_measure`) from the same LCF
/// evaluation: the CPU twin of the deform pass with detection on.
#[must_use]
pub fn deform_measuring(
    bindings: &[Binding],
    rest: &[DVec3],
    tables: &[FrameTable],
    criterion: crate::rig::LocalCriterion,
) -> (Vec<DVec3>, Vec<f64>) {
    bindings
        .par_iter()
        .zip(rest.par_iter())
        .map(|(b, &p)| {
            let lcf = tables[b.curve as usize].lcf_at(b.t);
            (place(b, p, &lcf), crate::detect::local::measure_at(b, &lcf, criterion))
        })
        .unzip()
}
