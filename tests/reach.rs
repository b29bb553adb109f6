//! Editing that stays where it is put (docs/design.md §2): a handle's `reach` keeps the curve, its
//! frames and every vertex bound outside the reaches where they were, on every frame method,
//! with twist and scale keys on both sides, open and closed, on a child curve; the smooth solve
//! makes one bump where the least change wiggles.

use axdeform::BoundScene;
use axdeform::gpu::GpuEngine;
use axdeform::pose::hierarchy;
use axdeform::rig::Rig;
use axdeform::shapes;
use glam::DVec3;

use crate::common::{assert_close, gpu, points_json, rig};

/// Positions of a scene's vertices posed by `r` on the CPU.
fn cpu_positions(scene: &BoundScene, r: &Rig) -> Vec<DVec3> {
    let (_, tables) = scene.pose(r).unwrap_or_else(|e| panic!("pose: {e}"));
    scene.deform_cpu(&tables)
}

/// The diagonal of the points' bounding box.
fn diagonal(p: &[DVec3]) -> f64 {
    let (lo, hi) = p.iter().fold((DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)), |(a, b), q| (a.min(*q), b.max(*q)));
    (hi - lo).length()
}

/// Whether t lies in the reach (a, b), wrapping when a > b.
fn in_reach(t: f64, (a, b): (f64, f64)) -> bool {
    if a <= b { t >= a && t <= b } else { t >= a || t <= b }
}

/// One scene posed without and with handles whose reaches' union is `reach`.
struct Case {
    what: String,
    scene: BoundScene,
    without: Rig,
    with: Rig,
    reach: (f64, f64),
    /// Only the vertices of this curve are compared (a child's reach is its own curve's).
    curve: u32,
}

/// Vertices bound outside the reach stay within `tol` of the diagonal between `a` and `b`,
/// and enough inside it move.
fn check_outside_stays(case: &Case, a: &[DVec3], b: &[DVec3], tol: f64, backend: &str) {
    let diag = diagonal(a);
    let (mut stayed, mut moved, mut worst) = (0, 0, 0.0f64);
    for (i, bind) in case.scene.bindings.iter().enumerate().filter(|(_, b)| b.curve == case.curve) {
        let d = (a[i] - b[i]).length();
        if in_reach(bind.t, case.reach) {
            if d > 1e-4 * diag {
                moved += 1;
            }
        } else {
            worst = worst.max(d / diag);
            stayed += 1;
        }
    }
    let what = &case.what;
    assert!(worst <= tol, "{what} ({backend}): a vertex bound outside the reach moved by {worst:.2e} of the diagonal");
    assert!(stayed > 100 && moved > 50, "{what} ({backend}): {stayed} outside, {moved} moved inside");
}

fn check_cpu(case: &Case) {
    let a = cpu_positions(&case.scene, &case.without);
    let b = cpu_positions(&case.scene, &case.with);
    check_outside_stays(case, &a, &b, 1e-12, "cpu");
}

/// GPU positions of the scene posed by `r`.
fn gpu_positions(ctx: &axdeform::gpu::GpuContext, scene: &BoundScene, r: &Rig) -> Vec<DVec3> {
    let mut engine = GpuEngine::from_parts(ctx, r, &scene.bindings, &scene.rest_positions).unwrap();
    let posed = hierarchy::resolve(r, &scene.rest_tables).unwrap();
    engine.pose(&posed).unwrap();
    engine.read_positions().unwrap().iter().map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect()
}

/// The GPU twin: the posed mesh equals the CPU's, and outside the reach the GPU's pose with
/// handles equals its pose without them to f32 rounding.
fn check_gpu(ctx: &axdeform::gpu::GpuContext, case: &Case) {
    let cpu = cpu_positions(&case.scene, &case.with);
    let mut engine = GpuEngine::from_parts(ctx, &case.with, &case.scene.bindings, &case.scene.rest_positions).unwrap();
    engine.pose(&hierarchy::resolve(&case.with, &case.scene.rest_tables).unwrap()).unwrap();
    let with = engine.read_positions().unwrap();
    assert_close(&case.what, &cpu, &with, 1e-5 * diagonal(&cpu));
    let with: Vec<DVec3> = with.iter().map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect();
    let without = gpu_positions(ctx, &case.scene, &case.without);
    check_outside_stays(case, &without, &with, GPU_ROUNDING, "gpu");
}

/// How far f32 lets a vertex the handles do not reach differ between two GPU poses: the same
/// inputs outside the reach, but the table's arc lengths, keys and (RMF) carried frames pass
/// through the reach in f32.
const GPU_ROUNDING: f64 = 2e-6;

fn wavy(n: usize, length: f64, closed: bool) -> Vec<DVec3> {
    (0..n)
        .map(|i| {
            let s = i as f64 / if closed { n as f64 } else { (n - 1) as f64 };
            if closed {
                let a = std::f64::consts::TAU * s;
                DVec3::new(2.0 * a.cos(), 0.3 * (3.0 * a).sin(), 2.0 * a.sin())
            } else {
                DVec3::new(length * s, 0.4 * (5.0 * s).sin(), 0.3 * (7.0 * s).cos())
            }
        })
        .collect()
}

const METHODS: [&str; 3] = ["normal_projection", "frenet", "rotation_minimizing"];

/// Open curves: every frame method, interpolation and a few degrees; own keys on both sides of
/// the reach and one inside it.
fn open_cases(all: bool) -> Vec<Case> {
    let rest: Vec<DVec3> = (0..12).map(|i| DVec3::new(i as f64 * 4.0 / 11.0, 0.0, 0.0)).collect();
    let pose = wavy(12, 4.0, false);
    let mesh = shapes::tube(0.0, 4.0, 0.15, 200, 8);
    let mut out = Vec::new();
    let kinds = [
        (1, "control_points"),
        (2, "control_points"),
        (3, "control_points"),
        (3, "through_points"),
        (4, "through_points"),
        (5, "control_points"),
    ];
    for method in METHODS {
        for interp in ["cosine", "cubic", "linear"] {
            for (degree, kind) in kinds {
                if !all && (degree != 3 || interp == "linear") {
                    continue;
                }
                let base = format!(
                    r#"{{"version":1,"curves":[{{"name":"rod","degree":{degree},"{kind}":{},"pose":{{"{kind}":{}}},
                        "frames":{{"method":"{method}"}},
                        "twist":{{"interpolation":"{interp}","keys":[{{"t":0.1,"degrees":20}},{{"t":0.9,"degrees":-70}}]}},
                        "scale":{{"interpolation":"{interp}","keys":[{{"t":0.15,"value":1.2}},{{"t":0.45,"value":1.0}},{{"t":0.85,"value":0.7}}]}}HANDLES}}]}}"#,
                    points_json(&rest),
                    points_json(&pose)
                );
                let without = rig(&base.replace("HANDLES", ""));
                let with = rig(&base.replace(
                    "HANDLES",
                    r#","handles":[{"t":0.5,"position":[2.1,0.8,0.4],"tangent":[1,0.5,0.2],"x":[0,0,1],"scale":1.5,"reach":[0.3,0.7]}]"#,
                ));
                let scene = BoundScene::bind(without.clone(), mesh.positions.clone()).unwrap();
                out.push(Case {
                    what: format!("open {method} {interp} p={degree} {kind}"),
                    scene,
                    without,
                    with,
                    reach: (0.3, 0.7),
                    curve: 0,
                });
            }
        }
    }
    out
}

/// Closed curves: a reach inside, and two across the seam.
fn closed_cases() -> Vec<Case> {
    let pts = wavy(16, 0.0, true);
    let mesh = shapes::torus(2.0, 0.2, 256, 8);
    let mut out = Vec::new();
    for method in METHODS {
        for (t, reach) in [(0.02, (0.8, 0.2)), (0.5, (0.35, 0.65)), (0.9, (0.75, 0.05))] {
            let base = format!(
                r#"{{"version":1,"curves":[{{"name":"ring","closed":true,"control_points":{},
                    "frames":{{"method":"{method}","up":[0,1,0]}},
                    "twist":{{"interpolation":"cubic","keys":[{{"t":0.3,"degrees":40}},{{"t":0.7,"degrees":-30}}]}},
                    "scale":{{"keys":[{{"t":0.25,"value":1.1}},{{"t":0.6,"value":0.9}}]}}HANDLES}}]}}"#,
                points_json(&pts)
            );
            let without = rig(&base.replace("HANDLES", ""));
            let at = without.curves[0].pose.evaluate(t);
            let handles = format!(
                r#","handles":[{{"t":{t},"position":[{},{},{}],"tangent":[{},{},{}],"twist_degrees":60,"reach":[{},{}]}}]"#,
                at.position.x * 1.2,
                at.position.y + 0.5,
                at.position.z * 1.2,
                at.d1.x,
                at.d1.y + 0.3 * at.d1.length(),
                at.d1.z,
                reach.0,
                reach.1
            );
            let with = rig(&base.replace("HANDLES", &handles));
            let scene = BoundScene::bind(without.clone(), mesh.positions.clone()).unwrap();
            out.push(Case { what: format!("closed {method} t={t}"), scene, without, with, reach, curve: 0 });
        }
    }
    out
}

/// A child curve with its own handle and reach, on an RMF parent with a pose of its own.
fn child_case() -> Case {
    let body: Vec<DVec3> = (0..8).map(|i| DVec3::new(0.0, i as f64 * 0.5, 0.0)).collect();
    let arm: Vec<DVec3> = (0..10).map(|i| DVec3::new(0.2 + i as f64 * 0.35, 1.5, 0.0)).collect();
    let arm_pose = wavy(10, 3.15, false).iter().map(|p| *p + DVec3::new(0.2, 1.5, 0.0)).collect::<Vec<_>>();
    let base = format!(
        r#"{{"version":1,"curves":[
            {{"name":"body","control_points":{},"frames":{{"method":"rotation_minimizing"}},
              "pose":{{"control_points":{}}},"twist":{{"keys":[{{"t":0,"degrees":0}},{{"t":1,"degrees":30}}]}}}},
            {{"name":"arm","control_points":{},"pose":{{"control_points":{}}},"parent":{{"curve":"body","t":0.43}},
              "frames":{{"method":"rotation_minimizing"}},
              "twist":{{"keys":[{{"t":0.1,"degrees":-20}},{{"t":0.95,"degrees":50}}]}}HANDLES}}]}}"#,
        points_json(&body),
        points_json(&body.iter().map(|p| *p + DVec3::new(0.3 * p.y * p.y, 0.0, 0.1 * p.y)).collect::<Vec<_>>()),
        points_json(&arm),
        points_json(&arm_pose)
    );
    let without = rig(&base.replace("HANDLES", ""));
    let scene0 = BoundScene::bind(without.clone(), Vec::new()).unwrap();
    let (_, tables) = scene0.pose(&without).unwrap();
    let at = tables[1].lcf_at(0.6);
    let handles = format!(
        r#","handles":[{{"t":0.6,"position":[{},{},{}],"x":[{},{},{}],"reach":[0.4,0.8]}}]"#,
        at.origin.x,
        at.origin.y + 0.6,
        at.origin.z + 0.3,
        at.frame.y.x,
        at.frame.y.y,
        at.frame.y.z
    );
    let with = rig(&base.replace("HANDLES", &handles));
    let mut mesh = shapes::tube(0.2, 3.35, 0.12, 160, 8);
    for p in &mut mesh.positions {
        p.y += 1.5;
    }
    let scene = BoundScene::bind(without.clone(), mesh.positions).unwrap();
    Case { what: "child curve".into(), scene, without, with, reach: (0.4, 0.8), curve: 1 }
}

#[test]
fn vertices_bound_outside_a_reach_do_not_move_on_every_frame_method_open_curves() {
    for case in open_cases(true) {
        check_cpu(&case);
    }
}

#[test]
fn a_reach_across_a_closed_curves_seam_keeps_the_rest_of_the_ring() {
    for case in closed_cases() {
        check_cpu(&case);
    }
}

#[test]
fn a_child_curves_reach_is_its_own_curves() {
    check_cpu(&child_case());
}

#[test]
fn gpu_keeps_what_a_reach_leaves_and_equals_the_cpu() {
    let Some(ctx) = gpu("gpu_keeps_what_a_reach_leaves_and_equals_the_cpu") else { return };
    let mut cases = open_cases(false);
    cases.extend(closed_cases());
    cases.push(child_case());
    for case in &cases {
        check_gpu(ctx, case);
    }
}

/// Peak curvature, bending energy Σκ²·Δs over the table samples, and the number of extrema of
/// the lifted coordinate y along the curve.
fn bend_stats(table: &axdeform::frames::FrameTable, curve: &axdeform::curve::BSpline) -> (f64, f64, usize) {
    let peak = table.samples.iter().map(|s| s.curvature).fold(0.0, f64::max);
    let energy: f64 =
        table.samples.windows(2).map(|w| w[0].curvature.powi(2) * (w[1].arc_length - w[0].arc_length)).sum();
    let ys: Vec<f64> = (0..=400).map(|i| curve.position(i as f64 / 400.0).y).collect();
    let extrema = ys.windows(3).filter(|w| (w[1] - w[0]) * (w[2] - w[1]) < 0.0 && (w[1] - w[0]).abs() > 1e-12).count();
    (peak, energy, extrema)
}

fn bar_rig(solve: &str, handles: &str) -> Rig {
    let pts: Vec<DVec3> = (0..9).map(|i| DVec3::new(i as f64 * 0.5, 0.0, 0.0)).collect();
    rig(&format!(
        r#"{{"version":1,"curves":[{{"name":"bar","control_points":{},"edit":{{"solve":"{solve}"}},"handles":[{handles}]}}]}}"#,
        points_json(&pts)
    ))
}

fn stats_of(r: &Rig) -> (f64, f64, usize) {
    let (posed, tables) = hierarchy::pose(r, &hierarchy::rest_tables(r)).unwrap();
    bend_stats(&tables[0], &posed[0].spline)
}

#[test]
fn a_smooth_lift_is_one_bump_with_less_curvature_than_the_least_change() {
    // The bar of 9 control points, 4 long, lifted by 1/8 of its length at the middle with its
    // ends held.
    let lift = r#"{"t":0,"position":[0,0,0],"tangent":[1,0,0]},{"t":0.5,"position":[2,0.5,0]},{"t":1,"position":[4,0,0],"tangent":[1,0,0]}"#;
    let (least, smooth) = (stats_of(&bar_rig("least_change", lift)), stats_of(&bar_rig("smooth", lift)));
    assert_eq!(smooth.2, 1, "the smooth lift's y has one extremum");
    assert!(
        (least.0 - 4.0).abs() < 0.2 && (smooth.0 - 1.2).abs() < 0.1,
        "peak κ: least {} smooth {}",
        least.0,
        smooth.0
    );
    assert!(smooth.1 < 0.5 * least.1, "bending energy: least {} smooth {}", least.1, smooth.1);
    // The bar of docs/rig.md: three handles (root held, middle lifted and turned, tip swung down).
    let three = r#"{"t":0,"position":[0,0,0],"tangent":[1,0,0],"twist_degrees":0},
        {"t":0.5,"position":[1.9,0.5,0],"tangent":[1,-0.15,0],"x":[0,1,1]},
        {"t":1,"position":[3.7,-0.4,0],"tangent":[1,-0.9,0],"twist_degrees":150}"#;
    let (least, smooth) = (stats_of(&bar_rig("least_change", three)), stats_of(&bar_rig("smooth", three)));
    assert!(smooth.0 < least.0 && smooth.1 < least.1, "three handles: least {least:?} smooth {smooth:?}");
    // A wider falloff spreads the lift further still.
    let wide = bar_rig("smooth", lift);
    let mut wider = wide.clone();
    wider.curves[0].edit.falloff = 0.5;
    assert!(stats_of(&wider).0 < stats_of(&wide).0);
}

#[test]
fn a_reach_too_narrow_names_the_narrowest_that_would_do_and_that_one_does() {
    let rod = |reach: (f64, f64)| {
        format!(
            r#"{{"version":1,"curves":[{{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
                "handles":[{{"t":0.5,"position":[2,1,0],"tangent":[1,1,0],"reach":[{},{}]}}]}}]}}"#,
            reach.0, reach.1
        )
    };
    let parse = |text: &str| axdeform::pose::parse_rig(std::path::Path::new("rod.json"), text);
    let err = parse(&rod((0.499, 0.501))).unwrap_err().to_string();
    assert!(err.starts_with("rod.json: curves[0].handles[0].reach: reach [0.499, 0.501] is too narrow"), "{err}");
    let tail = &err[err.find("the narrowest reach that would do is [").expect("names one") + 38..];
    let nums: Vec<f64> = tail.trim_end_matches(']').split(", ").map(|v| v.parse().unwrap()).collect();
    assert!(nums[0] < 0.5 && nums[1] > 0.5 && nums[1] - nums[0] < 0.1, "{nums:?}");
    let r = parse(&rod((nums[0], nums[1]))).unwrap_or_else(|e| panic!("the named reach does: {e}"));
    let (posed, _) = hierarchy::pose(&r, &hierarchy::rest_tables(&r)).unwrap();
    assert!((posed[0].spline.position(0.5) - DVec3::new(2.0, 1.0, 0.0)).length() < 1e-12);
    assert!(parse(&rod((nums[0] + 0.003, nums[1] - 0.003))).is_err(), "a narrower one does not");
}

#[test]
fn keyframe_handles_keep_their_reach_and_must_give_the_curves() {
    let base = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[0.5,0,0],[1,0,0],[1.5,0,0],[2,0,0],[2.5,0,0],[3,0,0],[3.5,0,0],[4,0,0]],
        "handles":[{"t":0.5,"position":[2,0,0],"reach":[0.25,0.75]}]}],
      "animation":{"fps":10,"keyframes":[
        {"time":0,"curves":{"rod":{"handles":[{"t":0.5,"position":[2,0,0],"reach":[0.25,0.75]}]}}},
        {"time":1,"curves":{"rod":{"handles":[{"t":0.5,"position":[2,1,0],"REACH"}]}}}]}}"#;
    let r = rig(&base.replace("\"REACH\"", r#""reach":[0.25,0.75]"#));
    let at = r.at_time(0.5).unwrap();
    assert_eq!(at.curves[0].handles[0].reach, Some((0.25, 0.75)));
    let (posed, _) = hierarchy::pose(&at, &hierarchy::rest_tables(&at)).unwrap();
    let s = &posed[0].spline;
    assert!((s.position(0.5) - DVec3::new(2.0, 0.5, 0.0)).length() < 1e-12);
    for t in [0.0, 0.1, 0.2, 0.8, 0.9, 1.0] {
        assert!((s.position(t) - r.curves[0].pose.position(t)).length() < 1e-14, "t = {t} is outside the reach");
    }
    let err =
        axdeform::pose::parse_rig(std::path::Path::new("r.json"), &base.replace("\"REACH\"", r#""reach":[0.3,0.7]"#))
            .unwrap_err()
            .to_string();
    assert!(
        err.contains("animation.keyframes[1].curves.rod.handles[0].reach: handles[0] must give the same reach"),
        "{err}"
    );
}
