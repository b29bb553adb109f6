//! `axdeform view` in a real window (docs/design.md §9): scripted sessions and real key events under
//! an X server (`xvfb-run`, from the `xvfb` package that CI installs; else the `DISPLAY` given),
//! on the GPU the engine picks (lavapipe here). Without a display these tests skip loudly, and
//! fail under `AXDEFORM_REQUIRE_GPU=1` like the GPU tests. The bad-input rows need no display.

use std::path::{Path, PathBuf};
use std::process::Command;

use axdeform::frames::Lcf;
use axdeform::view::camera::{Camera, Rect};
use glam::DVec3;
use serde_json::Value;

use crate::cli::{axdeform, deform_cpu};
use crate::common::scratch;

const ROD: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/rod/rod.obj");
const ROD_HANDLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/rod/handles.json");

/// A straight rod rig without handles (defaults shown at t = 0, 0.5, 1).
const PLAIN_ROD: &str = r#"{ "version": 1, "curves": [ { "name": "rod",
  "control_points": [[0,0,0],[0.5,0,0],[1,0,0],[1.5,0,0],[2,0,0],[2.5,0,0],[3,0,0]],
  "pose": { "control_points": [[0,0,0],[0.5,0.1,0],[1,0.2,0],[1.5,0.25,0],[2,0.2,0],[2.5,0.1,0],[3,0,0]] },
  "frames": { "method": "rotation_minimizing" } } ] }"#;

/// The rod bent into a hairpin whose arms run into each other (flagged by `deform --detect`).
const FOLDED_ROD: &str = r#"{ "version": 1, "curves": [ { "name": "rod",
  "control_points": [[0,0,0],[0.5,0,0],[1,0,0],[1.5,0,0],[2,0,0],[2.5,0,0],[3,0,0]],
  "pose": { "control_points": [[0,0,0],[1,0,0],[1.8,0,0],[2.1,0.2,0],[1.8,0.4,0],[1,0.4,0],[0.2,0.4,0]] },
  "frames": { "method": "rotation_minimizing" } } ] }"#;

/// How the viewer gets a display here: its own Xvfb per run, or the one in `DISPLAY`.
pub(crate) enum Display {
    XvfbRun,
    Given,
}

pub(crate) fn has(program: &str) -> bool {
    Command::new("sh").args(["-c", &format!("command -v {program}")]).output().is_ok_and(|o| o.status.success())
}

pub(crate) fn display(test: &str) -> Option<Display> {
    if has("xvfb-run") {
        return Some(Display::XvfbRun);
    }
    if std::env::var("DISPLAY").is_ok_and(|d| !d.is_empty()) {
        return Some(Display::Given);
    }
    if std::env::var("AXDEFORM_REQUIRE_GPU").is_ok_and(|v| v == "1") {
        panic!("{test}: AXDEFORM_REQUIRE_GPU=1 but no X display (apt-get install xvfb, or set DISPLAY)");
    }
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {test}: no X display (apt-get install xvfb, or set DISPLAY); AXDEFORM_REQUIRE_GPU=1 makes this a failure"
    );
    None
}

/// Whether `xdotool` (real key and mouse events) is here; without it a test skips loudly, and
/// fails under `AXDEFORM_REQUIRE_GPU=1`.
fn xdotool(test: &str) -> bool {
    if has("xdotool") {
        return true;
    }
    if std::env::var("AXDEFORM_REQUIRE_GPU").is_ok_and(|v| v == "1") {
        panic!("AXDEFORM_REQUIRE_GPU=1 but xdotool is missing (apt-get install xdotool)");
    }
    eprintln!("SKIPPED {test}: no xdotool");
    false
}

/// A shell command run with a display: (exit code, stdout, stderr).
fn with_display(how: &Display, dir: &Path, shell: &str) -> (i32, String, String) {
    let mut c = match how {
        Display::XvfbRun => {
            let mut c = Command::new("xvfb-run");
            c.args(["-a", "-s", "-screen 0 1600x1000x24", "sh", "-c", shell]);
            c
        }
        Display::Given => {
            let mut c = Command::new("sh");
            c.args(["-c", shell]);
            c
        }
    };
    let out = c
        .current_dir(dir)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .env("AXDEFORM", env!("CARGO_BIN_EXE_axdeform"))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs a scripted session in `dir`: (exit code, the JSON log lines, stderr).
pub(crate) fn scripted(
    how: &Display,
    dir: &Path,
    mesh: &str,
    rig: &Path,
    script: &str,
    extra: &str,
) -> (i32, Vec<Value>, String) {
    scripted_at_scale(how, dir, mesh, rig, script, extra, 1.0)
}

/// [`scripted`] with the window's scale factor forced (winit's `WINIT_X11_SCALE_FACTOR`).
fn scripted_at_scale(
    how: &Display,
    dir: &Path,
    mesh: &str,
    rig: &Path,
    script: &str,
    extra: &str,
    scale: f64,
) -> (i32, Vec<Value>, String) {
    std::fs::write(dir.join("events.json"), script).unwrap();
    let shell = format!(
        "WINIT_X11_SCALE_FACTOR={scale} timeout 300 \"$AXDEFORM\" view --mesh '{mesh}' --rig '{}' --size 1000x700 --script events.json {extra}",
        rig.display()
    );
    let (code, out, err) = with_display(how, dir, &shell);
    let lines = out.lines().filter_map(|l| serde_json::from_str(l).ok()).collect();
    (code, lines, err)
}

fn find<'a>(log: &'a [Value], key: &str) -> Vec<&'a Value> {
    log.iter().filter_map(|v| v.get(key)).collect()
}

fn camera_of(v: &Value) -> Camera {
    let n = |k: &str| v[k].as_f64().unwrap();
    let t = &v["target"];
    let r = &v["view"];
    Camera {
        target: DVec3::new(t[0].as_f64().unwrap(), t[1].as_f64().unwrap(), t[2].as_f64().unwrap()),
        distance: n("distance"),
        yaw: n("yaw"),
        pitch: n("pitch"),
        fov_y: n("fov_y"),
        view: Rect {
            x: r[0].as_f64().unwrap(),
            y: r[1].as_f64().unwrap(),
            width: r[2].as_f64().unwrap(),
            height: r[3].as_f64().unwrap(),
        },
    }
}

fn handle_position(rig: &Value, curve: usize, handle: usize) -> DVec3 {
    let p = &rig["curves"][curve]["handles"][handle]["position"];
    DVec3::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), p[2].as_f64().unwrap())
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The posed LCF of curve 0 at t under a rig file.
fn lcf(rig: &Path, t: f64) -> Lcf {
    let rig = axdeform::pose::load_rig(rig).unwrap();
    let rest = axdeform::pose::hierarchy::rest_tables(&rig);
    let (_, tables) = axdeform::pose::hierarchy::pose(&rig, &rest).unwrap();
    tables[0].lcf_at(t)
}

fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgba);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Pixels drawn in the flagged red (the view's shading keeps its hue: g, b ≪ r).
fn red_pixels(path: &Path) -> Vec<(f64, f64)> {
    let (w, _, rgba) = read_png(path);
    rgba.chunks_exact(4)
        .enumerate()
        .filter(|(_, p)| {
            let (r, g, b) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
            r > 60.0 && g < 0.25 * r && b < 0.25 * r
        })
        .map(|(i, _)| ((i as u32 % w) as f64 + 0.5, (i as u32 / w) as f64 + 0.5))
        .collect()
}

/// The value with every number as an f64 (a rig written back says 0.0 where the file said 0).
fn as_floats(v: &Value) -> Value {
    match v {
        Value::Number(n) => serde_json::json!(n.as_f64().unwrap()),
        Value::Array(a) => Value::Array(a.iter().map(as_floats).collect()),
        Value::Object(o) => Value::Object(o.iter().map(|(k, v)| (k.clone(), as_floats(v))).collect()),
        other => other.clone(),
    }
}

fn write_rig(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("rig.json");
    std::fs::write(&p, text).unwrap();
    p
}

fn read_positions(path: &Path) -> Vec<DVec3> {
    axdeform::mesh::read_mesh(path).unwrap().positions
}

#[test]
fn a_scripted_origin_drag_moves_the_handle_by_the_pixels_and_the_saved_rig_reproduces_the_view() {
    let Some(how) =
        display("a_scripted_origin_drag_moves_the_handle_by_the_pixels_and_the_saved_rig_reproduces_the_view")
    else {
        return;
    };
    let dir = scratch("view_origin_drag");
    let script = r#"{ "events": [
      { "wait_frames": 2 }, { "screenshot": "before.png" },
      { "drag_handle": { "curve": "rod", "handle": 1, "part": "origin", "by_pixels": [80, -50] } },
      { "save_rig": "after.json" }, { "save_mesh": "viewed.ply" }, { "screenshot": "after.png" },
      { "quit": true } ] }"#;
    let (code, log, err) = scripted(&how, &dir, ROD, Path::new(ROD_HANDLES), script, "--detect");
    assert_eq!(code, 0, "{err}");
    let drag = find(&log, "drag_handle")[0];
    let camera = camera_of(&drag["camera"]);
    let before = read_json(Path::new(ROD_HANDLES));
    let after = read_json(&dir.join("after.json"));
    let (p0, p1) = (handle_position(&before, 0, 1), handle_position(&after, 0, 1));
    let (x0, y0, _) = camera.project(p0).unwrap();
    let (x1, y1, _) = camera.project(p1).unwrap();
    // The handle's projection moved by the dragged pixels (within a pixel), in the plane
    // parallel to the screen.
    assert!((x1 - x0 - 80.0).abs() < 1.0 && (y1 - y0 + 50.0).abs() < 1.0, "moved by ({}, {})", x1 - x0, y1 - y0);
    assert!((p1 - p0).dot(camera.back()).abs() < 1e-9 * (p1 - p0).length().max(1.0));
    assert!((p1 - p0).length() > 0.1, "{p0} -> {p1}");
    // The other handles were not moved: what they gave is kept (local editing held them,
    // adding their tangent, turn and reach where they gave none), met where they were.
    for h in [0, 2] {
        let (was, now) = (as_floats(&before["curves"][0]["handles"][h]), as_floats(&after["curves"][0]["handles"][h]));
        for (key, value) in was.as_object().unwrap() {
            assert_eq!(&now[key], value, "handle {h}: {key}");
        }
        assert!(now.get("reach").is_some(), "handle {h} was held with a reach: {now}");
        let t = before["curves"][0]["handles"][h]["t"].as_f64().unwrap();
        let (a, b) = (lcf(Path::new(ROD_HANDLES), t), lcf(&dir.join("after.json"), t));
        assert!((a.origin - b.origin).length() < 1e-9 && (a.frame.z - b.frame.z).length() < 1e-9, "handle {h}");
    }
    // The saved rig reproduces what was on screen through `deform`.
    let (code, err) = deform_cpu(Path::new(ROD), &dir.join("after.json"), &dir.join("deformed.ply"), &[]);
    assert_eq!(code, 0, "{err}");
    let viewed = read_positions(&dir.join("viewed.ply"));
    let deformed = read_positions(&dir.join("deformed.ply"));
    let diagonal = axdeform::mesh::bbox_diagonal(&deformed);
    let worst = crate::common::max_distance(&viewed, &deformed);
    assert!(worst <= 1e-5 * diagonal, "viewed vs deform: {worst} (diagonal {diagonal})");
    // The picture changed; the file's pose is clean (`deform --detect` flags nothing) and shows
    // no red, the dragged one folds the rod near the middle handle and shows it.
    let (a, b) = (read_png(&dir.join("before.png")), read_png(&dir.join("after.png")));
    let differing = a.2.chunks_exact(4).zip(b.2.chunks_exact(4)).filter(|(p, q)| p != q).count();
    assert!(differing > 2000, "only {differing} pixels changed");
    let settled = find(&log, "detection");
    assert_eq!(settled.first().unwrap()["flagged"], 0, "{settled:?}");
    assert!(red_pixels(&dir.join("before.png")).is_empty());
    assert!(settled.last().unwrap()["flagged"].as_u64().unwrap() > 0, "{settled:?}");
    assert!(!red_pixels(&dir.join("after.png")).is_empty());
}

#[test]
fn a_scripted_ring_drag_turns_the_frame_half_a_degree_per_pixel_and_held_frames_stay() {
    let Some(how) = display("a_scripted_ring_drag_turns_the_frame_half_a_degree_per_pixel_and_held_frames_stay") else {
        return;
    };
    let dir = scratch("view_twist_drag");
    let rig = write_rig(&dir, PLAIN_ROD);
    // Click the end handle (a drag by nothing: it selects, edits nothing), twist the middle one
    // by 60 px — local editing holds its neighbours, the end among them — then move the middle
    // one: the end's frame must not change.
    let script = r#"{ "events": [
      { "drag_handle": { "curve": "rod", "handle": 2, "part": "origin", "by_pixels": [0, 0] } },
      { "drag_handle": { "curve": "rod", "handle": 1, "part": "twist", "by_pixels": [60, 7] } },
      { "save_rig": "twisted.json" },
      { "drag_handle": { "curve": "rod", "handle": 1, "part": "origin", "by_pixels": [30, -40] } },
      { "save_rig": "moved.json" },
      { "quit": true } ] }"#;
    let (code, _, err) = scripted(&how, &dir, ROD, &rig, script, "");
    assert_eq!(code, 0, "{err}");
    let (a, b) = (lcf(&rig, 0.5), lcf(&dir.join("twisted.json"), 0.5));
    assert!((a.origin - b.origin).length() < 1e-9 && (a.frame.z - b.frame.z).length() < 1e-9);
    let turned = b.frame.x.dot(a.frame.y).atan2(b.frame.x.dot(a.frame.x)).to_degrees();
    assert!((turned - 30.0).abs() < 1e-6, "turned by {turned}°");
    let (end, end_moved) = (lcf(&rig, 1.0), lcf(&dir.join("moved.json"), 1.0));
    assert!((end.origin - end_moved.origin).length() < 1e-9);
    assert!((end.frame.x - end_moved.frame.x).length() < 1e-9, "{:?} {:?}", end.frame, end_moved.frame);
    assert!((end.frame.z - end_moved.frame.z).length() < 1e-9);
    assert!((lcf(&dir.join("moved.json"), 0.5).origin - b.origin).length() > 0.05);
}

#[test]
fn the_screenshot_shows_red_where_deform_detect_flags() {
    let Some(how) = display("the_screenshot_shows_red_where_deform_detect_flags") else { return };
    let dir = scratch("view_detect");
    let rig = write_rig(&dir, FOLDED_ROD);
    let script = r#"{ "events": [
      { "drag_handle": { "curve": "rod", "handle": 1, "part": "origin", "by_pixels": [0, 6] } },
      { "save_rig": "after.json" }, { "save_mesh": "viewed.ply" }, { "screenshot": "after.png" },
      { "quit": true } ] }"#;
    let (code, log, err) = scripted(&how, &dir, ROD, &rig, script, "--detect");
    assert_eq!(code, 0, "{err}");
    let (code, err) = deform_cpu(
        Path::new(ROD),
        &dir.join("after.json"),
        &dir.join("deformed.ply"),
        &["--detect", "--report", dir.join("report.json").to_str().unwrap()],
    );
    assert_eq!(code, 0, "{err}");
    let report = read_json(&dir.join("report.json"));
    let flagged: Vec<usize> = report["detection"]["flagged_vertices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    assert!(flagged.len() > 20, "the hairpin is flagged by deform: {}", flagged.len());
    // The viewer's own finished detection agrees in count.
    let settled = find(&log, "detection");
    assert_eq!(settled.last().unwrap()["flagged"].as_u64().unwrap() as usize, flagged.len(), "{settled:?}");
    let camera = log.iter().find(|v| v.get("screenshot").is_some()).map(|v| camera_of(&v["camera"])).unwrap();
    let viewed = read_positions(&dir.join("viewed.ply"));
    let mesh = axdeform::mesh::read_mesh(Path::new(ROD)).unwrap();
    let screen: Vec<Option<(f64, f64)>> = viewed.iter().map(|p| camera.project(*p).map(|(x, y, _)| (x, y))).collect();
    let edge = mesh
        .triangles
        .iter()
        .flat_map(|f| (0..3).map(move |e| (f[e] as usize, f[(e + 1) % 3] as usize)))
        .filter_map(|(a, b)| Some((screen[a]?.0 - screen[b]?.0).hypot(screen[a]?.1 - screen[b]?.1)))
        .fold(0.0, f64::max);
    let red = red_pixels(&dir.join("after.png"));
    assert!(red.len() > 200, "{} red pixels", red.len());
    // A face is coloured by its first vertex: every red pixel lies within an edge's length on
    // screen of a vertex `deform --detect` flags.
    let far: Vec<_> = red
        .iter()
        .filter(|px| !flagged.iter().any(|&v| screen[v].is_some_and(|s| (s.0 - px.0).hypot(s.1 - px.1) <= edge + 1.5)))
        .collect();
    assert!(
        far.is_empty(),
        "{} of {} red pixels are away from every flagged vertex: {:?}",
        far.len(),
        red.len(),
        &far[..far.len().min(5)]
    );
}

#[test]
fn real_keys_ctrl_s_writes_the_rig_and_ctrl_q_quits() {
    let Some(how) = display("real_keys_ctrl_s_writes_the_rig_and_ctrl_q_quits") else { return };
    if !xdotool("real_keys_ctrl_s_writes_the_rig_and_ctrl_q_quits") {
        return;
    }
    let dir = scratch("view_keys");
    let shell = format!(
        r#"timeout 240 "$AXDEFORM" view --mesh '{ROD}' --rig '{ROD_HANDLES}' --save-rig saved.json --size 800x600 &
pid=$!
wid=$(timeout 120 xdotool search --sync --onlyvisible --name 'axdeform view' | head -1)
sleep 3
xdotool mousemove --window "$wid" 200 200
xdotool windowfocus --sync "$wid" 2>/dev/null || true
xdotool key --clearmodifiers ctrl+s
for i in $(seq 300); do [ -s saved.json ] && break; sleep 0.2; done
xdotool key --clearmodifiers ctrl+q
wait $pid
echo "viewer exit $?""#
    );
    let (_, out, err) = with_display(&how, &dir, &shell);
    assert!(out.contains("viewer exit 0"), "{out}\n{err}");
    // The rig written by Ctrl+S is the opened one (nothing was dragged): its handles met alike.
    let saved = read_json(&dir.join("saved.json"));
    let opened = read_json(Path::new(ROD_HANDLES));
    assert_eq!(as_floats(&saved["curves"][0]["handles"]), as_floats(&opened["curves"][0]["handles"]));
}

#[test]
fn bad_inputs_exit_2_before_a_window_and_no_display_exits_3() {
    let dir = scratch("view_errors");
    let rig = write_rig(&dir, PLAIN_ROD);
    let bad_script = dir.join("bad_events.json");
    std::fs::write(
        &bad_script,
        r#"{"events":[{"drag_handle":{"curve":"rod","handle":0,"part":"ring","by_pixels":[1,2]}}]}"#,
    )
    .unwrap();
    let bad_rig = dir.join("bad_rig.json");
    std::fs::write(
        &bad_rig,
        r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0]],"degree":7}]}"#,
    )
    .unwrap();
    let bad_mesh = dir.join("bad.obj");
    std::fs::write(&bad_mesh, "v 0 0 0\nf 1 2 3\n").unwrap();
    let rig_s = rig.display().to_string();
    let script_s = bad_script.display().to_string();
    let rows: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--mesh", bad_mesh.to_str().unwrap(), "--rig", &rig_s], "bad.obj"),
        (vec!["--mesh", ROD, "--rig", bad_rig.to_str().unwrap()], "bad_rig.json"),
        (vec!["--mesh", ROD, "--rig", &rig_s, "--script", &script_s], "events[0].drag_handle.part"),
        (vec!["--mesh", ROD, "--rig", &rig_s, "--size", "12x9000"], "--size"),
        (vec!["--mesh", ROD, "--rig", &rig_s, "--save-rig", "/no/such/dir/r.json"], "--save-rig"),
        (vec!["--mesh", "/no/such.obj", "--rig", &rig_s], "/no/such.obj"),
    ];
    for (args, place) in rows {
        let out =
            axdeform().arg("view").args(&args).env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY").output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("axdeform:")).collect();
        assert_eq!(lines.len(), 1, "{err}");
        assert!(lines[0].contains(place), "{args:?}: {err}");
    }
    // Good input and no display: exit 3, one line, before anything is drawn.
    let out = axdeform()
        .args(["view", "--mesh", ROD, "--rig", &rig_s])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(err.contains("no window"), "{err}");
}

#[test]
fn tilt_orbit_add_delete_and_undo_through_the_script() {
    let Some(how) = display("tilt_orbit_add_delete_and_undo_through_the_script") else { return };
    let dir = scratch("view_keys_script");
    let rig = write_rig(&dir, PLAIN_ROD);
    // The camera the session opens with (deterministic for this mesh, rig and size).
    let (code, log, err) = scripted(&how, &dir, ROD, &rig, r#"{"events":[{"quit":true}]}"#, "");
    assert_eq!(code, 0, "{err}");
    let camera = camera_of(&log.iter().find(|v| v.get("window").is_some()).unwrap()["camera"]);
    let at = lcf(&rig, 0.25).origin;
    let (x, y, _) = camera.project(at).unwrap();
    let script = format!(
        r#"{{ "events": [
      {{ "drag_handle": {{ "curve": "rod", "handle": 2, "part": "tangent", "by_pixels": [-40, -70] }} }},
      {{ "save_rig": "tilted.json" }},
      {{ "mouse": {{ "action": "move", "at": [{x}, {y}] }} }},
      {{ "key": "a" }}, {{ "save_rig": "added.json" }},
      {{ "key": "delete" }}, {{ "save_rig": "deleted.json" }},
      {{ "key": "ctrl+z" }}, {{ "save_rig": "undone.json" }},
      {{ "key": "ctrl+shift+z" }}, {{ "save_rig": "redone.json" }},
      {{ "mouse": {{ "action": "press", "button": "right", "at": [300, 300] }} }},
      {{ "mouse": {{ "action": "move", "at": [350, 320] }} }},
      {{ "mouse": {{ "action": "release", "button": "right", "at": [350, 320] }} }},
      {{ "mouse": {{ "action": "wheel", "lines": 2, "at": [350, 320] }} }},
      {{ "screenshot": "orbited.png" }},
      {{ "quit": true }} ] }}"#
    );
    let (code, log, err) = scripted(&how, &dir, ROD, &rig, &script, "");
    assert_eq!(code, 0, "{err}");
    // Tilt: the arrow's tip went where it was dragged, in the plane of the screen.
    let drag = find(&log, "drag_handle")[0];
    let pressed = (drag["pressed_at"][0].as_f64().unwrap(), drag["pressed_at"][1].as_f64().unwrap());
    let tilted = read_json(&dir.join("tilted.json"));
    let origin = handle_position(&tilted, 0, 2);
    let d = &tilted["curves"][0]["handles"][2]["tangent"];
    let tangent = DVec3::new(d[0].as_f64().unwrap(), d[1].as_f64().unwrap(), d[2].as_f64().unwrap());
    let (tx, ty, _) = camera.project(origin + tangent).unwrap();
    assert!(
        (tx - pressed.0 + 40.0).abs() < 0.5 && (ty - pressed.1 + 70.0).abs() < 0.5,
        "tip at ({tx}, {ty}) from {pressed:?}"
    );
    let lz = lcf(&dir.join("tilted.json"), 1.0).frame.z;
    assert!((lz - tangent.normalize()).length() < 1e-9);
    // A adds a handle where the cursor is on the curve (t within a pixel's worth of 0.25),
    // Delete removes it, Ctrl+Z brings it back, Ctrl+Shift+Z deletes it again.
    let ts = |f: &str| -> Vec<f64> {
        read_json(&dir.join(f))["curves"][0]["handles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|h| h["t"].as_f64().unwrap())
            .collect()
    };
    let added = ts("added.json");
    assert_eq!(added.len(), 4, "{added:?}");
    let new_t = added[1];
    let pixel_t = 1.0 / (camera.project(lcf(&rig, 0.26).origin).unwrap().0 - x).abs() * 0.01;
    assert!((new_t - 0.25).abs() < 2.0 * pixel_t, "added at t = {new_t} (a pixel is {pixel_t} of t)");
    assert_eq!(ts("deleted.json"), vec![0.0, 0.5, 1.0]);
    assert_eq!(ts("undone.json"), added);
    assert_eq!(ts("redone.json"), vec![0.0, 0.5, 1.0]);
    // Right drag orbits by 0.008 rad a pixel; the wheel zooms by 0.9 a line.
    let shot = log.iter().find(|v| v.get("screenshot").is_some()).unwrap();
    let orbited = camera_of(&shot["camera"]);
    assert!((orbited.yaw - (camera.yaw - 50.0 * 0.008)).abs() < 1e-12, "{} {}", orbited.yaw, camera.yaw);
    assert!((orbited.pitch - (camera.pitch + 20.0 * 0.008)).abs() < 1e-12);
    assert!((orbited.distance - camera.distance * 0.81).abs() < 1e-9 * camera.distance);
}

#[test]
fn no_adapter_that_can_present_exits_3_with_one_line() {
    let Some(how) = display("no_adapter_that_can_present_exits_3_with_one_line") else { return };
    let dir = scratch("view_no_adapter");
    let rig = write_rig(&dir, PLAIN_ROD);
    let shell = format!(
        "WGPU_ADAPTER_NAME=no-such-adapter timeout 120 \"$AXDEFORM\" view --mesh '{ROD}' --rig '{}'; echo \"exit $?\"",
        rig.display()
    );
    let (_, out, err) = with_display(&how, &dir, &shell);
    assert!(out.contains("exit 3"), "{out}\n{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("axdeform:")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].contains("no GPU adapter") && lines[0].contains("no-such-adapter"), "{err}");
}

#[test]
fn the_fish_tail_drag_of_the_viewer_guide_leaves_the_head_where_it_was() {
    let Some(how) = display("the_fish_tail_drag_of_the_viewer_guide_leaves_the_head_where_it_was") else { return };
    let dir = scratch("view_fish_local");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // examples/fish/view_session.json, with the mesh saved before and after.
    let session = std::fs::read_to_string(root.join("examples/fish/view_session.json")).unwrap();
    let script = session
        .replace(r#"{ "screenshot": "fish_before.png" },"#, r#"{ "save_mesh": "before.ply" },"#)
        .replace(r#"{ "screenshot": "fish_after.png" },"#, r#"{ "save_mesh": "after.ply" },"#);
    assert!(script.contains("before.ply") && script.contains("after.ply"), "the session's shape changed: {session}");
    let fish = root.join("examples/fish/fish.obj").display().to_string();
    let (code, _, err) = scripted(&how, &dir, &fish, &root.join("examples/fish/swim.json"), &script, "");
    assert_eq!(code, 0, "{err}");
    let (before, after) = (read_positions(&dir.join("before.ply")), read_positions(&dir.join("after.ply")));
    // The session holds the middle handle (t = 0.5) and drags the tail: every vertex bound
    // below the held neighbour's t stays, the tail moves.
    let rig = axdeform::pose::load_rig(&root.join("examples/fish/swim.json")).unwrap();
    let scene =
        axdeform::BoundScene::bind(rig, axdeform::mesh::read_mesh(Path::new(&fish)).unwrap().positions).unwrap();
    let diagonal = axdeform::mesh::bbox_diagonal(&before);
    let (mut head, mut tail_moved) = (0, 0);
    for (i, b) in scene.bindings.iter().enumerate() {
        let d = (before[i] - after[i]).length();
        if b.t < 0.5 {
            assert!(d <= 1e-6 * diagonal, "vertex {i} at t = {} moved by {d}", b.t);
            head += 1;
        } else if b.t > 0.6 && d > 0.05 * diagonal {
            tail_moved += 1;
        }
    }
    assert!(head > 500 && tail_moved > 300, "{head} head vertices, {tail_moved} tail vertices moved");
    // The saved rig holds the middle handle with a reach, and `deform` reproduces the view.
    let saved = read_json(&dir.join("fish_viewed.json"));
    let handles = &saved["curves"][0]["handles"];
    assert!(handles[0]["reach"].is_array() && handles[1]["reach"] == serde_json::json!([0.5, 1.0]), "{handles}");
    let (code, err) = deform_cpu(Path::new(&fish), &dir.join("fish_viewed.json"), &dir.join("deformed.ply"), &[]);
    assert_eq!(code, 0, "{err}");
    let worst = crate::common::max_distance(&after, &read_positions(&dir.join("deformed.ply")));
    assert!(worst <= 1e-5 * diagonal, "viewed vs deform: {worst}");
}

#[test]
fn a_drag_with_stop_at_contact_stops_where_the_rod_would_fold() {
    let Some(how) = display("a_drag_with_stop_at_contact_stops_where_the_rod_would_fold") else {
        return;
    };
    let dir = scratch("view_prevent_drag");
    // The drag that folds the rod near its middle handle (the origin-drag test above), with
    // "stop at contact" on from the command line.
    let script = r#"{ "events": [
      { "wait_frames": 2 },
      { "drag_handle": { "curve": "rod", "handle": 1, "part": "origin", "by_pixels": [80, -50] } },
      { "wait_frames": 3 }, { "save_rig": "after.json" }, { "screenshot": "after.png" },
      { "quit": true } ] }"#;
    let (code, log, err) = scripted(&how, &dir, ROD, Path::new(ROD_HANDLES), script, "--detect --prevent");
    assert_eq!(code, 0, "{err}");
    let drag = find(&log, "drag_handle")[0];
    let camera = camera_of(&drag["camera"]);
    let (p0, p1) = (
        handle_position(&read_json(Path::new(ROD_HANDLES)), 0, 1),
        handle_position(&read_json(&dir.join("after.json")), 0, 1),
    );
    let (x0, y0, _) = camera.project(p0).unwrap();
    let (x1, y1, _) = camera.project(p1).unwrap();
    let moved = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
    let asked = (80f64.powi(2) + 50f64.powi(2)).sqrt();
    // The handle went part of the way: up to the contact, not through it.
    assert!(moved > 5.0 && moved < 0.95 * asked, "moved {moved} px of {asked}");
    // The pose it stopped at is clean: deform with the saved rig flags nothing, and neither does
    // the viewer's own detection.
    let report = dir.join("report.json");
    let (code, err) = deform_cpu(
        Path::new(ROD),
        &dir.join("after.json"),
        &dir.join("o.ply"),
        &["--detect", "--report", &report.display().to_string()],
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(read_json(&report)["detection"]["flagged_vertices"].as_array().unwrap().len(), 0);
    assert_eq!(find(&log, "detection").last().unwrap()["flagged"], 0);
    assert!(red_pixels(&dir.join("after.png")).is_empty());
    // The steps were weighed off the frame: the window drew while they were.
    let weighing = find(&log, "frames_while_weighing")[0];
    assert!(weighing.as_u64().unwrap() > 0, "frames drawn while weighing: {weighing}");
    let phases = find(&log, "drag_phases_ms")[0];
    assert!(phases["prevent"].as_f64().is_some_and(|ms| ms > 0.0), "{phases}");
}

#[test]
fn a_click_on_a_handle_is_no_edit_and_no_undo_step() {
    let Some(how) = display("a_click_on_a_handle_is_no_edit_and_no_undo_step") else { return };
    let dir = scratch("view_click");
    // Two clicks on handle 1 (no motion; 2 px, under the 3 px slop), then a drag, a click on
    // handle 2 and one Ctrl+Z.
    let script = r#"{ "events": [
      { "wait_frames": 2 }, { "screenshot": "before.png" },
      { "drag_handle": { "curve": "rod", "handle": 1, "part": "origin", "by_pixels": [0, 0] } },
      { "drag_handle": { "curve": "rod", "handle": 1, "part": "twist", "by_pixels": [2, 0] } },
      { "save_rig": "clicked.json" }, { "screenshot": "clicked.png" },
      { "drag_handle": { "curve": "rod", "handle": 1, "part": "origin", "by_pixels": [60, -30] } },
      { "save_rig": "dragged.json" },
      { "drag_handle": { "curve": "rod", "handle": 2, "part": "origin", "by_pixels": [0, 0] } },
      { "key": "ctrl+z" }, { "save_rig": "undone.json" },
      { "quit": true } ] }"#;
    let (code, log, err) = scripted(&how, &dir, ROD, Path::new(ROD_HANDLES), script, "--detect");
    assert_eq!(code, 0, "{err}");
    let handles = |f: &Path| as_floats(&read_json(f)["curves"][0]["handles"]);
    let opened = handles(Path::new(ROD_HANDLES));
    // The clicks posed nothing: the same pose (generation) on screen, no detection settled
    // between, and the rig as opened (no handle held, no reach added).
    let at = |name: &str| log.iter().position(|v| v["screenshot"] == name).unwrap_or_else(|| panic!("{log:?}"));
    let (before, clicked) = (at("before.png"), at("clicked.png"));
    assert_eq!(log[before]["generation"], log[clicked]["generation"], "a click posed anew: {log:?}");
    let settled_between = log[before..clicked].iter().filter(|v| v.get("detection").is_some()).count();
    assert_eq!(settled_between, 0, "the clicks made a pose to settle: {log:?}");
    assert_eq!(handles(&dir.join("clicked.json")), opened);
    // The drag changed the rig; after the click on handle 2, one undo step takes back the drag.
    assert_ne!(handles(&dir.join("dragged.json")), opened);
    assert_eq!(handles(&dir.join("undone.json")), opened, "the click after the drag was an undo step");
}

#[test]
fn the_scale_factor_makes_pick_reach_and_the_ring_rate_logical_pixels() {
    let Some(how) = display("the_scale_factor_makes_pick_reach_and_the_ring_rate_logical_pixels") else { return };
    let dir = scratch("view_scale");
    let rig = write_rig(&dir, PLAIN_ROD);
    let scene = axdeform::BoundScene::bind(
        axdeform::pose::load_rig(&rig).unwrap(),
        axdeform::mesh::read_mesh(Path::new(ROD)).unwrap().positions,
    )
    .unwrap();
    let edit = axdeform::view::edit::Edit::new(&scene).unwrap();
    let cameras: Vec<Camera> = [1.0, 2.0]
        .iter()
        .map(|&scale| {
            let (code, log, err) = scripted_at_scale(&how, &dir, ROD, &rig, r#"{"events":[{"quit":true}]}"#, "", scale);
            assert_eq!(code, 0, "{err}");
            let window = log.iter().find(|v| v.get("window").is_some()).unwrap();
            assert_eq!(window["scale"], scale, "{window}");
            camera_of(&window["camera"])
        })
        .collect();
    // The panel is 300 logical pixels wide: 600 physical at scale 2.
    assert_eq!((cameras[0].view.width, cameras[1].view.width), (700.0, 400.0));
    // The gizmo size the viewer uses: from the box of the rest mesh and the posed curves.
    let points =
        scene.rest_positions.iter().chain(edit.tables.iter().flat_map(|t| t.samples.iter().map(|s| &s.position)));
    let (lo, hi) = axdeform::mesh::bbox(points).unwrap();
    let gizmo_size = axdeform::view::draw::gizmo_size((hi - lo).length());
    let origin = lcf(&rig, 0.5).origin;
    let mut turned = Vec::new();
    for (i, scale) in [1.0, 2.0].into_iter().enumerate() {
        let camera = &cameras[i];
        let (x, y, _) = camera.project(origin).unwrap();
        // 14 px off handle 1's origin: out of its reach at scale 1 (10 logical px; the ring,
        // about as far out, is grabbed there), within it at scale 2 (7 logical px).
        let gizmo = |p: (f64, f64), s: f64| axdeform::view::gizmo::pick(&edit, camera, gizmo_size, p, s);
        let off = (0..24)
            .map(|k| f64::from(k) * std::f64::consts::TAU / 24.0)
            .map(|a| (x + 14.0 * a.cos(), y + 14.0 * a.sin()))
            .find(|&p| {
                let origin = Some((0, 1, axdeform::view::edit::Part::Origin));
                gizmo(p, 1.0) != origin && gizmo(p, 2.0) == origin
            })
            .unwrap_or_else(|| {
                let around: Vec<_> = (0..24)
                    .map(|k| f64::from(k) * std::f64::consts::TAU / 24.0)
                    .map(|a| (x + 14.0 * a.cos(), y + 14.0 * a.sin()))
                    .map(|p| (gizmo(p, 1.0), gizmo(p, 2.0)))
                    .collect();
                panic!("no pixel 14 px off the origin away from the ring and the arrow: {around:?}")
            });
        let (ox, oy) = off;
        let script = format!(
            r#"{{ "events": [
          {{ "mouse": {{ "action": "press", "button": "left", "at": [{ox}, {oy}] }} }},
          {{ "mouse": {{ "action": "move", "at": [{}, {oy}] }} }}, {{ "wait_frames": 1 }},
          {{ "mouse": {{ "action": "release", "button": "left", "at": [{}, {oy}] }} }},
          {{ "save_rig": "pressed_{i}.json" }},
          {{ "drag_handle": {{ "curve": "rod", "handle": 1, "part": "twist", "by_pixels": [80, 0] }} }},
          {{ "save_rig": "twisted_{i}.json" }},
          {{ "quit": true }} ] }}"#,
            ox + 40.0,
            ox + 40.0
        );
        let (code, _, err) = scripted_at_scale(&how, &dir, ROD, &rig, &script, "", scale);
        assert_eq!(code, 0, "{err}");
        let moved = (lcf(&dir.join(format!("pressed_{i}.json")), 0.5).origin - origin).length();
        if scale == 1.0 {
            assert!(moved < 1e-9, "a press 14 px off the origin moved it at scale 1 (by {moved})");
        } else {
            assert!(moved > 0.05, "a press 14 px off the origin did not move it at scale 2");
        }
        let (a, b) =
            (lcf(&dir.join(format!("pressed_{i}.json")), 0.5), lcf(&dir.join(format!("twisted_{i}.json")), 0.5));
        turned.push(b.frame.x.dot(a.frame.y).atan2(b.frame.x.dot(a.frame.x)).to_degrees());
    }
    // 80 px of ring drag: 40° at scale 1, 20° at scale 2 (0.5° a logical pixel).
    assert!((turned[0] - 40.0).abs() < 1e-6 && (turned[1] - 20.0).abs() < 1e-6, "turned {turned:?}");
}

#[test]
fn an_idle_window_and_a_button_held_still_draw_nothing() {
    let Some(how) = display("an_idle_window_and_a_button_held_still_draw_nothing") else { return };
    if !xdotool("an_idle_window_and_a_button_held_still_draw_nothing") {
        return;
    }
    let dir = scratch("view_idle");
    // CPU ticks (utime + stime) of the viewer over 2 s: idle with detection settled, and with
    // the right button held still over the view (an orbit that does not move).
    let shell = format!(
        r#"timeout 240 "$AXDEFORM" view --mesh '{ROD}' --rig '{ROD_HANDLES}' --detect --size 800x600 &
pid=$!
wid=$(timeout 120 xdotool search --sync --onlyvisible --name 'axdeform view' | head -1)
ticks() {{ awk '{{print $14 + $15}}' /proc/$pid/stat; }}
sleep 6
a=$(ticks); sleep 2; b=$(ticks)
xdotool mousemove --window "$wid" 250 300
xdotool mousedown 3
sleep 1
c=$(ticks); sleep 2; d=$(ticks)
xdotool mouseup 3
xdotool windowfocus --sync "$wid" 2>/dev/null || true
xdotool key --clearmodifiers ctrl+q
wait $pid
echo "viewer exit $? idle $((b - a)) held $((d - c)) hz $(getconf CLK_TCK)""#
    );
    let (_, out, err) = with_display(&how, &dir, &shell);
    let line = out.lines().find(|l| l.starts_with("viewer exit")).unwrap_or_else(|| panic!("{out}\n{err}"));
    let words: Vec<&str> = line.split_whitespace().collect();
    let number = |key: &str| -> f64 {
        let i = words.iter().position(|w| *w == key).unwrap_or_else(|| panic!("{line}"));
        words[i + 1].parse().unwrap_or_else(|_| panic!("{line}"))
    };
    assert_eq!(number("exit"), 0.0, "{line}\n{err}");
    let hz = number("hz");
    // Under 3 % of one core each: a window that redraws without cause takes most of one.
    for key in ["idle", "held"] {
        let share = number(key) / hz / 2.0;
        assert!(share < 0.03, "{key}: {:.1} % of a core ({line})", share * 100.0);
    }
}

#[test]
fn where_gizmos_overlap_the_handle_in_front_is_grabbed() {
    let Some(how) = display("where_gizmos_overlap_the_handle_in_front_is_grabbed") else { return };
    let dir = scratch("view_depth_pick");
    let rig = write_rig(&dir, PLAIN_ROD);
    // Orbit to look down the rod from beyond its end (yaw π/2, pitch near 0) and zoom far out:
    // the three handles' gizmos fall within a few pixels of each other, the end's (t = 1) in
    // front, the start's (t = 0) at the back.
    let (code, log, err) = scripted(&how, &dir, ROD, &rig, r#"{"events":[{"quit":true}]}"#, "");
    assert_eq!(code, 0, "{err}");
    let opened = camera_of(&log.iter().find(|v| v.get("window").is_some()).unwrap()["camera"]);
    let (dx, dy) = ((opened.yaw - std::f64::consts::FRAC_PI_2) / 0.008, (0.02 - opened.pitch) / 0.008);
    let turn = format!(
        r#"{{ "mouse": {{ "action": "press", "button": "right", "at": [350, 350] }} }},
      {{ "mouse": {{ "action": "move", "at": [{}, {}] }} }},
      {{ "mouse": {{ "action": "release", "button": "right", "at": [{}, {}] }} }},
      {{ "mouse": {{ "action": "wheel", "lines": -20, "at": [350, 350] }} }}"#,
        350.0 + dx,
        350.0 + dy,
        350.0 + dx,
        350.0 + dy
    );
    let (code, log, err) = scripted(
        &how,
        &dir,
        ROD,
        &rig,
        &format!(r#"{{"events":[{turn}, {{"screenshot":"turned.png"}}, {{"quit":true}}]}}"#),
        "",
    );
    assert_eq!(code, 0, "{err}");
    let camera = camera_of(&log.iter().find(|v| v.get("screenshot").is_some()).unwrap()["camera"]);
    assert!((camera.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{}", camera.yaw);
    let pixel = |t: f64| camera.project(lcf(&rig, t).origin).unwrap();
    let (back, front) = (pixel(0.0), pixel(1.0));
    let apart = (back.0 - front.0).hypot(back.1 - front.1);
    assert!(apart < 5.0, "the end handles are {apart} px apart on screen");
    // Press on the back handle's own origin pixel and drag: the front handle is the one moved.
    let script = format!(
        r#"{{"events":[{turn},
      {{ "mouse": {{ "action": "press", "button": "left", "at": [{bx}, {by}] }} }},
      {{ "mouse": {{ "action": "move", "at": [{mx}, {by}] }} }}, {{ "wait_frames": 1 }},
      {{ "mouse": {{ "action": "release", "button": "left", "at": [{mx}, {by}] }} }},
      {{ "save_rig": "picked.json" }}, {{ "quit": true }} ]}}"#,
        bx = back.0,
        by = back.1,
        mx = back.0 + 40.0
    );
    let (code, _, err) = scripted(&how, &dir, ROD, &rig, &script, "");
    assert_eq!(code, 0, "{err}");
    let moved = |t: f64| {
        let (a, b) = (lcf(&rig, t), lcf(&dir.join("picked.json"), t));
        (a.origin - b.origin).length() + (a.frame.x - b.frame.x).length() + (a.frame.z - b.frame.z).length()
    };
    assert!(moved(0.0) < 1e-9, "the back handle was grabbed (its LCF changed by {})", moved(0.0));
    assert!(moved(1.0) > 1e-3, "the front handle did not move ({})", moved(1.0));
}
