//! Per-stage throughput, CPU reference, fast CPU backend and GPU apart (docs/design.md §7). Inputs are built before the timed
//! loops. Run: `cargo bench --bench stages`. GPU groups name their adapter, or skip with a message.

use std::hint::black_box;
use std::time::Duration;

use axdeform::BoundScene;
use axdeform::bind::Binder;
use axdeform::curve::BSpline;
use axdeform::detect::Detector;
use axdeform::gpu::{GpuContext, GpuEngine};
use axdeform::pose::hierarchy;
use axdeform::rig::parse_rig;
use axdeform::shapes;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const VERTICES: usize = 1_000_000;

/// A bent, twisted rod rig with 1024 samples, and a dense tube of about `VERTICES` vertices.
fn scene() -> (axdeform::rig::Rig, axdeform::mesh::Mesh) {
    let rig = parse_rig(
        std::path::Path::new("bench.json"),
        r#"{"version":1,"samples_per_curve":1024,"curves":[{"name":"rod",
        "control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0],[5,0,0]],
        "pose":{"control_points":[[0,0,0],[1,1,0],[2,0,1],[3,-1,0],[4,0,-1],[5,0,0]]},
        "twist":{"interpolation":"cubic","keys":[{"t":0,"degrees":0},{"t":0.5,"degrees":180},{"t":1,"degrees":90}]}}]}"#,
    )
    .expect("bench rig parses");
    let segments = 64;
    let rings = VERTICES / segments;
    (rig, shapes::tube(0.0, 5.0, 0.3, rings, segments))
}

fn cpu(c: &mut Criterion) {
    let (rig, mesh) = scene();
    let positions = mesh.positions.clone();
    let mut g = c.benchmark_group("cpu");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.throughput(Throughput::Elements(positions.len() as u64));
    let rest_tables = hierarchy::rest_tables(&rig);
    let splines: Vec<BSpline> = rig.curves.iter().map(|c| c.rest.clone()).collect();
    g.bench_function("bind_1m_vertices_1024_samples", |b| {
        b.iter(|| {
            let binder = Binder::new(&splines, &rest_tables, vec![None]);
            black_box(binder.bind_all(black_box(&positions)))
        })
    });
    let scene = BoundScene::bind(rig.clone(), positions.clone()).unwrap();
    g.throughput(Throughput::Elements(rig.samples_per_curve as u64));
    g.bench_function("frames_1024_samples", |b| b.iter(|| black_box(scene.pose(black_box(&rig)))));
    let (_, tables) = scene.pose(&rig).unwrap();
    g.throughput(Throughput::Elements(positions.len() as u64));
    g.bench_function("deform_1m_vertices", |b| b.iter(|| black_box(scene.deform_cpu(black_box(&tables)))));
    // Detection per pose: broad phase, fold + winding count per vertex, face passes.
    let det = Detector::of_scene(&scene, &mesh.triangles).unwrap();
    let posed_positions = scene.deform_cpu(&tables);
    // Its per-pose part that no vertex is involved in, shared by both backends.
    g.bench_function("broad_phase_1023_segments", |b| b.iter(|| black_box(det.broad_phase(black_box(&tables)))));
    g.bench_function("detect_1m_vertices", |b| {
        b.iter(|| black_box(det.detect_cpu(&scene.bindings, black_box(&tables), &posed_positions)))
    });
    // The straightforward per-vertex implementation of the same math, one thread: the baseline the
    // reference path's parallel loop is measured against.
    g.bench_function("deform_1m_vertices_single_thread", |b| {
        b.iter(|| {
            let out: Vec<_> = scene
                .bindings
                .iter()
                .zip(&scene.rest_positions)
                .map(|(bi, &p)| axdeform::deform::deform_vertex(bi, p, &tables))
                .collect();
            black_box(out)
        })
    });
    g.finish();
}

/// The fast CPU backend (`--backend cpu-fast`) on the same rod and pose: its layout once, then
/// the deform (f32 lanes from the span records, into kept buffers), with the fold measure, and
/// the normals.
fn cpu_fast(c: &mut Criterion) {
    use axdeform::fast::FastDeformer;
    let (rig, mesh) = scene();
    let scene = BoundScene::bind(rig.clone(), mesh.positions.clone()).unwrap();
    let (_, tables) = scene.pose(&rig).unwrap();
    let mut g = c.benchmark_group("cpu-fast");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    g.throughput(Throughput::Elements(scene.bindings.len() as u64));
    g.bench_function("layout_1m_vertices", |b| {
        b.iter(|| black_box(FastDeformer::new(&scene, &mesh.triangles).unwrap()))
    });
    let fast = FastDeformer::new(&scene, &mesh.triangles).unwrap();
    let mut pose = fast.pose(&scene, &tables, None);
    g.bench_function("deform_1m_vertices", |b| b.iter(|| fast.pose_into(&scene, black_box(&tables), None, &mut pose)));
    let fold = Some(axdeform::rig::LocalCriterion::PrincipalNormal);
    g.bench_function("deform_with_fold_measure_1m_vertices", |b| {
        b.iter(|| fast.pose_into(&scene, black_box(&tables), fold, &mut pose))
    });
    g.bench_function("pose_1m_vertices", |b| {
        b.iter(|| {
            let (_, tables) = scene.pose(black_box(&rig)).unwrap();
            fast.pose_into(&scene, &tables, None, &mut pose)
        })
    });
    g.bench_function("normals_1m_vertices", |b| b.iter(|| black_box(fast.normals(&pose.positions))));
    g.finish();
}

fn gpu(c: &mut Criterion) {
    let ctx = match GpuContext::new() {
        Ok(ctx) => ctx,
        Err(e) => {
            eprintln!("skipping GPU benches: {e}");
            return;
        }
    };
    let (rig, mesh) = scene();
    let scene = BoundScene::bind(rig.clone(), mesh.positions.clone()).unwrap();
    let det = Detector::of_scene(&scene, &mesh.triangles).unwrap();
    let (_, tables) = scene.pose(&rig).unwrap();
    let mut engine = GpuEngine::from_parts(&ctx, &rig, &scene.bindings, &scene.rest_positions).expect("engine");
    let posed = hierarchy::resolve(&rig, &scene.rest_tables).unwrap();
    engine.pose(&posed).expect("warm-up pose compiles the pipelines");
    let mut g = c.benchmark_group(format!("gpu [{}]", ctx.adapter_name()));
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.throughput(Throughput::Elements(scene.bindings.len() as u64));
    g.bench_function("frames", |b| {
        b.iter(|| {
            engine.upload_pose(&posed).unwrap();
            engine.run(|e| engine.encode_frames(e)).unwrap()
        })
    });
    g.bench_function("deform_1m_vertices", |b| b.iter(|| engine.run(|e| engine.encode_deform(e)).unwrap()));
    g.bench_function("pose_1m_vertices", |b| b.iter(|| engine.pose(&posed).unwrap()));
    // The deform pass's reads and writes with no math: the floor under the deform stage.
    engine.run(|e| engine.encode_memory_floor(e)).expect("warm-up compiles the floor pass");
    g.bench_function("memory_floor_1m_vertices", |b| b.iter(|| engine.run(|e| engine.encode_memory_floor(e)).unwrap()));
    engine.pose(&posed).expect("positions restored after the floor pass");
    // With detection, whole on the GPU: the deform pass writes the fold bits, the overlap pass
    // runs over the busy segments, then the region and (as far as the pose needs) the face
    // passes; the broad phase is built from the posed curves on the CPU. Nothing read back.
    engine.set_detection(true, &rig);
    engine.set_faces(&mesh.triangles).expect("faces");
    engine.prepare_detection(&det).expect("detection prepared");
    let broad = det.broad_phase(&tables);
    engine.upload_detection(&det.sections, &broad).expect("detection data");
    engine
        .run(|e| {
            engine.encode_deform(e);
            engine.encode_detect(e);
        })
        .expect("warm-up detect compiles its pipelines");
    g.bench_function("deform_and_detect_1m_vertices", |b| {
        b.iter(|| {
            let broad = det.broad_phase(&tables);
            engine.upload_detection(&det.sections, &broad).unwrap();
            engine
                .run(|e| {
                    engine.encode_deform(e);
                    engine.encode_detect(e);
                })
                .unwrap()
        })
    });
    g.bench_function("readback_1m_vertices", |b| b.iter(|| black_box(engine.read_positions().unwrap())));
    g.finish();
}

/// The per-pose handle solve for one curve of 64 control points and 16 handles (a position and a
/// tangent each: 32 constraint rows), beside the same curve resolved without handles: by the
/// least change and by the smooth solve, over the whole curve and with each handle reaching to
/// its neighbours (16 groups, each its own solve holding the others; with `x` handles the local
/// frames' two key-free tables); and with an `x` on every handle, which adds a key-free table of
/// the solved curve (1024 samples).
fn handles(c: &mut Criterion) {
    use axdeform::rig::{Handle, Solve};
    use glam::DVec3;
    let points: Vec<String> = (0..64).map(|i| format!("[{},0,0]", i as f64 / 16.0)).collect();
    let json = format!(
        r#"{{"version":1,"samples_per_curve":1024,"curves":[{{"name":"rod","control_points":[{}]}}]}}"#,
        points.join(",")
    );
    let plain = parse_rig(std::path::Path::new("bench.json"), &json).expect("bench rig parses");
    let rest = hierarchy::rest_tables(&plain);
    let with = |x: bool, solve: Solve, reached: bool| {
        let mut r = plain.clone();
        r.curves[0].edit.solve = solve;
        r.curves[0].handles = (0..16)
            .map(|i| {
                let t = (i as f64 + 0.5) / 16.0;
                let h = Handle::at(t)
                    .position(DVec3::new(4.0 * t, 0.3 * (7.0 * t).sin(), 0.2 * (5.0 * t).cos()))
                    .tangent(DVec3::new(1.0, 0.3 * (3.0 * t).cos(), 0.1));
                let h = if reached { h.reach((t - 1.0 / 16.0).max(0.0), (t + 1.0 / 16.0).min(1.0)) } else { h };
                if x { h.x(DVec3::new(0.0, (2.0 * t).cos(), (2.0 * t).sin())) } else { h }
            })
            .collect();
        hierarchy::resolve(&r, &rest).expect("the bench's handles solve");
        r
    };
    let mut g = c.benchmark_group("handles");
    g.sample_size(30).measurement_time(Duration::from_secs(5));
    g.bench_function("resolve_64_points_no_handles", |b| {
        b.iter(|| black_box(hierarchy::resolve(black_box(&plain), &rest).unwrap()))
    });
    for (name, x, solve, reached) in [
        ("least_change_64_points_16_handles", false, Solve::LeastChange, false),
        ("smooth_64_points_16_handles", false, Solve::Smooth, false),
        ("least_change_64_points_16_handles_reached", false, Solve::LeastChange, true),
        ("smooth_64_points_16_handles_reached", false, Solve::Smooth, true),
        ("least_change_64_points_16_handles_with_x", true, Solve::LeastChange, false),
        ("smooth_64_points_16_handles_with_x_reached", true, Solve::Smooth, true),
    ] {
        let r = with(x, solve, reached);
        g.bench_function(name, |b| b.iter(|| black_box(hierarchy::resolve(black_box(&r), &rest).unwrap())));
    }
    g.finish();
}

criterion_group!(benches, cpu, cpu_fast, gpu, handles);
criterion_main!(benches);
