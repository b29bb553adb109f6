//! The web page (`web/`, docs/web.md) in headless Chromium on its WebGPU (SwiftShader), judged
//! against the native engine: the page is built (`bash web/build.sh`), served on 127.0.0.1 and
//! driven once by `web/test/page.mjs` (puppeteer-core, real mouse events); each test below
//! reads its part of that one session. Without Chromium, node or `npm ci --prefix web` the tests
//! skip loudly, and fail under `AXDEFORM_REQUIRE_GPU=1` like the other GPU tests.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;

use axdeform::detect::Detector;
use axdeform::mesh::Mesh;
use axdeform::scene::BoundScene;
use glam::DVec3;
use serde_json::{Value, json};

use crate::common::{rig, scratch};
use crate::view::has;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// The page's size: the canvas is this less the 300-pixel side panel, as the viewer's 3D view
/// is its window less its panel (tests/view.rs opens 1000 × 700), so both frame the same view.
const PAGE: (u32, u32) = (1000, 700);
/// The scenes the page embeds, in the order the session shows them.
const SCENES: [&str; 4] = ["fish", "bar_handles", "octopus", "u_rod_tight"];
/// The drag: handle 1 of the bar's curve, by its origin, this many pixels.
const DRAG: (f64, f64) = (60.0, -40.0);
/// A mesh file with a bad line (a vertex with two coordinates), for the error rows.
const BAD_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1\nf 1 2 3\n";
/// A good triangle and a rig cut short, for the bad rig's row.
const TRIANGLE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
const CUT_RIG: &str = "{\"version\": 1, \"curves\": [{\"name\": \"c\",\n \"control_points\": [[0,0,0],[1,0,0]";
/// Where each part of the session is in its steps (after one step per scene).
const BAD_MESH: usize = SCENES.len();
const BAD_RIG: usize = SCENES.len() + 1;
const FISH_AGAIN: usize = SCENES.len() + 2;
const DRAGGED: usize = SCENES.len() + 4;
const SHOT: usize = SCENES.len() + 5;
const GLB_IN: usize = SCENES.len() + 6;
const GLB_OUT: usize = SCENES.len() + 7;
const DROP_ONE: usize = SCENES.len() + 8;
const DROP_PAIR: usize = SCENES.len() + 9;
/// The rod of `examples/rod` and its handles, the mesh written as a GLB for the page to open.
const ROD: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/rod/rod.obj");
const ROD_HANDLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/rod/handles.json");

fn require_gpu() -> bool {
    std::env::var("AXDEFORM_REQUIRE_GPU").is_ok_and(|v| v == "1")
}

fn skip(test: &str, why: &str) -> Option<&'static Value> {
    if require_gpu() {
        panic!("{test}: AXDEFORM_REQUIRE_GPU=1 but {why}");
    }
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "SKIPPED {test}: {why}; AXDEFORM_REQUIRE_GPU=1 makes this a failure");
    None
}

/// The page's server on a free port of 127.0.0.1, killed when dropped.
struct Server(Child, u16);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn serve(dist: &Path) -> Server {
    let port = TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let child = Command::new("python3")
        .args(["-m", "http.server", &port.to_string(), "--bind", "127.0.0.1", "--directory"])
        .arg(dist)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("python3 serves the page");
    for _ in 0..100 {
        if std::net::TcpStream::connect(("127.0.0.1", port)).is_ok() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    Server(child, port)
}

/// What the session needs beside the page: the files of the bad-file rows (bad mesh, good rig;
/// good mesh, bad rig).
fn fixtures(dir: &Path) -> [PathBuf; 5] {
    let files = [
        dir.join("bad.obj"),
        dir.join("rig.json"),
        dir.join("triangle.obj"),
        dir.join("cut.json"),
        dir.join("rod.glb"),
    ];
    axdeform::mesh::write_mesh(&files[4], &axdeform::mesh::read_mesh(Path::new(ROD)).unwrap(), None).unwrap();
    std::fs::write(&files[0], BAD_OBJ).unwrap();
    std::fs::write(&files[1], scene("bar_handles").rig_json).unwrap();
    std::fs::write(&files[2], TRIANGLE_OBJ).unwrap();
    std::fs::write(&files[3], CUT_RIG).unwrap();
    files
}

/// The one browser session every test here reads (None: skipped, said why).
fn session(test: &str) -> Option<&'static Value> {
    static SESSION: OnceLock<Result<Value, String>> = OnceLock::new();
    // web/build.sh gets the wasm target and wasm-bindgen-cli itself where they are missing.
    let missing = ["chromium", "node", "python3", "cargo"].into_iter().find(|p| !has(p));
    if let Some(p) = missing {
        return skip(test, &format!("{p} is missing (.ci/run installs what the web tests need)"));
    }
    if !Path::new(ROOT).join("web/node_modules/puppeteer-core").is_dir() {
        return skip(test, "web/node_modules lacks puppeteer-core (npm ci --prefix web)");
    }
    let result = SESSION.get_or_init(|| {
        let build = Command::new("bash").arg(Path::new(ROOT).join("web/build.sh")).output().unwrap();
        if !build.status.success() {
            return Err(format!("web/build.sh failed:\n{}", String::from_utf8_lossy(&build.stderr)));
        }
        let dir = scratch("web_session");
        let [bad, rig_file, triangle, cut, glb] = fixtures(&dir);
        let server = serve(&Path::new(ROOT).join("web/dist"));
        let mut steps: Vec<Value> =
            SCENES.iter().map(|s| json!({"scene": s, "flagged": *s == "u_rod_tight"})).collect();
        steps.push(json!({"load": {"mesh": bad, "format": "obj", "rig": rig_file}}));
        steps.push(json!({"load": {"mesh": triangle, "format": "obj", "rig": cut}}));
        steps.push(json!({"scene": "fish"}));
        steps.push(json!({"scene": "bar_handles"}));
        steps.push(json!({"drag": {"curve": 0, "handle": 1, "part": "origin", "by": [DRAG.0, DRAG.1], "steps": 10}}));
        steps.push(json!({"screenshot": dir.join("page.png")}));
        steps.push(json!({"load": {"mesh": glb, "format": "glb", "rig": ROD_HANDLES}}));
        steps.push(json!({"glb": true}));
        steps.push(json!({"drop": [{"name": "triangle.obj", "text": TRIANGLE_OBJ}]}));
        let triangle_rig = r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[0.3,0,0],[0.6,0,0],[1,0,0]]}]}"#;
        steps.push(json!({"drop": [{"name": "tri.json", "text": triangle_rig}, {"name": "tri.obj", "text": TRIANGLE_OBJ}]}));
        let plan = json!({"url": format!("http://127.0.0.1:{}/", server.1), "width": PAGE.0, "height": PAGE.1, "steps": steps});
        let (plan_file, result_file) = (dir.join("plan.json"), dir.join("result.json"));
        std::fs::write(&plan_file, plan.to_string()).unwrap();
        let out = Command::new("timeout")
            .args(["600", "node"])
            .arg(Path::new(ROOT).join("web/test/page.mjs"))
            .args([&plan_file, &result_file])
            .output()
            .unwrap();
        drop(server);
        if !out.status.success() {
            return Err(format!("the page's driver failed:\n{}", String::from_utf8_lossy(&out.stderr)));
        }
        let mut result: Value = serde_json::from_str(&std::fs::read_to_string(&result_file).unwrap()).unwrap();
        result["dir"] = json!(dir);
        match result["error"].as_str() {
            Some(e) => Err(format!("the page failed: {e}\npage log: {}", result["log"])),
            None => Ok(result),
        }
    });
    match result {
        Ok(v) => Some(v),
        Err(e) => panic!("{test}: {e}"),
    }
}

fn scene(name: &str) -> axdeform::scenes::Scene {
    axdeform::scenes::demo_scenes().into_iter().find(|s| s.name == name).unwrap()
}

fn floats(v: &Value) -> Vec<DVec3> {
    let f: Vec<f64> = v.as_array().expect("an array of numbers").iter().map(|x| x.as_f64().unwrap()).collect();
    f.chunks(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect()
}

/// The largest distance between two position lists, over the diagonal of `reference`'s box.
fn relative_gap(page: &[DVec3], reference: &[DVec3]) -> f64 {
    assert_eq!(page.len(), reference.len(), "vertex counts differ");
    let gap = page.iter().zip(reference).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
    gap / axdeform::mesh::bbox_diagonal(reference)
}

fn bound(s: &axdeform::scenes::Scene) -> BoundScene {
    BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone()).unwrap()
}

#[test]
fn the_page_poses_every_embedded_scene_as_the_cpu_reference_does() {
    let Some(r) = session("the_page_poses_every_embedded_scene_as_the_cpu_reference_does") else { return };
    assert!(r["adapter"].as_str().unwrap().contains("BrowserWebGpu"), "not on the browser's WebGPU: {}", r["adapter"]);
    let mut worst = Vec::new();
    for (i, name) in SCENES.iter().enumerate() {
        let s = scene(name);
        let b = bound(&s);
        let (_, tables) = b.pose(&b.rig).unwrap();
        let cpu = b.deform_cpu(&tables);
        let step = &r["steps"][i];
        assert_eq!(step["summary"]["vertices"], json!(s.mesh.positions.len()), "{name}");
        assert_eq!(step["summary"]["faces"], json!(s.mesh.triangles.len()), "{name}");
        let gap = relative_gap(&floats(&step["positions"]), &cpu);
        eprintln!("{name}: page vs CPU reference, largest gap {gap:.2e} of the diagonal");
        worst.push((name, gap));
    }
    let off: Vec<_> = worst.iter().filter(|(_, g)| *g > 1e-5).collect();
    assert!(
        off.is_empty(),
        "the page's positions are off the CPU reference by more than 1e-5 of the diagonal: {off:?}"
    );
}

#[test]
fn the_page_flags_the_tight_u_as_the_native_gpu_path_does() {
    let Some(r) = session("the_page_flags_the_tight_u_as_the_native_gpu_path_does") else { return };
    let Some(ctx) = crate::common::gpu("the_page_flags_the_tight_u_as_the_native_gpu_path_does") else { return };
    let s = scene("u_rod_tight");
    let b = std::sync::Arc::new(bound(&s));
    let detector = std::sync::Arc::new(Detector::of_scene(&b, &s.mesh.triangles).unwrap());
    let posed = axdeform::posing::pose_on(
        axdeform::posing::Backend::Gpu,
        Some(ctx),
        &b,
        &s.mesh.triangles.clone().into(),
        Some(&detector),
        &mut Default::default(),
        &mut Vec::new(),
    )
    .unwrap();
    let native = posed.detection.unwrap().flagged;
    let step = &r["steps"][SCENES.iter().position(|n| *n == "u_rod_tight").unwrap()];
    let page: Vec<u32> = step["flagged"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as u32).collect();
    assert!(!native.is_empty(), "the tight U intersects: the native path flags it");
    assert!(page.windows(2).all(|w| w[0] < w[1]), "flagged() is sorted");
    let only_page: Vec<_> = page.iter().filter(|v| native.binary_search(v).is_err()).collect();
    let only_native: Vec<_> = native.iter().filter(|v| page.binary_search(v).is_err()).collect();
    assert!(
        only_page.is_empty() && only_native.is_empty(),
        "flagged differ: {} on the page, {} native; only the page: {:?}; only native: {:?}",
        page.len(),
        native.len(),
        &only_page[..only_page.len().min(10)],
        &only_native[..only_native.len().min(10)]
    );
}

#[test]
fn a_bad_file_on_the_page_is_one_line_naming_it_and_the_page_still_works() {
    let Some(r) = session("a_bad_file_on_the_page_is_one_line_naming_it_and_the_page_still_works") else { return };
    let last = SCENES[SCENES.len() - 1];
    for (step, starts) in [(BAD_MESH, "mesh.obj: line 3:"), (BAD_RIG, "rig.json: line 2 column")] {
        let load = &r["steps"][step];
        let error = load["outcome"]["error"].as_str().unwrap_or_else(|| panic!("{starts}: not refused: {load}"));
        assert!(!error.contains('\n'), "one line: {error:?}");
        assert!(error.starts_with(starts), "names the file and the place ({starts}): {error:?}");
        assert_eq!(load["outcome"]["shown"].as_str(), Some(error), "the page shows the same line");
        // The scene shown before stays.
        assert!(load["status"].as_str().unwrap().starts_with(last), "{}", load["status"]);
    }
    // And the next one loads and poses.
    let fish = &r["steps"][FISH_AGAIN];
    assert_eq!(floats(&fish["positions"]).len(), scene("fish").mesh.positions.len());
    // A mesh dropped without its rig: one line saying what to drop; a pair dropped opens.
    let one = &r["steps"][DROP_ONE]["outcome"];
    assert_eq!(
        one["shown"].as_str(),
        Some("drop a mesh (.obj, .ply, .glb) and a rig (.json) together: got triangle.obj"),
        "{one}"
    );
    let pair = &r["steps"][DROP_PAIR]["outcome"];
    assert_eq!(pair["shown"].as_str(), Some(""), "{pair}");
    assert!(pair["status"].as_str().unwrap().starts_with("tri.obj + tri.json: 3 vertices"), "{pair}");
}

#[test]
fn a_real_mouse_drag_on_the_page_poses_as_the_viewer_does_for_the_same_drag() {
    let test = "a_real_mouse_drag_on_the_page_poses_as_the_viewer_does_for_the_same_drag";
    let Some(r) = session(test) else { return };
    let Some(display) = crate::view::display(test) else { return };
    let drag = &r["steps"][DRAGGED];
    let at = drag["pressed_at"].as_array().unwrap();
    let at = (at[0].as_f64().unwrap(), at[1].as_f64().unwrap());
    let s = scene("bar_handles");
    let page = floats(&drag["positions"]);
    let rest = bound(&s);
    let (_, tables) = rest.pose(&rest.rig).unwrap();
    let before = rest.deform_cpu(&tables);
    assert!(relative_gap(&page, &before) > 1e-2, "the drag moved the mesh");
    // The same drag in `axdeform view`, at the same pixels of a 3D view of the same size.
    let dir = scratch("web_drag_native");
    let mesh_file = dir.join("bar.ply");
    axdeform::mesh::write_mesh(
        &mesh_file,
        &Mesh { positions: s.mesh.positions.clone(), triangles: s.mesh.triangles.clone() },
        None,
    )
    .unwrap();
    let rig_file = dir.join("bar.json");
    std::fs::write(&rig_file, &s.rig_json).unwrap();
    let mut events = vec![json!({"wait_frames": 2}), json!({"mouse": {"action": "move", "at": [at.0, at.1]}})];
    events.push(json!({"mouse": {"action": "press", "button": "left", "at": [at.0, at.1]}}));
    for k in 1..=10 {
        let f = f64::from(k) / 10.0;
        events.push(json!({"mouse": {"action": "move", "at": [at.0 + DRAG.0 * f, at.1 + DRAG.1 * f]}}));
    }
    events.push(json!({"mouse": {"action": "release", "button": "left", "at": [at.0 + DRAG.0, at.1 + DRAG.1]}}));
    events.extend([json!({"wait_frames": 2}), json!({"save_mesh": "viewed.ply"}), json!({"quit": true})]);
    let script = json!({ "events": events }).to_string();
    let (code, _, err) =
        crate::view::scripted(&display, &dir, &mesh_file.display().to_string(), &rig_file, &script, "");
    assert_eq!(code, 0, "the viewer's session: {err}");
    let viewed = axdeform::mesh::read_mesh(&dir.join("viewed.ply")).unwrap().positions;
    let gap = relative_gap(&page, &viewed);
    eprintln!("drag: page vs viewer, largest gap {gap:.2e} of the diagonal");
    assert!(gap <= 1e-4, "the page's drag is {gap:.2e} of the diagonal off the viewer's");
    // The page's edited rig reproduces its pose on the CPU reference.
    let edited = BoundScene::bind(rig(drag["rig"].as_str().unwrap()), s.mesh.positions.clone()).unwrap();
    let (_, tables) = edited.pose(&edited.rig).unwrap();
    let gap = relative_gap(&page, &edited.deform_cpu(&tables));
    assert!(gap <= 1e-5, "the downloaded rig poses {gap:.2e} of the diagonal off the page");
    assert!(Path::new(r["steps"][SHOT]["saved"].as_str().unwrap()).is_file(), "the screenshot is saved");
}

#[test]
fn a_glb_opened_on_the_page_poses_as_the_cpu_and_its_posed_glb_reads_back_the_same() {
    let Some(r) = session("a_glb_opened_on_the_page_poses_as_the_cpu_and_its_posed_glb_reads_back_the_same") else {
        return;
    };
    let opened = &r["steps"][GLB_IN];
    assert!(opened["outcome"]["ok"].is_object(), "the GLB and its rig load: {opened}");
    let mesh = axdeform::mesh::read_mesh(&Path::new(r["dir"].as_str().unwrap()).join("rod.glb")).unwrap();
    let rod = BoundScene::bind(
        axdeform::pose::parse_rig(Path::new(ROD_HANDLES), &std::fs::read_to_string(ROD_HANDLES).unwrap()).unwrap(),
        mesh.positions.clone(),
    )
    .unwrap();
    let (_, tables) = rod.pose(&rod.rig).unwrap();
    let page = floats(&opened["positions"]);
    let gap = relative_gap(&page, &rod.deform_cpu(&tables));
    assert!(gap <= 1e-5, "the rod's handles pose {gap:.2e} of the diagonal off the CPU reference on the page");
    // The download: a GLB of the posed positions, in the mesh's order, with its faces.
    use base64::Engine;
    let bytes = base64::engine::general_purpose::STANDARD.decode(r["steps"][GLB_OUT]["glb"].as_str().unwrap()).unwrap();
    let (posed, source) = axdeform::mesh::parse_mesh_with_source(Path::new("posed.glb"), &bytes).unwrap();
    assert!(source.is_some());
    assert_eq!(posed.triangles, mesh.triangles, "the posed GLB keeps the faces");
    let gap = relative_gap(&posed.positions, &page);
    assert!(gap <= 1e-7, "the posed GLB's positions are {gap:.2e} of the diagonal off the page's");
}
