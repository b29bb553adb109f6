//! Degenerate geometry is handled or refused explicitly (issue: robustness).

use axdeform::BoundScene;
use axdeform::frames::FrameTable;
use glam::DVec3;

use crate::common::{max_distance, rig};

/// Coincident control points: the derivative vanishes where three coincide; the tangent falls
/// back to the chord to the neighbouring sample and everything stays finite.
#[test]
fn coincident_control_points_give_finite_frames_and_output() {
    let json = r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[1,0,0],[1,0,0],[1,0,0],[2,0.5,0],[3,0,0]],
        "pose":{"control_points":[[0,0,0],[1,0.3,0],[1,0.3,0],[1,0.3,0],[2,1,0],[3,0.5,0]]},
        "twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":45}]}}]}"#;
    let r = rig(json);
    for method in ["normal_projection", "frenet", "rotation_minimizing"] {
        let r = rig(&json.replace(r#""twist""#, &format!(r#""frames":{{"method":"{method}"}},"twist""#)));
        let mesh = axdeform::shapes::tube(0.0, 3.0, 0.2, 30, 8);
        let scene = BoundScene::bind(r.clone(), mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&r).unwrap();
        for i in 0..=200 {
            let f = tables[0].lcf_at(i as f64 / 200.0).frame;
            assert!(f.x.is_finite() && f.y.is_finite() && f.z.is_finite(), "{method}");
            assert!((f.x.cross(f.y) - f.z).length() < 1e-9, "{method}");
        }
        assert!(scene.deform_cpu(&tables).iter().all(|p| p.is_finite()), "{method}");
    }
    let _ = r;
}

/// Vertices exactly on the axis (radius 0) stay on the posed axis.
#[test]
fn vertices_on_the_axis_follow_the_curve() {
    let json = r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
        "pose":{"control_points":[[0,0,0],[1,1,0],[2,1,1],[3,0,0]]},"twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":400}]}}]}"#;
    let r = rig(json);
    let pts: Vec<DVec3> = (0..=30).map(|i| DVec3::new(3.0 * i as f64 / 30.0, 0.0, 0.0)).collect();
    let scene = BoundScene::bind(r.clone(), pts).unwrap();
    assert!(scene.bindings.iter().all(|b| b.u == 0.0 && b.v == 0.0));
    let (_, tables) = scene.pose(&r).unwrap();
    let out = scene.deform_cpu(&tables);
    for (b, p) in scene.bindings.iter().zip(&out) {
        assert!((tables[0].lcf_at(b.t).origin - *p).length() < 1e-12);
    }
}

/// A vertex equidistant from many points of one curve (the centre of a closed circle) binds the
/// same way every time, to a point as near as any other; and a tie between two curves goes to
/// the lower curve index (src/bind/mod.rs), exactly.
#[test]
fn equidistant_vertices_bind_deterministically() {
    let ring = crate::common::circle_points(16, 1.0);
    let json = format!(
        r#"{{"version":1,"curves":[{{"name":"ring","closed":true,"through_points":{}}}]}}"#,
        crate::common::points_json(&ring)
    );
    let r = rig(&json);
    let first = BoundScene::bind(r.clone(), vec![DVec3::ZERO; 50]).unwrap();
    assert!(first.bindings.windows(2).all(|w| w[0] == w[1]), "same vertex, same binding, across threads");
    for _ in 0..5 {
        let again = BoundScene::bind(r.clone(), vec![DVec3::ZERO]).unwrap();
        assert_eq!(again.bindings[0], first.bindings[0]);
    }
    let b = first.bindings[0];
    let bound = r.curves[0].rest.position(b.t).length();
    let nearest = (0..10_000).map(|k| r.curves[0].rest.position(k as f64 / 10_000.0).length()).fold(f64::MAX, f64::min);
    assert!(bound <= nearest + 1e-9, "bound at distance {bound}, a point at {nearest} exists");
    // Two identical curves: every vertex is equally near both and goes to the first.
    let twice = rig(&json.replace(
        "]}]}",
        &format!(r#"]}},{{"name":"copy","closed":true,"through_points":{}}}]}}"#, crate::common::points_json(&ring)),
    ));
    let pts: Vec<DVec3> = (0..40)
        .map(|i| DVec3::new(0.3 * (i as f64).cos(), 0.1 * (i % 5) as f64, 1.4 * (i as f64 * 0.7).sin()))
        .collect();
    let scene = BoundScene::bind(twice, pts).unwrap();
    assert!(scene.bindings.iter().all(|b| b.curve == 0), "ties between curves go to the lower index");
}

/// A curve with no length left after coincident points is refused (not divided by zero).
#[test]
fn zero_length_curves_are_refused() {
    let e = axdeform::rig::parse_rig(
        std::path::Path::new("r.json"),
        r#"{"version":1,"curves":[{"name":"c","control_points":[[1,2,3],[1,2,3],[1,2,3],[1,2,3]]}]}"#,
    )
    .unwrap_err();
    assert!(e.to_string().contains("curves[0].control_points: all points coincide"), "{e}");
    // A pose that collapses a valid rest curve to a point is refused the same way.
    let e = axdeform::rig::parse_rig(
        std::path::Path::new("r.json"),
        r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
            "pose":{"control_points":[[5,5,5],[5,5,5],[5,5,5],[5,5,5]]}}]}"#,
    )
    .unwrap_err();
    assert!(e.to_string().contains("curves[0].pose.control_points: all points coincide"), "{e}");
}

/// A rod along +Y with the default up (+Y) uses the fallback frame and deforms like any other.
#[test]
fn tangent_parallel_to_up_uses_the_fallback_and_deforms() {
    let json = r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[0,1,0],[0,2,0],[0,3,0]],
        "twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":90}]}}]}"#;
    let r = rig(json);
    let table = FrameTable::rest(&r.curves[0].rest, 64, r.curves[0].frames);
    assert!((table.lcf_at(0.5).frame.y - DVec3::NEG_X).length() < 1e-12);
    let mut mesh = axdeform::shapes::tube(0.0, 3.0, 0.2, 10, 8);
    for p in &mut mesh.positions {
        *p = DVec3::new(p.y, p.x, p.z);
    }
    let scene = BoundScene::bind(r.clone(), mesh.positions.clone()).unwrap();
    let (_, tables) = scene.pose(&r).unwrap();
    let out = scene.deform_cpu(&tables);
    // The top ring turned 90° about +Y; the bottom ring stayed.
    assert!(max_distance(&out[..8], &mesh.positions[..8]) < 1e-9);
    let top = out.len() - 2 - 8;
    for (p, q) in out[top..top + 8].iter().zip(&mesh.positions[top..top + 8]) {
        assert!((p.y - q.y).abs() < 1e-9 && (p.length() - q.length()).abs() < 1e-9);
        assert!((DVec3::new(p.x, 0.0, p.z).dot(DVec3::new(q.x, 0.0, q.z))).abs() < 1e-9, "turned by 90°");
    }
}
