//! The bench's one-time GPU upload in its parts (`axdeform bench --backend gpu`'s `upload`), and
//! a clean pose's detect stage at small and large sizes in its parts: what each piece of
//! `GpuEngine::new`, `set_faces`, `set_detection` and `prepare_detection` costs, then the detect
//! stage's broad phase, its upload and its passes (BENCHMARKS.md, "Detection's cost at 2 k and
//! 1 M vertices"). Run:
//! `cargo run --release --example upload_costs [VERTICES...]` (default 2000 1000000).

use std::time::Instant;

use axdeform::BoundScene;
use axdeform::detect::Detector;
use axdeform::gpu::{GpuContext, GpuEngine};
use axdeform::pose::hierarchy;
use axdeform::rig::parse_rig;

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let sizes: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let sizes = if sizes.is_empty() { vec![2000, 1_000_000] } else { sizes };
    let ctx = GpuContext::new().expect("a GPU adapter");
    ctx.pipelines();
    let rig = |f: usize| parse_rig(std::path::Path::new("bench"), &axdeform::scenes::bench_rig_json(f)).unwrap();
    for n in sizes {
        let mesh = axdeform::scenes::bench_tube(n);
        let scene = BoundScene::bind(rig(0), mesh.positions.clone()).unwrap();
        let detector = Detector::of_scene(&scene, &mesh.triangles).unwrap();
        let n = mesh.positions.len();
        // The faces around each vertex, as detection's adjacency, the normals pass's fans (which
        // detection's region and inside passes read too) and the fast backend's rings hold them.
        let clock = Instant::now();
        drop(axdeform::detect::surface::Adjacency::new(n, &mesh.triangles));
        let adjacency_ms = ms(clock);
        let clock = Instant::now();
        drop(axdeform::gpu::engine::vertex_fans(n, &mesh.triangles));
        let fans_ms = ms(clock);
        let clock = Instant::now();
        drop(axdeform::gpu::engine::vertex_rings(n, &mesh.triangles));
        let rings_ms = ms(clock);
        println!(
            "{n:>8} vertices  Adjacency::new {adjacency_ms:.1} ms, vertex_fans {fans_ms:.1} (its adjacency included), vertex_rings {rings_ms:.1}"
        );
        let clock = Instant::now();
        let mut engine = GpuEngine::new(&ctx, &scene).unwrap();
        let new_ms = ms(clock);
        let clock = Instant::now();
        engine.set_faces(&mesh.triangles).unwrap();
        let faces_ms = ms(clock);
        let clock = Instant::now();
        engine.set_detection(true, &scene.rig);
        let set_ms = ms(clock);
        engine.pose(&hierarchy::resolve(&scene.rig, &scene.rest_tables).unwrap()).unwrap();
        let clock = Instant::now();
        let whole = axdeform::posing::prepare_detection(&mut engine, &detector).unwrap();
        let prepare_ms = ms(clock);
        println!(
            "{n:>8} vertices  upload: new {new_ms:.1} ms, set_faces {faces_ms:.1}, set_detection {set_ms:.1}, prepare_detection {prepare_ms:.1} (whole on the GPU: {})",
            whole.is_none()
        );
        let (mut broad_t, mut upload_t, mut passes_t, mut pose_t) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut listed = 0;
        for f in 0..15 {
            let posed_rig = rig(f + 1);
            let posed = hierarchy::resolve(&posed_rig, &scene.rest_tables).unwrap();
            engine.upload_pose(&posed).unwrap();
            engine
                .run(|e| {
                    engine.encode_frames(e);
                    engine.encode_deform(e);
                })
                .unwrap();
            let clock = Instant::now();
            let (_, tables) = scene.pose(&posed_rig).unwrap();
            pose_t.push(ms(clock));
            let clock = Instant::now();
            let broad = detector.broad_phase(&tables);
            broad_t.push(ms(clock));
            listed = broad.candidates.len();
            let clock = Instant::now();
            engine.upload_detection(&detector.sections, &broad).unwrap();
            upload_t.push(ms(clock));
            let clock = Instant::now();
            engine.run(|e| engine.encode_detect(e)).unwrap();
            passes_t.push(ms(clock));
        }
        println!(
            "{n:>8} vertices  detect: scene.pose {:.2} ms, broad phase {:.2} ({listed} candidates, near band {:.4}), upload_detection {:.2}, passes {:.2}",
            median(pose_t),
            median(broad_t),
            detector.sections.near,
            median(upload_t),
            median(passes_t)
        );
    }
}
