//! `axdeform demo` runs on embedded scenes and writes every mesh and report.

use crate::cli::run;
use crate::common::scratch;

#[test]
fn demo_writes_every_scene() {
    let dir = scratch("demo");
    let (code, err) = run(&["demo", "--out", &dir.display().to_string(), "--backend", "cpu"]);
    assert_eq!(code, 0, "{err}");
    for s in axdeform::commands::demo::scenes() {
        let mesh = axdeform::mesh::read_mesh(&dir.join(format!("{}.ply", s.name))).unwrap();
        assert_eq!(mesh.positions.len(), s.mesh.positions.len(), "{}", s.name);
        assert_eq!(mesh.triangles, s.mesh.triangles, "{}", s.name);
        // The pose moved the mesh (every scene deforms something) and kept it finite.
        let moved = crate::common::max_distance(&mesh.positions, &s.mesh.positions);
        assert!(moved > 0.05 && mesh.positions.iter().all(|p| p.is_finite()), "{}: moved {moved}", s.name);
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(format!("{}.json", s.name))).unwrap()).unwrap();
        assert_eq!(report["vertices"], s.mesh.positions.len());
    }
}

/// Share of an RGBA picture's pixels that are not background.
pub fn coverage(path: &std::path::Path) -> f64 {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (800, 600));
    let px = &buf[..info.buffer_size()];
    let bg = axdeform::render::BACKGROUND;
    let covered = px.chunks(4).filter(|p| (0..3).any(|c| (p[c] as i32 - bg[c] as i32).abs() > 8)).count();
    covered as f64 / (px.len() / 4) as f64
}

#[test]
fn demo_pictures_show_the_mesh() {
    if crate::common::gpu("demo_pictures_show_the_mesh").is_none() {
        return;
    }
    let dir = scratch("demo_png");
    let (code, err) = run(&["demo", "--out", &dir.display().to_string(), "--backend", "auto"]);
    assert_eq!(code, 0, "{err}");
    for s in axdeform::commands::demo::scenes() {
        let share = coverage(&dir.join(format!("{}.png", s.name)));
        // Framed: the mesh neither vanishes nor overflows the picture.
        assert!((0.03..0.9).contains(&share), "{}: the mesh covers {:.1}% of the picture", s.name, share * 100.0);
    }
}

#[test]
fn render_and_deform_write_pictures() {
    if crate::common::gpu("render_and_deform_write_pictures").is_none() {
        return;
    }
    let dir = scratch("render_png");
    let mesh = dir.join("tube.obj");
    axdeform::mesh::write_mesh(&mesh, &axdeform::shapes::tube(0.0, 3.0, 0.3, 20, 12), None).unwrap();
    let png = dir.join("tube.png");
    let (code, err) = run(&["render", "--mesh", &mesh.display().to_string(), "--png", &png.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    assert!(coverage(&png) > 0.03);
    let (code, err) =
        run(&["render", "--mesh", &mesh.display().to_string(), "--png", &dir.join("x.jpg").display().to_string()]);
    assert_eq!(code, 2, "{err}");
    std::fs::write(dir.join("rig.json"), r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],"pose":{"control_points":[[0,0,0],[1,1,0],[2,1,0],[3,0,0]]}}]}"#).unwrap();
    let posed_png = dir.join("posed.png");
    let (code, err) = run(&[
        "deform",
        "--mesh",
        &mesh.display().to_string(),
        "--rig",
        &dir.join("rig.json").display().to_string(),
        "--out",
        &dir.join("posed.obj").display().to_string(),
        "--backend",
        "cpu",
        "--png",
        &posed_png.display().to_string(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(coverage(&posed_png) > 0.03);
}

#[test]
fn examples_deform_and_the_fish_swims() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let dir = scratch("examples");
    let out = dir.join("rod.ply");
    let (code, err) = run(&[
        "deform",
        "--mesh",
        &root.join("rod/rod.obj").display().to_string(),
        "--rig",
        &root.join("rod/twist.json").display().to_string(),
        "--out",
        &out.display().to_string(),
        "--backend",
        "cpu",
    ]);
    assert_eq!(code, 0, "{err}");
    let frames = dir.join("swim");
    let (code, err) = run(&[
        "animate",
        "--mesh",
        &root.join("fish/fish.obj").display().to_string(),
        "--rig",
        &root.join("fish/swim.json").display().to_string(),
        "--out-dir",
        &frames.display().to_string(),
        "--backend",
        "cpu",
    ]);
    assert_eq!(code, 0, "{err}");
    // 1 s at 24 fps, both ends included.
    assert_eq!(axdeform::commands::animate::frame_count(1.0, 24.0), 25);
    let written: Vec<_> = std::fs::read_dir(&frames).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(written.len(), 25, "{written:?}");
    let first = axdeform::mesh::read_mesh(&axdeform::commands::animate::frame_path(&frames, 0)).unwrap();
    let middle = axdeform::mesh::read_mesh(&axdeform::commands::animate::frame_path(&frames, 12)).unwrap();
    let last = axdeform::mesh::read_mesh(&axdeform::commands::animate::frame_path(&frames, 24)).unwrap();
    // The tail swings to the other side at t = 0.5 s and back at 1 s.
    assert!(crate::common::max_distance(&first.positions, &middle.positions) > 1.0);
    assert!(crate::common::max_distance(&first.positions, &last.positions) < 1e-9);
    // A rig without animation is refused, naming the place.
    let (code, err) = run(&[
        "animate",
        "--mesh",
        &root.join("rod/rod.obj").display().to_string(),
        "--rig",
        &root.join("rod/twist.json").display().to_string(),
        "--out-dir",
        &dir.join("none").display().to_string(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("twist.json: animation: the rig has no animation to play"), "{err}");
}

#[test]
fn the_s_rod_folds_and_the_thesis_deformations_do_not() {
    let dir = scratch("demo_folds");
    let rows = axdeform::commands::demo::run(&dir, axdeform::commands::Backend::Cpu).unwrap();
    for r in &rows {
        if r.name == "s_rod_fold" {
            assert!(r.folds > 50, "the S-rod's inner sides fold: {}", r.folds);
        } else {
            assert_eq!(r.folds, 0, "{} should not fold", r.name);
        }
    }
    assert!(axdeform::commands::demo::table(&rows).contains("s_rod_fold"));
}
