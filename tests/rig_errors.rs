//! Every malformed rig gives one error naming the file and the JSON path (docs/design.md §3).

use std::path::Path;

use axdeform::rig::parse_rig;

/// A valid one-curve rig; cases below edit it.
const BASE: &str = r#"{"version":1,"curves":[{"name":"spine","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]}"#;

fn err(json: &str) -> String {
    match parse_rig(Path::new("rig.json"), json) {
        Ok(_) => panic!("accepted a bad rig: {json}"),
        Err(e) => {
            let s = e.to_string();
            assert_eq!(e.exit_code(), 2);
            assert!(s.starts_with("rig.json: "), "names the file: {s}");
            assert!(!s.contains('\n'), "one line: {s}");
            s
        }
    }
}

fn with_curve(extra: &str) -> String {
    BASE.replace(r#""name":"spine","#, &format!(r#""name":"spine",{extra},"#))
}

/// (case, rig, expected place and message fragment) — the RELIABILITY.md table lists these.
pub const CASES: &[(&str, &str, &str)] = &[
    ("syntax error", r#"{"version":1,"curves":[}"#, "line 1 column 24"),
    ("truncated document", r#"{"version":1,"curves":["#, "line 1 column 23"),
    ("not an object", "[1,2]", "$: expected an object"),
    ("missing version", r#"{"curves":[]}"#, "$: missing required key `version`"),
    ("wrong version", r#"{"version":2,"curves":[]}"#, "version: unsupported rig version 2"),
    ("unknown top-level key", r#"{"version":1,"curvs":[]}"#, "curvs: unknown key"),
    ("duplicate key", r#"{"version":1,"version":1,"curves":[]}"#, "version: duplicate key"),
    ("no curves", r#"{"version":1,"curves":[]}"#, "curves: a rig needs at least one curve"),
    (
        "samples out of range",
        r#"{"version":1,"samples_per_curve":3,"curves":[]}"#,
        "samples_per_curve: 3 is out of range",
    ),
];

#[test]
fn top_level_errors_name_the_place() {
    for (case, json, want) in CASES {
        let e = err(json);
        assert!(e.contains(want), "{case}: got `{e}`, want `{want}`");
    }
}

#[test]
fn curve_errors_name_the_json_path() {
    let cases: Vec<(String, &str)> = vec![
        (BASE.replace(r#""name":"spine""#, r#""name":7"#), "curves[0].name: expected a string, found a number"),
        (with_curve(r#""degree":6"#), "curves[0].degree: 6 is out of range (1..=5)"),
        (with_curve(r#""degree":0"#), "curves[0].degree: 0 is out of range"),
        (with_curve(r#""degree":2.5"#), "curves[0].degree: expected a whole number"),
        (with_curve(r#""closed":"yes""#), "curves[0].closed: expected true or false, found a string"),
        (with_curve(r#""colour":1"#), "curves[0].colour: unknown key"),
        (
            BASE.replace("[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]", "[[0,0,0],[1,0,0],[2,0,0]]"),
            "curves[0].control_points: needs at least 4 points (degree 3)",
        ),
        (
            BASE.replace("[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]", "[[1,1,1],[1,1,1],[1,1,1],[1,1,1]]"),
            "curves[0].control_points: all points coincide",
        ),
        (
            BASE.replace("[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]", "[[0,0,0],[1,0],[2,0,0],[3,0,0]]"),
            "curves[0].control_points[1]: expected [x, y, z], found 2 numbers",
        ),
        (
            BASE.replace("[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]", r#"[[0,0,0],[1,"a",0],[2,0,0],[3,0,0]]"#),
            "curves[0].control_points[1][1]: expected a number, found a string",
        ),
        (BASE.replace("[3,0,0]", "[3,0,1e999]"), "line 1 column"),
        (
            BASE.replace(r#""control_points""#, r#""through_points""#).replace("[2,0,0]", "[1,0,0]"),
            "curves[0].through_points: points repeat consecutively",
        ),
        (
            BASE.replace(r#","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]"#, ""),
            "curves[0]: rest geometry missing",
        ),
        (
            with_curve(r#""through_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]"#),
            "curves[0].through_points: give control_points or through_points, not both",
        ),
        (
            with_curve(r#""pose":{"control_points":[[0,0,0],[1,0,0],[2,0,0]]}"#),
            "curves[0].pose.control_points: pose has 3 points but the rest curve has 4",
        ),
        (with_curve(r#""pose":{"points":[]}"#), "curves[0].pose.points: unknown key"),
        (with_curve(r#""frames":{"method":"bishop"}"#), "curves[0].frames.method: unknown frame method `bishop`"),
        (with_curve(r#""frames":{"up":[0,0,0]}"#), "curves[0].frames.up: up must not be the zero vector"),
        (
            with_curve(r#""twist":{"interpolation":"spline"}"#),
            "curves[0].twist.interpolation: unknown interpolation `spline`",
        ),
        (
            with_curve(r#""twist":{"keys":[{"t":0.5,"degrees":10},{"t":0.2,"degrees":0}]}"#),
            "curves[0].twist.keys[1].t: keys must be sorted by t",
        ),
        (
            with_curve(r#""twist":{"keys":[{"t":0.5,"degrees":10},{"t":0.5,"degrees":0}]}"#),
            "curves[0].twist.keys[1].t: duplicate key at t = 0.5",
        ),
        (
            with_curve(r#""twist":{"keys":[{"t":1.5,"degrees":10}]}"#),
            "curves[0].twist.keys[0].t: t = 1.5 is outside [0, 1]",
        ),
        (with_curve(r#""twist":{"keys":[{"t":0.5}]}"#), "curves[0].twist.keys[0].degrees: missing required key"),
        (
            with_curve(r#""twist":{"keys":[{"t":0.5,"degrees":1,"angle":2}]}"#),
            "curves[0].twist.keys[0].angle: unknown key",
        ),
        (
            with_curve(r#""closed":true,"twist":{"keys":[{"t":1,"degrees":10}]}"#),
            "curves[0].twist.keys[0].t: on a closed curve t must be below 1",
        ),
        (
            with_curve(r#""scale":{"keys":[{"t":0.5,"value":-1}]}"#),
            "curves[0].scale.keys[0].value: scale must not be negative",
        ),
        (
            with_curve(r#""influence":{"r_min":1,"r_max":0.5}"#),
            "curves[0].influence.r_max: r_max must be greater than r_min",
        ),
        (
            with_curve(r#""influence":{"r_min":-1,"r_max":0.5}"#),
            "curves[0].influence.r_min: r_min must not be negative",
        ),
        (with_curve(r#""parent":{"curve":"torso"}"#), "curves[0].parent.curve: unknown parent curve `torso`"),
        (with_curve(r#""parent":{"curve":"spine"}"#), "curves[0].parent.curve: a curve cannot be its own parent"),
        (with_curve(r#""parent":{"curve":"x","t":2}"#), "curves[0].parent.t: t = 2 is outside [0, 1]"),
    ];
    for (json, want) in cases {
        let e = err(&json);
        assert!(e.contains(want), "got `{e}`\nwant `{want}`\nrig {json}");
    }
    let many: Vec<String> = (0..65).map(|i| format!(r#"{{"t":{},"degrees":0}}"#, i as f64 / 100.0)).collect();
    let e = err(&with_curve(&format!(r#""twist":{{"keys":[{}]}}"#, many.join(","))));
    assert!(e.contains("curves[0].twist.keys[64]: at most 64 keys"), "{e}");
}

#[test]
fn hierarchy_cycles_and_duplicate_names_are_refused() {
    let two = r#"{"version":1,"curves":[
        {"name":"a","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],"parent":{"curve":"b"}},
        {"name":"b","control_points":[[0,1,0],[1,1,0],[2,1,0],[3,1,0]],"parent":{"curve":"a"}}]}"#;
    let e = err(two);
    assert!(e.contains("curves[0].parent: parent chain of `a` is a cycle"), "{e}");
    let dup = r#"{"version":1,"curves":[
        {"name":"a","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]},
        {"name":"a","control_points":[[0,1,0],[1,1,0],[2,1,0],[3,1,0]]}]}"#;
    assert!(err(dup).contains("curves[1].name: duplicate curve name `a`"));
}

#[test]
fn detect_and_animation_errors_name_the_path() {
    let cases = [
        (BASE.replace("]}]}", r#"]}],"detect":{"local_criterion":"loose"}}"#), "detect.local_criterion: unknown local_criterion `loose`"),
        (BASE.replace("]}]}", r#"]}],"detect":{"global":1}}"#), "detect.global: expected true or false"),
        (
            BASE.replace("]}]}", r#"]}],"detect":{"global_criterion":"circles"}}"#),
            "detect.global_criterion: unknown global_criterion `circles` (winding, thesis)",
        ),
        (BASE.replace("]}]}", r#"]}],"detect":{"exact":"some"}}"#), "detect.exact: unknown exact `some` (candidates, all)"),
        (BASE.replace("]}]}", r#"]}],"animation":{"fps":0}}"#), "animation.fps: fps must be in (0, 1000]"),
        (BASE.replace("]}]}", r#"]}],"animation":{"keyframes":[{"time":1},{"time":0.5}]}}"#), "animation.keyframes[1].time: keyframes must have increasing times"),
        (BASE.replace("]}]}", r#"]}],"animation":{"keyframes":[{"time":0,"curves":{"tail":{}}}]}}"#), "animation.keyframes[0].curves.tail: unknown curve `tail`"),
        (BASE.replace("]}]}", r#"]}],"animation":{"keyframes":[{"time":0,"curves":{"spine":{"pose":{"control_points":[[0,0,0]]}}}}]}}"#), "animation.keyframes[0].curves.spine.pose.control_points: pose has 1 points but the rest curve has 4"),
        (BASE.replace("]}]}", r#"]}],"animation":{"keyframes":[{"time":0,"curves":{"spine":{"twist":{"keys":[{"t":0.3,"degrees":"x"}]}}}}]}}"#), "animation.keyframes[0].curves.spine.twist.keys[0].degrees: expected a number"),
    ];
    for (json, want) in cases {
        let e = err(&json);
        assert!(e.contains(want), "got `{e}`\nwant `{want}`");
    }
}

#[test]
fn the_design_example_parses() {
    // The design contract's example rig: both curves, the child's pose, handles (a moved, tilted,
    // turned frame and a twisted, scaled one) and keyframes that blend the handles.
    let json = r#"{
  "version": 1,
  "samples_per_curve": 1024,
  "curves": [
    { "name": "body", "control_points": [[0,-1,0],[0,-0.5,0],[0,0,0],[0,0.5,0]], "frames": { "up": [0,0,1] } },
    {
      "name": "spine",
      "degree": 3,
      "closed": false,
      "control_points": [[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
      "pose": { "control_points": [[0,0,0],[1,0.5,0],[2,0.5,0],[3,0,0]] },
      "frames": { "method": "normal_projection", "up": [0,1,0], "fallback": [-1,0,0] },
      "twist": { "interpolation": "cosine", "keys": [{"t":0,"degrees":0},{"t":1,"degrees":180}] },
      "scale": { "interpolation": "cosine", "keys": [{"t":0,"value":1}] },
      "influence": { "r_min": 0.5, "r_max": 1.0 },
      "parent": { "curve": "body", "t": 0.25 },
      "handles": [ { "t": 0.5, "position": [1.5, 0.8, 0.2], "tangent": [1, 0.2, 0], "x": [0, 0, 1] },
                   { "t": 0.8, "twist_degrees": 90, "scale": 0.8 } ]
    }
  ],
  "detect": { "local": true, "global": true, "local_criterion": "principal_normal" },
  "animation": { "fps": 30, "keyframes": [
    { "time": 0.0, "curves": { "spine": { "pose": { "control_points": [[0,0,0],[1,0,0],[2,0,0],[3,0,0]] } } } },
    { "time": 1.0, "curves": { "spine": { "twist": { "keys": [{"t":0,"degrees":0},{"t":1,"degrees":90}] },
                                          "handles": [ { "t": 0.5, "position": [1.5, 1.2, 0], "tangent": [1, 0, 0], "x": [0, 0, 1] },
                                                       { "t": 0.8, "twist_degrees": 45, "scale": 1.0 } ] } } } ] }
}"#;
    let rig = parse_rig(Path::new("rig.json"), json).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(rig.curves[1].parent.unwrap().curve, 0);
    assert_eq!(rig.curves[1].parent.unwrap().t, 0.25);
    assert_eq!(rig.curves[1].handles.len(), 2);
    let anim = rig.animation.as_ref().unwrap();
    assert_eq!((anim.fps, anim.keyframes.len()), (30.0, 2));
    // The handles hold in world space at the rig's own pose and at each keyframe (the child is
    // carried by `body` first).
    let rest = axdeform::pose::hierarchy::rest_tables(&rig);
    for (time, want) in [(None, [1.5, 0.8, 0.2]), (Some(1.0), [1.5, 1.2, 0.0]), (Some(0.5), [1.5, 1.0, 0.1])] {
        let r = time.map_or_else(|| rig.clone(), |t| rig.at_time(t).unwrap());
        let posed = axdeform::pose::hierarchy::resolve(&r, &rest).unwrap();
        let got = posed[1].spline.position(0.5);
        assert!((got - glam::DVec3::from_array(want)).length() < 1e-12, "time {time:?}: {got:?}");
    }
}
