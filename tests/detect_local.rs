//! The local fold test (eq 31–32) against the analytic answer on a rod bent into a half circle.

use axdeform::BoundScene;
use axdeform::detect::{fold_measure, fold_vertices};
use axdeform::rig::LocalCriterion;
use axdeform::shapes;
use glam::DVec3;

use crate::common::{points_json, rig, scratch};

/// Radius of the half circle the rod is bent into, and the rod's own radius (thicker: it folds).
const BEND: f64 = 0.5;
const ROD: f64 = 0.7;

fn bent_rod() -> (BoundScene, Vec<DVec3>) {
    let length = std::f64::consts::PI * BEND;
    let n = 16;
    let rest: Vec<DVec3> = (0..=n).map(|i| DVec3::new(length * i as f64 / n as f64, 0.0, 0.0)).collect();
    // A half circle of radius BEND from the origin, heading +X, centre (0, BEND, 0).
    let pose: Vec<DVec3> = (0..=n)
        .map(|i| {
            let a = std::f64::consts::PI * i as f64 / n as f64;
            DVec3::new(BEND * a.sin(), BEND - BEND * a.cos(), 0.0)
        })
        .collect();
    let json = format!(
        r#"{{"version":1,"curves":[{{"name":"rod","through_points":{},"pose":{{"through_points":{}}}}}]}}"#,
        points_json(&rest),
        points_json(&pose)
    );
    let mesh = shapes::tube(0.2, length - 0.2, ROD, 30, 24);
    (BoundScene::bind(rig(&json), mesh.positions.clone()).unwrap(), mesh.positions)
}

#[test]
fn fold_flags_match_the_half_circle_analytically() {
    let (scene, _) = bent_rod();
    let (_, tables) = scene.pose(&scene.rig).unwrap();
    let deformed = scene.deform_cpu(&tables);
    let centre = DVec3::new(0.0, BEND, 0.0);
    for criterion in [LocalCriterion::PrincipalNormal, LocalCriterion::Conservative] {
        let flags = fold_vertices(&scene.bindings, &tables, criterion);
        let (mut agree, mut folded) = (0, 0);
        for (i, b) in scene.bindings.iter().enumerate() {
            let origin = tables[0].lcf_at(b.t).origin;
            let o = deformed[i] - origin;
            // Exact circle: κ = 1/BEND, N points from the curve point to the centre.
            let n = (centre - origin).normalize();
            let exact = match criterion {
                LocalCriterion::PrincipalNormal => o.dot(n) / BEND,
                LocalCriterion::Conservative => o.length() / BEND,
            };
            // The interpolated circle is a circle to ~1e-3: leave that band out.
            if (exact - 1.0).abs() < 2e-2 {
                continue;
            }
            let flagged = flags.binary_search(&(i as u32)).is_ok();
            assert_eq!(flagged, exact >= 1.0, "{criterion:?} vertex {i}: exact measure {exact}");
            agree += 1;
            folded += usize::from(flagged);
        }
        assert!(agree > 500 && folded > 50, "{criterion:?}: {agree} checked, {folded} folded");
    }
    // The conservative form flags a superset.
    let strict = fold_vertices(&scene.bindings, &tables, LocalCriterion::PrincipalNormal);
    let loose = fold_vertices(&scene.bindings, &tables, LocalCriterion::Conservative);
    assert!(strict.iter().all(|i| loose.binary_search(i).is_ok()) && loose.len() > strict.len());
}

#[test]
fn a_gentle_bend_has_no_folds() {
    let (scene, _) = bent_rod();
    let thin = BoundScene::bind(scene.rig.clone(), shapes::tube(0.2, 1.3, 0.3, 20, 12).positions).unwrap();
    let (_, tables) = thin.pose(&thin.rig).unwrap();
    assert!(fold_vertices(&thin.bindings, &tables, LocalCriterion::PrincipalNormal).is_empty());
    // The measure is the axial map's: a straight rest rod never folds.
    let (_, rest_tables) = thin
        .pose(&rig(r#"{"version":1,"curves":[{"name":"r","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]}"#))
        .unwrap();
    assert!(thin.bindings.iter().all(|b| fold_measure(b, &rest_tables, LocalCriterion::Conservative) == 0.0));
}

#[test]
fn deform_detect_colours_folds_orange_and_reports_them() {
    let (scene, rest) = bent_rod();
    let dir = scratch("detect_cli");
    let mesh = axdeform::mesh::Mesh { positions: rest, triangles: shapes::tube(0.2, 1.0, ROD, 30, 24).triangles };
    axdeform::mesh::write_mesh(&dir.join("rod.obj"), &mesh, None).unwrap();
    let rig_json = {
        let r = &scene.rig.curves[0];
        format!(
            r#"{{"version":1,"curves":[{{"name":"rod","through_points":{},"pose":{{"through_points":{}}}}}]}}"#,
            points_json(&r.rest_points.points),
            points_json(&r.pose_points.points)
        )
    };
    std::fs::write(dir.join("rig.json"), &rig_json).unwrap();
    let out = dir.join("out.obj");
    let report = dir.join("r.json");
    let (code, err) = crate::cli::run(&[
        "deform",
        "--mesh",
        &dir.join("rod.obj").display().to_string(),
        "--rig",
        &dir.join("rig.json").display().to_string(),
        "--out",
        &out.display().to_string(),
        "--backend",
        "cpu",
        "--detect",
        "--report",
        &report.display().to_string(),
    ]);
    assert_eq!(code, 0, "{err}");
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let folds: Vec<u64> =
        r["detection"]["fold_vertices"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    // Counts and lists are the library's own detection of the same pose.
    let library = crate::common::library_detection(&mesh, &rig_json);
    assert_eq!(r["detection"]["local"], library.folds.len());
    assert_eq!(folds, library.folds.iter().map(|&v| v as u64).collect::<Vec<_>>());
    assert!(!folds.is_empty() && folds.windows(2).all(|w| w[0] < w[1]), "sorted, non-empty");
    let flagged: Vec<u64> =
        r["detection"]["flagged_vertices"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    assert_eq!(r["detection"]["global"], library.flagged.len());
    assert_eq!(flagged, library.flagged.iter().map(|&v| v as u64).collect::<Vec<_>>());
    // OBJ colours: flagged vertices red, fold-only vertices orange, the others neither.
    let text = std::fs::read_to_string(&out).unwrap();
    let colours: Vec<[f32; 3]> = text
        .lines()
        .filter(|l| l.starts_with("v "))
        .map(|l| {
            let w: Vec<f32> = l.split_whitespace().skip(4).map(|x| x.parse().unwrap()).collect();
            [w[0], w[1], w[2]]
        })
        .collect();
    for (i, c) in colours.iter().enumerate() {
        let (fold, flag) = (folds.contains(&(i as u64)), flagged.contains(&(i as u64)));
        assert_eq!(*c == axdeform::commands::deform::FLAGGED, flag, "vertex {i}");
        assert_eq!(*c == axdeform::commands::deform::FOLD, fold && !flag, "vertex {i}");
    }
    // On the GPU backend the WGSL detect pass answers: the same folds outside the margin.
    if crate::common::gpu("deform_detect_colours_folds_orange_and_reports_them (gpu)").is_none() {
        return;
    }
    let (code, err) = crate::cli::run(&[
        "deform",
        "--mesh",
        &dir.join("rod.obj").display().to_string(),
        "--rig",
        &dir.join("rig.json").display().to_string(),
        "--out",
        &dir.join("gpu.obj").display().to_string(),
        "--backend",
        "gpu",
        "--detect",
        "--report",
        &dir.join("gpu.json").display().to_string(),
    ]);
    assert_eq!(code, 0, "{err}");
    let g: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("gpu.json")).unwrap()).unwrap();
    assert_eq!(g["backend"], "gpu");
    let gpu_folds: Vec<u64> =
        g["detection"]["fold_vertices"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    let (_, tables) = scene.pose(&scene.rig).unwrap();
    for i in 0..scene.bindings.len() as u64 {
        if folds.contains(&i) != gpu_folds.contains(&i) {
            let m = fold_measure(&scene.bindings[i as usize], &tables, LocalCriterion::PrincipalNormal);
            assert!((m - 1.0).abs() < axdeform::detect::FOLD_MARGIN, "vertex {i}: backends disagree at measure {m}");
        }
    }
}

/// The deform pass's fold bits flag the same vertices as the CPU, except within FOLD_MARGIN of the
/// threshold, on the half circle and on random rigs, for both criteria.
#[test]
fn gpu_fold_flags_match_cpu() {
    let Some(ctx) = crate::common::gpu("gpu_fold_flags_match_cpu") else { return };
    let (bent, _) = bent_rod();
    let mut scenes = vec![bent];
    let mut rng = crate::common::Rng(77);
    for _ in 0..6 {
        let r = rig(&crate::common::random_rig(&mut rng, 4.0));
        scenes.push(BoundScene::bind(r, shapes::tube(0.0, 4.0, 0.6, 30, 12).positions).unwrap());
    }
    for (si, scene) in scenes.into_iter().enumerate() {
        for criterion in [LocalCriterion::PrincipalNormal, LocalCriterion::Conservative] {
            let mut r = scene.rig.clone();
            r.detect.local_criterion = criterion;
            let mut engine =
                axdeform::gpu::GpuEngine::from_parts(ctx, &r, &scene.bindings, &scene.rest_positions).unwrap();
            engine.set_detection(true, &r);
            let posed = axdeform::pose::hierarchy::resolve(&r, &scene.rest_tables).unwrap();
            ctx.checked("detect", || {
                engine.upload_pose(&posed)?;
                engine.run(|e| {
                    engine.encode_frames(e);
                    engine.encode_deform(e);
                })
            })
            .unwrap();
            let gpu_flags = engine.read_flags().unwrap();
            let (_, tables) = scene.pose(&r).unwrap();
            let mut compared = 0;
            for (i, b) in scene.bindings.iter().enumerate() {
                let m = fold_measure(b, &tables, criterion);
                if (m - 1.0).abs() < axdeform::detect::FOLD_MARGIN * m.abs().max(1.0) {
                    continue;
                }
                assert_eq!(gpu_flags[i] & 1 == 1, m >= 1.0, "scene {si} {criterion:?} vertex {i}: measure {m}");
                compared += 1;
            }
            assert!(compared > scene.bindings.len() * 9 / 10);
        }
    }
}
