//! Blended curves (`bind.blend`, docs/design.md §2): a vertex follows every curve within the
//! blend distance of its nearest, with weights that sum to 1 and fall to 0 at that distance, so
//! the surface has no tear where the nearest curve changes. On a two-curve Y the tests build,
//! the largest jump between neighbouring vertices across the border shrinks at least tenfold
//! against blend 0; both backends place every vertex alike, with influence zones and a
//! hierarchy; detection leaves blended vertices out of the per-vertex overlap test, as the thesis
//! leaves influence-zone vertices out, and both backends flag the same.

use std::sync::Arc;

use axdeform::glam::DVec3;
use axdeform::mesh::Mesh;
use axdeform::{Backend, BoundScene, Deformer};

use crate::along::{both, gpu_agrees};
use crate::common::{gpu, rig};

/// A flat sheet in z = 0 over x ∈ [x0, x1], y ∈ [y0, y1], `step` apart.
fn sheet(x0: f64, x1: f64, y0: f64, y1: f64, step: f64) -> Mesh {
    let (nx, ny) = (((x1 - x0) / step).round() as usize + 1, ((y1 - y0) / step).round() as usize + 1);
    let mut m = Mesh::default();
    for j in 0..ny {
        for i in 0..nx {
            m.positions.push(DVec3::new(x0 + i as f64 * step, y0 + j as f64 * step, 0.0));
        }
    }
    let at = |i: usize, j: usize| (j * nx + i) as u32;
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            m.triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            m.triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    m
}

/// The Y: a trunk running on into the left arm, and the right arm from the fork; the right arm
/// posed down out of the sheet's plane.
fn y_rig(blend: f64) -> String {
    format!(
        r#"{{"version":1,"samples_per_curve":256,"bind":{{"blend":{blend}}},"curves":[
        {{"name":"left","through_points":[[-2,0,0],[-1,0,0],[0,0,0],[1,0.5,0],[2,1,0]],"frames":{{"up":[0,0,1]}}}},
        {{"name":"right","through_points":[[0,0,0],[0.667,-0.333,0],[1.333,-0.667,0],[2,-1,0]],"frames":{{"up":[0,0,1]}},
          "pose":{{"through_points":[[0,0,0],[0.667,-0.333,-0.4],[1.333,-0.667,-0.8],[2,-1,-1.2]]}}}}]}}"#
    )
}

/// The largest change of an edge's length, over the edges whose two ends follow different
/// nearest curves (the border).
fn border_jump(mesh: &Mesh, scene: &BoundScene, posed: &[DVec3]) -> f64 {
    let mut worst: f64 = 0.0;
    for t in &mesh.triangles {
        for e in 0..3 {
            let (a, b) = (t[e] as usize, t[(e + 1) % 3] as usize);
            if scene.bindings[a].curve != scene.bindings[b].curve {
                let rest = (mesh.positions[a] - mesh.positions[b]).length();
                worst = worst.max(((posed[a] - posed[b]).length() - rest).abs());
            }
        }
    }
    worst
}

#[test]
fn blend_shrinks_the_jump_across_the_border_tenfold_on_both_backends() {
    let mesh = sheet(0.2, 2.0, -1.1, 1.1, 0.02);
    let mut jumps = Vec::new();
    for blend in [0.0, 0.6] {
        let json = y_rig(blend);
        let scene = BoundScene::bind(rig(&json), mesh.positions.clone()).unwrap();
        let (cpu, gpu) = both("blend_shrinks_the_jump_across_the_border_tenfold_on_both_backends", &mesh, &json);
        gpu_agrees(&format!("Y, blend {blend}"), &cpu, &gpu);
        let jump = border_jump(&mesh, &scene, &cpu);
        if let Some(g) = &gpu {
            let on_gpu = border_jump(&mesh, &scene, g);
            assert!((on_gpu - jump).abs() < 1e-4, "blend {blend}: the GPU's jump {on_gpu} vs {jump}");
        }
        if blend > 0.0 {
            assert!(!scene.blends.is_empty(), "vertices near the border follow both arms");
            for b in &scene.blends {
                let sum: f64 = b.each().map(|(_, w)| w).sum();
                assert!((sum - 1.0).abs() < 1e-12 && b.count >= 2, "vertex {}: weights sum to {sum}", b.vertex);
                assert!(b.weights[0] >= b.weights[1], "the nearest curve weighs most");
            }
        } else {
            assert!(scene.blends.is_empty());
        }
        jumps.push(jump);
    }
    let (torn, blended) = (jumps[0], jumps[1]);
    eprintln!("largest jump across the border: blend 0: {torn:.4}, blend 0.6: {blended:.4} ({:.1}×)", torn / blended);
    assert!(torn > 0.2, "without blend the sheet tears along the border: {torn}");
    assert!(blended * 10.0 <= torn, "the jump shrinks tenfold: {torn} → {blended}");
}

#[test]
fn weights_fall_continuously_to_zero_at_the_blend_distance() {
    // Across the border the blended position moves by less than an edge's worth of the pose's
    // displacement between neighbours: no step anywhere in the blend zone.
    let mesh = sheet(0.5, 1.5, -0.8, 0.8, 0.01);
    let json = y_rig(0.4);
    let scene = BoundScene::bind(rig(&json), mesh.positions.clone()).unwrap();
    let (_, tables) = scene.pose(&scene.rig).unwrap();
    let posed = scene.deform_cpu(&tables);
    let nx = 101;
    for j in 1..161 {
        for i in 0..nx {
            let (a, b) = ((j - 1) * nx + i, j * nx + i);
            let step = (posed[a].z - posed[b].z).abs();
            assert!(step < 0.05, "z steps by {step} between rows {} and {j} at column {i}", j - 1);
        }
    }
}

#[test]
fn influence_zones_and_a_hierarchy_keep_working_with_blend() {
    let mesh = sheet(-1.0, 2.0, -1.0, 1.0, 0.05);
    let json = r#"{"version":1,"samples_per_curve":256,"bind":{"blend":0.5},"curves":[
        {"name":"body","through_points":[[-2,0,0],[-1,0,0],[0,0,0],[1,0,0],[2,0,0]],"frames":{"up":[0,0,1]},
         "pose":{"through_points":[[-2,0,0],[-1,0,0.2],[0,0,0.3],[1,0,0.2],[2,0,0]]},
         "twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":30}]}},
        {"name":"fin","through_points":[[0.5,0,0],[0.5,0.333,0],[0.5,0.667,0],[0.5,1,0]],"frames":{"up":[1,0,0]},
         "parent":{"curve":"body"},"influence":{"r_min":0.2,"r_max":0.6},
         "pose":{"through_points":[[0.5,0,0],[0.63,0.333,0.13],[0.77,0.667,0.3],[0.9,1,0.5]]}}]}"#;
    let (cpu, gpu) = both("influence_zones_and_a_hierarchy_keep_working_with_blend", &mesh, json);
    gpu_agrees("body and fin, blended", &cpu, &gpu);
    let scene = BoundScene::bind(rig(json), mesh.positions.clone()).unwrap();
    let zoned = scene.blends.iter().filter(|b| b.each().any(|(p, _)| p.weight < 1.0)).count();
    assert!(zoned > 0, "some blended vertices take the fin's influence zone");
}

#[test]
fn detection_leaves_blended_vertices_out_of_the_overlap_test_and_both_backends_agree() {
    let s = axdeform::scenes::demo_scenes().into_iter().find(|s| s.name == "octopus").expect("the octopus");
    let mut value: serde_json::Value = serde_json::from_str(&s.rig_json).unwrap();
    value["bind"] = serde_json::json!({"blend": 0.08});
    let json = value.to_string();
    let scene = Arc::new(BoundScene::bind(rig(&json), s.mesh.positions.clone()).unwrap());
    assert!(!scene.blends.is_empty(), "the arms' roots blend with the body");
    let faces: Arc<[[u32; 3]]> = s.mesh.triangles.clone().into();
    let mut cpu = Deformer::new(Backend::Cpu, None, scene.clone(), faces.clone()).unwrap();
    cpu.pose(&scene.rig).unwrap();
    let found = cpu.detect().unwrap();
    let blended: Vec<u32> = scene.blends.iter().map(|b| b.vertex).collect();
    assert!(
        found.overlaps.iter().all(|v| blended.binary_search(v).is_err()),
        "a blended vertex is on no one curve's axial map: the overlap test leaves it out"
    );
    // The fast CPU backend: its pose judged by the reference's detection, the same flags.
    let mut fast = Deformer::new(Backend::CpuFast, None, scene.clone(), faces.clone()).unwrap();
    fast.pose(&scene.rig).unwrap();
    assert_eq!(fast.backend_name(), "cpu-fast");
    gpu_agrees("blended octopus (cpu-fast)", &cpu.positions().unwrap(), &Some(fast.positions().unwrap()));
    let on_fast = fast.detect().unwrap();
    assert!(on_fast.overlaps.iter().all(|v| blended.binary_search(v).is_err()));
    let differ = on_fast.flagged.iter().filter(|v| found.flagged.binary_search(v).is_err()).count()
        + found.flagged.iter().filter(|v| on_fast.flagged.binary_search(v).is_err()).count();
    assert!(differ <= 2 + found.flagged.len() / 50, "cpu-fast: flags differ at {differ} of {}", found.flagged.len());
    if let Some(ctx) = gpu("detection_leaves_blended_vertices_out_of_the_overlap_test_and_both_backends_agree") {
        let mut g = Deformer::new(Backend::Gpu, Some(ctx), scene.clone(), faces).unwrap();
        g.pose(&scene.rig).unwrap();
        gpu_agrees("blended octopus", &cpu.positions().unwrap(), &Some(g.positions().unwrap()));
        let on_gpu = g.detect().unwrap();
        assert!(on_gpu.overlaps.iter().all(|v| blended.binary_search(v).is_err()));
        let differ = on_gpu.flagged.iter().filter(|v| found.flagged.binary_search(v).is_err()).count()
            + found.flagged.iter().filter(|v| on_gpu.flagged.binary_search(v).is_err()).count();
        assert!(differ <= 2 + found.flagged.len() / 50, "flags differ at {differ} of {} vertices", found.flagged.len());
    }
}

#[test]
fn bad_bind_and_slide_values_are_refused_with_their_path() {
    let base = r#""name":"c","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]"#;
    for (json, want) in [
        (
            format!(r#"{{"version":1,"bind":{{"blend":-1}},"curves":[{{{base}}}]}}"#),
            "bind.blend: blend = -1 must not be negative",
        ),
        (format!(r#"{{"version":1,"bind":{{"spread":1}},"curves":[{{{base}}}]}}"#), "bind.spread"),
        (format!(r#"{{"version":1,"curves":[{{{base},"slide":"far"}}]}}"#), "curves[0].slide"),
        (
            format!(r#"{{"version":1,"curves":[{{{base},"length":"shrink"}}]}}"#),
            "curves[0].length: unknown length `shrink` (stretch, keep)",
        ),
        (
            format!(
                r#"{{"version":1,"curves":[{{{base}}}],"animation":{{"keyframes":[{{"time":0,"curves":{{"c":{{"slide":true}}}}}}]}}}}"#
            ),
            "animation.keyframes[0].curves.c.slide",
        ),
    ] {
        let e = axdeform::rig::parse_rig(std::path::Path::new("r.json"), &json).unwrap_err().to_string();
        assert!(e.starts_with("r.json: ") && e.contains(want), "{want}: {e}");
    }
    // Values built in code: the same rules.
    let mut r = rig(&format!(r#"{{"version":1,"curves":[{{{base}}}]}}"#));
    r.bind.blend = f64::NAN;
    assert!(r.validate().unwrap_err().to_string().starts_with("bind.blend"));
    r.bind.blend = 0.0;
    r.curves[0].slide = f64::INFINITY;
    assert!(r.validate().unwrap_err().to_string().starts_with("curves[0].slide"));
}
