//! Slide and keep length (docs/design.md §2 "Slide and length"), on both backends: slide on a
//! straight rig is a translation along it; a closed curve wraps; what passes an open end runs on
//! straight; keep on a curve twice as long leaves every vertex's distance along the axis as it
//! was (and stretch doubles it); twist keys stay where they are on the curve; the GPU places
//! every vertex where the f64 reference does (within 1e-5 of the diagonal), slide keyframed
//! included; detection judges a slid pose where its vertices are.

use std::sync::Arc;

use axdeform::glam::DVec3;
use axdeform::mesh::Mesh;
use axdeform::{Backend, BoundScene, Deformer, shapes};

use crate::common::{gpu, rig};

/// The scene posed by its own rig on the CPU reference, and on the GPU where there is one; the
/// fast CPU backend is checked against the reference here too (within 1e-5 of the diagonal).
pub fn both(test: &str, mesh: &Mesh, rig_json: &str) -> (Vec<DVec3>, Option<Vec<DVec3>>) {
    let scene = Arc::new(BoundScene::bind(rig(rig_json), mesh.positions.clone()).unwrap());
    let faces: Arc<[[u32; 3]]> = mesh.triangles.clone().into();
    let pose = |backend, ctx| {
        let mut d = Deformer::new(backend, ctx, scene.clone(), faces.clone()).unwrap();
        d.pose(&scene.rig).unwrap();
        d.positions().unwrap()
    };
    let cpu = pose(Backend::Cpu, None);
    gpu_agrees(&format!("{test} (cpu-fast)"), &cpu, &Some(pose(Backend::CpuFast, None)));
    let gpu = gpu(test).map(|ctx| pose(Backend::Gpu, Some(ctx)));
    (cpu, gpu)
}

/// The GPU's (or the fast backend's) positions within 1e-5 of the posed bounding-box diagonal
/// of the reference's.
pub fn gpu_agrees(what: &str, cpu: &[DVec3], gpu: &Option<Vec<DVec3>>) {
    let Some(gpu) = gpu else { return };
    let diagonal = axdeform::mesh::bbox_diagonal(cpu);
    let off = crate::common::max_distance(cpu, gpu) / diagonal;
    assert!(off < 1e-5, "{what}: the GPU is {off:.3e} of the diagonal off the CPU reference");
}

fn rod(curve: &str) -> String {
    format!(r#"{{"version":1,"curves":[{curve}]}}"#)
}

const STRAIGHT: &str = r#""name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]"#;

#[test]
fn slide_on_a_straight_rig_is_a_translation_along_it() {
    let tube = shapes::tube(0.3, 2.7, 0.2, 40, 12);
    for slide in [0.2, -0.35, 0.9] {
        let json = rod(&format!(r#"{{{STRAIGHT},"slide":{slide}}}"#));
        let (cpu, gpu) = both("slide_on_a_straight_rig_is_a_translation_along_it", &tube, &json);
        let shift = DVec3::new(3.0 * slide, 0.0, 0.0);
        for (i, (p, r)) in cpu.iter().zip(&tube.positions).enumerate() {
            assert!((*p - (*r + shift)).length() < 1e-9, "slide {slide}: vertex {i} at {p}, not {}", *r + shift);
        }
        gpu_agrees(&format!("slide {slide}"), &cpu, &gpu);
    }
}

#[test]
fn past_an_open_end_a_slid_mesh_runs_on_straight_along_the_ends_frame() {
    // A rod posed into a quarter circle and slid by half its length: the vertices slid past the
    // end continue along the end's tangent on the end's frame, not round the bend.
    let rest = r#""name":"rod","through_points":[[0,0,0],[0.75,0,0],[1.5,0,0],[2.25,0,0],[3,0,0]]"#;
    let pose = r#""pose":{"through_points":[[0,0,0],[0.7654,0,0.1522],[1.4142,0,0.5858],[1.8478,0,1.2346],[2,0,2]]}"#;
    let tube = shapes::tube(0.0, 3.0, 0.15, 60, 10);
    let slid = rod(&format!(r#"{{{rest},{pose},"slide":0.5}}"#));
    let (cpu, gpu) = both("past_an_open_end_a_slid_mesh_runs_on_straight_along_the_ends_frame", &tube, &slid);
    let scene = BoundScene::bind(rig(&slid), tube.positions.clone()).unwrap();
    let (_, tables) = scene.pose(&scene.rig).unwrap();
    let (end, length) = (tables[0].lcf_at(1.0), tables[0].length);
    let mut past = 0;
    for (i, b) in scene.bindings.iter().enumerate() {
        let at = tables[0].arc_length_at(b.t) + 0.5 * length;
        if at > length + 1e-9 {
            // On the end's frame, (at − L) and the bound w further along its tangent.
            let f = end.frame;
            let want = end.origin + (f.x * b.u + f.y * b.v) * end.scale + f.z * (b.w + at - length);
            assert!((cpu[i] - want).length() < 1e-9, "vertex {i}: {} not {want}", cpu[i]);
            past += 1;
        }
    }
    assert!(past > tube.positions.len() / 3, "{past} vertices slid past the end");
    gpu_agrees("slid past the end", &cpu, &gpu);
}

#[test]
fn a_closed_curve_wraps_the_slide() {
    let ring = r#""name":"ring","closed":true,"through_points":[[2,0,0],[1.414,0,1.414],[0,0,2],[-1.414,0,1.414],[-2,0,0],[-1.414,0,-1.414],[0,0,-2],[1.414,0,-1.414]],
        "twist":{"keys":[{"t":0,"degrees":0},{"t":0.5,"degrees":90}]}"#;
    let torus = axdeform::scenes::demo_scenes().into_iter().find(|s| s.name == "twisted_ring").unwrap().mesh;
    let mut last: Option<Vec<DVec3>> = None;
    for slide in [0.0, 0.3, 1.3, -0.7] {
        let (cpu, gpu) =
            both("a_closed_curve_wraps_the_slide", &torus, &rod(&format!(r#"{{{ring},"slide":{slide}}}"#)));
        gpu_agrees(&format!("ring slide {slide}"), &cpu, &gpu);
        if slide == 1.3 {
            // 1.3 of the length is 0.3 of it, round once more.
            let off = crate::common::max_distance(last.as_ref().unwrap(), &cpu);
            assert!(off < 1e-9, "slide 1.3 and 0.3 differ by {off}");
        }
        last = Some(cpu);
    }
}

#[test]
fn keep_on_a_curve_twice_as_long_leaves_every_vertexs_distance_along_the_axis() {
    let tube = shapes::tube(0.2, 2.8, 0.2, 40, 12);
    // Posed straight, twice as long, and posed bent, twice as long (a half circle of length 6).
    let straight = r#""pose":{"control_points":[[0,0,0],[2,0,0],[4,0,0],[6,0,0]]}"#;
    let r = 6.0 / std::f64::consts::PI;
    let bent: Vec<String> = (0..9)
        .map(|k| {
            let a = std::f64::consts::PI * k as f64 / 8.0;
            format!("[{},{},0]", r * a.sin(), r * (1.0 - a.cos()))
        })
        .collect();
    let bent = format!(r#""pose":{{"through_points":[{}]}}"#, bent.join(","));
    for (name, pose) in [("straight", straight.to_owned()), ("bent", bent)] {
        let json = |length: &str| {
            let rest = if name == "bent" {
                r#""through_points":[[0,0,0],[0.375,0,0],[0.75,0,0],[1.125,0,0],[1.5,0,0],[1.875,0,0],[2.25,0,0],[2.625,0,0],[3,0,0]]"#
            } else {
                STRAIGHT.split_once(',').unwrap().1
            };
            rod(&format!(r#"{{"name":"rod",{rest},{pose},"length":"{length}"}}"#))
        };
        for length in ["keep", "stretch"] {
            let text = json(length);
            let (cpu, gpu) = both("keep_on_a_curve_twice_as_long", &tube, &text);
            gpu_agrees(&format!("{name} {length}"), &cpu, &gpu);
            let scene = BoundScene::bind(rig(&text), tube.positions.clone()).unwrap();
            let (_, posed) = scene.pose(&scene.rig).unwrap();
            for (i, b) in scene.bindings.iter().enumerate() {
                let rest_arc = scene.rest_tables[0].arc_length_at(b.t);
                let now = axdeform::deform::along::along(b, &scene.rest_tables[0], &posed[0]);
                let posed_arc = posed[0].arc_length_at(now.t) + (now.w - b.w);
                // Keep: the rest arc length. Stretch maps by t: twice it where the pose is the rest
                // curve scaled (the straight one).
                if length == "keep" || name == "straight" {
                    let want = if length == "keep" { rest_arc } else { 2.0 * rest_arc };
                    assert!(
                        (posed_arc - want).abs() < 1e-6,
                        "{name} {length}: vertex {i} at arc {posed_arc}, not {want}"
                    );
                }
                if name == "straight" && length == "keep" {
                    assert!((cpu[i] - tube.positions[i]).length() < 1e-9, "kept straight: vertex {i} moved");
                }
            }
        }
    }
}

#[test]
fn twist_keys_stay_on_the_track_while_the_mesh_slides() {
    // A 90° twist key at t = 1: a vertex slid to the end turns with the key there, wherever it
    // was bound.
    let tube = shapes::tube(0.0, 1.0, 0.2, 20, 8);
    let json = rod(&format!(
        r#"{{{STRAIGHT},"slide":0.5,"twist":{{"interpolation":"linear","keys":[{{"t":0,"degrees":0}},{{"t":1,"degrees":90}}]}}}}"#
    ));
    let (cpu, gpu) = both("twist_keys_stay_on_the_track_while_the_mesh_slides", &tube, &json);
    gpu_agrees("twisted slide", &cpu, &gpu);
    let scene = BoundScene::bind(rig(&json), tube.positions.clone()).unwrap();
    let (_, posed) = scene.pose(&scene.rig).unwrap();
    for (i, b) in scene.bindings.iter().enumerate() {
        let now = axdeform::deform::along::along(b, &scene.rest_tables[0], &posed[0]);
        let theta = posed[0].lcf_at(now.t).theta.to_degrees();
        let want = 90.0 * posed[0].arc_length_at(now.t) / posed[0].length;
        assert!((theta - want).abs() < 1e-6, "vertex {i}: θ {theta} where the key puts {want}");
    }
}

#[test]
fn a_keyframed_slide_plays_and_the_gpu_follows_it() {
    let fish = axdeform::mesh::read_mesh(std::path::Path::new("examples/fish/fish.obj")).unwrap();
    let json = r#"{"version":1,"curves":[{"name":"spine","through_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
        "pose":{"through_points":[[0,0,0],[1,0.5,0],[2,0,0],[3,-0.5,0],[4,0,0]]},"length":"keep"}],
        "animation":{"fps":10,"keyframes":[{"time":0,"curves":{"spine":{"slide":0}}},{"time":1,"curves":{"spine":{"slide":-0.4}}}]}}"#;
    let r = rig(json);
    let scene = Arc::new(BoundScene::bind(r.clone(), fish.positions.clone()).unwrap());
    assert_eq!(r.at_time(0.5).unwrap().curves[0].slide, -0.2, "slide keyframes blend linearly in time");
    let faces: Arc<[[u32; 3]]> = fish.triangles.clone().into();
    let mut cpu = Deformer::new(Backend::Cpu, None, scene.clone(), faces.clone()).unwrap();
    let mut on_gpu = gpu("a_keyframed_slide_plays_and_the_gpu_follows_it")
        .map(|ctx| Deformer::new(Backend::Gpu, Some(ctx), scene.clone(), faces.clone()).unwrap());
    let mut seen = Vec::new();
    for k in 0..=10 {
        let at = r.at_time(k as f64 / 10.0).unwrap();
        cpu.pose(&at).unwrap();
        let c = cpu.positions().unwrap();
        if let Some(g) = &mut on_gpu {
            g.pose(&at).unwrap();
            gpu_agrees(&format!("frame {k}"), &c, &Some(g.positions().unwrap()));
        }
        seen.push(c[0]);
    }
    assert!(seen[10].x < seen[0].x - 1.0, "the fish slid back along its spine: {} → {}", seen[0].x, seen[10].x);
}

#[test]
fn detection_judges_a_slid_pose_where_its_vertices_are() {
    // A tube slid along a straight rod is as clean as at rest: judged by its rest segments, its
    // vertices would sit a fifth of the rod away from the planes they are tested against.
    let tube = shapes::tube(0.3, 2.7, 0.2, 60, 16);
    let clean = rod(&format!(r#"{{{STRAIGHT},"slide":0.2}}"#));
    for backend in [Backend::Cpu, Backend::Gpu] {
        let ctx = if backend == Backend::Gpu {
            match gpu("detection_judges_a_slid_pose_where_its_vertices_are") {
                Some(c) => Some(c),
                None => continue,
            }
        } else {
            None
        };
        let scene = Arc::new(BoundScene::bind(rig(&clean), tube.positions.clone()).unwrap());
        let mut d = Deformer::new(backend, ctx, scene.clone(), tube.triangles.clone().into()).unwrap();
        d.pose(&scene.rig).unwrap();
        let found = d.detect().unwrap();
        assert!(
            found.flagged.is_empty() && found.overlaps.is_empty(),
            "{backend:?}: a slid straight tube flags {:?}",
            found.overlaps
        );
    }
    // A U whose legs overlap, slid: the flags are where the oracle finds the surface crossing.
    let u = axdeform::scenes::detection_scenes().into_iter().find(|s| s.name == "u_rod_tight").unwrap();
    let mut value: serde_json::Value = serde_json::from_str(&u.rig_json).unwrap();
    value["curves"][0]["slide"] = serde_json::json!(0.05);
    let json = value.to_string();
    let scene = Arc::new(BoundScene::bind(rig(&json), u.mesh.positions.clone()).unwrap());
    let mut d = Deformer::new(Backend::Cpu, None, scene.clone(), u.mesh.triangles.clone().into()).unwrap();
    d.pose(&scene.rig).unwrap();
    let found = d.detect().unwrap();
    let positions = d.positions().unwrap();
    let truth = axdeform::detect::oracle::truth(&positions, &u.mesh.triangles).vertices;
    let hits = found.flagged.iter().filter(|v| truth.binary_search(v).is_ok()).count();
    let (precision, recall) =
        (hits as f64 / found.flagged.len().max(1) as f64, hits as f64 / truth.len().max(1) as f64);
    assert!(
        !truth.is_empty() && precision >= 0.95 && recall >= 0.95,
        "slid U: precision {precision:.3}, recall {recall:.3}"
    );
    if let Some(ctx) = gpu("detection_judges_a_slid_pose_where_its_vertices_are") {
        let mut g = Deformer::new(Backend::Gpu, Some(ctx), scene.clone(), u.mesh.triangles.clone().into()).unwrap();
        g.pose(&scene.rig).unwrap();
        let on_gpu = g.detect().unwrap();
        let differ = on_gpu.flagged.iter().filter(|v| found.flagged.binary_search(v).is_err()).count()
            + found.flagged.iter().filter(|v| on_gpu.flagged.binary_search(v).is_err()).count();
        assert!(differ <= found.flagged.len() / 100 + 2, "GPU and CPU flags differ at {differ} vertices");
        assert!(g.notes().iter().any(|n| n.contains("detection ran on the CPU")), "{:?}", g.notes());
    }
}
