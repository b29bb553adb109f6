//! Global (overlap) detection scored against the exact oracle on the thesis's scenes.

use axdeform::BoundScene;
use axdeform::detect::{Detection, Detector, oracle};
use axdeform::scenes::{Scene, detection_scenes};

use crate::common::rig;

/// A scene bound, posed on the CPU and detected; with the oracle's labels.
pub struct Scored {
    pub name: &'static str,
    pub detection: Detection,
    pub truth: oracle::Truth,
    pub precision: f64,
    pub recall: f64,
}

pub fn score_scene(s: &Scene) -> Scored {
    let scene = BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone());
    let (_, tables) = scene.pose(&scene.rig);
    let positions = scene.deform_cpu(&tables);
    let detector =
        Detector::new(scene.rig.detect, &scene.bindings, &scene.rest_positions, &scene.rest_tables, &s.mesh.triangles);
    let detection = detector.detect_cpu(&scene.bindings, &tables, &positions);
    let truth = oracle::truth(&positions, &s.mesh.triangles);
    let (precision, recall) = oracle::score(&detection.flagged, &truth.vertices);
    Scored { name: s.name, detection, truth, precision, recall }
}

#[test]
fn thesis_scenes_score_against_the_oracle() {
    let mut failures = Vec::new();
    for s in detection_scenes() {
        let r = score_scene(&s);
        println!(
            "{:<16} truth {:>5} (inside {:>5}, pairs {:>5})  flagged {:>5} overlap {:>5} folds {:>5} crossing {:>4}  P {:.3} R {:.3}",
            r.name,
            r.truth.vertices.len(),
            r.truth.inside,
            r.truth.crossing_pairs,
            r.detection.flagged.len(),
            r.detection.overlaps.len(),
            r.detection.folds.len(),
            r.detection.crossing_faces,
            r.precision,
            r.recall
        );
        if s.intersecting {
            if r.truth.vertices.is_empty() {
                failures.push(format!("{}: the oracle finds no intersection", s.name));
            }
            if r.precision < 0.8 || r.recall < 0.9 {
                failures.push(format!("{}: precision {:.3} recall {:.3}", s.name, r.precision, r.recall));
            }
        } else {
            if !r.truth.vertices.is_empty() {
                failures.push(format!("{}: the oracle finds {} vertices", s.name, r.truth.vertices.len()));
            }
            if !r.detection.flagged.is_empty() {
                failures.push(format!("{}: {} vertices flagged on a clean scene", s.name, r.detection.flagged.len()));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn debug_fingers() {
    use axdeform::detect::winding::{OverlapInput, winding};
    let s = detection_scenes().into_iter().find(|s| s.name == "finger_rods").unwrap();
    let scene = BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone());
    let (_, tables) = scene.pose(&scene.rig);
    let positions = scene.deform_cpu(&tables);
    let detector =
        Detector::new(scene.rig.detect, &scene.bindings, &scene.rest_positions, &scene.rest_tables, &s.mesh.triangles);
    let broad = detector.broad_phase(&tables);
    println!("busy {}", broad.busy_segments());
    let truth = oracle::truth(&positions, &s.mesh.triangles);
    let input = OverlapInput { bindings: &scene.bindings, positions: &positions, tables: &tables, sections: &detector.sections, broad: &broad };
    for &v in truth.vertices.iter().step_by(10) {
        let b = scene.bindings[v as usize];
        let k = tables[b.curve as usize].interval(b.t).1;
        let g = b.curve as usize * broad.segments_per_curve + k;
        println!("v {v} curve {} t {:.3} p {:?} w {:?} cands {}", b.curve, b.t, positions[v as usize], winding(&input, v as usize), broad.of(g).len());
    }
    println!("sections c0 k500 {:?}", &detector.sections.radii[500*16..501*16]);
    println!("caps {:?}", detector.sections.caps);
}
