//! The fold sweep (`scenes::fold_sweep`: U, elbow, S and stadium bends from 0.4 r to 1.15 r, three
//! densities, two frame methods; `scenes::dense_sweep`: the folding bends at 3× and 5× the finest
//! density) scored against the exact oracle.

use axdeform::scenes::{dense_sweep, fold_sweep};

use crate::detect_global::score_scene;

/// Every scene where the oracle finds an intersection scores precision ≥ 0.95 and recall ≥ 0.95,
/// except the crossings of mesh resolution only (bends wider than the rod, where the smooth
/// axial map is clean but a coarse mesh's faces still cut the inner side): there the default
/// (exact pass on candidate faces, seeded by near-fold vertices) must not over-flag, and
/// `detect.exact: "all"` must find them. Where the oracle finds nothing, nothing is flagged.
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
        if r.precision < 0.95 || (smooth_map_intersects && r.recall < 0.95) {
            failures.push(format!("{}: precision {:.3} recall {:.3}", s.label, r.precision, r.recall));
        }
        if !smooth_map_intersects {
            // Crossings of mesh resolution only: `exact: "all"` must find them.
            let mut all = axdeform::scenes::Scene {
                rig_json: s.scene.rig_json.replacen(r#"{"version":1,"#, r#"{"version":1,"detect":{"exact":"all"},"#, 1),
                ..s.scene
            };
            all.mesh = all.mesh.clone();
            let a = score_scene(&all);
            println!(
                "{:<44} exact all: flagged {:>5} crossing {:>5}  P {:.3} R {:.3}",
                s.label,
                a.detection.flagged.len(),
                a.detection.crossing_faces,
                a.precision,
                a.recall
            );
            if a.precision < 0.95 || a.recall < 0.95 {
                failures.push(format!("{} (exact all): precision {:.3} recall {:.3}", s.label, a.precision, a.recall));
            }
        }
    }
    assert_eq!(scored, 120);
    assert!(intersecting >= 96, "{intersecting}");
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The dense sweep (rings 0.04 r and 0.024 r apart, where precision once fell to 0.75: a fold's
/// and a dilation's extra ring of flags is a large share of a small truth there), scored on both
/// backends against the oracle of the CPU's positions: precision and recall ≥ 0.95 on every pose,
/// the GPU's detection the CPU's finish of its own flags (`assert_gpu_detection`).
#[test]
fn the_dense_sweep_scores_above_the_targets_on_both_backends() {
    use axdeform::BoundScene;
    use axdeform::detect::{Detector, oracle};
    use axdeform::gpu::GpuEngine;
    let ctx = crate::common::gpu("the_dense_sweep_scores_above_the_targets_on_both_backends");
    let mut failures = Vec::new();
    let scenes = dense_sweep();
    assert_eq!(scenes.len(), 48);
    for s in scenes {
        let scene = BoundScene::bind(crate::common::rig(&s.scene.rig_json), s.scene.mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let positions = scene.deform_cpu(&tables);
        let detector = Detector::of_scene(&scene, &s.scene.mesh.triangles).unwrap();
        let truth = oracle::truth(&positions, &s.scene.mesh.triangles);
        assert!(!truth.vertices.is_empty(), "{}: the oracle finds no intersection", s.label);
        let cpu = detector.detect_cpu(&scene.bindings, &tables, &positions);
        let mut scores = vec![("cpu", oracle::score(&cpu.flagged, &truth.vertices))];
        if let Some(ctx) = ctx {
            let mut engine = GpuEngine::new(ctx, &scene).unwrap();
            let flags = crate::common::gpu_detect_flags(&mut engine, &scene, &detector, &detector.broad_phase(&tables));
            crate::common::assert_gpu_detection(&s.label, &mut engine, &detector, &flags);
            let gpu = engine.read_detection().unwrap();
            scores.push(("gpu", oracle::score(&gpu.flagged, &truth.vertices)));
        }
        println!(
            "{:<36} vertices {:>6} truth {:>5} flagged {:>5} unconfirmed {:>4} near {:>5} tested {:>6}  {}",
            s.label,
            positions.len(),
            truth.vertices.len(),
            cpu.flagged.len(),
            cpu.unconfirmed.len(),
            cpu.near,
            cpu.exact_faces,
            scores.iter().map(|(b, (p, r))| format!("{b} P {p:.3} R {r:.3}")).collect::<Vec<_>>().join("  ")
        );
        for (backend, (p, r)) in scores {
            if p < 0.95 || r < 0.95 {
                failures.push(format!("{} ({backend}): precision {p:.3} recall {r:.3}", s.label));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Tight folds at high density (`scenes::tight_folds`: S and U tubes of radius r turned at
/// 0.5, 0.6 and 0.8 r, rings 0.05, 0.1 and 0.2 r apart, both frame methods; the inside of each
/// turn folds through itself many rings deep): `flagged_vertices` is what crosses or is inside
/// — never a fold or a ring around it for that alone — with precision and recall ≥ 0.98 against
/// the exact oracle on every scene, on the f64 reference, the GPU and the fast CPU backend.
#[test]
fn tight_folds_flag_what_crosses_or_is_inside_on_every_backend() {
    use axdeform::detect::{Detector, oracle};
    use axdeform::gpu::GpuEngine;
    use axdeform::{Backend, BoundScene, Deformer};
    use std::sync::Arc;
    let ctx = crate::common::gpu("tight_folds_flag_what_crosses_or_is_inside_on_every_backend");
    let mut failures = Vec::new();
    let scenes = axdeform::scenes::tight_folds();
    assert_eq!(scenes.len(), 36);
    let mut orange_only = 0;
    for s in scenes {
        let triangles = s.scene.mesh.triangles.clone();
        let scene =
            Arc::new(BoundScene::bind(crate::common::rig(&s.scene.rig_json), s.scene.mesh.positions.clone()).unwrap());
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let positions = scene.deform_cpu(&tables);
        let detector = Detector::of_scene(&scene, &triangles).unwrap();
        let truth = oracle::truth(&positions, &triangles);
        assert!(truth.closed && truth.inside > 0, "{}: a closed tube with vertices inside", s.label);
        let cpu = detector.detect_cpu(&scene.bindings, &tables, &positions);
        assert!(!cpu.folds.is_empty(), "{}: the turns fold", s.label);
        let mut scores = vec![("cpu", oracle::score(&cpu.flagged, &truth.vertices))];
        // A fold vertex is flagged only where it crosses or is inside (precision against the
        // oracle says so); those that do neither stay orange.
        let fold_only = cpu.folds.iter().filter(|v| cpu.flagged.binary_search(v).is_err()).count();
        orange_only += fold_only;
        let mut fast = Deformer::new(Backend::CpuFast, None, Arc::clone(&scene), triangles.clone().into()).unwrap();
        fast.pose(&scene.rig).unwrap();
        scores.push(("cpu-fast", oracle::score(&fast.detect().unwrap().flagged, &truth.vertices)));
        if let Some(ctx) = ctx {
            let mut engine = GpuEngine::new(ctx, &scene).unwrap();
            let flags = crate::common::gpu_detect_flags(&mut engine, &scene, &detector, &detector.broad_phase(&tables));
            crate::common::assert_gpu_detection(&s.label, &mut engine, &detector, &flags);
            let gpu = engine.read_detection().unwrap();
            scores.push(("gpu", oracle::score(&gpu.flagged, &truth.vertices)));
        }
        println!(
            "{:<40} vertices {:>6} truth {:>5} flagged {:>5} folds {:>5} (orange only {:>4})  {}",
            s.label,
            positions.len(),
            truth.vertices.len(),
            cpu.flagged.len(),
            cpu.folds.len(),
            fold_only,
            scores.iter().map(|(b, (p, r))| format!("{b} P {p:.3} R {r:.3}")).collect::<Vec<_>>().join("  ")
        );
        for (backend, (p, r)) in scores {
            if p < 0.98 || r < 0.98 {
                failures.push(format!("{} ({backend}): precision {p:.3} recall {r:.3}", s.label));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
    println!("fold vertices neither crossing nor inside (orange only), all scenes: {orange_only}");
}

/// Two rods crossing at rest (a thin one pushed through a thick one, like an eye or a limb put
/// into a body): the rest's crossings are reported as such and flag nothing; a pose that moves
/// something else flags nothing; a pose that makes a new crossing is flagged.
#[test]
fn parts_crossing_at_rest_are_rest_crossings_and_only_what_a_pose_adds_is_flagged() {
    use axdeform::BoundScene;
    use axdeform::detect::{Detector, oracle};
    use glam::DVec3;
    let mut mesh = axdeform::shapes::tube(0.0, 4.0, 0.3, 80, 16);
    // The pin along +Z through the body at x = 1 (tube along +X turned onto +Z).
    let pin = axdeform::shapes::tube(0.0, 2.0, 0.1, 40, 8);
    mesh.append(&pin, |p| DVec3::new(1.0 + p.y, p.z, p.x - 1.0));
    let body = r#"{"name":"body","control_points":[[0,0,0],[0.5,0,0],[1,0,0],[1.5,0,0],[2,0,0],[2.5,0,0],[3,0,0],[3.5,0,0],[4,0,0]]POSE}"#;
    let pin_curve = r#"{"name":"pin","control_points":[[1,0,-1],[1,0,-0.5],[1,0,0],[1,0,0.5],[1,0,1]]PIN}"#;
    let rig_with = |pose: &str, pin_pose: &str| {
        format!(r#"{{"version":1,"curves":[{},{}]}}"#, body.replace("POSE", pose), pin_curve.replace("PIN", pin_pose))
    };
    let detect = |rig_json: &str| {
        let scene = BoundScene::bind(crate::common::rig(rig_json), mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let posed = scene.deform_cpu(&tables);
        let d = Detector::of_scene(&scene, &mesh.triangles).unwrap();
        (d.detect_cpu(&scene.bindings, &tables, &posed), posed)
    };
    // At rest: the pin's faces cross the body's; none of it is flagged.
    let (rest, _) = detect(&rig_with("", ""));
    assert!(rest.rest_crossing_faces.unwrap() > 20, "{:?}", rest.rest_crossing_faces);
    assert!(rest.flagged.is_empty(), "{} flagged at rest", rest.flagged.len());
    // The body's far end lifted: the joint at x = 1 does not move; nothing is flagged.
    let lift = r#","pose":{"control_points":[[0,0,0],[0.5,0,0],[1,0,0],[1.5,0,0],[2,0,0],[2.5,0,0],[3,0.3,0],[3.5,0.7,0],[4,1.2,0]]}"#;
    let (lifted, _) = detect(&rig_with(lift, ""));
    assert!(lifted.flagged.is_empty(), "{} flagged", lifted.flagged.len());
    // The body's far end curled back down onto the pin's top: a new crossing, flagged where
    // the oracle (all faces, the rest's pairs left out) finds it.
    let curl = r#","pose":{"control_points":[[0,0,0],[0.5,0,0],[1,0,0],[1.5,0,0],[2,0,0],[2.6,0,0.4],[2.4,0,1.0],[1.6,0,1.1],[1.0,0,0.9]]}"#;
    let (curled, posed) = detect(&rig_with(curl, ""));
    assert!(curled.crossing_faces > 0 && !curled.flagged.is_empty(), "{curled:?}");
    let truth = oracle::truth(&posed, &mesh.triangles);
    let (precision, _) = oracle::score(&curled.flagged, &truth.vertices);
    assert!(precision > 0.9, "{precision}");
    // The new crossing is at the curled tip (x ≤ 1.8 along the body's far end or the pin's top).
    assert!(curled.flagged.iter().all(|&v| posed[v as usize].z > 0.4), "flags outside the new contact");
}

/// The same two-part mesh, and the fold sweep's scenes under `exact: "all"`, whole on the GPU:
/// its detection is the CPU's finish of the same flags (pairs within rounding excepted), the
/// rest's crossings are found when a pose first needs them, and only what a pose adds is
/// flagged.
#[test]
fn gpu_detection_reports_rest_crossings_and_every_exact_mode_as_the_cpu() {
    use axdeform::BoundScene;
    use axdeform::detect::Detector;
    use axdeform::gpu::GpuEngine;
    use glam::DVec3;
    let Some(ctx) = crate::common::gpu("gpu_detection_reports_rest_crossings_and_every_exact_mode_as_the_cpu") else {
        return;
    };
    let run = |name: &str, mesh: &axdeform::mesh::Mesh, rig_json: &str| {
        let scene = BoundScene::bind(crate::common::rig(rig_json), mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let detector = Detector::of_scene(&scene, &mesh.triangles).unwrap();
        let mut engine = GpuEngine::new(ctx, &scene).unwrap();
        let flags = crate::common::gpu_detect_flags(&mut engine, &scene, &detector, &detector.broad_phase(&tables));
        assert!(!engine.rest_zone_ready(), "{name}: the rest's contacts wait for a pose that needs them");
        let marginal = crate::common::assert_gpu_detection(name, &mut engine, &detector, &flags);
        (engine.read_detection().unwrap(), marginal)
    };
    let mut mesh = axdeform::shapes::tube(0.0, 4.0, 0.3, 80, 16);
    let pin = axdeform::shapes::tube(0.0, 2.0, 0.1, 40, 8);
    mesh.append(&pin, |p| DVec3::new(1.0 + p.y, p.z, p.x - 1.0));
    let body = r#"{"name":"body","control_points":[[0,0,0],[0.5,0,0],[1,0,0],[1.5,0,0],[2,0,0],[2.5,0,0],[3,0,0],[3.5,0,0],[4,0,0]]POSE}"#;
    let pin_curve = r#"{"name":"pin","control_points":[[1,0,-1],[1,0,-0.5],[1,0,0],[1,0,0.5],[1,0,1]]}"#;
    let curl = r#","pose":{"control_points":[[0,0,0],[0.5,0,0],[1,0,0],[1.5,0,0],[2,0,0],[2.6,0,0.4],[2.4,0,1.0],[1.6,0,1.1],[1.0,0,0.9]]}"#;
    for exact in ["candidates", "all"] {
        let rig_with = |pose: &str| {
            format!(
                r#"{{"version":1,"detect":{{"exact":"{exact}"}},"curves":[{},{pin_curve}]}}"#,
                body.replace("POSE", pose)
            )
        };
        let (rest, _) = run(&format!("rest ({exact})"), &mesh, &rig_with(""));
        assert!(rest.flagged.is_empty(), "{exact}: {} flagged at rest", rest.flagged.len());
        if exact == "all" {
            assert!(rest.rest_crossing_faces.unwrap() > 20, "{:?}", rest.rest_crossing_faces);
        }
        let (curled, _) = run(&format!("curled ({exact})"), &mesh, &rig_with(curl));
        assert!(curled.crossing_faces > 0 && !curled.flagged.is_empty(), "{exact}: {curled:?}");
        assert!(curled.rest_crossing_faces.unwrap() > 20, "{exact}: {:?}", curled.rest_crossing_faces);
    }
    // The sweep's poses under `exact: "all"`, every eighth (closed and open curves, both frame
    // methods), on the GPU as on the CPU.
    let mut marginal = 0;
    for (n, s) in axdeform::scenes::fold_sweep().into_iter().enumerate().filter(|(n, _)| n % 8 == 0) {
        let mut json: serde_json::Value = serde_json::from_str(&s.scene.rig_json).unwrap();
        json["detect"]["exact"] = serde_json::json!("all");
        let (found, m) = run(&format!("sweep {n} {}", s.label), &s.scene.mesh, &json.to_string());
        assert_eq!(found.exact_faces, s.scene.mesh.triangles.len(), "{}: every face tested", s.label);
        marginal += m;
    }
    println!("sweep under exact all: {marginal} pairs decided within rounding");
}
