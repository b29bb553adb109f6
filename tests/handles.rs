//! LCF handles (thesis §3.6.1, docs/design.md §2): the solved curve meets every handle, the change is
//! the least one, it stays local, frames turn as asked, hierarchies carry handles, errors name
//! the JSON path, and `lcf` prints the frames `deform` uses.

use std::path::Path;

use axdeform::BoundScene;
use axdeform::curve::BSpline;
use axdeform::curve::constrained::{Constraint, minimal_norm_change};
use axdeform::frames::FrameTable;
use axdeform::pose::hierarchy::{self, PosedCurve};
use axdeform::rig::Handle;
use axdeform::rig::{Rig, parse_rig};
use axdeform::{mesh, shapes};
use glam::DVec3;

use crate::cli::run;
use crate::common::{points_json, rig, scratch};

fn posed(r: &Rig) -> (Vec<PosedCurve>, Vec<FrameTable>) {
    hierarchy::pose(r, &hierarchy::rest_tables(r)).unwrap_or_else(|e| panic!("pose: {e}"))
}

fn unit(v: [f64; 3]) -> DVec3 {
    DVec3::from_array(v).normalize()
}

/// A wavy pose path with `n` points (open) or a wobbly loop (closed).
fn wavy(n: usize, closed: bool) -> Vec<DVec3> {
    (0..n)
        .map(|i| {
            if closed {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                DVec3::new(2.0 * a.cos(), 0.3 * (3.0 * a).sin(), 2.0 * a.sin())
            } else {
                let s = 4.0 * i as f64 / (n - 1) as f64;
                DVec3::new(s, 0.4 * (1.3 * s).sin(), 0.3 * (0.9 * s).cos())
            }
        })
        .collect()
}

#[test]
fn handles_are_met_on_every_degree_method_closure_and_point_kind() {
    let (x0, tangent0) = ([0.0, 0.3, 1.0], [1.0, 0.4, -0.2]);
    for closed in [false, true] {
        for degree in 1..=5 {
            for method in ["normal_projection", "frenet", "rotation_minimizing"] {
                for kind in ["control_points", "through_points"] {
                    let pts = wavy(10, closed);
                    // On a closed curve the second handle sits just before the seam, where its
                    // basis row reaches both ends of the point list.
                    // t0 is no knot of any of these curves: a degree-1 curve has no tangent at one.
                    let (t0, t1) = if closed { (0.31, 0.97) } else { (0.31, 0.8) };
                    let p0 = DVec3::new(1.2, 0.9, -0.4);
                    let p1 = if closed { DVec3::new(2.3, -0.5, -0.3) } else { DVec3::new(3.1, -0.6, 0.5) };
                    let json = format!(
                        r#"{{"version":1,"curves":[{{"name":"c","degree":{degree},"closed":{closed},
                        "{kind}":{pts},"frames":{{"method":"{method}"}},
                        "twist":{{"keys":[{{"t":0.1,"degrees":40}}]}},
                        "handles":[{{"t":{t0},"position":[{},{},{}],"tangent":{tangent0:?},"x":{x0:?}}},
                                   {{"t":{t1},"position":[{},{},{}],"twist_degrees":725,"scale":0.6}}]}}]}}"#,
                        p0.x,
                        p0.y,
                        p0.z,
                        p1.x,
                        p1.y,
                        p1.z,
                        pts = points_json(&pts),
                    );
                    let what = format!("degree {degree} closed {closed} {method} {kind}");
                    let r = rig(&json);
                    let before = &r.curves[0].pose;
                    let (curves, tables) = posed(&r);
                    let (spline, table) = (&curves[0].spline, &tables[0]);
                    assert_eq!(spline.knots(), before.knots(), "{what}: the knots are kept");
                    for (t, p) in [(t0, p0), (t1, p1)] {
                        let got = spline.evaluate(t).position;
                        assert!((got - p).length() <= 1e-12 * p.length(), "{what}: c({t}) = {got:?}, want {p:?}");
                    }
                    let (old, new) = (before.evaluate(t0).d1, spline.evaluate(t0).d1);
                    assert!((new.normalize() - unit(tangent0)).length() < 1e-12, "{what}: tangent direction");
                    assert!((new.length() - old.length()).abs() <= 1e-12 * old.length(), "{what}: speed kept");
                    // lx at t0 is x projected onto the normal plane of the posed LCF, normalized.
                    let l0 = table.lcf_at(t0);
                    let x = DVec3::from_array(x0);
                    let want = (x - l0.frame.z * x.dot(l0.frame.z)).normalize();
                    assert!((l0.frame.x - want).length() < 1e-12, "{what}: lx {:?} want {want:?}", l0.frame.x);
                    // The table's tangent is the Hermite interpolant's: the handle's direction to
                    // the table's accuracy.
                    assert!((l0.frame.z - unit(tangent0)).length() < 1e-6, "{what}: lz {:?}", l0.frame.z);
                    // θ(t1) is the handle's twist exactly (plus the closing spread of carried
                    // frames on closed curves), multi-turn; the scale key is met.
                    let l1 = table.lcf_at(t1);
                    let spread = -table.closing * l1.arc_length / table.length;
                    assert!((l1.theta - spread - 725f64.to_radians()).abs() < 1e-12, "{what}: θ {}", l1.theta);
                    assert!((l1.scale - 0.6).abs() < 1e-12, "{what}: scale {}", l1.scale);
                    // The x key stays within half a turn of the curve's own twist there (40°).
                    let key = curves[0].twist.keys.iter().find(|k| k.0 == t0).expect("x became a key").1;
                    assert!((key - 40f64.to_radians()).abs() <= std::f64::consts::PI + 1e-12, "{what}: key {key}");
                }
            }
        }
    }
}

/// Constraint rows of a curve's position and tangent handles, as the solve builds them.
fn rows(curve: &BSpline, handles: &[Handle]) -> Vec<Constraint> {
    let mut out = Vec::new();
    for h in handles {
        if let Some(p) = h.position {
            out.push(Constraint { row: curve.basis_row(h.t, 0), target: p });
        }
        if let Some(d) = h.tangent {
            out.push(Constraint {
                row: curve.basis_row(h.t, 1),
                target: d.normalize() * curve.evaluate(h.t).d1.length(),
            });
        }
    }
    out
}

#[test]
fn the_solved_change_is_the_least_that_meets_the_handles() {
    let pts = wavy(12, false);
    let json = format!(
        r#"{{"version":1,"curves":[{{"name":"c","control_points":{},"edit":{{"solve":"least_change"}},"handles":[
        {{"t":0.25,"position":[1,1,0.5],"tangent":[1,0,1]}},{{"t":0.6,"position":[2.5,-0.5,0]}}]}}]}}"#,
        points_json(&pts)
    );
    let r = rig(&json);
    let (curves, _) = posed(&r);
    let solved = curves[0].spline.distinct_points().to_vec();
    let change: Vec<DVec3> = solved.iter().zip(&pts).map(|(a, b)| *a - *b).collect();
    let norm = |d: &[DVec3]| d.iter().map(|v| v.length_squared()).sum::<f64>();
    let cs = rows(&r.curves[0].pose, &r.curves[0].handles);
    // Null-space steps of A: a deterministic vector with its row-space part removed (the row-space
    // part is the least-norm vector with the same image, which the solver finds for A·v).
    for seed in 0..5 {
        let v: Vec<DVec3> = (0..pts.len())
            .map(|j| DVec3::new(((j + seed) as f64).sin(), ((2 * j + seed) as f64).cos(), (j as f64 * 0.7).sin()))
            .collect();
        let image: Vec<Constraint> = cs
            .iter()
            .map(|c| Constraint { row: c.row.clone(), target: c.row.iter().map(|&(j, w)| v[j] * w).sum() })
            .collect();
        let row_part = minimal_norm_change(&vec![DVec3::ZERO; pts.len()], &image).unwrap();
        let null: Vec<DVec3> = v.iter().zip(&row_part).map(|(a, b)| (*a - *b) * 0.05).collect();
        for c in &cs {
            let moved: DVec3 = c.row.iter().map(|&(j, w)| null[j] * w).sum();
            assert!(moved.length() < 1e-12, "a null-space step keeps every constraint");
        }
        let other: Vec<DVec3> = change.iter().zip(&null).map(|(a, b)| *a + *b).collect();
        assert!(norm(&other) > norm(&change), "seed {seed}: another change meeting the handles is larger");
    }
}

#[test]
fn a_position_handle_moves_only_its_support_and_the_vertices_bound_there() {
    let pts: Vec<DVec3> = (0..16).map(|i| DVec3::new(i as f64 * 0.4, 0.0, 0.0)).collect();
    let json = format!(
        r#"{{"version":1,"curves":[{{"name":"rod","control_points":{},"edit":{{"solve":"least_change"}},"handles":[{{"t":0.5,"position":[3,0.6,0.3]}}]}}]}}"#,
        points_json(&pts)
    );
    let r = rig(&json);
    let curve = &r.curves[0].pose;
    let support: Vec<usize> = curve.basis_row(0.5, 0).iter().filter(|e| e.1 != 0.0).map(|e| e.0).collect();
    let (curves, _) = posed(&r);
    let solved = curves[0].spline.distinct_points();
    for (j, (a, b)) in solved.iter().zip(&pts).enumerate() {
        if support.contains(&j) {
            assert!((*a - *b).length() > 1e-3, "point {j} in the support moves");
        } else {
            assert_eq!(a, b, "point {j} outside the support stays");
        }
    }
    // Vertices bound where no moved point has basis weight (and not in a sample interval that
    // reaches there) are placed from unchanged samples: exactly where they were.
    let (lo, hi) = (support[0], *support.last().unwrap());
    let (t_lo, t_hi) = (curve.knots()[lo], curve.knots()[hi + curve.degree() + 1]);
    let mesh = shapes::tube(0.0, 6.0, 0.2, 120, 8);
    let scene = BoundScene::bind(r.clone(), mesh.positions.clone()).unwrap();
    let (_, rest_pose) =
        scene.pose(&rig(&json.replace(r#","handles":[{"t":0.5,"position":[3,0.6,0.3]}]"#, ""))).unwrap();
    let (_, with_handle) = scene.pose(&scene.rig).unwrap();
    let (a, b) = (scene.deform_cpu(&rest_pose), scene.deform_cpu(&with_handle));
    let h = 1.0 / (scene.rig.samples_per_curve - 1) as f64;
    let (mut outside, mut inside_moved) = (0, 0);
    for (i, bind) in scene.bindings.iter().enumerate() {
        if bind.t < t_lo - 2.0 * h || bind.t > t_hi + 2.0 * h {
            assert_eq!(a[i], b[i], "vertex {i} at t {} outside the support [{t_lo}, {t_hi}] moved", bind.t);
            outside += 1;
        } else if (a[i] - b[i]).length() > 1e-6 {
            inside_moved += 1;
        }
    }
    assert!(outside > 200 && inside_moved > 200, "both sides tested: {outside} outside, {inside_moved} moved");
}

#[test]
fn handles_set_on_a_rig_value_pose_like_the_file() {
    let json = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
      "handles":[{"t":0.5,"position":[2,1,0],"tangent":[1,1,0],"x":[0,0,1]},{"t":0.9,"twist_degrees":90,"scale":0.5}]}]}"#;
    let from_file = rig(json);
    let mut value = rig(&json.replace(r#","handles":[{"t":0.5,"position":[2,1,0],"tangent":[1,1,0],"x":[0,0,1]},{"t":0.9,"twist_degrees":90,"scale":0.5}]"#, ""));
    let i = value.curve_index("rod").unwrap();
    value.curves[i].handles = vec![
        Handle::at(0.5).position(DVec3::new(2.0, 1.0, 0.0)).tangent(DVec3::new(1.0, 1.0, 0.0)).x(DVec3::Z),
        Handle::at(0.9).twist_degrees(90.0).scale(0.5),
    ];
    assert_eq!(value.curves[i].handles, from_file.curves[i].handles);
    let (a, b) = (posed(&from_file).1, posed(&value).1);
    for k in 0..=20 {
        let t = k as f64 / 20.0;
        assert_eq!(a[0].lcf_at(t), b[0].lcf_at(t));
    }
    // Moving a handle every frame: a new pose each time, no JSON, and the rest untouched.
    for step in 0..5 {
        value.curves[i].handles[0].position = Some(DVec3::new(2.0, 1.0 + 0.1 * step as f64, 0.0));
        let (curves, _) = posed(&value);
        assert!((curves[0].spline.position(0.5) - DVec3::new(2.0, 1.0 + 0.1 * step as f64, 0.0)).length() < 1e-12);
    }
    // An impossible handle on a value is an error naming the curve and the handle.
    value.curves[i].handles.push(Handle::at(0.5).position(DVec3::Y));
    let e = hierarchy::pose(&value, &hierarchy::rest_tables(&value)).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    let s = e.to_string();
    assert!(s.contains("curves[0].handles[") && s.contains("curve `rod`") && s.contains("cannot all be met"), "{s}");
    value.curves[i].handles.pop();
    value.curves[i].handles.push(Handle::at(0.2).tangent(DVec3::new(f64::NAN, 0.0, 0.0)));
    let s = hierarchy::pose(&value, &hierarchy::rest_tables(&value)).unwrap_err().to_string();
    assert!(s.starts_with("curves[0].handles[2].tangent: ") && s.contains("not finite"), "{s}");
}

#[test]
fn parent_handles_carry_children_and_child_handles_are_met_in_world_space() {
    let body = r#"{"name":"body","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]]HANDLES}"#;
    let arm = r#"{"name":"arm","control_points":[[2,0,0],[2,1,0],[2,2,0],[2,3,0]],"parent":{"curve":"body","t":0.5},"frames":{"up":[1,0,0]}ARM}"#;
    let build = |h: &str, a: &str| {
        rig(&format!(r#"{{"version":1,"curves":[{},{}]}}"#, body.replace("HANDLES", h), arm.replace("ARM", a)))
    };
    let plain = build("", "");
    let moved = build(r#","handles":[{"t":0.5,"position":[2,0.5,0.5],"tangent":[1,0,1],"twist_degrees":30}]"#, "");
    let (_, t_plain) = posed(&plain);
    let (c_moved, t_moved) = posed(&moved);
    assert!((c_moved[0].spline.position(0.5) - DVec3::new(2.0, 0.5, 0.5)).length() < 1e-12);
    // The child follows the parent's LCF at its attachment rigidly: its points are the plain
    // ones mapped by that frame's motion.
    let (lp, lr) = (t_moved[0].lcf_at(0.5), t_plain[0].lcf_at(0.5));
    let rot = lp.frame.matrix() * lr.frame.matrix().transpose();
    for k in 0..=10 {
        let t = k as f64 / 10.0;
        let want = lp.origin + rot * (t_plain[1].lcf_at(t).origin - lr.origin);
        assert!((t_moved[1].lcf_at(t).origin - want).length() < 1e-9, "arm at t {t}");
    }
    // A handle on the child is met in world space, after the parent carried it.
    let target = DVec3::new(2.6, 1.4, 1.1);
    let both = build(
        r#","handles":[{"t":0.5,"position":[2,0.5,0.5],"tangent":[1,0,1],"twist_degrees":30}]"#,
        r#","handles":[{"t":1,"position":[2.6,1.4,1.1],"x":[0,0,1]}]"#,
    );
    let (c_both, t_both) = posed(&both);
    assert!((c_both[1].spline.position(1.0) - target).length() < 1e-12, "{:?}", c_both[1].spline.position(1.0));
    let l = t_both[1].lcf_at(1.0);
    let want = (DVec3::Z - l.frame.z * l.frame.z.z).normalize();
    assert!((l.frame.x - want).length() < 1e-12, "child lx in world space");
}

#[test]
fn keyframe_handles_blend_linearly_and_renormalize_directions() {
    let json = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
      "handles":[{"t":0.5,"position":[2,0,0],"tangent":[1,0,0],"twist_degrees":0}]}],
      "animation":{"fps":10,"keyframes":[
        {"time":0,"curves":{"rod":{"handles":[{"t":0.5,"position":[2,0,0],"tangent":[1,0,0],"twist_degrees":0}]}}},
        {"time":1,"curves":{"rod":{"handles":[{"t":0.5,"position":[2,1,0],"tangent":[0,1,0],"twist_degrees":90}]}}}]}}"#;
    let r = rig(json);
    let mid = r.at_time(0.5).unwrap();
    let (curves, tables) = posed(&mid);
    assert!((curves[0].spline.position(0.5) - DVec3::new(2.0, 0.5, 0.0)).length() < 1e-12);
    let d = curves[0].spline.evaluate(0.5).d1.normalize();
    assert!((d - DVec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-12, "direction lerped then renormalized: {d:?}");
    assert!((tables[0].lcf_at(0.5).theta - 45f64.to_radians()).abs() < 1e-12);
    // Keyframe handles must match the curve's own.
    let bad = json.replace(
        r#"[{"t":0.5,"position":[2,1,0],"tangent":[0,1,0],"twist_degrees":90}]"#,
        r#"[{"t":0.4,"position":[2,1,0],"tangent":[0,1,0],"twist_degrees":90}]"#,
    );
    let e = parse_rig(Path::new("rig.json"), &bad).unwrap_err().to_string();
    assert!(
        e.contains("animation.keyframes[1].curves.rod.handles[0].t: t = 0.4 but the curve's handles[0] is at t = 0.5"),
        "{e}"
    );
    let bad = json.replace(
        r#"{"t":0.5,"position":[2,1,0],"tangent":[0,1,0],"twist_degrees":90}"#,
        r#"{"t":0.5,"position":[2,1,0],"twist_degrees":90}"#,
    );
    let e = parse_rig(Path::new("rig.json"), &bad).unwrap_err().to_string();
    assert!(e.contains("animation.keyframes[1].curves.rod.handles[0]: handles[0] must give the same keys"), "{e}");
    // A keyframe whose handle cannot be met is named at load.
    let bad = json.replace(
        r#""tangent":[0,1,0],"twist_degrees":90"#,
        r#""tangent":[0,1,0],"twist_degrees":90},{"t":0.5,"position":[0,0,9]"#,
    );
    let e = parse_rig(Path::new("rig.json"), &bad).unwrap_err().to_string();
    assert!(e.contains("animation.keyframes[1].curves.rod.handles"), "{e}");
}

/// (case, handles JSON on the base rod, expected place and message fragment): every handle
/// error, as the CLI prints it (RELIABILITY.md lists these).
pub const HANDLE_CASES: &[(&str, &str, &str)] = &[
    (
        "handle at a twist key's t",
        r#""twist":{"keys":[{"t":0.5,"degrees":10}]},"handles":[{"t":0.5,"twist_degrees":30}]"#,
        "curves[0].handles[0].twist_degrees: a twist key of the curve already sets the twist at t = 0.5",
    ),
    (
        "two positions at one t",
        r#""handles":[{"t":0.4,"position":[1,1,0]},{"t":0.4,"position":[1,2,0]}]"#,
        "curves[0].handles[0].position: these constraints cannot all be met by moving the curve's 5 control points",
    ),
    (
        "more constraints than control points",
        r#""handles":[{"t":0.1,"position":[0,1,0],"tangent":[1,0,0]},{"t":0.5,"position":[2,1,0],"tangent":[1,0,0]},{"t":0.9,"position":[4,1,0],"tangent":[1,0,0]}]"#,
        "cannot all be met by moving the curve's 5 control points",
    ),
    (
        "x along the solved tangent",
        r#""handles":[{"t":0.5,"tangent":[0,0,1],"x":[0,0,2]}]"#,
        "curves[0].handles[0].x: x runs along the tangent",
    ),
    (
        "zero tangent",
        r#""handles":[{"t":0.5,"tangent":[0,0,0]}]"#,
        "curves[0].handles[0].tangent: tangent must not be the zero vector",
    ),
    ("zero x", r#""handles":[{"t":0.5,"x":[0,0,0]}]"#, "curves[0].handles[0].x: x must not be the zero vector"),
    ("non-finite number", r#""handles":[{"t":0.5,"position":[1,1e999,0]}]"#, "line 1 column"),
    ("unknown handle key", r#""handles":[{"t":0.5,"postion":[1,1,0]}]"#, "curves[0].handles[0].postion: unknown key"),
    (
        "x and twist_degrees",
        r#""handles":[{"t":0.5,"x":[0,1,0],"twist_degrees":3}]"#,
        "curves[0].handles[0].twist_degrees: give x or twist_degrees, not both",
    ),
    ("t outside [0, 1]", r#""handles":[{"t":1.5}]"#, "curves[0].handles[0].t: t = 1.5 is outside [0, 1]"),
    (
        "reach of one number",
        r#""handles":[{"t":0.5,"position":[2,1,0],"reach":[0.2]}]"#,
        "curves[0].handles[0].reach: reach needs two parameters [a, b], got 1",
    ),
    (
        "reach without its handle's t",
        r#""handles":[{"t":0.5,"twist_degrees":5,"reach":[0.6,0.9]}]"#,
        "curves[0].handles[0].reach: reach [0.6, 0.9] does not contain the handle's t = 0.5",
    ),
    (
        "backwards reach on an open curve",
        r#""handles":[{"t":0.5,"position":[2,1,0],"reach":[0.8,0.2]}]"#,
        "curves[0].handles[0].reach: reach [0.8, 0.2] runs backwards",
    ),
    (
        "reach past the curve",
        r#""handles":[{"t":0.5,"position":[2,1,0],"reach":[0.2,1.5]}]"#,
        "curves[0].handles[0].reach[1]: t = 1.5 is outside [0, 1]",
    ),
    (
        "reach too narrow",
        r#""handles":[{"t":0.5,"position":[2,1,0],"tangent":[1,1,0],"reach":[0.499,0.501]}]"#,
        "curves[0].handles[0].reach: reach [0.499, 0.501] is too narrow to meet the position and tangent at t = 0.5",
    ),
    (
        "twist at its reach's end",
        r#""handles":[{"t":0.5,"twist_degrees":30,"reach":[0.5,0.8]}]"#,
        "curves[0].handles[0].reach: the handle's twist sits at its reach's end (t = 0.5)",
    ),
    (
        "unknown solve",
        r#""edit":{"solve":"fast"}"#,
        "curves[0].edit.solve: unknown solve `fast` (least_change, smooth)",
    ),
    ("falloff out of range", r#""edit":{"falloff":0}"#, "curves[0].edit.falloff: falloff = 0 must be in (0, 4]"),
    ("unknown edit key", r#""edit":{"radius":1}"#, "curves[0].edit.radius: unknown key"),
    ("missing t", r#""handles":[{"position":[1,1,0]}]"#, "curves[0].handles[0].t: missing required key"),
    ("negative scale", r#""handles":[{"t":0.5,"scale":-1}]"#, "curves[0].handles[0].scale: scale must not be negative"),
    (
        "t = 1 on a closed curve",
        r#""closed":true,"handles":[{"t":1}]"#,
        "curves[0].handles[0].t: on a closed curve t must be below 1",
    ),
];

const ROD: &str =
    r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]]}]}"#;

#[test]
fn handle_errors_name_the_json_path_exit_2_and_write_nothing() {
    let dir = scratch("handle_errors");
    mesh::write_mesh(&dir.join("rod.obj"), &shapes::tube(0.0, 4.0, 0.2, 20, 8), None).unwrap();
    for (case, extra, want) in HANDLE_CASES {
        let json = ROD.replace(r#""name":"rod","#, &format!(r#""name":"rod",{extra},"#));
        let rig_path = dir.join("bad.json");
        std::fs::write(&rig_path, &json).unwrap();
        let out = dir.join("out.ply");
        let (code, err) = crate::cli::deform_cpu(&dir.join("rod.obj"), &rig_path, &out, &[]);
        assert_eq!(code, 2, "{case}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{case}: one line: {err}");
        assert!(err.contains(&format!("{}: ", rig_path.display())) && err.contains(want), "{case}: {err}");
        assert!(!out.exists(), "{case}: nothing written");
        let (code, err) = run(&["lcf", "--rig", &rig_path.display().to_string()]);
        assert_eq!(code, 2, "{case}: lcf: {err}");
    }
}

#[test]
fn lcf_prints_the_frames_deform_uses() {
    let dir = scratch("lcf_frames");
    let json = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
      "frames":{"method":"rotation_minimizing"},"scale":{"keys":[{"t":0,"value":1},{"t":1,"value":0.8}]},
      "handles":[{"t":0.35,"position":[1.4,0.8,0.2],"tangent":[1,0.5,0.3],"x":[0,0.2,1]},{"t":0.8,"twist_degrees":-70}]}]}"#;
    std::fs::write(dir.join("rig.json"), json).unwrap();
    let rig_arg = dir.join("rig.json").display().to_string();
    let ts = [0.1, 0.35, 0.6, 0.8, 0.95];
    let read = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["lcf", "--rig", &rig_arg, "--t", "0.1,0.35,0.6,0.8,0.95"];
        args.extend_from_slice(extra);
        let out = crate::cli::axdeform().args(&args).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (rest, pose) = (read(&["--rest"]), read(&[]));
    assert_eq!(pose["pose"], "posed");
    let v3 = |v: &serde_json::Value| DVec3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap());
    // One vertex per t, placed at c(t) + u·lx + v·ly of the rest LCF as printed.
    let (u, v) = (0.15, -0.1);
    let mut rest_points = Vec::new();
    let mut want = Vec::new();
    for (k, _) in ts.iter().enumerate() {
        let (r, p) = (&rest["curves"][0]["frames"][k], &pose["curves"][0]["frames"][k]);
        rest_points.push(v3(&r["origin"]) + v3(&r["lx"]) * u + v3(&r["ly"]) * v);
        let s = p["scale"].as_f64().unwrap();
        want.push(v3(&p["origin"]) + (v3(&p["lx"]) * u + v3(&p["ly"]) * v) * s);
    }
    let m = mesh::Mesh { positions: rest_points, triangles: vec![[0, 1, 2], [2, 3, 4]] };
    mesh::write_mesh(&dir.join("points.obj"), &m, None).unwrap();
    let (code, err) = crate::cli::deform_cpu(&dir.join("points.obj"), Path::new(&rig_arg), &dir.join("posed.obj"), &[]);
    assert_eq!(code, 0, "{err}");
    let got = mesh::read_mesh(&dir.join("posed.obj")).unwrap().positions;
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        // OBJ keeps ~7 significant digits.
        assert!((*g - *w).length() < 1e-5, "t {}: deform put the vertex at {g:?}, lcf says {w:?}", ts[k]);
    }
    // The handle's frame as printed: lx along x projected, θ as given at the twist handle.
    let h = &pose["curves"][0]["frames"][1];
    let (lz, x) = (v3(&h["lz"]), DVec3::new(0.0, 0.2, 1.0));
    assert!((v3(&h["lx"]) - (x - lz * x.dot(lz)).normalize()).length() < 1e-12);
    assert!((v3(&h["origin"]) - DVec3::new(1.4, 0.8, 0.2)).length() < 1e-12);
    assert!((pose["curves"][0]["frames"][3]["theta_degrees"].as_f64().unwrap() + 70.0).abs() < 1e-9);
    // Each handle's reach and the solve are printed with the frames.
    let c = &pose["curves"][0];
    assert_eq!(c["handle_reach"], serde_json::json!([null, null]));
    assert_eq!(c["solve"], axdeform::rig::EditSettings::default().solve.name());
    assert_eq!(c["local"], false);
    let local = json
        .replace(r#""x":[0,0.2,1]}"#, r#""x":[0,0.2,1],"reach":[0.1,0.6]}"#)
        .replace(r#""twist_degrees":-70}"#, r#""twist_degrees":-70,"reach":[0.65,0.95]}"#)
        .replace(r#""frames":"#, r#""edit":{"solve":"smooth","falloff":0.3},"frames":"#);
    std::fs::write(dir.join("rig.json"), local).unwrap();
    let c = read(&[])["curves"][0].clone();
    assert_eq!(c["handle_reach"], serde_json::json!([[0.1, 0.6], [0.65, 0.95]]));
    assert_eq!(
        (c["solve"].as_str(), c["falloff"].as_f64(), c["local"].as_bool()),
        (Some("smooth"), Some(0.3), Some(true))
    );
    assert!(c["control_points"].as_u64().unwrap() > 5, "the reach refined the curve: {}", c["control_points"]);
    // Bad arguments name the flag.
    let (code, err) = run(&["lcf", "--rig", &rig_arg, "--curve", "tail"]);
    assert!(code == 2 && err.contains("--curve: the rig has no curve `tail`"), "{err}");
    let (code, err) = run(&["lcf", "--rig", &rig_arg, "--t", "0.5,2"]);
    assert!(code == 2 && err.contains("--t: t = 2 is outside [0, 1]"), "{err}");
}

#[test]
fn the_shipped_handle_rigs_parse_and_meet_their_handles() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let guide = std::fs::read_to_string(root.join("docs/rig.md")).unwrap();
    let section = &guide[guide.find("## Rig file (version 1)").expect("docs/rig.md has the rig section")..];
    let start = section.find("```json").unwrap() + "```json".len();
    let guide_rig = &section[start..start + section[start..].find("```").unwrap()];
    let example = std::fs::read_to_string(root.join("examples/rod/handles.json")).unwrap();
    let demo: Vec<String> = axdeform::commands::demo::scenes()
        .into_iter()
        .filter(|s| s.rig_json.contains("\"handles\""))
        .map(|s| s.rig_json)
        .collect();
    assert!(demo.len() >= 2, "the butterfly and the bar are built from handles");
    for json in demo.iter().map(String::as_str).chain([guide_rig, example.as_str()]) {
        let r = rig(json);
        let (curves, tables) = posed(&r);
        let mut handles = 0;
        for ((c, pc), table) in r.curves.iter().zip(&curves).zip(&tables) {
            for h in &c.handles {
                handles += 1;
                if let Some(p) = h.position {
                    assert!((pc.spline.position(h.t) - p).length() < 1e-12 * p.length().max(1.0), "{}: {h:?}", c.name);
                }
                if let Some(d) = h.tangent {
                    assert!(
                        (pc.spline.evaluate(h.t).d1.normalize() - d.normalize()).length() < 1e-12,
                        "{}: {h:?}",
                        c.name
                    );
                }
                if let Some(axdeform::rig::Turn::Twist(a)) = h.turn {
                    assert!((table.lcf_at(h.t).theta - a).abs() < 1e-12, "{}: {h:?}", c.name);
                }
            }
        }
        assert!(handles > 0);
    }
}

#[test]
fn animate_refuses_a_blend_no_curve_can_meet_before_writing_a_frame() {
    let dir = scratch("handle_animate");
    mesh::write_mesh(&dir.join("rod.obj"), &shapes::tube(0.0, 4.0, 0.2, 20, 8), None).unwrap();
    // The tangent turns from +X to −X between keyframes: half-way the blend has no direction.
    let json = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
      "handles":[{"t":1,"tangent":[1,0,0]}]}],
      "animation":{"fps":10,"keyframes":[
        {"time":0,"curves":{"rod":{"handles":[{"t":1,"tangent":[1,0,0]}]}}},
        {"time":1,"curves":{"rod":{"handles":[{"t":1,"tangent":[-1,0,0]}]}}}]}}"#;
    std::fs::write(dir.join("rig.json"), json).unwrap();
    let out = dir.join("frames");
    let (code, err) = run(&[
        "animate",
        "--mesh",
        &dir.join("rod.obj").display().to_string(),
        "--rig",
        &dir.join("rig.json").display().to_string(),
        "--out-dir",
        &out.display().to_string(),
        "--backend",
        "cpu",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(
            "curves[0].handles[0].tangent (animation frame 5, time 0.500 s): tangent must not be the zero vector"
        ),
        "{err}"
    );
    let written = std::fs::read_dir(&out).map(|d| d.count()).unwrap_or(0);
    assert_eq!(written, 0, "no frame written");
}

#[test]
fn nearly_dependent_handles_are_refused_above_a_condition_of_1e8_and_met_below() {
    // Two positions at t and t + δ on one curve: their rows grow parallel as δ shrinks. With
    // rows a, b normalized and c = a·b, the singular values are √(1 ± c), so the condition the
    // solve must report is √((1 + c)/(1 − c)).
    let pts: Vec<DVec3> = (0..5).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
    let curve = BSpline::from_control_points(&pts, 3, false).unwrap();
    let unit_row = |t: f64| {
        let mut r = vec![0.0; 5];
        for (j, w) in curve.basis_row(t, 0) {
            r[j] = w;
        }
        let n = r.iter().map(|w| w * w).sum::<f64>().sqrt();
        r.into_iter().map(|w| w / n).collect::<Vec<f64>>()
    };
    let (mut met, mut refused) = (0, 0);
    for delta in [1e-2, 1e-4, 1e-6, 1e-8, 1e-10] {
        let (a, b) = (unit_row(0.4), unit_row(0.4 + delta));
        // √((1 + c)/(1 − c)) = |a + b| / |a − b| for unit rows, without the cancellation of 1 − c.
        let norm = |f: &dyn Fn(f64, f64) -> f64| a.iter().zip(&b).map(|(x, y)| f(*x, *y).powi(2)).sum::<f64>().sqrt();
        let expected = norm(&|x, y| x + y) / norm(&|x, y| x - y);
        let json = format!(
            r#"{{"version":1,"curves":[{{"name":"rod","control_points":{},"edit":{{"solve":"least_change"}},
               "handles":[{{"t":0.4,"position":[1.6,0.3,0]}},{{"t":{},"position":[1.6,0.31,0]}}]}}]}}"#,
            points_json(&pts),
            0.4 + delta
        );
        match axdeform::pose::parse_rig(Path::new("near.json"), &json) {
            Ok(r) => {
                assert!(expected < 1e8 * 1.01, "δ = {delta}: condition {expected:.2e} was accepted");
                let (posed, _) = posed(&r);
                let s = &posed[0].spline;
                assert!((s.position(0.4) - DVec3::new(1.6, 0.3, 0.0)).length() < 1e-9, "δ = {delta}");
                assert!((s.position(0.4 + delta) - DVec3::new(1.6, 0.31, 0.0)).length() < 1e-9, "δ = {delta}");
                met += 1;
            }
            Err(e) => {
                let e = e.to_string();
                assert!(expected > 1e8 * 0.99, "δ = {delta}: condition {expected:.2e} was refused: {e}");
                assert!(e.contains("handles[0].position") && e.contains("handles[1].position"), "{e}");
                let at = e.find("condition number ").unwrap() + 17;
                let reported: f64 = e[at..].split([';', ')']).next().unwrap().parse().unwrap();
                if expected.is_finite() && expected < 1e15 {
                    assert!(
                        (reported / expected - 1.0).abs() < 0.1,
                        "δ = {delta}: reported {reported:.2e}, expected {expected:.2e}"
                    );
                }
                refused += 1;
            }
        }
    }
    assert!(met >= 2 && refused >= 1, "{met} met, {refused} refused");
}
