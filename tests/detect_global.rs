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
    let scene = BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone()).unwrap();
    let (_, tables) = scene.pose(&scene.rig).unwrap();
    let positions = scene.deform_cpu(&tables);
    let detector = Detector::of_scene(&scene, &s.mesh.triangles).unwrap();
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
            if r.precision < 0.9 || r.recall < 0.95 {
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

/// Asserts the GPU's fold, overlap and near bits equal the CPU's on every vertex the CPU is
/// certain of; returns how many those were.
fn same_flags(cpu: &[u32], gpu: &[u32], what: &str) -> usize {
    use axdeform::detect::{FLAG_FOLD, FLAG_NEAR, FLAG_OVERLAP, FLAG_UNCERTAIN};
    let mut compared = 0;
    for (i, (&c, &g)) in cpu.iter().zip(gpu).enumerate() {
        if c & FLAG_UNCERTAIN == 0 {
            assert_eq!(c & (FLAG_FOLD | FLAG_OVERLAP | FLAG_NEAR), g, "{what}: vertex {i} (cpu {c:#b}, gpu {g:#b})");
            compared += 1;
        }
    }
    compared
}

/// The WGSL detect pass gives the CPU reference's per-vertex flags on every scene, except
/// vertices where a decision was within the documented margin; the finished flags agree.
#[test]
fn gpu_flags_match_cpu_on_every_scene() {
    use axdeform::gpu::GpuEngine;
    let Some(ctx) = crate::common::gpu("gpu_flags_match_cpu_on_every_scene") else { return };
    // Both global criteria: the axial winding count, and the thesis's test (its WGSL twin).
    let with_criterion = |json: &str, criterion: &str| {
        let mut v: serde_json::Value = serde_json::from_str(json).unwrap();
        v["detect"]["global_criterion"] = serde_json::json!(criterion);
        v.to_string()
    };
    let runs = detection_scenes().into_iter().flat_map(|s| {
        ["winding", "thesis"].map(|c| (format!("{} ({c})", s.name), s.mesh.clone(), with_criterion(&s.rig_json, c)))
    });
    for (name, mesh, rig_json) in runs {
        let s = axdeform::scenes::Scene { name: "scene", figure: "", mesh, rig_json, intersecting: false };
        let name = name.as_str();
        let scene = BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let cpu_positions = scene.deform_cpu(&tables);
        let detector = Detector::of_scene(&scene, &s.mesh.triangles).unwrap();
        let broad = detector.broad_phase(&tables);
        let cpu = detector.per_vertex(&scene.bindings, &tables, &cpu_positions, &broad);
        let mut engine = GpuEngine::new(ctx, &scene).unwrap();
        let gpu = crate::common::gpu_detect_flags(&mut engine, &scene, &detector, &broad);
        let uncertain = cpu.len() - same_flags(&cpu, &gpu, name);
        // The rest of detection on the GPU is the CPU's finish of the GPU's flags and positions.
        let positions: Vec<glam::DVec3> = engine
            .read_positions()
            .unwrap()
            .iter()
            .map(|p| glam::DVec3::new(p[0].into(), p[1].into(), p[2].into()))
            .collect();
        let marginal = crate::common::assert_gpu_detection(name, &mut engine, &detector, &gpu);
        assert!(uncertain * 20 < cpu.len(), "{}: {uncertain} uncertain vertices", name);
        let (on_gpu, on_cpu) = (detector.finish(&gpu, &positions), detector.finish(&cpu, &cpu_positions));
        let differ = on_gpu.flagged.iter().filter(|v| on_cpu.flagged.binary_search(v).is_err()).count()
            + on_cpu.flagged.iter().filter(|v| on_gpu.flagged.binary_search(v).is_err()).count();
        println!("{}: {uncertain} uncertain, {marginal} marginal pairs, {differ} finished flags differ", name);
        assert!(differ <= 2 * uncertain + on_cpu.flagged.len() / 100, "{}: {differ} finished flags differ", name);
    }
}

/// Scores of one scene under the three detectors docs/detection.md compares.
fn variants(s: &Scene) -> [(f64, f64); 3] {
    use axdeform::rig::GlobalCriterion;
    let scene = BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone()).unwrap();
    let (_, tables) = scene.pose(&scene.rig).unwrap();
    let positions = scene.deform_cpu(&tables);
    let truth = oracle::truth(&positions, &s.mesh.triangles);
    let mut out = [(0.0, 0.0); 3];
    for (n, (criterion, exact)) in
        [(GlobalCriterion::Winding, true), (GlobalCriterion::Winding, false), (GlobalCriterion::Thesis, false)]
            .into_iter()
            .enumerate()
    {
        let mut settings = scene.rig.detect;
        settings.global_criterion = criterion;
        let d = Detector::new(settings, &scene.bindings, &scene.rest_positions, &scene.rest_tables, &s.mesh.triangles)
            .unwrap();
        let broad = d.broad_phase(&tables);
        let flags = d.per_vertex(&scene.bindings, &tables, &positions, &broad);
        out[n] = oracle::score(&d.finish_with(&flags, &positions, exact).flagged, &truth.vertices);
    }
    out
}

/// docs/detection.md's table: the shipped detector, its per-vertex pass alone (winding count plus one
/// ring, no exact face pass), and the thesis's own test. The per-vertex pass must carry the
/// overlap scenes by itself; the exact pass is what the local fold needs.
#[test]
fn the_detection_guides_table_of_detectors() {
    println!("| scene | oracle | shipped P / R | per-vertex only P / R | thesis test P / R |");
    for s in detection_scenes() {
        let [full, per_vertex, thesis] = variants(&s);
        println!(
            "| {} | {} | {:.2} / {:.2} | {:.2} / {:.2} | {:.2} / {:.2} |",
            s.name,
            if s.intersecting { "intersects" } else { "clean" },
            full.0,
            full.1,
            per_vertex.0,
            per_vertex.1,
            thesis.0,
            thesis.1
        );
        if s.intersecting && s.name != "s_rod_fold" {
            assert!(per_vertex.0 >= 0.8 && per_vertex.1 >= 0.8, "{}: per-vertex pass {per_vertex:?}", s.name);
        }
    }
}

/// Eq: winding count on the straight legs of the tight U is exactly 2 where a vertex is inside
/// the other leg's tube (distance to its axis below R·(1 − margin)) and 1 elsewhere.
#[test]
fn winding_count_on_parallel_legs_is_the_analytic_inside_test() {
    use axdeform::detect::winding::{INSIDE_MARGIN, OverlapInput, winding};
    let s = detection_scenes().into_iter().find(|s| s.name == "u_rod_tight").unwrap();
    let scene = BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone()).unwrap();
    let (_, tables) = scene.pose(&scene.rig).unwrap();
    let positions = scene.deform_cpu(&tables);
    let d = Detector::of_scene(&scene, &s.mesh.triangles).unwrap();
    let broad = d.broad_phase(&tables);
    let input = OverlapInput {
        bindings: &scene.bindings,
        positions: &positions,
        tables: &tables,
        sections: &d.sections,
        broad: &broad,
    };
    // Legs along X at z = 0 and z = 0.44 (bend 0.22), tube radius 0.3; legs end at x ≈ 2.65.
    let (radius, gap) = (0.3, 0.44);
    let mut checked = 0;
    for (i, p) in positions.iter().enumerate() {
        if p.x < 0.3 || p.x > 2.0 {
            continue;
        }
        let own_leg_lower = scene.bindings[i].t < 0.5;
        let other_axis_z = if own_leg_lower { gap } else { 0.0 };
        let dist = p.y.hypot(p.z - other_axis_z);
        let limit = radius * (1.0 - INSIDE_MARGIN);
        if (dist - limit).abs() < 2e-3 * radius {
            continue;
        }
        let w = winding(&input, i);
        assert_eq!(w.count, if dist < limit { 2 } else { 1 }, "vertex {i} at {p:?}: distance {dist}");
        checked += 1;
    }
    assert!(checked > 1000, "{checked}");
}

/// §4.2.1.3: the thesis's test cannot see parallel planes, so it misses the straight legs of the
/// tight U that the winding count catches.
#[test]
fn the_thesis_test_misses_parallel_legs_and_the_winding_count_does_not() {
    use axdeform::rig::GlobalCriterion;
    let s = detection_scenes().into_iter().find(|s| s.name == "u_rod_tight").unwrap();
    let scene = BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone()).unwrap();
    let (_, tables) = scene.pose(&scene.rig).unwrap();
    let positions = scene.deform_cpu(&tables);
    let legs = |flagged: &[u32]| flagged.iter().filter(|&&v| positions[v as usize].x < 1.5).count();
    let mut settings = scene.rig.detect;
    let winding =
        Detector::new(settings, &scene.bindings, &scene.rest_positions, &scene.rest_tables, &s.mesh.triangles)
            .unwrap()
            .detect_cpu(&scene.bindings, &tables, &positions);
    settings.global_criterion = GlobalCriterion::Thesis;
    let thesis = Detector::new(settings, &scene.bindings, &scene.rest_positions, &scene.rest_tables, &s.mesh.triangles)
        .unwrap()
        .detect_cpu(&scene.bindings, &tables, &positions);
    let (w, t) = (legs(&winding.flagged), legs(&thesis.flagged));
    assert!(w > 300 && t * 10 < w, "winding count {w}, thesis test {t} flagged vertices on the legs");
    assert!(!thesis.flagged.is_empty(), "the thesis's test does fire at the bend");
}

/// The broad phase: on gentle poses every segment is clean (a vertex costs one lookup), and on
/// the tight U a busy segment visits a small share of all segments.
#[test]
fn the_broad_phase_keeps_per_vertex_work_local() {
    for (name, busy_share) in
        [("u_rod_gentle", 0.0), ("clean_ring", 0.0), ("twisted_ribbon", 0.0), ("u_rod_tight", 1.0)]
    {
        let s = detection_scenes().into_iter().find(|s| s.name == name).unwrap();
        let scene = BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let d = Detector::of_scene(&scene, &s.mesh.triangles).unwrap();
        let broad = d.broad_phase(&tables);
        let segments = broad.offsets.len() - 1;
        let busy = broad.busy_segments();
        assert!(busy as f64 <= busy_share * segments as f64, "{name}: {busy} of {segments} segments busy");
        if busy > 0 {
            let mean = broad.candidates.len() as f64 / busy as f64;
            assert!(mean < 0.25 * segments as f64, "{name}: {mean} candidates per busy segment of {segments}");
        }
    }
}

/// Eq 34: a tube whose rings are farther apart than its diameter warns and names the curve; a
/// dense one does not.
#[test]
fn coarse_meshes_get_the_density_warning() {
    use axdeform::detect::surface::density_warning;
    let json = r#"{"version":1,"curves":[{"name":"rod","through_points":[[0,0,0],[1,0,0],[3,0,0],[4,0,0]],
        "pose":{"through_points":[[0,0,0],[1,0,0.6],[3,0,0.6],[4,0,0]]}}]}"#;
    for (rings, warns) in [(5, true), (60, false)] {
        let mesh = axdeform::shapes::tube(0.0, 4.0, 0.3, rings, 12);
        let scene = BoundScene::bind(rig(json), mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let positions = scene.deform_cpu(&tables);
        let w = density_warning(&scene.bindings, &tables, &positions, &mesh.triangles);
        assert_eq!(w.is_some(), warns, "{rings} rings");
        if let Some(w) = w {
            let msg = w.message(&["rod".to_owned()]);
            assert!(msg.contains("`rod` t ∈ [0.000, 1.000]") && w.worst_ratio > 1.0, "{msg}");
        }
    }
}

/// `deform --detect` on an overlapping scene: the report's detection fields filled, the flags
/// scored against the oracle, and the GPU backend flagging what the CPU flags.
#[test]
fn deform_detect_reports_overlaps_on_both_backends() {
    let s = detection_scenes().into_iter().find(|s| s.name == "u_rod_tight").unwrap();
    let dir = crate::common::scratch("detect_overlap_cli");
    axdeform::mesh::write_mesh(&dir.join("rod.obj"), &s.mesh, None).unwrap();
    std::fs::write(dir.join("rig.json"), &s.rig_json).unwrap();
    let library = crate::common::library_detection(&s.mesh, &s.rig_json);
    assert!(!library.flagged.is_empty() && !library.folds.is_empty(), "the tight U overlaps and folds");
    let run = |backend: &str| {
        let (out, report) = (dir.join(format!("{backend}.ply")), dir.join(format!("{backend}.json")));
        let (code, err) = crate::cli::run(&[
            "deform",
            "--mesh",
            &dir.join("rod.obj").display().to_string(),
            "--rig",
            &dir.join("rig.json").display().to_string(),
            "--out",
            &out.display().to_string(),
            "--backend",
            backend,
            "--detect",
            "--report",
            &report.display().to_string(),
        ]);
        assert_eq!(code, 0, "{err}");
        let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        let list = |key: &str| -> Vec<u64> {
            r["detection"][key].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect()
        };
        let (flagged, folds) = (list("flagged_vertices"), list("fold_vertices"));
        // The counts are the library's own detection of the same pose (the CPU path's lists; a
        // GPU run may differ by the documented margin, checked below).
        let near = |a: usize, b: usize| a.abs_diff(b) <= 2 + b / 50;
        let (global, local) = (r["detection"]["global"].as_u64().unwrap(), r["detection"]["local"].as_u64().unwrap());
        assert_eq!((global as usize, local as usize), (flagged.len(), folds.len()), "{backend}: counts are the lists'");
        if backend == "cpu" {
            assert_eq!((flagged.len(), folds.len()), (library.flagged.len(), library.folds.len()));
        } else {
            assert!(near(flagged.len(), library.flagged.len()) && near(folds.len(), library.folds.len()), "{backend}");
        }
        assert!(r["detection"]["density_warning"].is_null(), "this rod is dense enough: {}", r["detection"]);
        // Overlaps the exact passes did not confirm are listed apart, never flagged; the near
        // vertices (seeds of the candidate faces) are counted.
        let unconfirmed = list("unconfirmed_vertices");
        assert!(unconfirmed.iter().all(|v| !flagged.contains(v)), "{backend}: an unconfirmed vertex is flagged");
        if backend == "cpu" {
            assert_eq!(unconfirmed.len(), library.unconfirmed.len());
            assert_eq!(r["detection"]["near_vertices"].as_u64().unwrap() as usize, library.near);
        }
        assert!(r["detection"]["near_vertices"].as_u64().unwrap() > 0, "{backend}: the tight U has near vertices");
        assert_eq!(r["detection"]["global_criterion"], "winding");
        (flagged, r)
    };
    let (cpu, _) = run("cpu");
    let truth = {
        let scene = BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        oracle::truth(&scene.deform_cpu(&tables), &s.mesh.triangles).vertices
    };
    let (precision, recall) = oracle::score(&cpu.iter().map(|&v| v as u32).collect::<Vec<_>>(), &truth);
    assert!(precision >= 0.95 && recall >= 0.95, "{precision} {recall}");
    let differ = |other: &[u64]| {
        cpu.iter().filter(|v| !other.contains(v)).count() + other.iter().filter(|v| !cpu.contains(v)).count()
    };
    // The fast CPU backend: its f32 pose judged by the same detection.
    let (fast, report) = run("cpu-fast");
    assert_eq!(report["backend"], "cpu-fast");
    assert!(differ(&fast) * 100 <= cpu.len(), "{} of {} flags differ from cpu-fast", differ(&fast), cpu.len());
    if crate::common::gpu("deform_detect_reports_overlaps_on_both_backends (gpu)").is_none() {
        return;
    }
    let (gpu, report) = run("gpu");
    assert_eq!(report["backend"], "gpu");
    assert!(differ(&gpu) * 100 <= cpu.len(), "{} of {} flags differ between backends", differ(&gpu), cpu.len());
}

/// Random rigs (every frame method and interpolation, influence zones, strong bends that fold
/// and overlap): the GPU's per-vertex flags equal the CPU's outside the decision margins.
#[test]
fn gpu_overlap_flags_match_cpu_on_random_rigs() {
    use axdeform::detect::FLAG_OVERLAP;
    use axdeform::gpu::GpuEngine;
    let Some(ctx) = crate::common::gpu("gpu_overlap_flags_match_cpu_on_random_rigs") else { return };
    let mut rng = crate::common::Rng(2026);
    let mesh = axdeform::shapes::tube(0.0, 4.0, 0.5, 80, 16);
    let (mut overlapping, mut compared) = ([0, 0], 0);
    // Both global criteria, alternating: the winding count and the thesis's test.
    for n in 0..12 {
        let criterion = ["winding", "thesis"][n % 2];
        let mut json: serde_json::Value = serde_json::from_str(&crate::common::random_rig(&mut rng, 4.0)).unwrap();
        json["detect"]["global_criterion"] = serde_json::json!(criterion);
        let scene = BoundScene::bind(rig(&json.to_string()), mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let positions = scene.deform_cpu(&tables);
        let detector = Detector::of_scene(&scene, &mesh.triangles).unwrap();
        let broad = detector.broad_phase(&tables);
        let cpu = detector.per_vertex(&scene.bindings, &tables, &positions, &broad);
        let mut engine = GpuEngine::new(ctx, &scene).unwrap();
        let gpu = crate::common::gpu_detect_flags(&mut engine, &scene, &detector, &broad);
        let same = same_flags(&cpu, &gpu, &format!("rig {n} ({criterion})"));
        crate::common::assert_gpu_detection(&format!("rig {n} ({criterion})"), &mut engine, &detector, &gpu);
        let uncertain = cpu.len() - same;
        compared += same;
        assert!(uncertain * 10 < cpu.len(), "rig {n} ({criterion}): {uncertain} uncertain");
        overlapping[n % 2] += usize::from(cpu.iter().any(|&c| c & FLAG_OVERLAP != 0));
    }
    assert!(
        overlapping[0] >= 2 && overlapping[1] >= 2 && compared > 12000,
        "{overlapping:?} rigs overlap (winding, thesis), {compared} vertices compared"
    );
}

/// Detection on meshes without faces, on a ribbon, and with every test off never fails and
/// keeps its meaning: no faces, no face passes; nothing on, nothing flagged.
#[test]
fn detection_handles_point_clouds_sheets_and_disabled_tests() {
    let json = r#"{"version":1,"curves":[{"name":"rod","through_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
        "pose":{"through_points":[[0,0,0],[1,0,0.9],[1.2,0,0.2],[0.4,0,0.25]]}}]}"#;
    let tube = axdeform::shapes::tube(0.0, 3.0, 0.3, 90, 16);
    let ribbon = axdeform::shapes::ribbon(0.0, 3.0, 0.6, 90, 7);
    for (name, mesh) in [("tube", &tube), ("ribbon", &ribbon)] {
        let scene = BoundScene::bind(rig(json), mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let positions = scene.deform_cpu(&tables);
        let full =
            Detector::of_scene(&scene, &mesh.triangles).unwrap().detect_cpu(&scene.bindings, &tables, &positions);
        let cloud = Detector::of_scene(&scene, &[]).unwrap().detect_cpu(&scene.bindings, &tables, &positions);
        assert_eq!(cloud.crossing_faces, 0, "{name}");
        assert!(cloud.flagged.iter().all(|v| full.flagged.contains(v)), "{name}: no faces flags a subset");
        let mut off = scene.rig.detect;
        off.local = false;
        off.global = false;
        let none = Detector::new(off, &scene.bindings, &scene.rest_positions, &scene.rest_tables, &mesh.triangles)
            .unwrap()
            .detect_cpu(&scene.bindings, &tables, &positions);
        assert!(none.flagged.is_empty() && none.folds.is_empty(), "{name}");
        if name == "tube" {
            assert!(!full.flagged.is_empty(), "this pose folds the tube back onto itself");
        }
    }
}

/// The overlap pass across chunks, with a detection buffer that must grow: the tight U with 64
/// samples a curve (little room reserved) split into chunks of 1024 vertices.
#[test]
fn gpu_overlap_pass_works_across_chunks_and_grows_its_buffer() {
    use axdeform::detect::FLAG_OVERLAP;
    use axdeform::gpu::GpuEngine;
    let Some(ctx) = crate::common::gpu("gpu_overlap_pass_works_across_chunks_and_grows_its_buffer") else {
        return;
    };
    let s = detection_scenes().into_iter().find(|s| s.name == "u_rod_tight").unwrap();
    let json = s.rig_json.replacen(r#"{"version":1,"#, r#"{"version":1,"samples_per_curve":64,"#, 1);
    let scene = BoundScene::bind(rig(&json), s.mesh.positions.clone()).unwrap();
    let (_, tables) = scene.pose(&scene.rig).unwrap();
    let positions = scene.deform_cpu(&tables);
    let detector = Detector::of_scene(&scene, &s.mesh.triangles).unwrap();
    let broad = detector.broad_phase(&tables);
    assert!(broad.candidates.len() + broad.busy_segments() > 9 * 63, "the buffer must grow");
    let cpu = detector.per_vertex(&scene.bindings, &tables, &positions, &broad);
    let mut engine =
        GpuEngine::with_chunk_limit(ctx, &scene.rig, &scene.bindings, &scene.rest_positions, 1024).unwrap();
    assert!(engine.chunk_count() >= 3);
    let gpu = crate::common::gpu_detect_flags(&mut engine, &scene, &detector, &broad);
    same_flags(&cpu, &gpu, "chunked");
    crate::common::assert_gpu_detection("chunked", &mut engine, &detector, &gpu);
    let overlaps = gpu.iter().filter(|&&g| g & FLAG_OVERLAP != 0).count();
    assert!(overlaps > 500, "{overlaps}");
}

/// With the global or the local test off, or both, the GPU's detection is still the CPU's finish
/// of its flags: no overlap, no face pass where the global test is off; no fold where the local
/// one is.
#[test]
fn gpu_detection_with_tests_turned_off_is_the_cpus() {
    use axdeform::gpu::GpuEngine;
    let Some(ctx) = crate::common::gpu("gpu_detection_with_tests_turned_off_is_the_cpus") else { return };
    let s = detection_scenes().into_iter().find(|s| s.name == "u_rod_tight").unwrap();
    for (local, global) in [(true, false), (false, true), (false, false)] {
        let mut v: serde_json::Value = serde_json::from_str(&s.rig_json).unwrap();
        v["detect"]["local"] = serde_json::json!(local);
        v["detect"]["global"] = serde_json::json!(global);
        let scene = BoundScene::bind(rig(&v.to_string()), s.mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let detector = Detector::of_scene(&scene, &s.mesh.triangles).unwrap();
        let mut engine = GpuEngine::new(ctx, &scene).unwrap();
        let gpu = crate::common::gpu_detect_flags(&mut engine, &scene, &detector, &detector.broad_phase(&tables));
        let what = format!("local {local}, global {global}");
        crate::common::assert_gpu_detection(&what, &mut engine, &detector, &gpu);
        let found = engine.read_detection().unwrap();
        assert_eq!(found.folds.is_empty(), !local, "{what}");
        if !global {
            assert!(found.overlaps.is_empty() && found.exact_faces == 0, "{what}: {found:?}");
            assert_eq!(found.flagged, found.overlaps, "{what}");
        } else {
            assert!(!found.flagged.is_empty(), "{what}");
        }
    }
}

/// The oracle's face test (Möller's intervals) against the detector's (edges through triangles)
/// on random triangle pairs — apart, sharing a vertex, sharing an edge — at several scales: they
/// must agree on every pair whose answer a tiny nudge does not change (degenerate contacts,
/// where a vertex lies on the other triangle's plane within rounding, are counted apart).
#[test]
fn the_oracles_face_test_and_the_detectors_agree_on_random_triangles() {
    use glam::DVec3;
    let mut rng = crate::common::Rng(17);
    let point = |rng: &mut crate::common::Rng, scale: f64| {
        DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)) * scale
    };
    let (mut pairs, mut crossing, mut disagree, mut degenerate) = ([0usize; 3], [0usize; 3], 0usize, 0usize);
    for i in 0..60_000 {
        let shared = i % 3;
        let scale = [1e-3, 1.0, 1e3][i / 3 % 3];
        let mut positions: Vec<DVec3> = (0..6).map(|_| point(&mut rng, scale)).collect();
        // The second triangle's corners; the first `shared` of them are the first triangle's.
        let b: [u32; 3] = match shared {
            0 => [3, 4, 5],
            1 => [0, 4, 5],
            _ => [1, 0, 5],
        };
        let a = [0u32, 1, 2];
        let tri = |p: &[DVec3], f: [u32; 3]| f.map(|v| p[v as usize]);
        let detector = axdeform::detect::faces::faces_cross(&positions, a, b);
        let own = oracle::triangles_cross(&tri(&positions, a), &tri(&positions, b), shared);
        pairs[shared] += 1;
        crossing[shared] += usize::from(own);
        if detector != own {
            // Marginal when a nudge of 1e-9 of the scale changes either answer.
            let mut marginal = false;
            for _ in 0..8 {
                let mut nudged = positions.clone();
                for p in &mut nudged {
                    *p += point(&mut rng, 1e-9 * scale);
                }
                let d = axdeform::detect::faces::faces_cross(&nudged, a, b);
                let o = oracle::triangles_cross(&tri(&nudged, a), &tri(&nudged, b), shared);
                marginal |= d != detector || o != own;
            }
            if marginal {
                degenerate += 1;
            } else {
                disagree += 1;
                eprintln!("disagree (shared {shared}): detector {detector}, oracle {own}: {:?}", &positions);
            }
        }
        positions.clear();
    }
    eprintln!("pairs {pairs:?}, crossing {crossing:?}, degenerate disagreements {degenerate}");
    assert_eq!(disagree, 0, "the two face tests disagree away from degenerate contacts");
    assert!(degenerate <= 3, "{degenerate} degenerate disagreements");
    // Both kinds occur in numbers: the comparison is not of empty sets.
    assert!(crossing[0] > 2000 && crossing[1] > 2000 && crossing[2] == 0, "{crossing:?}");
}

/// The oracle's own pair search (a sweep over x) finds what an all-pairs loop finds.
#[test]
fn the_oracles_sweep_finds_every_crossing_pair() {
    for s in detection_scenes().into_iter().take(3) {
        let scene = BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let positions = scene.deform_cpu(&tables);
        let t = &s.mesh.triangles;
        let swept = oracle::crossing_pairs(&positions, t);
        let tri = |f: usize| t[f].map(|v| positions[v as usize]);
        let mut all = Vec::new();
        for f in 0..t.len() {
            for g in f + 1..t.len() {
                let shared = t[f].iter().filter(|v| t[g].contains(v)).count();
                if oracle::triangles_cross(&tri(f), &tri(g), shared) {
                    all.push((f as u32, g as u32));
                }
            }
        }
        assert_eq!(swept, all, "{}", s.name);
        // And the detector's BVH search agrees with it on the scene.
        let items: Vec<u32> = (0..t.len() as u32).collect();
        let detector = axdeform::detect::faces::crossing_pairs(&positions, t, &items);
        // Where the two differ, the pair is a degenerate contact: a nudge of 1e-9 of the scene
        // changes one of the answers (the U's legs put rings of both in common planes, so edges
        // of the two legs meet edge to edge within rounding).
        let mut rng = crate::common::Rng(5);
        let scale = positions.iter().fold(0.0f64, |m, p| m.max(p.abs().max_element()));
        let differ = crate::common::differing_pairs(&detector, &swept);
        for &(f, g) in &differ {
            let (a, b) = (t[f as usize], t[g as usize]);
            let shared = a.iter().filter(|v| b.contains(v)).count();
            let (d0, o0) = (
                axdeform::detect::faces::faces_cross(&positions, a, b),
                oracle::triangles_cross(&tri(f as usize), &tri(g as usize), shared),
            );
            let marginal = (0..16).any(|_| {
                let mut nudged = positions.clone();
                for &v in a.iter().chain(&b) {
                    nudged[v as usize] +=
                        glam::DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0))
                            * (1e-9 * scale);
                }
                let tri_n = |f: [u32; 3]| f.map(|v| nudged[v as usize]);
                axdeform::detect::faces::faces_cross(&nudged, a, b) != d0
                    || oracle::triangles_cross(&tri_n(a), &tri_n(b), shared) != o0
            });
            if !marginal {
                eprintln!("a {:?}\nb {:?} shared {shared}", tri(f as usize), tri(g as usize));
            }
            assert!(
                marginal,
                "{}: faces {f} and {g} differ (detector {d0}, oracle {o0}) and a nudge changes neither",
                s.name
            );
        }
        eprintln!("{}: {} pairs, {} differing, all degenerate contacts", s.name, swept.len(), differ.len());
    }
}
