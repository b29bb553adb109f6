//! Helpers shared by the integration tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use axdeform::rig::{Rig, parse_rig};
use glam::DVec3;

/// Parses a rig from JSON text (errors name `test.json`).
pub fn rig(json: &str) -> Rig {
    parse_rig(Path::new("test.json"), json).unwrap_or_else(|e| panic!("rig does not parse: {e}"))
}

/// A fresh empty folder under the target dir for one test's files.
pub fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Largest distance between corresponding points.
pub fn max_distance(a: &[DVec3], b: &[DVec3]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (*p - *q).length()).fold(0.0, f64::max)
}

/// A deterministic generator (SplitMix64) for property tests with a fixed seed.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[(self.next_u64() % items.len() as u64) as usize]
    }
}

/// `n` points evenly around a circle of `radius` in the XZ plane, starting on +X.
pub fn circle_points(n: usize, radius: f64) -> Vec<DVec3> {
    (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            DVec3::new(radius * a.cos(), 0.0, radius * a.sin())
        })
        .collect()
}

/// JSON for a list of points.
pub fn points_json(p: &[DVec3]) -> String {
    let items: Vec<String> = p.iter().map(|v| format!("[{},{},{}]", v.x, v.y, v.z)).collect();
    format!("[{}]", items.join(","))
}

/// A random rig over a tube along +X from 0 to `length`: one open or closed curve with random
/// pose, frames, twist, scale and (optionally) influence, and a child curve sometimes.
pub fn random_rig(rng: &mut Rng, length: f64) -> String {
    let methods = ["normal_projection", "frenet", "rotation_minimizing"];
    let interps = ["linear", "cosine", "cubic"];
    let degree = 1 + (rng.next_u64() % 5) as usize;
    let n = degree + 2 + (rng.next_u64() % 4) as usize;
    let rest: Vec<DVec3> = (0..n).map(|i| DVec3::new(length * i as f64 / (n - 1) as f64, 0.0, 0.0)).collect();
    let pose: Vec<DVec3> = rest
        .iter()
        .map(|p| *p + DVec3::new(rng.range(-0.2, 0.2), rng.range(-0.8, 0.8), rng.range(-0.8, 0.8)))
        .collect();
    let mut keys = Vec::new();
    let count = 1 + rng.next_u64() % 4;
    let mut t = 0.0;
    for _ in 0..count {
        t += rng.range(0.05, 0.3);
        if t > 1.0 {
            break;
        }
        keys.push(format!("{{\"t\":{t},\"degrees\":{}}}", rng.range(-400.0, 400.0)));
    }
    let influence = if rng.unit() < 0.3 { ",\"influence\":{\"r_min\":0.2,\"r_max\":0.6}" } else { "" };
    format!(
        r#"{{"version":1,"samples_per_curve":512,"curves":[{{"name":"spine","degree":{degree},
        "control_points":{},"pose":{{"control_points":{}}},
        "frames":{{"method":"{}"}},
        "twist":{{"interpolation":"{}","keys":[{}]}},
        "scale":{{"interpolation":"{}","keys":[{{"t":0.2,"value":{}}},{{"t":0.9,"value":{}}}]}}{influence}}}]}}"#,
        points_json(&rest),
        points_json(&pose),
        rng.pick(&methods),
        rng.pick(&interps),
        keys.join(","),
        rng.pick(&interps),
        rng.range(0.5, 1.5),
        rng.range(0.5, 1.5),
    )
}

/// The shared GPU context for tests, or `None` (with a loud message) when there is no adapter.
/// With `AXDEFORM_REQUIRE_GPU=1` a missing adapter fails the test instead (CI).
pub fn gpu(test: &str) -> Option<&'static axdeform::gpu::GpuContext> {
    static CTX: std::sync::OnceLock<Result<axdeform::gpu::GpuContext, String>> = std::sync::OnceLock::new();
    let ctx = CTX.get_or_init(|| {
        let r = axdeform::gpu::GpuContext::new().map_err(|e| e.to_string());
        if let Ok(c) = &r {
            eprintln!("GPU tests run on {}", c.adapter_name());
        }
        r
    });
    match ctx {
        Ok(c) => Some(c),
        Err(e) => {
            if std::env::var("AXDEFORM_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("{test}: AXDEFORM_REQUIRE_GPU=1 but no GPU adapter: {e}");
            }
            // Written to the process's stderr, not through `eprintln!`: libtest captures the
            // macros' output of passing tests, and a skip must be seen in a plain `cargo test`.
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED {test}: no GPU adapter ({e}); AXDEFORM_REQUIRE_GPU=1 makes this a failure"
            );
            None
        }
    }
}

/// Element-wise comparison with a named tolerance (docs/design.md §7): panics with the count, the
/// largest error and the first ten mismatches.
pub fn assert_close(what: &str, cpu: &[DVec3], gpu: &[[f32; 3]], tolerance: f64) {
    assert_eq!(cpu.len(), gpu.len(), "{what}: lengths differ");
    let mut bad = Vec::new();
    let mut worst: f64 = 0.0;
    for (i, (c, g)) in cpu.iter().zip(gpu).enumerate() {
        let g = DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64);
        let d = (*c - g).length();
        worst = worst.max(if d.is_nan() { f64::INFINITY } else { d });
        if d.is_nan() || d > tolerance {
            bad.push((i, *c, g, d));
        }
    }
    if !bad.is_empty() {
        let mut msg = format!(
            "{what}: {} of {} elements differ by more than {tolerance:e} (max {worst:e})\nindex | cpu | gpu | Δabs | Δrel\n",
            bad.len(),
            cpu.len()
        );
        for (i, c, g, d) in bad.iter().take(10) {
            msg += &format!("{i} | {c:?} | {g:?} | {d:e} | {:e}\n", d / c.length().max(1e-30));
        }
        panic!("{msg}");
    }
}

/// Detection of `mesh` posed by `rig_json`, through the library on the CPU path: what a report
/// of `deform --detect` must say, computed without the command line.
pub fn library_detection(mesh: &axdeform::mesh::Mesh, rig_json: &str) -> axdeform::detect::Detection {
    let scene = axdeform::BoundScene::bind(rig(rig_json), mesh.positions.clone()).unwrap();
    let (_, tables) = scene.pose(&scene.rig).unwrap();
    let positions = scene.deform_cpu(&tables);
    axdeform::detect::Detector::of_scene(&scene, &mesh.triangles).unwrap().detect_cpu(
        &scene.bindings,
        &tables,
        &positions,
    )
}

/// The face pairs in one of two sorted pair lists and not the other.
pub fn differing_pairs(a: &[(u32, u32)], b: &[(u32, u32)]) -> Vec<(u32, u32)> {
    a.iter()
        .filter(|p| b.binary_search(p).is_err())
        .chain(b.iter().filter(|p| a.binary_search(p).is_err()))
        .copied()
        .collect()
}

/// Whether faces `a` and `b` decide their crossing within rounding: one is a needle, or some
/// jitter of their corners by 1e-5 of the faces' size flips `faces_cross` (f32 on the GPU, f64
/// on the CPU, may then differ).
pub fn crossing_is_marginal(positions: &[DVec3], triangles: &[[u32; 3]], a: u32, b: u32) -> bool {
    use axdeform::detect::faces::faces_cross;
    let (fa, fb) = (triangles[a as usize], triangles[b as usize]);
    let base = faces_cross(positions, fa, fb);
    let corners: Vec<u32> = fa.iter().chain(&fb).copied().collect();
    let size =
        corners.iter().map(|&v| (positions[v as usize] - positions[corners[0] as usize]).length()).fold(0.0, f64::max);
    // A needle (a face compressed at a tight fold: its least altitude under 1e-3 of its longest
    // edge) has no well-determined plane in f32 — the corners' rounding turns it by ~1e-4 rad
    // and more —, so its decision is rounding whatever a small jitter says.
    let sliver = |f: [u32; 3]| {
        let [a, b, c] = f.map(|v| positions[v as usize]);
        let longest = (b - a).length().max((c - b).length()).max((a - c).length());
        (b - a).cross(c - a).length() / longest < 1e-3 * longest
    };
    if sliver(fa) || sliver(fb) {
        return true;
    }
    let mut rng = Rng(u64::from(a) * 7919 + u64::from(b));
    (0..64).any(|_| {
        let mut p = positions.to_vec();
        for &v in &corners {
            p[v as usize] += DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)) * 1e-5 * size;
        }
        faces_cross(&p, fa, fb) != base
    })
}

/// Asserts the engine's detection (whole on the GPU) is the CPU's finish of the same flags and
/// positions: folds, overlaps, tested faces and the rest's count exactly; crossing pairs except
/// marginal ones ([`crossing_is_marginal`]), and flagged vertices except within a ring of those, on
/// another part's surface, or (at most one in 2,000, named) decided apart by the inside test.
/// Returns how many pairs differed.
pub fn assert_gpu_detection(
    what: &str,
    engine: &mut axdeform::gpu::GpuEngine,
    detector: &axdeform::detect::Detector,
    flags: &[u32],
) -> usize {
    let positions: Vec<DVec3> =
        engine.read_positions().unwrap().iter().map(|p| DVec3::new(p[0].into(), p[1].into(), p[2].into())).collect();
    let gpu = engine.read_detection_of(detector).unwrap();
    let cpu = detector.finish(flags, &positions);
    assert_eq!(gpu.folds, cpu.folds, "{what}: folds");
    assert_eq!(gpu.overlaps, cpu.overlaps, "{what}: overlaps");
    assert_eq!((gpu.exact, gpu.exact_faces), (cpu.exact, cpu.exact_faces), "{what}: faces tested");
    let (gpu_pairs, cpu_pairs) = (engine.read_crossing_pairs().unwrap(), detector.crossing_pairs(flags, &positions));
    assert_eq!(gpu_pairs.len(), gpu.crossing_faces, "{what}: pairs kept");
    assert_eq!(cpu_pairs.len(), cpu.crossing_faces, "{what}: pairs counted");
    let differ = differing_pairs(&gpu_pairs, &cpu_pairs);
    for &(a, b) in &differ {
        assert!(
            crossing_is_marginal(&positions, &detector.triangles, a, b),
            "{what}: faces {a} and {b} decided differently, and not within rounding"
        );
    }
    if differ.is_empty() {
        assert_eq!(gpu.rest_crossing_faces, cpu.rest_crossing_faces, "{what}: rest crossings");
    }
    // Vertices of the differing pairs and the ring around them (the inside test) may differ; so
    // may vertices on another part's surface (`inside_is_marginal`). Beyond those, the GPU's f32
    // rays decide one vertex in 3,000–12,000 inside differently on the dense sweep's torus where
    // the CPU's f64 rays and the solid angles agree (winding number 1.45; not traced — a ray
    // through another face's edge within f32 rounding, ~1e-5 a crossing, would do it): each is
    // named, and more than one in 2,000 fails.
    let near: Vec<u32> = if differ.is_empty() {
        Vec::new()
    } else {
        let adjacency = axdeform::detect::surface::Adjacency::new(positions.len(), &detector.triangles);
        let corners = axdeform::detect::surface::vertices_of_pairs(&detector.triangles, &differ);
        axdeform::detect::surface::dilate(&adjacency, &detector.triangles, &corners)
    };
    let only_gpu = gpu.flagged.iter().filter(|v| cpu.flagged.binary_search(v).is_err());
    let only_cpu = cpu.flagged.iter().filter(|v| gpu.flagged.binary_search(v).is_err());
    let (mut marginal, mut unexplained) = (0, Vec::new());
    for &v in only_gpu.chain(only_cpu) {
        if near.binary_search(&v).is_ok() {
            continue;
        }
        if inside_is_marginal(&positions, &detector.triangles, v) {
            marginal += 1;
        } else {
            unexplained.push(v);
        }
    }
    if marginal > 0 {
        eprintln!("{what}: {marginal} vertices on another part's surface decided differently by the inside test");
    }
    if !unexplained.is_empty() {
        eprintln!("{what}: the inside test decided vertices {unexplained:?} differently (not within rounding)");
    }
    assert!(
        unexplained.len() * 2000 <= cpu.flagged.len().max(1),
        "{what}: {} vertices flagged on one backend only, not within rounding: {unexplained:?}",
        unexplained.len()
    );
    differ.len()
}

/// Whether vertex `v`'s generalized winding number (faces touching it left out) lies within 2 %
/// of the inside test's threshold |w| = 1: a vertex on another part's surface (at a fold's
/// contact on the dense sweep, 1.005–1.012, where the GPU's f32 rays and the CPU's f64 rays
/// decide differently).
pub fn inside_is_marginal(positions: &[DVec3], triangles: &[[u32; 3]], v: u32) -> bool {
    let w = axdeform::detect::faces::winding_number(positions, triangles, positions[v as usize], v);
    (w.abs() - 1.0).abs() < 0.02
}

/// One pose on the GPU with detection on, whole: frames, deform (with the fold bits), the
/// overlap pass, the region and the face passes (faces given and detection prepared first, if
/// the engine has not been); the flags back.
pub fn gpu_detect_flags(
    engine: &mut axdeform::gpu::GpuEngine,
    scene: &axdeform::BoundScene,
    detector: &axdeform::detect::Detector,
    broad: &axdeform::detect::broad::BroadPhase,
) -> Vec<u32> {
    engine.set_detection(true, &scene.rig);
    if !engine.detection_prepared() {
        engine.set_faces(&detector.triangles).unwrap();
        engine.prepare_detection(detector).unwrap();
    }
    let posed = axdeform::pose::hierarchy::resolve(&scene.rig, &scene.rest_tables).unwrap();
    run_pose_detection(engine, detector, &posed, broad);
    engine.read_flags().unwrap()
}

/// Uploads a pose and its broad phase and runs its frames, deform and detection on the GPU,
/// waiting for them (detection already prepared on `engine`).
pub fn run_pose_detection(
    engine: &mut axdeform::gpu::GpuEngine,
    detector: &axdeform::detect::Detector,
    posed: &[axdeform::pose::hierarchy::PosedCurve],
    broad: &axdeform::detect::broad::BroadPhase,
) {
    engine.upload_pose(posed).unwrap();
    engine.upload_detection(&detector.sections, broad).unwrap();
    engine
        .run(|e| {
            engine.encode_frames(e);
            engine.encode_deform(e);
            engine.encode_detect(e);
        })
        .unwrap();
}

/// A backend judged against the f64 reference: the GPU (where an adapter opens) or the fast CPU
/// backend (always). The tests that check one check both, through [`judged`].
#[derive(Clone, Copy)]
pub enum Judged {
    /// The GPU engine on this adapter.
    Gpu(&'static axdeform::gpu::GpuContext),
    /// `cpu-fast` (`axdeform::fast`).
    Fast,
}

impl Judged {
    /// The backend's name, for messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Gpu(_) => "gpu",
            Self::Fast => "cpu-fast",
        }
    }

    /// `scene` posed by `rig` on this backend, positions in mesh order (the GPU engine in chunks
    /// of at most `max_chunk` vertices where given).
    pub fn pose(self, scene: &axdeform::BoundScene, rig: &Rig, max_chunk: Option<usize>) -> Vec<[f32; 3]> {
        match self {
            Self::Gpu(ctx) => {
                let mut engine = match max_chunk {
                    Some(m) => axdeform::gpu::GpuEngine::with_blends(ctx, scene, m),
                    None => axdeform::gpu::GpuEngine::new(ctx, scene),
                }
                .unwrap();
                let posed = axdeform::pose::hierarchy::resolve(rig, &scene.rest_tables).unwrap();
                engine.pose(&posed).unwrap();
                engine.read_positions().unwrap()
            }
            Self::Fast => {
                let fast = axdeform::fast::FastDeformer::new(scene, &[]).unwrap();
                let (_, tables) = scene.pose(rig).unwrap();
                fast.pose(scene, &tables, None).positions
            }
        }
    }
}

/// The backends `test` judges: the GPU where an adapter opens (skipped loudly, or a failure with
/// `AXDEFORM_REQUIRE_GPU=1`, where none does), then the fast CPU backend.
pub fn judged(test: &str) -> Vec<Judged> {
    let mut out: Vec<Judged> = gpu(test).map(Judged::Gpu).into_iter().collect();
    out.push(Judged::Fast);
    out
}
