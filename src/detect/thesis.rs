//! The thesis's own global test (§4.2, eq 22–30), kept as the documented mode
//! `detect.global_criterion: "thesis"` so its results can be compared; CPU only.
//!
//! For vertex i with reference point c_i = c(t_i), normal plane Π_i (normal lz(t_i)) and circle
//! radius r_i = |p_i − c_i| (eq 27), and every curve sample k of its broad-phase candidates that
//! is not its arc-length neighbour (same curve and |L_k − L_i| < r_i + R_k, where the spheres
//! overlap by construction): when the planes are not parallel (eq 22: |n_i × n_k| > 1e-6), their
//! intersection line L (eq 23–25) is tested against the vertex's circle — distance from p_i to L
//! below the diameter 2r_i (eq 29–30) — and against the other section's disc — distance from c_k
//! to L below its reach R_k. Both hold: flagged.
//!
//! As the thesis says (§4.2.1.3) and DETECTION-NOTES.md measured, this misses parallel planes
//! (a U's legs, a ring's ends) and flags whole cross-sections where it fires.

use glam::DVec3;

use super::broad::BroadPhase;
use super::sections::Sections;
use crate::bind::Binding;
use crate::frames::FrameTable;

/// Planes whose normals' cross product is below this are parallel (eq 22).
pub const PARALLEL: f64 = 1e-6;

/// Does the thesis's test flag vertex `i`?
#[must_use]
pub fn thesis_flag(
    bindings: &[Binding],
    positions: &[DVec3],
    tables: &[FrameTable],
    sections: &Sections,
    broad: &BroadPhase,
    i: usize,
) -> bool {
    let b = &bindings[i];
    let own = b.curve as usize;
    let per_curve = broad.segments_per_curve;
    let (_, k_own, _) = tables[own].interval(b.t);
    let lcf = tables[own].lcf_at(b.t);
    let (ci, ni) = (lcf.origin, lcf.frame.z);
    let p = positions[i];
    let ri = (p - ci).length();
    if ri <= 0.0 {
        return false;
    }
    for &g in broad.of(own * per_curve + k_own) {
        let (c, k0) = (g as usize / per_curve, g as usize % per_curve);
        let table = &tables[c];
        for k in [k0, k0 + 1] {
            let sample = &table.samples[k];
            let reach = sections.max_at(c, k) * table.scale.value(sample.arc_length).abs();
            if c == own {
                let mut d = (sample.arc_length - lcf.arc_length).abs();
                if table.closed {
                    d = d.min(table.length - d);
                }
                if d < ri + reach {
                    continue;
                }
            }
            let nk = sample.frame.z;
            let dir = ni.cross(nk);
            let len2 = dir.length_squared();
            if len2.sqrt() <= PARALLEL {
                continue;
            }
            // A point of L: the combination of the normals satisfying both plane equations.
            let (h1, h2, n12) = (ni.dot(ci), nk.dot(sample.position), ni.dot(nk));
            let x0 = (ni * (h1 - h2 * n12) + nk * (h2 - h1 * n12)) / len2;
            let dist = |q: DVec3| (q - x0).cross(dir).length() / len2.sqrt();
            if dist(p) < 2.0 * ri && dist(sample.position) < reach {
                return true;
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_plane_line_point_satisfies_both_planes() {
        use glam::DVec3;
        let (ni, nk) = (DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 0.6, 0.8));
        let (ci, ck) = (DVec3::new(2.0, 1.0, 0.0), DVec3::new(0.0, 1.0, 3.0));
        let (h1, h2, n12) = (ni.dot(ci), nk.dot(ck), ni.dot(nk));
        let len2 = ni.cross(nk).length_squared();
        let x0 = (ni * (h1 - h2 * n12) + nk * (h2 - h1 * n12)) / len2;
        assert!((ni.dot(x0) - h1).abs() < 1e-12 && (nk.dot(x0) - h2).abs() < 1e-12);
    }
}
