//! The core engine against independent answers (issue: core engine, "It is done when").

use axdeform::BoundScene;
use axdeform::curve::BSpline;
use axdeform::frames::{FrameSettings, FrameTable};
use axdeform::shapes;
use glam::DVec3;

use crate::common::{Rng, max_distance, points_json, random_rig, rig};

/// Rest pose reproduces the input to 1e-9 of the bounding-box diagonal, on random rigs with every
/// frame method, degree 1–5, open and closed curves.
#[test]
fn rest_pose_reproduces_the_input() {
    let mut rng = Rng(7);
    let mesh = shapes::tube(0.0, 4.0, 0.3, 40, 16);
    let diag = mesh.bbox_diagonal();
    for case in 0..24 {
        let mut json = random_rig(&mut rng, 4.0);
        // The same rig with its pose removed and no twist/scale: the rest pose.
        json = strip_to_rest(&json);
        if case % 2 == 1 {
            json = json.replace("\"degree\":", "\"closed\":true,\"degree\":");
        }
        let r = rig(&json);
        let scene = BoundScene::bind(r.clone(), mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&r).unwrap();
        let out = scene.deform_cpu(&tables);
        let err = max_distance(&out, &mesh.positions);
        assert!(err <= 1e-9 * diag, "case {case}: rest pose moved a vertex by {err}\n{json}");
    }
}

fn strip_to_rest(json: &str) -> String {
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    let mut v = v;
    let c = &mut v["curves"][0];
    let obj = c.as_object_mut().unwrap();
    obj.remove("pose");
    obj.remove("twist");
    obj.remove("scale");
    v.to_string()
}

/// A straight rod under a pure twist is rotated by exactly θ(s) about its axis, θ from eq 16
/// (cosine) over arc length, computed here from the keys alone.
#[test]
fn straight_rod_under_pure_twist_rotates_by_theta() {
    // Unevenly spaced collinear control points: t is not proportional to arc length, so this
    // also checks that keys interpolate by arc length, not by t.
    let xs = [0.0, 0.3, 1.5, 2.0, 3.2, 4.0];
    let ctrl: Vec<DVec3> = xs.iter().map(|&x| DVec3::new(x, 0.0, 0.0)).collect();
    let keys = [(0.0, 0.0), (0.4, 90.0), (1.0, 270.0)];
    for interp in ["linear", "cosine"] {
        let json = format!(
            r#"{{"version":1,"curves":[{{"name":"rod","control_points":{},
            "twist":{{"interpolation":"{interp}","keys":[{}]}}}}]}}"#,
            points_json(&ctrl),
            keys.iter().map(|k| format!("{{\"t\":{},\"degrees\":{}}}", k.0, k.1)).collect::<Vec<_>>().join(",")
        );
        let r = rig(&json);
        let mesh = shapes::tube(0.0, 4.0, 0.25, 60, 12);
        let scene = BoundScene::bind(r.clone(), mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&r).unwrap();
        let out = scene.deform_cpu(&tables);
        // Arc length of each key on the straight rod = x of its curve point (exact evaluation).
        let spline = BSpline::from_control_points(&ctrl, 3, false).unwrap();
        let key_s: Vec<f64> = keys.iter().map(|k| spline.position(k.0).x).collect();
        let theta = |s: f64| -> f64 {
            if s <= key_s[0] {
                return keys[0].1;
            }
            for i in 0..keys.len() - 1 {
                if s <= key_s[i + 1] {
                    let sigma = (s - key_s[i]) / (key_s[i + 1] - key_s[i]);
                    let w = if interp == "linear" { sigma } else { (1.0 - (sigma * std::f64::consts::PI).cos()) / 2.0 };
                    return (1.0 - w) * keys[i].1 + w * keys[i + 1].1;
                }
            }
            keys[keys.len() - 1].1
        };
        let mut worst: f64 = 0.0;
        for (p, q) in mesh.positions.iter().zip(&out) {
            // Caps' centre vertices lie on the axis; past-the-end points keep their x.
            let th = theta(p.x.clamp(0.0, 4.0)).to_radians();
            // Twist turns lx towards ly: with lz = +X that is a right-handed turn about +X.
            let (s, c) = th.sin_cos();
            let want = DVec3::new(p.x, c * p.y - s * p.z, s * p.y + c * p.z);
            worst = worst.max((*q - want).length());
        }
        assert!(worst < 1e-9, "{interp}: worst deviation from the analytic twist {worst}");
    }
}

/// 360° of twist between two keys returns to the identity at and beyond the second key.
#[test]
fn full_turn_is_identity_past_the_key() {
    // Cosine keys 0° → 360° → 360°: past t = 0.5 the twist is a constant full turn, so that half
    // of the rod must come back exactly where it was, while the half before the key turns.
    let json = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
        "twist":{"interpolation":"cosine","keys":[{"t":0,"degrees":0},{"t":0.5,"degrees":360},{"t":1,"degrees":360}]}}]}"#;
    let r = rig(json);
    let (_, tables) = BoundScene::bind(r.clone(), vec![DVec3::ZERO]).unwrap().pose(&r).unwrap();
    let past = shapes::tube(1.5, 3.0, 0.2, 10, 8);
    let scene = BoundScene::bind(r.clone(), past.positions.clone()).unwrap();
    assert!(scene.bindings.iter().all(|b| b.t >= 0.5 - 1e-12), "the tube lies past the key");
    let out = scene.deform_cpu(&tables);
    assert!(max_distance(&out, &past.positions) < 1e-9, "a full turn is the identity");
    let before = shapes::tube(0.3, 1.2, 0.2, 10, 8);
    let moved = BoundScene::bind(r, before.positions.clone()).unwrap().deform_cpu(&tables);
    assert!(max_distance(&moved, &before.positions) > 0.1, "the rod does turn before the key");
}

/// The normal-projection fallback engages exactly where the tangent is parallel to `up`.
#[test]
fn vertical_curve_uses_the_fallback_frame() {
    let ctrl: Vec<DVec3> = (0..4).map(|i| DVec3::new(0.0, i as f64, 0.0)).collect();
    let spline = BSpline::from_control_points(&ctrl, 3, false).unwrap();
    let table = FrameTable::rest(&spline, 64, FrameSettings::default());
    for t in [0.0, 0.3, 0.77, 1.0] {
        let f = table.lcf_at(t).frame;
        assert!((f.y - DVec3::NEG_X).length() < 1e-12, "ly is the fallback (-1,0,0) at t={t}");
        assert!((f.z - DVec3::Y).length() < 1e-12);
    }
    // Tilted by 1e-6 rad towards +Z the projection is well defined: no fallback; ly is the
    // projection of +Y, which points to −Z (the fallback would give −X).
    let tilted: Vec<DVec3> = (0..4).map(|i| DVec3::new(0.0, i as f64, 1e-6 * i as f64)).collect();
    let table =
        FrameTable::rest(&BSpline::from_control_points(&tilted, 3, false).unwrap(), 64, FrameSettings::default());
    let f = table.lcf_at(0.5).frame;
    assert!(f.y.z < -0.99, "projection of +Y onto the normal plane is ≈ −Z, not the fallback: {:?}", f.y);
}

/// A child curve with no pose of its own moves rigidly with its parent.
#[test]
fn child_curve_moves_rigidly_with_its_parent() {
    let json = r#"{"version":1,"curves":[
        {"name":"body","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
         "pose":{"control_points":[[0,0,0],[1,0.3,0],[2,1.0,0.4],[2.8,2.0,0.6],[3.2,3.0,0.5]]},
         "twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":70}]}},
        {"name":"arm","control_points":[[2,0.4,0],[2,1.0,0],[2,1.6,0],[2,2.2,0]],
         "parent":{"curve":"body"}}]}"#;
    let r = rig(json);
    let link = r.curves[1].parent.unwrap();
    assert!((link.t - 0.5).abs() < 1e-6, "default attachment: body point closest to the arm's start");
    // An arm-only mesh: a thin tube around the arm, away from the body.
    let mut arm = shapes::tube(0.5, 2.1, 0.15, 12, 8);
    for p in &mut arm.positions {
        *p = DVec3::new(2.0 + p.z, p.x, p.y);
    }
    let scene = BoundScene::bind(r.clone(), arm.positions.clone()).unwrap();
    assert!(scene.bindings.iter().all(|b| b.curve == 1), "every arm vertex binds to the arm");
    let (_, tables) = scene.pose(&r).unwrap();
    let out = scene.deform_cpu(&tables);
    // Rigid: every pairwise distance kept.
    let mut worst: f64 = 0.0;
    for i in (0..arm.positions.len()).step_by(3) {
        for j in (0..arm.positions.len()).step_by(5) {
            let d0 = (arm.positions[i] - arm.positions[j]).length();
            let d1 = (out[i] - out[j]).length();
            worst = worst.max((d0 - d1).abs());
        }
    }
    assert!(worst < 1e-9, "arm deformed non-rigidly by {worst}");
    // And it moved: the attachment follows the posed body point.
    let moved = max_distance(&out, &arm.positions);
    assert!(moved > 0.5);
    // Orientation preserved (a rotation, not a reflection): the signed volume of a tetrahedron of
    // four arm vertices keeps its sign.
    let vol = |p: &[DVec3]| (p[1] - p[0]).dot((p[2] - p[0]).cross(p[40] - p[0]));
    assert!(vol(&arm.positions) * vol(&out) > 0.0);
}

/// Binding a mesh converges in at most 5 Newton steps everywhere on ordinary meshes.
#[test]
fn binding_an_ordinary_mesh_takes_at_most_five_newton_steps() {
    let json =
        r#"{"version":1,"curves":[{"name":"s","through_points":[[0,0,0],[1,0.5,0],[2,-0.3,0.2],[3,0.4,0],[4,0,0]]}]}"#;
    let r = rig(json);
    let mut mesh = shapes::tube(0.0, 4.0, 0.2, 80, 16);
    // Bend the tube onto the curve so the mesh surrounds it.
    let table = FrameTable::rest(&r.curves[0].rest, 1024, FrameSettings::default());
    for p in &mut mesh.positions {
        let l = table.lcf_at(p.x / 4.0);
        *p = l.origin + l.frame.x * p.z + l.frame.y * p.y;
    }
    let scene = BoundScene::bind(r, mesh.positions).unwrap();
    assert!(scene.bind_stats.max_iterations <= 5, "{:?}", scene.bind_stats);
}

/// Influence zones: vertices beyond r_max stay at rest, inside r_min follow fully.
#[test]
fn influence_zone_blends_with_the_rest_position() {
    let json = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
        "pose":{"control_points":[[0,0,0],[1,1,0],[2,1,0],[3,0,0]]},
        "influence":{"r_min":0.2,"r_max":0.5}}]}"#;
    let r = rig(json);
    let pts = vec![DVec3::new(1.5, 0.1, 0.0), DVec3::new(1.5, 0.35, 0.0), DVec3::new(1.5, 0.0, 0.8)];
    let scene = BoundScene::bind(r.clone(), pts.clone()).unwrap();
    let (_, tables) = scene.pose(&r).unwrap();
    let out = scene.deform_cpu(&tables);
    assert_eq!(scene.bindings[0].weight, 1.0);
    assert!(scene.bindings[1].weight > 0.0 && scene.bindings[1].weight < 1.0);
    assert_eq!(scene.bindings[2].weight, 0.0);
    assert_eq!(out[2], pts[2], "outside r_max: untouched");
    assert!((out[0] - pts[0]).length() > 0.5, "inside r_min: follows the curve");
    let full =
        axdeform::deform::deform_vertex(&axdeform::bind::Binding { weight: 1.0, ..scene.bindings[1] }, pts[1], &tables);
    let w = scene.bindings[1].weight;
    assert!((out[1] - (pts[1] + (full - pts[1]) * w)).length() < 1e-12);
}

/// Closed ring: continuity across the seam on the deformed mesh (neighbouring vertices on both
/// sides of t = 0 stay neighbours) under twist.
#[test]
fn closed_ring_mesh_is_continuous_across_the_seam() {
    let n = 16;
    let ring = crate::common::circle_points(n, 2.0);
    let posed: Vec<DVec3> = ring
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            *p * (1.0 + 0.1 * (2.0 * a).sin()) + DVec3::Y * (0.4 * a.sin())
        })
        .collect();
    for method in ["normal_projection", "rotation_minimizing", "frenet"] {
        let json = format!(
            r#"{{"version":1,"curves":[{{"name":"ring","closed":true,"through_points":{},"pose":{{"through_points":{}}},
            "frames":{{"method":"{method}"}},
            "twist":{{"interpolation":"cubic","keys":[{{"t":0.2,"degrees":0}},{{"t":0.7,"degrees":120}}]}}}}]}}"#,
            points_json(&ring),
            points_json(&posed)
        );
        let r = rig(&json);
        let torus = shapes::torus(2.0, 0.3, 256, 12);
        let scene = BoundScene::bind(r.clone(), torus.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&r).unwrap();
        let out = scene.deform_cpu(&tables);
        // The edges that cross the seam (one end bound just after t = 0, the other just before
        // t = 1) stretch like their neighbours do: a tear there (a frame or twist that jumps at
        // the seam) would stretch them several times more than the pose stretches any other
        // edge. The pose itself (radius ±10 %, a wave, 120° of twist over a thick torus) stretches
        // inner edges by up to ~1.5 (measured), so an absolute bound would hide a small tear: the
        // seam's worst must stay within 2 % of the worst elsewhere.
        let (mut seam, mut elsewhere): (f64, f64) = (0.0, 0.0);
        for t in &torus.triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                let (a, b) = (a as usize, b as usize);
                let stretch = (out[a] - out[b]).length() / (torus.positions[a] - torus.positions[b]).length();
                let (ta, tb) = (scene.bindings[a].t, scene.bindings[b].t);
                if (ta - tb).abs() > 0.5 {
                    seam = seam.max(stretch);
                } else {
                    elsewhere = elsewhere.max(stretch);
                }
            }
        }
        assert!(seam > 0.0, "{method}: some edges cross the seam");
        assert!(
            seam <= elsewhere * 1.02,
            "{method}: a seam edge stretched {seam}x, others at most {elsewhere}x: a tear"
        );
    }
}

/// Frames stay orthonormal, and 1e-9 rest identity, for property-test rigs with a fixed seed;
/// posed output is finite.
#[test]
fn random_rigs_give_orthonormal_frames_and_finite_output() {
    let mut rng = Rng(2024);
    let mesh = shapes::tube(0.0, 3.0, 0.2, 24, 10);
    for case in 0..40 {
        let r = rig(&random_rig(&mut rng, 3.0));
        let scene = BoundScene::bind(r.clone(), mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&r).unwrap();
        for table in &tables {
            for i in 0..=50 {
                let f = table.lcf_at(i as f64 / 50.0).frame;
                assert!((f.x.cross(f.y) - f.z).length() < 1e-9, "case {case}");
                assert!((f.x.length() - 1.0).abs() < 1e-9 && f.x.dot(f.z).abs() < 1e-9, "case {case}");
            }
        }
        assert!(scene.deform_cpu(&tables).iter().all(|p| p.is_finite()), "case {case}");
    }
}

/// A normal-projection curve whose tangent passes near `up` gets a frame warning naming it.
#[test]
fn frames_near_up_are_warned_about() {
    let json = r#"{"version":1,"curves":[
        {"name":"flat","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]},
        {"name":"riser","control_points":[[0,2,0],[0.001,3,0],[0,4,0],[0.5,5,0]]}]}"#;
    let r = rig(json);
    let scene = BoundScene::bind(r.clone(), vec![DVec3::ZERO]).unwrap();
    let (posed, tables) = scene.pose(&r).unwrap();
    let w = axdeform::pose::hierarchy::frame_warnings(&r, &posed, &tables);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].starts_with("curve `riser`: the tangent comes within"), "{w:?}");
    // With another up, no warning.
    let fixed = rig(&json.replace(r#"[0.5,5,0]]}"#, r#"[0.5,5,0]],"frames":{"up":[0,0,1]}}"#));
    let (posed, tables) = scene.pose(&fixed).unwrap();
    assert!(axdeform::pose::hierarchy::frame_warnings(&fixed, &posed, &tables).is_empty());
}
