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

/// The decoded RGBA pixels of an 800×600 picture.
fn pixels(path: &std::path::Path) -> Vec<[u8; 4]> {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (800, 600));
    buf[..info.buffer_size()].chunks(4).map(|p| [p[0], p[1], p[2], p[3]]).collect()
}

/// Share of an RGBA picture's pixels that are not background.
pub fn coverage(path: &std::path::Path) -> f64 {
    let px = pixels(path);
    let bg = axdeform::render::BACKGROUND;
    let covered = px.iter().filter(|p| (0..3).any(|c| (p[c] as i32 - bg[c] as i32).abs() > 8)).count();
    covered as f64 / px.len() as f64
}

/// Pixels that are the flagged red, however shaded (orange folds, the magenta lx axis and the
/// grey surface are not).
fn red_pixels(path: &std::path::Path) -> usize {
    pixels(path)
        .iter()
        .filter(|p| {
            let (r, g, b) = (p[0] as f64, p[1] as f64, p[2] as f64);
            r > 90.0 && r > 2.5 * g && r > 2.5 * b
        })
        .count()
}

#[test]
fn demo_pictures_show_the_mesh_and_flagged_regions_red() {
    if crate::common::gpu("demo_pictures_show_the_mesh_and_flagged_regions_red").is_none() {
        return;
    }
    let dir = scratch("demo_png");
    let (code, err) = run(&["demo", "--out", &dir.display().to_string(), "--backend", "auto"]);
    assert_eq!(code, 0, "{err}");
    for s in axdeform::commands::demo::scenes() {
        let png = dir.join(format!("{}.png", s.name));
        let share = coverage(&png);
        // Framed: the mesh neither vanishes nor overflows the picture.
        assert!((0.03..0.9).contains(&share), "{}: the mesh covers {:.1}% of the picture", s.name, share * 100.0);
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(format!("{}.json", s.name))).unwrap()).unwrap();
        let flagged = report["detection"]["flagged_vertices"].as_array().unwrap().len();
        let red = red_pixels(&png);
        if flagged > 0 {
            // Red where detection flagged: at least a pixel per few flagged vertices is visible.
            assert!(red * 20 > flagged, "{}: {flagged} flagged vertices but {red} red pixels", s.name);
        } else {
            assert_eq!(red, 0, "{}: nothing flagged but {red} red pixels", s.name);
        }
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
fn demo_flags_the_intersecting_scenes_and_only_them() {
    let dir = scratch("demo_flags");
    let rows = axdeform::commands::demo::run(&dir, axdeform::commands::Backend::Cpu).unwrap();
    let scenes = axdeform::commands::demo::scenes();
    assert_eq!(rows.len(), scenes.len());
    for (r, s) in rows.iter().zip(&scenes) {
        if r.name == "octopus" {
            // Its arms are pushed into its head at rest: those crossings are the rest's and are
            // reported apart; the pose slides an arm root through the head wall a little.
            let report: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(dir.join("octopus.json")).unwrap()).unwrap();
            assert!(report["detection"]["rest_crossing_faces"].as_u64().unwrap() > 100, "{}", report["detection"]);
            assert!(r.flagged.unwrap() < 50, "the octopus flags {:?} beyond its rest contacts", r.flagged);
        } else if s.intersecting {
            assert!(r.flagged.unwrap() > 50, "{} runs into itself: {:?} flagged", r.name, r.flagged);
        } else {
            assert_eq!((r.flagged, r.folds), (Some(0), 0), "{} should be clean", r.name);
        }
    }
    let fold = rows.iter().find(|r| r.name == "s_rod_fold").unwrap();
    assert!(fold.folds > 50, "the S-rod's inner sides fold: {}", fold.folds);
    assert!(axdeform::commands::demo::table(&rows).contains("s_rod_fold"));
}
