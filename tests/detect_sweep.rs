//! The fold sweep (`scenes::fold_sweep`: U, elbow and stadium bends from 0.4 r to 1.15 r, three
//! densities, two frame methods) scored against the exact oracle.

use axdeform::scenes::fold_sweep;

use crate::detect_global::score_scene;

/// Every scene where the oracle finds an intersection scores precision ≥ 0.9 and recall ≥ 0.95,
/// except the crossings of mesh resolution only (bends wider than the rod, where the smooth
/// axial map is clean but a coarse mesh's faces still cut the inner side): there the default
/// (exact pass on candidate faces) must not over-flag, and finding them is `detect.exact: "all"`'s
/// job. Where the oracle finds nothing, nothing is flagged.
#[test]
fn the_fold_sweep_scores_above_the_targets() {
    let mut failures = Vec::new();
    let (mut scored, mut intersecting) = (0, 0);
    for s in fold_sweep() {
        let r = score_scene(&s.scene);
        println!(
            "{:<44} truth {:>5} flagged {:>5} overlap {:>5} folds {:>5} crossing {:>5}  P {:.3} R {:.3}",
            s.label,
            r.truth.vertices.len(),
            r.detection.flagged.len(),
            r.detection.overlaps.len(),
            r.detection.folds.len(),
            r.detection.crossing_faces,
            r.precision,
            r.recall
        );
        scored += 1;
        if r.truth.vertices.is_empty() {
            if !r.detection.flagged.is_empty() {
                failures.push(format!("{}: {} flagged on a clean pose", s.label, r.detection.flagged.len()));
            }
            continue;
        }
        intersecting += 1;
        let smooth_map_intersects = s.scene.intersecting;
        if r.precision < 0.9 || (smooth_map_intersects && r.recall < 0.95) {
            failures.push(format!("{}: precision {:.3} recall {:.3}", s.label, r.precision, r.recall));
        }
    }
    assert_eq!(scored, 90);
    assert!(intersecting >= 60, "{intersecting}");
    assert!(failures.is_empty(), "{failures:#?}");
}
