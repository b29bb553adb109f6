//! Prevention (docs/design.md §2 "Prevention"): a pose that would run into itself stops at the
//! contact. On the demo's scenes and the fold sweep: every prevented output is clean by the
//! exact oracle, the next bisection step is not, a clean pose is kept as it is (bit for bit),
//! both backends stop at the same fraction (within a step where a contact is decided within
//! rounding, said); a keyframe animation that would fold is held back frame by frame; the error
//! rows.

use std::path::Path;

use axdeform::detect::Detector;
use axdeform::mesh::Mesh;
use axdeform::prevent::{self, Prevented, Preventer, RESOLUTION};
use axdeform::rig::{ExactMode, Rig};
use axdeform::scene::BoundScene;

use crate::cli::{deform_cpu, run};
use crate::common::{rig, scratch};

/// One scene: (name, mesh, rig). The demo's detection scenes and part of the fold sweep (the
/// bends that fold, coarse, both frame methods, every shape).
fn scenes() -> Vec<(String, Mesh, String, bool)> {
    let mut out: Vec<(String, Mesh, String, bool)> = axdeform::scenes::detection_scenes()
        .into_iter()
        .map(|s| (s.name.to_owned(), s.mesh, s.rig_json, s.intersecting))
        .collect();
    for s in axdeform::scenes::fold_sweep() {
        let keep = (s.label.contains(" 0.40r ") || s.label.contains(" 0.60r ")) && s.label.contains("coarse");
        if keep {
            out.push((s.label.clone(), s.scene.mesh, s.scene.rig_json, s.scene.intersecting));
        }
    }
    out
}

/// The posed positions of `pose` on the CPU reference.
fn positions(scene: &BoundScene, pose: &Rig) -> Vec<glam::DVec3> {
    let (_, tables) = scene.pose(pose).unwrap();
    scene.deform_cpu(&tables)
}

/// Whether `pose` is clean for detection with every face tested (the exact oracle's answer, with
/// the rest's own contacts left out as detection leaves them).
fn clean_by_oracle(scene: &BoundScene, triangles: &[[u32; 3]], pose: &Rig) -> bool {
    let mut settings = scene.rig.detect;
    settings.exact = ExactMode::All;
    let d = Detector::new(settings, &scene.bindings, &scene.rest_positions, &scene.rest_tables, triangles).unwrap();
    let (_, tables) = scene.pose(pose).unwrap();
    d.detect_cpu(&scene.bindings, &tables, &positions(scene, pose)).flagged.is_empty()
}

#[test]
fn prevented_poses_are_clean_and_the_next_step_is_not_on_both_backends() {
    let gpu = crate::common::gpu("prevented_poses_are_clean_and_the_next_step_is_not_on_both_backends");
    let mut stopped = 0;
    for (name, mesh, json, intersecting) in scenes() {
        let scene = BoundScene::bind(rig(&json), mesh.positions.clone()).unwrap();
        let from = prevent::rest_pose(&scene.rig, &scene.rest_tables);
        let (pose, done) =
            Preventer::cpu(&scene, &mesh.triangles).unwrap().stop_at_contact(&scene, &from, &scene.rig).unwrap();
        if done.requested_clean {
            assert!(!intersecting, "{name}: an intersecting scene came out clean");
            assert_eq!(done, Prevented::CLEAN);
            assert_eq!(pose, scene.rig, "{name}: a clean pose is kept as it is");
            continue;
        }
        stopped += 1;
        assert!(done.fraction < 1.0 && done.steps == 8, "{name}: {done:?}");
        assert!(
            clean_by_oracle(&scene, &mesh.triangles, &pose),
            "{name}: pose({}) is not clean by the oracle",
            done.fraction
        );
        let next = prevent::blend(&from, &scene.rig, done.fraction + 1.0 / f64::from(RESOLUTION)).unwrap();
        assert!(
            !clean_by_oracle(&scene, &mesh.triangles, &next),
            "{name}: the step after {} is clean too",
            done.fraction
        );
        if let Some(ctx) = gpu {
            let (_, on_gpu) = Preventer::gpu(ctx, &scene, &mesh.triangles)
                .unwrap()
                .stop_at_contact(&scene, &from, &scene.rig)
                .unwrap();
            let apart = ((on_gpu.fraction - done.fraction) * f64::from(RESOLUTION)).abs();
            assert!(apart <= 1.0 + 1e-9, "{name}: the GPU stops at {}, the CPU at {}", on_gpu.fraction, done.fraction);
            if apart > 0.0 {
                eprintln!(
                    "{name}: GPU {} vs CPU {}: a contact decided within rounding",
                    on_gpu.fraction, done.fraction
                );
            }
        }
    }
    assert!(stopped >= 12, "only {stopped} scenes were stopped");
}

/// The demo's tight U as files: (mesh, rig) in `dir`.
fn tight_u(dir: &Path, extra_detect: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let s = axdeform::scenes::detection_scenes().into_iter().find(|s| s.name == "u_rod_tight").unwrap();
    let mesh = dir.join("u.obj");
    axdeform::mesh::write_atomically(&mesh, |w| {
        axdeform::mesh::obj::write_obj(w, &s.mesh, &s.mesh.vertex_normals(), None)
    })
    .unwrap();
    let json = s.rig_json.replacen("{\"version\":1,", &format!("{{\"version\":1,{extra_detect}"), 1);
    let rig = dir.join("u.json");
    std::fs::write(&rig, json).unwrap();
    (mesh, rig)
}

#[test]
fn deform_prevent_stops_the_tight_u_and_keeps_a_clean_pose_bit_for_bit() {
    let dir = scratch("prevent_deform");
    let (mesh, rig_path) = tight_u(&dir, "");
    let report = dir.join("report.json");
    let (code, err) =
        deform_cpu(&mesh, &rig_path, &dir.join("out.ply"), &["--prevent", "--report", &report.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_eq!(r["prevent"]["requested_clean"], false, "{r}");
    let fraction = r["prevent"]["fraction"].as_f64().unwrap();
    assert!(fraction > 0.3 && fraction < 1.0, "{fraction}");
    assert_eq!(r["prevent"]["steps"], 8);
    assert_eq!(r["detection"]["flagged_vertices"].as_array().unwrap().len(), 0, "{r}");
    // The same with detect.prevent in the rig.
    let (_, in_rig) = tight_u(&dir, r#""detect":{"prevent":true},"#);
    let (code, err) = deform_cpu(&mesh, &in_rig, &dir.join("rig.ply"), &[]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read(dir.join("out.ply")).unwrap(), std::fs::read(dir.join("rig.ply")).unwrap());
    // A clean pose: --prevent changes nothing, bit for bit.
    let gentle = axdeform::scenes::detection_scenes().into_iter().find(|s| s.name == "u_rod_gentle").unwrap();
    std::fs::write(dir.join("gentle.json"), &gentle.rig_json).unwrap();
    let (code, err) = deform_cpu(&mesh, &dir.join("gentle.json"), &dir.join("plain.ply"), &["--detect"]);
    assert_eq!(code, 0, "{err}");
    let (code, err) = deform_cpu(
        &mesh,
        &dir.join("gentle.json"),
        &dir.join("kept.ply"),
        &["--prevent", "--report", &report.display().to_string()],
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read(dir.join("plain.ply")).unwrap(), std::fs::read(dir.join("kept.ply")).unwrap());
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_eq!(r["prevent"], serde_json::json!({"requested_clean": true, "fraction": 1.0, "steps": 0}));
}

#[test]
fn animate_prevent_holds_a_folding_animation_back_frame_by_frame() {
    let dir = scratch("prevent_animate");
    let (mesh, _) = tight_u(&dir, "");
    // A U of bend radius 1 at 0 s tightening to the demo's 0.22 at 1 s (keyframes every quarter
    // second, so each linear keyframe blend is a U): the legs meet part of the way.
    let u = |bend: f64| -> serde_json::Value {
        let at = axdeform::scenes::u_path(6.0, bend);
        serde_json::json!((0..25).map(|i| at(6.0 * f64::from(i) / 24.0).to_array()).collect::<Vec<_>>())
    };
    let straight: Vec<[f64; 3]> = (0..25).map(|i| [6.0 * f64::from(i) / 24.0, 0.0, 0.0]).collect();
    let keyframes: Vec<serde_json::Value> = [(0.0, 1.0), (0.25, 0.7), (0.5, 0.45), (0.75, 0.3), (1.0, 0.22)]
        .iter()
        .map(|&(time, bend)| serde_json::json!({"time": time, "curves": {"axis": {"pose": {"through_points": u(bend)}}}}))
        .collect();
    let doc = serde_json::json!({"version": 1, "curves": [{"name": "axis", "through_points": straight}],
        "animation": {"fps": 8, "keyframes": keyframes}});
    std::fs::write(dir.join("fold.json"), doc.to_string()).unwrap();
    let out = dir.join("frames");
    let args = |o: &Path| {
        vec![
            "animate".to_owned(),
            "--mesh".into(),
            mesh.display().to_string(),
            "--rig".into(),
            dir.join("fold.json").display().to_string(),
            "--out-dir".into(),
            o.display().to_string(),
            "--backend".into(),
            "cpu".into(),
        ]
    };
    let mut a = args(&out);
    a.push("--prevent".into());
    let (code, err) = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 0, "{err}");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("animation.json")).unwrap()).unwrap();
    let frames = report["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 9);
    let held = report["frames_held_back"].as_u64().unwrap();
    assert!(held >= 2, "{report}");
    // Early frames are clean as asked; once held, every later frame is held too (the legs stay
    // at the contact) and each output frame is clean.
    assert_eq!(frames[0]["requested_clean"], true);
    let first_held = frames.iter().position(|f| f["requested_clean"] == false).unwrap();
    assert!(frames[first_held..].iter().all(|f| f["requested_clean"] == false), "{report}");
    for i in 0..frames.len() {
        let posed = axdeform::mesh::read_mesh(&out.join(format!("frame_{i:04}.ply"))).unwrap();
        let truth = axdeform::detect::oracle::truth(&posed.positions, &posed.triangles);
        assert_eq!(truth.crossing_pairs, 0, "frame {i}: faces cross");
    }
    // Without prevention the last frame's legs pass through each other.
    let (code, err) = run(&args(&dir.join("plain")).iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 0, "{err}");
    let last = axdeform::mesh::read_mesh(&dir.join("plain").join("frame_0008.ply")).unwrap();
    assert!(axdeform::detect::oracle::truth(&last.positions, &last.triangles).crossing_pairs > 0);
    assert!(!dir.join("plain").join("animation.json").exists());
}

#[test]
fn prevent_errors_name_the_place() {
    let dir = scratch("prevent_errors");
    // --prevent with detection turned off in the rig.
    let (mesh, off) = tight_u(&dir, r#""detect":{"local":false,"global":false},"#);
    let (code, err) = deform_cpu(&mesh, &off, &dir.join("o.ply"), &["--prevent"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--prevent") && err.contains("detection off"), "{err}");
    assert!(!dir.join("o.ply").exists());
    // detect.prevent in a rig that turns detection off.
    let (_, both) = tight_u(&dir, r#""detect":{"prevent":true,"local":false,"global":false},"#);
    let (code, err) = deform_cpu(&mesh, &both, &dir.join("o.ply"), &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("detect.prevent") && err.lines().count() == 1, "{err}");
    // A curve that cannot blend: a handle whose tangent turns against the rest's has no
    // direction halfway.
    let s = axdeform::scenes::detection_scenes().into_iter().find(|s| s.name == "u_rod_tight").unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&s.rig_json).unwrap();
    doc["curves"][0]["handles"] = serde_json::json!([{"t": 0.5, "tangent": [-1, 0, 0]}]);
    std::fs::write(dir.join("against.json"), doc.to_string()).unwrap();
    let (code, err) = deform_cpu(&mesh, &dir.join("against.json"), &dir.join("o.ply"), &["--prevent"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("against.json") && err.contains("curves[0].handles[0].tangent") && err.contains("cannot blend"),
        "{err}"
    );
    assert!(!dir.join("o.ply").exists());
}

/// Prevention's early-answering clean test on the CPU says what the whole detection says: on the
/// demo's scenes (as posed and at rest) and the sweep's coarse poses, clean exactly where nothing
/// is flagged.
#[test]
fn the_cpus_early_clean_test_is_the_whole_detections_answer() {
    let (mut clean, mut not) = (0, 0);
    for (name, mesh, json, _) in scenes() {
        let scene = BoundScene::bind(rig(&json), mesh.positions.clone()).unwrap();
        let detector = Detector::of_scene(&scene, &mesh.triangles).unwrap();
        for pose in [scene.rig.clone(), prevent::rest_pose(&scene.rig, &scene.rest_tables)] {
            let (_, tables) = scene.pose(&pose).unwrap();
            let positions = scene.deform_cpu(&tables);
            let whole = detector.detect_cpu(&scene.bindings, &tables, &positions).flagged.is_empty();
            assert_eq!(detector.is_clean_cpu(&scene.bindings, &tables, &positions), whole, "{name}");
            if whole { clean += 1 } else { not += 1 }
        }
    }
    assert!(clean >= 10 && not >= 10, "{clean} clean, {not} not");
}

/// The GPU's verdict alone ([`GpuEngine::set_verdict_only`]: prevention's steps, where the face
/// passes stop at the first new crossing pair and no inside test follows one) is the whole
/// detection's answer: on the demo's scenes and the sweep's coarse poses, as posed, at rest and
/// at three fractions between, its count is zero exactly where the whole detection flags
/// nothing, and never more than the whole detection's count.
#[test]
fn the_gpus_verdict_alone_is_the_whole_detections_answer() {
    let Some(ctx) = crate::common::gpu("the_gpus_verdict_alone_is_the_whole_detections_answer") else { return };
    let (mut clean, mut not, mut fewer) = (0, 0, 0);
    for (name, mesh, json, _) in scenes() {
        let scene = BoundScene::bind(rig(&json), mesh.positions.clone()).unwrap();
        let detector = Detector::of_scene(&scene, &mesh.triangles).unwrap();
        let _ = detector.rest_contacts();
        let mut engine = axdeform::gpu::GpuEngine::new(ctx, &scene).unwrap();
        engine.set_faces(&mesh.triangles).unwrap();
        engine.set_detection(true, &scene.rig);
        engine.prepare_detection(&detector).unwrap();
        let rest = prevent::rest_pose(&scene.rig, &scene.rest_tables);
        let mut poses = vec![scene.rig.clone(), rest.clone()];
        for s in [0.25, 0.5, 0.75] {
            poses.push(prevent::blend(&rest, &scene.rig, s).unwrap());
        }
        for (p, pose) in poses.iter().enumerate() {
            let (posed, tables) = scene.pose(pose).unwrap();
            let broad = detector.broad_phase(&tables);
            // The whole detection's count and flagged set, read off one run; then the verdict's.
            run_pose(&mut engine, &detector, &posed, &broad, false);
            let whole = engine.read_intersection_count_of(&detector).unwrap();
            let flagged = engine.read_detection().unwrap().flagged.len();
            run_pose(&mut engine, &detector, &posed, &broad, true);
            let verdict = engine.read_intersection_count_of(&detector).unwrap();
            assert_eq!(whole == 0, flagged == 0, "{name}, pose {p}: the whole count {whole}, {flagged} flagged");
            assert_eq!(verdict == 0, whole == 0, "{name}, pose {p}: verdict {verdict}, whole {whole}");
            assert!(verdict <= whole, "{name}, pose {p}: verdict {verdict} > whole {whole}");
            if whole == 0 {
                clean += 1
            } else {
                not += 1
            }
            if verdict < whole {
                fewer += 1;
            }
        }
    }
    assert!(clean >= 10 && not >= 10, "{clean} clean, {not} not");
    // The early stop is taken (else the test would not tell the verdict mode from the whole).
    assert!(fewer > 0, "the verdict stopped early on no pose");
    eprintln!("verdict alone: {clean} clean, {not} not clean ({fewer} counted short)");
}

/// Runs one pose and its detection on `engine`, asking for the verdict alone or the whole.
fn run_pose(
    engine: &mut axdeform::gpu::GpuEngine,
    detector: &Detector,
    posed: &[axdeform::pose::hierarchy::PosedCurve],
    broad: &axdeform::detect::broad::BroadPhase,
    verdict_only: bool,
) {
    engine.set_verdict_only(verdict_only).unwrap();
    crate::common::run_pose_detection(engine, detector, posed, broad);
}
