//! Reliability, round two: all-or-nothing outputs, one fallback in every command, pictures on
//! any backend with one camera per sequence, blends that cannot be built, mismatched library
//! calls, and a non-finite result that names its path.

use std::path::Path;

use axdeform::{mesh, shapes};

use crate::cli::run;
use crate::common::{gpu, scratch};

const ROD: &str = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
  "pose":{"control_points":[[0,0,0],[1,0.5,0],[2,0.5,0],[3,0,0]]}}]}"#;

/// A rod swimming sideways: its pose moves 6 units along +Z over one second.
const DRIFT: &str = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}],
  "animation":{"fps":4,"keyframes":[
    {"time":0,"curves":{"rod":{"pose":{"control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}}}},
    {"time":1,"curves":{"rod":{"pose":{"control_points":[[0,0,6],[1,0,6],[2,0,6],[3,0,6]]}}}}]}}"#;

fn setup(name: &str, rig: &str) -> std::path::PathBuf {
    let dir = scratch(name);
    mesh::write_mesh(&dir.join("rod.obj"), &shapes::tube(0.0, 3.0, 0.2, 24, 8), None).unwrap();
    std::fs::write(dir.join("rig.json"), rig).unwrap();
    dir
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| d.map(|e| e.unwrap().file_name().into_string().unwrap()).collect())
        .unwrap_or_default();
    names.sort();
    names
}

#[test]
fn a_failed_deform_writes_none_of_its_outputs() {
    let dir = setup("rel_all_or_nothing", ROD);
    let (mesh_in, rig) = (s(&dir.join("rod.obj")), s(&dir.join("rig.json")));
    let out = dir.join("m.ply");
    let report = dir.join("bad/dir/r.json");
    let mut args = vec!["deform", "--mesh", &mesh_in, "--rig", &rig, "--out", out.to_str().unwrap()];
    args.extend(["--report", report.to_str().unwrap(), "--backend", "cpu"]);
    let png = dir.join("p.png");
    let with_picture = gpu("a_failed_deform_writes_none_of_its_outputs").is_some();
    if with_picture {
        args.extend(["--png", png.to_str().unwrap()]);
    }
    let (code, err) = run(&args);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad/dir/r.json"), "names the output that failed: {err}");
    assert_eq!(files_in(&dir), vec!["rig.json", "rod.obj"], "no mesh, picture or temporary left");
    // The same run with a writable report writes all three.
    let report = dir.join("r.json");
    let n = args.len();
    let at = args.iter().position(|a| *a == "--report").unwrap() + 1;
    let report_arg = s(&report);
    args[at] = &report_arg;
    let (code, err) = run(&args[..n]);
    assert_eq!(code, 0, "{err}");
    assert!(out.exists() && report.exists() && (png.exists() || !with_picture));
}

#[test]
#[cfg_attr(not(feature = "fault-injection"), ignore = "the fault hook: cargo test --features fault-injection")]
fn every_command_falls_back_to_the_cpu_when_the_gpu_dies_mid_run() {
    let Some(ctx) = gpu("every_command_falls_back_to_the_cpu_when_the_gpu_dies_mid_run") else {
        return;
    };
    // `auto` told to take the test's adapter (it passes a software one over otherwise).
    let axdeform = || crate::cli::axdeform_auto_on(ctx);
    let dir = setup("rel_fallback", DRIFT);
    let (mesh_in, rig) = (s(&dir.join("rod.obj")), s(&dir.join("rig.json")));
    // animate: the device is lost at its third frame.
    let frames = dir.join("frames");
    let animate = ["animate", "--mesh", &mesh_in, "--rig", &rig, "--out-dir", frames.to_str().unwrap()];
    let o = axdeform().env("AXDEFORM_TEST_LOSE_DEVICE", "3").args(animate).args(["--backend", "gpu"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "gpu: the failure is the answer: {err}");
    assert!(!frames.exists(), "gpu: no frame, and no folder, left behind: {:?}", files_in(&frames));
    let o =
        axdeform().env("AXDEFORM_TEST_LOSE_DEVICE", "3").args(animate).args(["--backend", "auto"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "auto: {err}");
    assert!(err.contains("GPU failed") && err.contains("using the fast CPU backend (cpu-fast)"), "{err}");
    assert_eq!(files_in(&frames).len(), 5, "every frame, from the CPU path: {:?}", files_in(&frames));
    // bench: lost at its second pose; under auto the JSON is the CPU path's, and says why.
    let o = axdeform()
        .env("AXDEFORM_TEST_LOSE_DEVICE", "2")
        .args(["bench", "--vertices", "4096", "--frames", "3", "--json", "--backend", "auto"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["backend"], "cpu-fast");
    assert!(report["notes"].as_array().unwrap().iter().any(|n| n.as_str().unwrap().contains("GPU failed")), "{report}");
    let o = axdeform()
        .env("AXDEFORM_TEST_LOSE_DEVICE", "2")
        .args(["bench", "--vertices", "4096", "--frames", "3", "--json", "--backend", "gpu"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    // demo: lost at its first pose; every scene is still written, from the CPU path.
    let out = dir.join("demo");
    let o = axdeform()
        .env("AXDEFORM_TEST_LOSE_DEVICE", "1")
        .args(["demo", "--out", out.to_str().unwrap(), "--backend", "auto"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let scenes = axdeform::commands::demo::scenes().len();
    assert_eq!(files_in(&out).iter().filter(|f| f.ends_with(".ply")).count(), scenes, "{err}");
    let first: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("s_ribbon.json")).unwrap()).unwrap();
    assert_eq!(first["backend"], "cpu-fast", "{first}");
}

/// Centroid (x, y) of the pixels that are not background.
fn drawn_centroid(png: &Path) -> (f64, f64) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(png).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for (i, p) in buf[..info.buffer_size()].chunks(4).enumerate() {
        if p[0] < 240 || p[1] < 240 || p[2] < 240 {
            sx += (i % info.width as usize) as f64;
            sy += (i / info.width as usize) as f64;
            n += 1.0;
        }
    }
    (sx / n, sy / n)
}

#[test]
fn animate_pictures_work_on_the_cpu_backend_and_keep_one_camera() {
    if gpu("animate_pictures_work_on_the_cpu_backend_and_keep_one_camera").is_none() {
        return;
    }
    let dir = setup("rel_animate_png", DRIFT);
    let frames = dir.join("frames");
    let (code, err) = run(&[
        "animate",
        "--mesh",
        &s(&dir.join("rod.obj")),
        "--rig",
        &s(&dir.join("rig.json")),
        "--out-dir",
        &s(&frames),
        "--backend",
        "cpu",
        "--png",
    ]);
    assert_eq!(code, 0, "the CPU path poses, the render pipeline draws: {err}");
    let (a, b) = (drawn_centroid(&frames.join("frame_0000.png")), drawn_centroid(&frames.join("frame_0004.png")));
    // Framed on itself, each picture would centre the rod; one camera shows it moving.
    let moved = ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
    assert!(moved > 100.0, "the rod moved {moved:.0} px between the first and last picture");
}

#[test]
fn blends_that_cannot_be_built_are_errors_naming_the_keyframe() {
    let base = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
      "twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":0}]}}],"animation":{"keyframes":[KEYS]}}"#;
    let parse = |keys: &str| axdeform::rig::parse_rig(Path::new("rig.json"), &base.replace("KEYS", keys));
    let e = parse(r#"{"time":0,"curves":{"rod":{"pose":{"through_points":[[0,0,0],[1,1,0],[2,0,0],[3,0,0]]}}}}"#)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("animation.keyframes[0].curves.rod.pose.through_points: the keyframe gives through_points but the curve's pose is control_points"),
        "{e}"
    );
    let e = parse(r#"{"time":0,"curves":{"rod":{"twist":{"keys":[{"t":0,"degrees":0},{"t":0.5,"degrees":90}]}}}}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("animation.keyframes[0].curves.rod.twist: keyframe twist keys at t = [0.0, 0.5] but the curve's own twist keys are at t = [0.0, 1.0]"), "{e}");
    // Two valid poses whose half-way blend has every point in one place.
    let mirrored = r#"{"time":0,"curves":{"rod":{"pose":{"control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}}}},
                      {"time":1,"curves":{"rod":{"pose":{"control_points":[[3,0,0],[2,0,0],[1,0,0],[0,0,0]]}}}}"#;
    let rig = parse(mirrored).unwrap();
    let e = rig.at_time(0.5).unwrap_err().to_string();
    assert!(e.contains("curves[0].pose: curve `rod`: the blend of keyframes 0 and 1 at time 0.5 is no curve"), "{e}");
    let dir = setup("rel_blend", &base.replace("KEYS", mirrored).replace(r#""keyframes""#, r#""fps":4,"keyframes""#));
    let frames = dir.join("frames");
    let (code, err) = run(&[
        "animate",
        "--mesh",
        &s(&dir.join("rod.obj")),
        "--rig",
        &s(&dir.join("rig.json")),
        "--out-dir",
        &s(&frames),
        "--backend",
        "cpu",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("rig.json: curves[0].pose (animation frame 2, time 0.500 s)"), "{err}");
    assert!(files_in(&frames).is_empty(), "no frame written: {:?}", files_in(&frames));
}

#[test]
fn mismatched_engine_calls_are_errors_not_panics() {
    let Some(ctx) = gpu("mismatched_engine_calls_are_errors_not_panics") else { return };
    // With an influence zone the deform pass blends towards the rest positions: too few is refused.
    let zoned = crate::common::rig(&ROD.replace(r#""pose""#, r#""influence":{"r_min":0.1,"r_max":0.3},"pose""#));
    let mesh = shapes::tube(0.0, 3.0, 0.2, 24, 8);
    let scene = axdeform::BoundScene::bind(zoned.clone(), mesh.positions.clone()).unwrap();
    assert!(scene.bindings.iter().any(|b| b.weight < 1.0));
    let short = &scene.rest_positions[..10];
    let e = axdeform::gpu::GpuEngine::from_parts(ctx, &zoned, &scene.bindings, short).err().expect("refused");
    assert!(e.to_string().contains("10 rest positions for"), "{e}");
    let rig = crate::common::rig(ROD);
    let scene = axdeform::BoundScene::bind(rig.clone(), mesh.positions.clone()).unwrap();
    let mut engine = axdeform::gpu::GpuEngine::from_parts(ctx, &rig, &scene.bindings, &scene.rest_positions).unwrap();
    // A pose of another rig: more curves than the engine's bindings know, or another sample count.
    let two = crate::common::rig(
        &ROD.replace(r#"}]}"#, r#"},{"name":"b","control_points":[[0,1,0],[1,1,0],[2,1,0],[3,1,0]]}]}"#),
    );
    let posed = axdeform::pose::hierarchy::resolve(&two, &axdeform::pose::hierarchy::rest_tables(&two)).unwrap();
    let e = engine.pose(&posed).unwrap_err().to_string();
    assert!(e.contains("GpuEngine::upload_pose: a pose of 2 curves for an engine of 1"), "{e}");
    let fewer = crate::common::rig(&ROD.replace(r#"{"version":1,"#, r#"{"version":1,"samples_per_curve":64,"#));
    let posed = axdeform::pose::hierarchy::resolve(&fewer, &axdeform::pose::hierarchy::rest_tables(&fewer)).unwrap();
    let e = engine.pose(&posed).unwrap_err().to_string();
    assert!(e.contains("the pose has 64 samples a curve; the engine was built for 1024"), "{e}");
    // The engine still works after refusing.
    engine.pose(&axdeform::pose::hierarchy::resolve(&rig, &scene.rest_tables).unwrap()).unwrap();
}

#[test]
fn a_non_finite_result_names_the_path_that_computed_it() {
    // A scale of 1e308 on a thick tube overflows f64: not bad input the parser can see, and not
    // the GPU's fault on the CPU path.
    let dir = scratch("rel_non_finite");
    mesh::write_mesh(&dir.join("rod.obj"), &shapes::tube(0.0, 3.0, 3.0, 8, 8), None).unwrap();
    std::fs::write(
        dir.join("rig.json"),
        r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],"scale":{"keys":[{"t":0.5,"value":1e308}]}}]}"#,
    )
    .unwrap();
    let out = dir.join("out.ply");
    let (code, err) = crate::cli::deform_cpu(&dir.join("rod.obj"), &dir.join("rig.json"), &out, &[]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("is not finite (cpu path)") && !err.contains("GPU"), "{err}");
    assert!(!out.exists());
}
