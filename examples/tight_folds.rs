//! Detection on the tight-fold tubes (`scenes::tight_folds`) against the exact oracle, on the
//! f64 reference: flagged, truth, precision and recall per scene (with `FP=1`, which vertices
//! are false positives or missed). Run: `cargo run --release --example tight_folds [filter]`.
//! With `--png DIR`: the README's picture of a tight S (`DIR/tight_s.png`: the tube whole, and
//! cut open along its bend plane, and its first turn cut open close up; red where flagged,
//! orange where folded and neither crossing nor inside).

use axdeform::BoundScene;
use axdeform::detect::{Detector, oracle};
use axdeform::rig::parse_rig;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().is_some_and(|a| a == "--png") {
        picture(std::path::Path::new(args.get(1).map_or("docs", String::as_str)));
        return;
    }
    let filter = args.first().cloned().unwrap_or_default();
    for s in axdeform::scenes::tight_folds().into_iter().filter(|s| s.label.contains(&filter)) {
        let rig = parse_rig(std::path::Path::new("tight.json"), &s.scene.rig_json).unwrap();
        let scene = BoundScene::bind(rig, s.scene.mesh.positions.clone()).unwrap();
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let posed = scene.deform_cpu(&tables);
        let detector = Detector::of_scene(&scene, &s.scene.mesh.triangles).unwrap();
        let clock = std::time::Instant::now();
        let found = scene.detect_cpu(&detector, &tables, &posed, None);
        let ms = clock.elapsed().as_secs_f64() * 1e3;
        let truth = oracle::truth(&posed, &s.scene.mesh.triangles);
        let (precision, recall) = oracle::score(&found.flagged, &truth.vertices);
        let false_pos: Vec<u32> =
            found.flagged.iter().copied().filter(|v| truth.vertices.binary_search(v).is_err()).collect();
        let fold_fp = false_pos.iter().filter(|v| found.folds.binary_search(v).is_ok()).count();
        if std::env::var("FP").is_ok() {
            let segs = 64;
            let rings: Vec<String> = false_pos.iter().map(|v| format!("{}:{}", v / segs, v % segs)).collect();
            println!("false positives (ring:segment): {}", rings.join(" "));
            let fn_: Vec<u32> =
                truth.vertices.iter().copied().filter(|v| found.flagged.binary_search(v).is_err()).collect();
            println!("missed: {fn_:?}");
        }
        println!(
            "{:<36} {:>6} v  flagged {:>5} truth {:>5} (pairs {:>5}, inside {:>5})  P {:.3} R {:.3}  fp {:>4} (folds {:>4})  folds {:>5} overlaps {:>5}  {:.0} ms",
            s.label,
            posed.len(),
            found.flagged.len(),
            truth.vertices.len(),
            truth.crossing_pairs,
            truth.inside,
            precision,
            recall,
            false_pos.len(),
            fold_fp,
            found.folds.len(),
            found.overlaps.len(),
            ms
        );
    }
}

/// The tight S (turns 0.6 r, rings 0.1 r apart), posed, coloured by detection, shown whole and
/// with the half of the tube on the camera's side of its bend plane taken away.
fn picture(dir: &std::path::Path) {
    use axdeform::glam::DVec3;
    use axdeform::mesh::Mesh;
    use axdeform::render::{Line, Shot};
    let s = axdeform::scenes::tight_folds()
        .into_iter()
        .find(|s| s.label == "s 0.6r 0.10r rotation_minimizing")
        .expect("the tight S");
    let rig = parse_rig(std::path::Path::new("tight.json"), &s.scene.rig_json).unwrap();
    let rest = s.scene.mesh.positions.clone();
    let scene = BoundScene::bind(rig, rest.clone()).unwrap();
    let (_, tables) = scene.pose(&scene.rig).unwrap();
    let posed = scene.deform_cpu(&tables);
    let detector = Detector::of_scene(&scene, &s.scene.mesh.triangles).unwrap();
    let found = scene.detect_cpu(&detector, &tables, &posed, None);
    let colors = found.colors(posed.len());
    // The S is drawn in its bend plane (XZ) turned to face the camera (XY).
    let turn = |p: DVec3| DVec3::new(p.x, p.z, -p.y);
    let shown: Vec<DVec3> = posed.iter().map(|&p| turn(p)).collect();
    let whole = Mesh { positions: shown.clone(), triangles: s.scene.mesh.triangles.clone() };
    // Cut open: the faces whose corners all lie on the camera's side (rest y < 0) taken away.
    let cut = Mesh {
        positions: shown,
        triangles: s
            .scene
            .mesh
            .triangles
            .iter()
            .copied()
            .filter(|t| t.iter().any(|&i| rest[i as usize].y >= -1e-9))
            .collect(),
    };
    let lines: Vec<Line> = Vec::new();
    let shots = [whole, cut].map(|posed| Shot { posed, colors: Some(colors.clone()), lines: lines.clone() });
    let ctx = axdeform::gpu::GpuContext::new().expect("a GPU adapter draws the picture (lavapipe works)");
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("tight_s.png");
    // Whole and cut open at one scale; then the first turn, cut open, close up.
    let (w, h, whole_rgba) = axdeform::render::tiles_rgba(&ctx, &[shots.iter().collect()], 440, 400, None).unwrap();
    let leg = 0.5 * (1.2 - 0.3 - std::f64::consts::PI * 0.06);
    let turn_centre = turn(DVec3::new(leg, 0.0, 0.06));
    let near = Some((turn_centre - DVec3::splat(0.13), turn_centre + DVec3::splat(0.13)));
    let (cw, _, close) = axdeform::render::tiles_rgba(&ctx, &[vec![&shots[1]]], 440, 400, near).unwrap();
    let mut rgba = vec![255u8; ((w + cw) * h * 4) as usize];
    for y in 0..h as usize {
        let row = |width: u32| y * width as usize * 4;
        let out = row(w + cw);
        rgba[out..out + w as usize * 4].copy_from_slice(&whole_rgba[row(w)..row(w) + w as usize * 4]);
        rgba[out + w as usize * 4..out + (w + cw) as usize * 4]
            .copy_from_slice(&close[row(cw)..row(cw) + cw as usize * 4]);
    }
    axdeform::render::encode_png(std::io::BufWriter::new(std::fs::File::create(&path).unwrap()), w + cw, h, &rgba)
        .unwrap();
    let truth = oracle::truth(&posed, &s.scene.mesh.triangles);
    let (precision, recall) = oracle::score(&found.flagged, &truth.vertices);
    println!(
        "{}: {} vertices, flagged {} (crossing-face corners and inside), folds {} ({} of them neither), oracle {} (precision {precision:.3}, recall {recall:.3})",
        path.display(),
        posed.len(),
        found.flagged.len(),
        found.folds.len(),
        found.folds.iter().filter(|v| found.flagged.binary_search(v).is_err()).count(),
        truth.vertices.len()
    );
}
