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

/// The WGSL detect pass gives the CPU reference's per-vertex flags on every scene, except
/// vertices where a decision was within the documented margin; the finished flags agree.
#[test]
fn gpu_flags_match_cpu_on_every_scene() {
    use axdeform::detect::{FLAG_FOLD, FLAG_OVERLAP, FLAG_UNCERTAIN};
    use axdeform::frames::hierarchy;
    use axdeform::gpu::GpuEngine;
    let Some(ctx) = crate::common::gpu("gpu_flags_match_cpu_on_every_scene") else { return };
    for s in detection_scenes() {
        let scene = BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone());
        let (_, tables) = scene.pose(&scene.rig);
        let cpu_positions = scene.deform_cpu(&tables);
        let detector = Detector::new(
            scene.rig.detect,
            &scene.bindings,
            &scene.rest_positions,
            &scene.rest_tables,
            &s.mesh.triangles,
        );
        let broad = detector.broad_phase(&tables);
        let cpu = detector.per_vertex(&scene.bindings, &tables, &cpu_positions, &broad);
        let mut engine = GpuEngine::new(ctx, &scene.rig, &scene.bindings, &scene.rest_positions).unwrap();
        engine.upload_pose(&hierarchy::resolve(&scene.rig, &scene.rest_tables), &scene.rig).unwrap();
        engine.upload_detection(&detector.sections, &broad).unwrap();
        engine
            .run(|e| {
                engine.encode_frames(e);
                engine.encode_deform(e);
                engine.encode_detect(e);
            })
            .unwrap();
        let gpu = engine.read_flags().unwrap();
        let mut uncertain = 0;
        for (i, (&c, &g)) in cpu.iter().zip(&gpu).enumerate() {
            if c & FLAG_UNCERTAIN != 0 {
                uncertain += 1;
                continue;
            }
            assert_eq!(c & (FLAG_FOLD | FLAG_OVERLAP), g, "{}: vertex {i} (cpu {c:#b}, gpu {g:#b})", s.name);
        }
        assert!(uncertain * 20 < cpu.len(), "{}: {uncertain} uncertain vertices", s.name);
        let positions: Vec<glam::DVec3> = engine
            .read_positions()
            .unwrap()
            .iter()
            .map(|p| glam::DVec3::new(p[0].into(), p[1].into(), p[2].into()))
            .collect();
        let (on_gpu, on_cpu) = (detector.finish(&gpu, &positions), detector.finish(&cpu, &cpu_positions));
        let differ = on_gpu.flagged.iter().filter(|v| on_cpu.flagged.binary_search(v).is_err()).count()
            + on_cpu.flagged.iter().filter(|v| on_gpu.flagged.binary_search(v).is_err()).count();
        println!("{}: {uncertain} uncertain, {differ} finished flags differ", s.name);
        assert!(differ <= 2 * uncertain + on_cpu.flagged.len() / 100, "{}: {differ} finished flags differ", s.name);
    }
}
