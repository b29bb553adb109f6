//! Rig values built or changed in code (docs/design.md §8): `RigBuilder` gives what the parser gives,
//! and every entry point that takes a `Rig` answers `Ok` or an `Err` naming the place for any
//! value — cycles, bad parents, unsorted, duplicate or too many keys, non-finite numbers, bad
//! handles — never a panic or a hang.

use std::path::Path;

use axdeform::BoundScene;
use axdeform::glam::DVec3;
use axdeform::pose::hierarchy;
use axdeform::rig::{CurveBuilder, Handle, ParentLink, Rig, RigBuilder, Solve, Turn};
use axdeform::shapes;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

const RIG: &str = r#"{"version":1,"samples_per_curve":64,"curves":[
 {"name":"a","degree":3,"control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
  "pose":{"control_points":[[0,0,0],[1,1,0],[2,1,0],[3,0,0],[4,0,0]]},
  "frames":{"method":"rotation_minimizing"},
  "twist":{"interpolation":"cubic","keys":[{"t":0,"degrees":0},{"t":1,"degrees":90}]},
  "scale":{"keys":[{"t":0.5,"value":2}]},"influence":{"r_min":0.1,"r_max":0.4},
  "handles":[{"t":0.4,"position":[1.2,0.6,0],"tangent":[1,0.2,0],"x":[0,0,1],"reach":[0.2,0.6]},{"t":0.8,"twist_degrees":30,"scale":1.5}]},
 {"name":"b","through_points":[[0,1,0],[1,1,0],[2,1,0],[3,1,0]],"parent":{"curve":"a","t":0.5}}],
 "animation":{"fps":24,"keyframes":[{"time":0,"curves":{"a":{"twist":{"keys":[{"t":0,"degrees":5},{"t":1,"degrees":45}]}}}},
   {"time":1,"curves":{"a":{"twist":{"keys":[{"t":0,"degrees":-5},{"t":1,"degrees":10}]}}}}]}}"#;

fn base() -> Rig {
    axdeform::rig::parse_rig(Path::new("r.json"), RIG).unwrap()
}

#[test]
fn the_builder_gives_what_the_parser_gives() {
    let pts = |y: f64| (0..5).map(|i| DVec3::new(i as f64, y, 0.0)).collect::<Vec<_>>();
    let pose = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(2.0, 1.0, 0.0),
        DVec3::new(3.0, 0.0, 0.0),
        DVec3::new(4.0, 0.0, 0.0),
    ];
    let built = RigBuilder::new()
        .samples_per_curve(64)
        .curve(
            CurveBuilder::control_points("a", &pts(0.0))
                .pose_control_points(&pose)
                .method(axdeform::frames::FrameMethod::RotationMinimizing)
                .twist_degrees(&[(0.0, 0.0), (1.0, 90.0)])
                .twist_interpolation(axdeform::frames::Interpolation::Cubic)
                .scale(&[(0.5, 2.0)])
                .influence(0.1, 0.4)
                .handle(
                    Handle::at(0.4)
                        .position(DVec3::new(1.2, 0.6, 0.0))
                        .tangent(DVec3::new(1.0, 0.2, 0.0))
                        .x(DVec3::Z)
                        .reach(0.2, 0.6),
                )
                .handle(Handle::at(0.8).twist_degrees(30.0).scale(1.5)),
        )
        .curve(CurveBuilder::through_points("b", &pts(1.0)[..4]).parent("a", Some(0.5)))
        .build()
        .unwrap();
    let mut parsed = base();
    parsed.animation = None;
    assert_eq!(built, parsed);
    // Its errors name the place a file would.
    let e =
        RigBuilder::new().curve(CurveBuilder::control_points("a", &pts(0.0)).parent("z", None)).build().unwrap_err();
    assert_eq!(e.to_string(), "curves[0].parent.curve: unknown parent curve `z`");
    let e = RigBuilder::new().curve(CurveBuilder::control_points("a", &pts(0.0)[..2])).build().unwrap_err();
    assert!(e.to_string().starts_with("curves[0].control_points: needs at least 4 points"), "{e}");
    let e = RigBuilder::new()
        .curve(CurveBuilder::control_points("a", &pts(0.0)).edit(Solve::Smooth, -1.0))
        .build()
        .unwrap_err();
    assert!(e.to_string().starts_with("curves[0].edit.falloff"), "{e}");
}

/// One random change of a rig value that a file could not make, or could.
fn mutate(r: &mut Rig, choice: u8, a: usize, x: f64) {
    let n = r.curves.len();
    let c = a % n;
    let bad = [f64::NAN, f64::INFINITY, -1.0, 2.0, x, 0.5, 1.0, 0.0][a % 8];
    match choice % 16 {
        0 => r.curves[c].parent = Some(ParentLink { curve: a % 4, t: bad }),
        1 => r.curves[c].twist.keys.push((bad, x)),
        2 => r.curves[c].twist.keys.reverse(),
        3 => r.curves[c].scale.keys = (0..(a % 80)).map(|k| (k as f64 / 80.0, x)).collect(),
        4 => r.curves[c].handles.push(Handle::at(bad).position(DVec3::splat(x))),
        5 => r.curves[c].handles.push(Handle::at(0.5).reach(bad, x).tangent(DVec3::new(x, 0.0, 0.0))),
        6 => r.curves[c].handles.push(Handle { turn: Some(Turn::X(DVec3::splat(bad))), ..Handle::at(0.3) }),
        7 => r.samples_per_curve = a % 100_000,
        8 => r.curves[c].influence = Some(axdeform::rig::Influence { r_min: x, r_max: bad }),
        9 => r.curves[c].edit.falloff = bad,
        10 => r.curves[c].pose_points.points.push(DVec3::splat(x)),
        11 => r.curves[c].rest_points.points[0] = DVec3::new(bad, 0.0, 0.0),
        12 => r.curves[c].frames.up = DVec3::new(0.0, bad * 0.0, 0.0),
        13 => {
            if let Some(an) = &mut r.animation {
                let k = a % an.keyframes.len();
                an.keyframes[k].curves.push((a % 5, Default::default()));
            }
        }
        14 => {
            if let Some(an) = &mut r.animation {
                let k = a % an.keyframes.len();
                an.keyframes[k].time = bad;
            }
        }
        _ => r.curves[c].twist.keys.push((x.clamp(0.0, 1.0), bad)),
    }
}

#[test]
fn random_rig_values_are_ok_or_an_error_never_a_panic_or_a_hang() {
    let original = base();
    let rest = hierarchy::rest_tables(&original);
    let positions = shapes::tube(0.0, 4.0, 0.2, 12, 6).positions;
    let mut runner = TestRunner::new_with_rng(
        Config { cases: 400, failure_persistence: None, ..Config::default() },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    let edits = prop::collection::vec((any::<u8>(), 0usize..1000, -2.0f64..2.0), 1..4);
    let (refused, accepted) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    runner
        .run(&edits, |edits| {
            let mut r = original.clone();
            for (choice, a, x) in edits {
                mutate(&mut r, choice, a, x);
            }
            let valid = r.validate();
            let _ = r.topological_order();
            match &valid {
                Ok(()) => accepted.set(accepted.get() + 1),
                Err(e) => {
                    refused.set(refused.get() + 1);
                    let s = e.to_string();
                    assert!(!s.contains('\n') && e.exit_code() == 2, "{s}");
                }
            }
            // Every entry point agrees: the same refusal, or a result.
            let posed = hierarchy::resolve(&r, &rest);
            assert_eq!(posed.is_err(), valid.is_err() || posed.is_err());
            if valid.is_err() {
                assert!(posed.is_err() && hierarchy::pose(&r, &rest).is_err());
                assert!(BoundScene::bind(r.clone(), positions.clone()).is_err());
                assert!(r.at_time(0.5).is_err());
            } else {
                let _ = r.at_time(0.5);
                let _ = BoundScene::bind(r.clone(), positions.clone());
            }
            Ok(())
        })
        .unwrap();
    let (refused, accepted) = (refused.get(), accepted.get());
    assert!(refused > 100 && accepted > 20, "{refused} refused, {accepted} accepted");
}

/// Two JSON documents alike, numbers to 1e-12 relative (twist goes degrees → radians → degrees).
fn same_json(a: &serde_json::Value, b: &serde_json::Value, at: &str) {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((x - y).abs() <= 1e-12 * (1.0 + x.abs()), "{at}: {x} vs {y}");
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}: lengths");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                same_json(p, q, &format!("{at}[{i}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.keys().collect::<Vec<_>>(), y.keys().collect::<Vec<_>>(), "{at}: keys");
            for (k, p) in x {
                same_json(p, &y[k], &format!("{at}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

/// `Rig::to_json` is what the parser reads back to the same rig: every demo and detection scene,
/// the examples and this file's rig (hierarchy, through points, handles with reaches,
/// animation), written, parsed and written again alike, and posing the same.
#[test]
fn a_rig_written_as_json_reads_back_as_the_same_rig() {
    let mut rigs: Vec<(String, Rig)> = vec![("RIG".into(), base())];
    for s in axdeform::scenes::demo_scenes().into_iter().chain(axdeform::scenes::detection_scenes()) {
        rigs.push((s.name.to_owned(), axdeform::rig::parse_rig(Path::new(s.name), &s.rig_json).unwrap()));
    }
    for file in ["examples/rod/twist.json", "examples/rod/handles.json", "examples/fish/swim.json"] {
        rigs.push((file.to_owned(), axdeform::rig::load_rig(Path::new(file)).unwrap()));
    }
    for (name, rig) in rigs {
        let text = rig.to_json_string();
        let back = axdeform::rig::parse_rig(Path::new("written.json"), &text).unwrap_or_else(|e| panic!("{name}: {e}"));
        same_json(&back.to_json(), &rig.to_json(), &name);
        assert_eq!(back.curves.len(), rig.curves.len());
        for (a, b) in back.curves.iter().zip(&rig.curves) {
            assert_eq!(
                (a.parent.map(|p| p.curve), a.handles.len()),
                (b.parent.map(|p| p.curve), b.handles.len()),
                "{name}"
            );
        }
        // The same pose: the posed tables' LCFs agree at every sample to rounding.
        let (rest_a, rest_b) = (hierarchy::rest_tables(&back), hierarchy::rest_tables(&rig));
        let (_, ta) = hierarchy::pose(&back, &rest_a).unwrap();
        let (_, tb) = hierarchy::pose(&rig, &rest_b).unwrap();
        for (a, b) in ta.iter().zip(&tb) {
            for k in 0..=16 {
                let t = k as f64 / 16.0;
                let (la, lb) = (a.lcf_at(t), b.lcf_at(t));
                let off = (la.origin - lb.origin).length() + (la.frame.x - lb.frame.x).length();
                assert!(off < 1e-9, "{name}: LCF at t = {t} off by {off}");
            }
        }
    }
}
