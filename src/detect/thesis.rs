//! The thesis's own global test (§4.2, eq 22–30), kept as the documented mode
//! `detect.global_criterion: "thesis"` so its results can be compared; its WGSL twin is
//! `thesis_flag` in `wgsl/detect_overlap.wgsl`.
//!
//! For vertex i with reference point c_i = c(t_i), normal plane Π_i (normal lz(t_i)) and circle
//! radius r_i = |p_i − c_i| (eq 27), and every curve sample k of its broad-phase candidates that
//! is not its arc-length neighbour (same curve and |L_k − L_i| < r_i + R_k, where the spheres
//! overlap by construction): when the planes are not parallel (eq 22: |n_i × n_k| > 1e-6), their
//! intersection line L (eq 23–25) is tested against the vertex's circle — distance from p_i to L
//! below the diameter 2r_i (eq 29–30) — and against the other section's disc — distance from c_k
//! to L below its reach R_k. Both hold: flagged.
//!
//! As the thesis says (§4.2.1.3) and docs/detection.md's table of detectors shows, this misses parallel planes
//! (a U's legs, a ring's ends) and flags whole cross-sections where it fires.

use glam::DVec3;

use super::broad::BroadPhase;
use super::sections::Sections;
use crate::bind::Binding;
use crate::frames::FrameTable;

/// Planes whose normals' cross product is below this are parallel (eq 22); shared with the
/// WGSL twin (`thesis_flag` in `wgsl/detect_overlap.wgsl`).
pub const PARALLEL: f64 = crate::constants::THESIS_PARALLEL as f64;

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
    thesis_flag_measured(bindings, positions, tables, sections, broad, i).0
}

/// [`thesis_flag`], and whether any decision on the way was within
/// [`super::winding::DECISION_MARGIN`] of its threshold (relative to the lengths compared): where
/// the f32 twin may decide the other way.
#[must_use]
pub fn thesis_flag_measured(
    bindings: &[Binding],
    positions: &[DVec3],
    tables: &[FrameTable],
    sections: &Sections,
    broad: &BroadPhase,
    i: usize,
) -> (bool, bool) {
    use super::winding::DECISION_MARGIN;
    let b = &bindings[i];
    // Vertices of blended influence zones are left out, as by the winding count.
    if b.weight < 1.0 {
        return (false, false);
    }
    let mut uncertain = false;
    let own = b.curve as usize;
    let per_curve = broad.segments_per_curve;
    let (_, k_own, _) = tables[own].interval(b.t);
    let lcf = tables[own].lcf_at(b.t);
    let (ci, ni) = (lcf.origin, lcf.frame.z);
    let p = positions[i];
    let ri = (p - ci).length();
    if ri <= 0.0 {
        return (false, false);
    }
    // Each sample's decision: skipped as a neighbour, skipped as parallel, or the two distance
    // tests. A decision near its threshold makes the vertex uncertain only where the other way
    // would change the answer (the sample would flag, or nearly).
    let near = |a: f64, limit: f64, margin: f64| (a - limit).abs() < margin * limit.abs().max(1e-12);
    for &g in broad.of(own * per_curve + k_own) {
        let (c, k0) = (g as usize / per_curve, g as usize % per_curve);
        let table = &tables[c];
        for k in [k0, k0 + 1] {
            let sample = &table.samples[k];
            let reach = sections.max_at(c, k) * table.scale_at_arc(sample.arc_length).abs();
            let (mut skipped, mut doubtful_skip) = (false, false);
            if c == own {
                let mut d = (sample.arc_length - lcf.arc_length).abs();
                if table.closed {
                    d = d.min(table.length - d);
                }
                skipped = d < ri + reach;
                doubtful_skip = near(d, ri + reach, DECISION_MARGIN);
            }
            let nk = sample.frame.z;
            let dir = ni.cross(nk);
            let len2 = dir.length_squared();
            let sine = len2.sqrt();
            // f32 normals carry ~1e-7 of error: near the threshold the twin may decide otherwise.
            skipped |= sine <= PARALLEL;
            doubtful_skip |= (sine - PARALLEL).abs() < 0.5 * PARALLEL;
            if sine <= 1e-12 {
                continue;
            }
            // The point of L nearest c_i: c_i + y with n_i·y = 0 and n_k·y = n_k·(c_k − c_i), i.e.
            // y = e·(dir × n_i)/|dir|² — written with dir so that nearly parallel planes (a
            // ring's ends) keep their line in f32 too (n_i·n_k rounds to 1 there).
            let e = nk.dot(sample.position - ci);
            let y = dir.cross(ni) * (e / len2);
            let dist = |q: DVec3| (q - ci - y).cross(dir).length() / sine;
            let (to_p, to_c) = (dist(p), dist(sample.position));
            let (hit_p, hit_c) = (to_p < 2.0 * ri, to_c < reach);
            // The f32 twin has dir to ~1e-7 absolute: relative 1e-7/sine on the distances.
            let margin = DECISION_MARGIN.max(2e-6 / sine);
            let (near_p, near_c) = (near(to_p, 2.0 * ri, margin), near(to_c, reach, margin));
            let flags_here = hit_p && hit_c;
            let nearly = (hit_p || near_p) && (hit_c || near_c);
            if skipped {
                uncertain |= doubtful_skip && nearly;
                continue;
            }
            uncertain |= doubtful_skip && nearly || (near_p && (hit_c || near_c)) || (near_c && (hit_p || near_p));
            if flags_here {
                return (true, uncertain);
            }
        }
    }
    (false, uncertain)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::detect::Detector;
    use crate::mesh::Mesh;
    use crate::scene::BoundScene;

    /// `thesis_flag` over every vertex of `mesh` posed by `rig_json` (thesis criterion).
    fn flags(mesh: &Mesh, rig_json: &str) -> Vec<bool> {
        let rig = crate::rig::parse_rig(std::path::Path::new("t.json"), rig_json).unwrap();
        let scene = BoundScene::bind(rig, mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let positions = scene.deform_cpu(&tables);
        let det = Detector::of_scene(&scene, &mesh.triangles).unwrap();
        let broad = det.broad_phase(&tables);
        (0..positions.len())
            .map(|i| thesis_flag(&scene.bindings, &positions, &tables, &det.sections, &broad, i))
            .collect()
    }

    const THESIS: &str = r#""detect":{"global_criterion":"thesis"}"#;

    #[test]
    fn a_straight_rod_is_never_flagged_by_its_own_neighbourhood() {
        let rig = format!(
            r#"{{"version":1,{THESIS},"curves":[{{"name":"r","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}}]}}"#
        );
        let f = flags(&crate::shapes::tube(0.0, 3.0, 0.4, 60, 16), &rig);
        assert_eq!(f.iter().filter(|&&x| x).count(), 0);
    }

    #[test]
    fn crossing_planes_of_a_tight_fold_are_flagged() {
        // The S fold of Fig 29: its sections swing through each other at non-parallel angles.
        let s = crate::scenes::detection_scenes().into_iter().find(|s| s.name == "s_rod_fold").unwrap();
        let rig = s.rig_json.replacen("{\"version\":1,", &format!("{{\"version\":1,{THESIS},"), 1);
        let f = flags(&s.mesh, &rig);
        let n = f.iter().filter(|&&x| x).count();
        assert!(n > 20 && n < f.len() / 2, "{n} of {} flagged", f.len());
    }

    #[test]
    fn parallel_planes_are_its_blind_spot() {
        // Two straight rods pushed into each other side by side: every plane pair is parallel
        // (eq 22), so the thesis's test sees nothing (§4.2.1.3) though the rods overlap.
        let mut mesh = crate::shapes::tube(0.0, 3.0, 0.4, 60, 16);
        mesh.append(&crate::shapes::tube(0.0, 3.0, 0.4, 60, 16), |p| p + DVec3::new(0.0, 0.0, 0.5));
        let rig = format!(
            r#"{{"version":1,{THESIS},"curves":[{{"name":"a","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}},
            {{"name":"b","control_points":[[0,0,0.5],[1,0,0.5],[2,0,0.5],[3,0,0.5]]}}]}}"#
        );
        assert!(flags(&mesh, &rig).iter().all(|&x| !x));
        // Tilt the second rod by a few degrees and the planes cross: now it fires.
        let tilted = rig
            .replace("[3,0,0.5]]", "[3,0.4,0.5]]")
            .replace("[2,0,0.5]", "[2,0.27,0.5]")
            .replace("[1,0,0.5]", "[1,0.13,0.5]");
        let mut moved = crate::shapes::tube(0.0, 3.0, 0.4, 60, 16);
        moved.append(&crate::shapes::tube(0.0, 3.0, 0.4, 60, 16), |p| p + DVec3::new(0.0, 0.133 * p.x, 0.5));
        assert!(flags(&moved, &tilted).iter().any(|&x| x), "crossing planes of overlapping rods are found");
    }
}
