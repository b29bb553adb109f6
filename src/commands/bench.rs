//! `axdeform bench`: per-stage throughput on a generated dense rod, beside the memory-bandwidth
//! ceiling measured in the same run (docs/design.md §4; the numbers in BENCHMARKS.md).

use std::collections::BTreeMap;
use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use super::Backend;
use crate::detect::Detector;
use crate::error::Error;
use crate::gpu::{GpuContext, GpuEngine};
use crate::pose::hierarchy;
use crate::posing::{fault_point, open_backend, run_with_fallback};
use crate::rig::{Rig, parse_rig};
use crate::scene::BoundScene;

/// Bytes each vertex must move in the deform stage on the CPU path: the 24-byte binding read, the
/// 12-byte position written and, with detection on, the 4-byte detect flags. The GPU path
/// reports its own (`GpuEngine::deform_bytes_per_vertex`: 28 with compact bindings, t, u, v
/// only). Rest positions (12 more) are read only where an influence zone blends, which the
/// bench rod has not.
pub const DEFORM_BYTES_PER_VERTEX: u64 = 24 + 12 + 4;

/// One stage's median time and throughput.
#[derive(Clone, Debug, Serialize)]
pub struct StageTime {
    /// Median milliseconds.
    pub ms: f64,
    /// Vertices per second at the median.
    pub vertices_per_s: f64,
}

/// What `bench --json` prints.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// `cpu` or `gpu`.
    pub backend: String,
    /// The GPU adapter's name (None on the CPU path).
    pub adapter: Option<String>,
    /// Vertices of the benched mesh.
    pub vertices: usize,
    /// Poses timed.
    pub frames: usize,
    /// Each stage's median, by name (`bind`, `upload`, `frames`, `deform`, `detect`, `readback`, …).
    pub stages: BTreeMap<String, StageTime>,
    /// Median of frames + deform + detect per new pose.
    pub pose_ms: f64,
    /// Median of one real-time frame with no read-back: pose (frames + deform) + normals + draw,
    /// detection off, recorded into one command buffer and waited for. The CPU path has no draw:
    /// its frame is frames + deform + normals.
    pub frame_ms: f64,
    /// The same frame with detection on (its flags are read back: the CPU finishes detection).
    pub frame_ms_with_detection: f64,
    /// Bytes each vertex must move per pose (the ceiling's unit).
    pub bytes_per_vertex: u64,
    /// Copy bandwidth measured in this run (read + write bytes per second / 1e9).
    pub bandwidth_gbs: f64,
    /// Vertices per second the bandwidth allows at `bytes_per_vertex`.
    pub ceiling_vertices_per_s: f64,
    /// What the ceiling's bandwidth is: the host's copy bandwidth with every core busy (the CPU
    /// path, and software adapters such as lavapipe, which run on the host's cores), or the
    /// device's buffer-to-buffer copy (hardware GPUs).
    pub ceiling_source: String,
    /// What the run noticed (fallbacks, skipped stages).
    pub notes: Vec<String>,
}

/// The bench rig ([`crate::scenes::bench_rig_json`]) at `frame`.
fn rig(frame: usize) -> Rig {
    parse_rig(std::path::Path::new("<bench rig>"), &crate::scenes::bench_rig_json(frame)).expect("the bench rig parses")
}

/// The bench rod (5 long, radius 0.3) bent into a U of bend radius 0.2: its legs 0.4 apart
/// pass through each other (what the prevent stage stops).
fn folded_rig() -> Rig {
    let length = 5.0;
    let bend = crate::scenes::u_path(length, 0.2);
    let points = |f: &dyn Fn(f64) -> glam::DVec3| {
        let p: Vec<String> = (0..31).map(|i| format!("{:?}", f(length * f64::from(i) / 30.0).to_array())).collect();
        format!("[{}]", p.join(","))
    };
    let json = format!(
        r#"{{"version":1,"samples_per_curve":1024,"curves":[{{"name":"rod","through_points":{},"pose":{{"through_points":{}}}}}]}}"#,
        points(&|s| glam::DVec3::new(s, 0.0, 0.0)),
        points(&bend)
    );
    parse_rig(std::path::Path::new("<bench folded rig>"), &json).expect("the folded bench rig parses")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() { 0.0 } else { v[v.len() / 2] }
}

fn stage(ms: f64, vertices: usize) -> StageTime {
    StageTime { ms, vertices_per_s: if ms > 0.0 { vertices as f64 / (ms * 1e-3) } else { 0.0 } }
}

/// One way of copying `src` into `dst` on every core, timed: the rayon pool, or one scoped
/// thread per core (optionally pinned to its core).
fn timed_copy(src: &[f64], dst: &mut [f64], how: HostCopy) -> f64 {
    use rayon::prelude::*;
    let clock = Instant::now();
    match how {
        HostCopy::Rayon => {
            let piece = src.len().div_ceil(rayon::current_num_threads().max(1) * 4);
            dst.par_chunks_mut(piece).zip(src.par_chunks(piece)).for_each(|(d, s)| d.copy_from_slice(s));
        }
        HostCopy::Threads { pinned } => {
            let cores = core_affinity::get_core_ids().unwrap_or_default();
            let threads = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
            let piece = src.len().div_ceil(threads);
            std::thread::scope(|scope| {
                for (i, (d, s)) in dst.chunks_mut(piece).zip(src.chunks(piece)).enumerate() {
                    let core = cores.get(i % cores.len().max(1)).copied();
                    scope.spawn(move || {
                        if let (true, Some(core)) = (pinned, core) {
                            core_affinity::set_for_current(core);
                        }
                        d.copy_from_slice(s);
                    });
                }
            });
        }
    }
    let seconds = clock.elapsed().as_secs_f64();
    std::hint::black_box(&dst);
    seconds
}

/// How [`timed_copy`] splits the copy.
#[derive(Clone, Copy, Debug)]
enum HostCopy {
    Rayon,
    Threads { pinned: bool },
}

/// Host memory copy bandwidth with every core busy, counting bytes read + written: the best
/// of several ways — arrays of 256 MiB and 1 GiB, split over the rayon pool or over one thread
/// per core, pinned or not — so the ceiling is what the host can do rather than what one way of
/// asking for it gets (a rayon-split 256 MiB copy read 14.6–16.7 GB/s where two threads copying
/// 1 GiB arrays read 26.9 on one host). Non-temporal stores are not among them: they need
/// `unsafe` intrinsics, which this crate forbids. Returns the bandwidth and what it is (the
/// `ceiling_source`, naming the way that won).
fn host_bandwidth_gbs() -> (f64, String) {
    let mut best = (0.0f64, String::new());
    for mib in [256usize, 1024] {
        let n = mib << 17; // f64s
        let src = vec![1.0f64; n];
        // Written once first so the timed copies do not pay for first-touch page faults.
        let mut dst = vec![0.0f64; n];
        timed_copy(&src, &mut dst, HostCopy::Rayon);
        for how in [HostCopy::Rayon, HostCopy::Threads { pinned: false }, HostCopy::Threads { pinned: true }] {
            let seconds = (0..3).map(|_| timed_copy(&src, &mut dst, how)).fold(f64::INFINITY, f64::min);
            let gbs = (2 * n * 8) as f64 / seconds / 1e9;
            if gbs > best.0 {
                let way = match how {
                    HostCopy::Rayon => "rayon pool".to_owned(),
                    HostCopy::Threads { pinned: false } => "a thread per core".to_owned(),
                    HostCopy::Threads { pinned: true } => "a thread per core, pinned".to_owned(),
                };
                best = (gbs, format!("host copy, all cores, best of 6 ways: {mib} MiB arrays, {way}"));
            }
        }
    }
    best
}

/// Device copy bandwidth: the best of a few 128 MiB buffer-to-buffer copies.
fn device_bandwidth_gbs(ctx: &GpuContext) -> Result<f64, Error> {
    let size = 128u64 << 20;
    let make = |usage| {
        ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("axdeform.bandwidth"),
            size,
            usage,
            mapped_at_creation: false,
        })
    };
    let a = make(wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::STORAGE);
    let b = make(wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::STORAGE);
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let clock = Instant::now();
        let mut e = ctx.device.create_command_encoder(&Default::default());
        e.copy_buffer_to_buffer(&a, 0, &b, 0, size);
        ctx.queue.submit([e.finish()]);
        ctx.wait()?;
        best = best.min(clock.elapsed().as_secs_f64());
    }
    Ok((2 * size) as f64 / best / 1e9)
}

/// Runs the benchmark; with `prevent`, also the prevent stage (see `folded_rig`).
pub fn run(vertices: usize, frames: usize, backend: Backend, prevent: bool) -> Result<BenchReport, Error> {
    if vertices < 64 || frames == 0 {
        return Err(Error::Usage {
            place: "--vertices/--frames".into(),
            message: "need at least 64 vertices and 1 frame".into(),
        });
    }
    let mut notes = Vec::new();
    let ctx = open_backend(backend, &mut notes)?;
    let mesh = crate::scenes::bench_tube(vertices);
    let n = mesh.positions.len();
    let clock = Instant::now();
    let scene = BoundScene::bind(rig(0), mesh.positions)?;
    let bind_ms = clock.elapsed().as_secs_f64() * 1e3;
    // Sections and face adjacency: once per rest state, like binding (not timed per pose).
    let detector = Detector::of_scene(&scene, &mesh.triangles)?;
    let mut stages = BTreeMap::new();
    stages.insert("bind".to_owned(), stage(bind_ms, n));
    // One fallback for every command (crate::posing): under `auto` a GPU that fails mid-run
    // gives the CPU path's numbers, said in the notes.
    let timed = run_with_fallback(
        backend,
        ctx.as_ref(),
        &mut notes,
        backend.host(),
        |ctx| bench_gpu(ctx, &scene, &mesh.triangles, &detector, frames),
        || match backend.host() {
            Backend::CpuFast => bench_fast(&scene, &mesh.triangles, &detector, frames),
            _ => bench_cpu(&scene, &mesh.triangles, &detector, frames),
        },
    )?;
    if let Some(ms) = timed.upload_ms {
        stages.insert("upload".to_owned(), stage(ms, n));
    }
    // A stage this backend does not have (the CPU path's readback and draw) has no times.
    for (name, times) in [
        ("frames", &timed.t_frames),
        ("deform", &timed.t_deform),
        ("detect", &timed.t_detect),
        ("readback", &timed.t_readback),
        ("normals", &timed.t_normals),
        ("draw", &timed.t_draw),
    ] {
        if !times.is_empty() {
            stages.insert(name.to_owned(), stage(median(times.clone()), n));
        }
    }
    notes.push(format!("detection on: deform also writes the fold bit; {}", timed.detect_note));
    if prevent {
        // Prevention: the rod bent into a U too tight for it, stopped at the contact from the rest
        // (steps × (pose + the scene's detection)), on the backend that posed.
        let u_scene = BoundScene::bind(folded_rig(), scene.rest_positions.clone())?;
        let from = crate::prevent::rest_pose(&u_scene.rig, &u_scene.rest_tables);
        let setup_ms = std::cell::Cell::new(0.0);
        let clock = Instant::now();
        let (_, done) = run_with_fallback(
            backend,
            ctx.as_ref(),
            &mut notes,
            // Prevention's host path is the reference (its detection runs there whatever poses).
            Backend::Cpu,
            |ctx| {
                let mut p = crate::prevent::Preventer::gpu(ctx, &u_scene, &mesh.triangles)?;
                setup_ms.set(clock.elapsed().as_secs_f64() * 1e3);
                p.stop_at_contact(&u_scene, &from, &u_scene.rig)
            },
            || {
                let mut p = crate::prevent::Preventer::cpu(&u_scene, &mesh.triangles)?;
                setup_ms.set(clock.elapsed().as_secs_f64() * 1e3);
                p.stop_at_contact(&u_scene, &from, &u_scene.rig)
            },
        )?;
        let setup_ms = setup_ms.get();
        let prevent_ms = clock.elapsed().as_secs_f64() * 1e3 - setup_ms;
        stages.insert("prevent".to_owned(), stage(prevent_ms, n));
        notes.push(format!(
            "prevent: a U too tight for the rod stopped at fraction {} in {} steps + the requested pose, {:.1} ms a step (pose + detection, exact: {}); its setup (the GPU's: the rest's contacts over every face, once per rest state) {:.0} ms",
            done.fraction,
            done.steps,
            prevent_ms / f64::from(done.steps + 1),
            u_scene.rig.detect.exact.name(),
            setup_ms
        ));
    }
    Ok(BenchReport {
        vertices: n,
        frames,
        stages,
        pose_ms: median(timed.t_pose),
        frame_ms: median(timed.t_frame),
        frame_ms_with_detection: median(timed.t_frame_detect),
        bytes_per_vertex: timed.bytes_per_vertex,
        bandwidth_gbs: timed.bandwidth,
        ceiling_vertices_per_s: timed.bandwidth * 1e9 / timed.bytes_per_vertex as f64,
        ceiling_source: timed.ceiling_source,
        backend: timed.backend,
        adapter: timed.adapter,
        notes,
    })
}

/// Per-pose times of one backend's run.
struct Timed {
    t_frames: Vec<f64>,
    t_deform: Vec<f64>,
    t_detect: Vec<f64>,
    t_pose: Vec<f64>,
    t_readback: Vec<f64>,
    t_normals: Vec<f64>,
    t_draw: Vec<f64>,
    t_frame: Vec<f64>,
    t_frame_detect: Vec<f64>,
    upload_ms: Option<f64>,
    backend: String,
    adapter: Option<String>,
    bandwidth: f64,
    ceiling_source: String,
    /// Bytes a vertex moves in the deform stage as this backend runs it.
    bytes_per_vertex: u64,
    /// What the detect stage's time holds.
    detect_note: String,
}

fn bench_gpu(
    ctx: &GpuContext,
    scene: &BoundScene,
    triangles: &[[u32; 3]],
    detector: &Detector,
    frames: usize,
) -> Result<Timed, Error> {
    let (mut t_frames, mut t_deform, mut t_pose, mut t_readback) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut t_detect = Vec::new();
    // Shader compilation is start-up, not upload.
    ctx.pipelines();
    let clock = Instant::now();
    let mut engine = GpuEngine::new(ctx, scene)?;
    engine.set_faces(triangles)?;
    // Detection on: the deform pass writes the fold bits (timed as deform).
    engine.set_detection(true, &scene.rig);
    let upload_ms = clock.elapsed().as_secs_f64() * 1e3;
    // The draw an app's frame does: the posed mesh from the engine's buffers, offscreen, framed
    // on the rest mesh with a margin for the motion.
    let (lo, hi) = scene
        .rest_positions
        .iter()
        .fold((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let margin = DVec3::splat(0.5 * (hi - lo).length());
    let draw = crate::render::BufferDraw::new(ctx, triangles, (lo - margin, hi + margin), 800, 600);
    let normals = engine.normals().expect("faces were given").clone();
    let (mut t_normals, mut t_draw, mut t_frame, mut t_frame_detect) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    // Warm-up: the first dispatch of each pipeline compiles it (lavapipe JITs there).
    engine.pose(&hierarchy::resolve(&scene.rig, &scene.rest_tables)?)?;
    engine.run(|e| draw.encode(e, engine.positions(), &normals))?;
    // Detection whole on the GPU: what stays fixed uploaded once (timed as upload).
    let clock = Instant::now();
    let (whole, detect_note) = match crate::posing::prepare_detection(&mut engine, detector)? {
        None => (true, "detect = broad phase (CPU, per curve sample) + every pass on the GPU: overlap over busy segments, region, face passes as far as the pose needs them; nothing read back".to_owned()),
        Some(why) => (false, format!("{why}; detect = broad phase + overlap pass on the GPU + flags back + face passes on the CPU")),
    };
    let upload_ms = upload_ms + clock.elapsed().as_secs_f64() * 1e3;
    {
        let (_, tables) = scene.pose(&scene.rig)?;
        engine.upload_detection(&detector.sections, &detector.broad_phase(&tables))?;
        engine.run(|e| engine.encode_detect(e))?;
    }
    for f in 0..frames {
        let posed_rig = rig(f + 1);
        let clock = Instant::now();
        let posed = hierarchy::resolve(&posed_rig, &scene.rest_tables)?;
        fault_point(ctx);
        ctx.checked("frames", || {
            engine.upload_pose(&posed)?;
            engine.run(|e| engine.encode_frames(e))
        })?;
        let a = clock.elapsed().as_secs_f64() * 1e3;
        let clock = Instant::now();
        ctx.checked("deform", || engine.run(|e| engine.encode_deform(e)))?;
        let b = clock.elapsed().as_secs_f64() * 1e3;
        // Detect: the broad phase from the posed curves (CPU, per curve sample), then every
        // pass on the GPU (overlap, region, the face passes as far as the pose needs them);
        // nothing read back (an app draws the region; `read_detection` reads it when asked).
        let clock = Instant::now();
        let (_, tables) = scene.pose(&posed_rig)?;
        let broad = detector.broad_phase(&tables);
        engine.upload_detection(&detector.sections, &broad)?;

        ctx.checked("detect", || engine.run(|e| engine.encode_detect(e)))?;
        if !whole {
            let flags = engine.read_flags()?;
            if flags.iter().any(|&f| f != 0) {
                let p: Vec<DVec3> = engine
                    .read_positions()?
                    .iter()
                    .map(|q| DVec3::new(q[0].into(), q[1].into(), q[2].into()))
                    .collect();
                std::hint::black_box(detector.finish(&flags, &p));
            }
        }
        let d = clock.elapsed().as_secs_f64() * 1e3;
        let clock = Instant::now();
        std::hint::black_box(engine.read_positions()?);
        t_readback.push(clock.elapsed().as_secs_f64() * 1e3);
        let clock = Instant::now();
        ctx.checked("normals", || engine.run(|e| engine.encode_normals(e)))?;
        t_normals.push(clock.elapsed().as_secs_f64() * 1e3);
        let clock = Instant::now();
        ctx.checked("draw", || engine.run(|e| draw.encode(e, engine.positions(), &normals)))?;
        t_draw.push(clock.elapsed().as_secs_f64() * 1e3);
        t_frames.push(a);
        t_deform.push(b);
        t_detect.push(d);
        t_pose.push(a + b + d);
    }
    // Real-time frames: each pose recorded with its normals and its draw into one command
    // buffer, submitted and waited for, nothing read back: without detection, then with it
    // (whole on the GPU; the region stays there for the draw).
    for detect in [false, true] {
        engine.set_detection(detect, &scene.rig);
        for f in 0..frames {
            let posed_rig = rig(f + 1);
            let clock = Instant::now();
            let posed = hierarchy::resolve(&posed_rig, &scene.rest_tables)?;
            if detect {
                let (_, tables) = scene.pose(&posed_rig)?;
                engine.upload_detection(&detector.sections, &detector.broad_phase(&tables))?;
            }
            ctx.checked("frame", || {
                let mut encoder = ctx.device.create_command_encoder(&Default::default());
                engine.encode_pose(&mut encoder, &posed)?;
                if detect {
                    engine.encode_detect(&mut encoder);
                }
                draw.encode(&mut encoder, engine.positions(), &normals);
                ctx.queue.submit([encoder.finish()]);
                ctx.wait()
            })?;
            let ms = clock.elapsed().as_secs_f64() * 1e3;
            if detect { t_frame_detect.push(ms) } else { t_frame.push(ms) }
        }
    }
    // A software adapter runs on the host's cores: its ceiling is the host's, all cores busy.
    let software = ctx.info.device_type == wgpu::DeviceType::Cpu;
    let (bandwidth, ceiling_source) = if software {
        let (gbs, source) = host_bandwidth_gbs();
        (gbs, format!("{source} (software adapter on the host's cores)"))
    } else {
        (device_bandwidth_gbs(ctx)?, "device buffer-to-buffer copy".to_owned())
    };
    Ok(Timed {
        t_frames,
        t_deform,
        t_detect,
        t_pose,
        t_readback,
        t_normals,
        t_draw,
        t_frame,
        t_frame_detect,
        upload_ms: Some(upload_ms),
        backend: "gpu".to_owned(),
        adapter: Some(ctx.adapter_name()),
        bandwidth,
        ceiling_source,
        bytes_per_vertex: engine.deform_bytes_per_vertex().round() as u64,
        detect_note,
    })
}

/// A host backend's run: `pose` times one posed rig's stages (frames, deform, detect, normals,
/// in ms); the medians and the host's ceiling around them.
fn bench_host(
    frames: usize,
    host: &str,
    upload_ms: Option<f64>,
    bytes_per_vertex: u64,
    detect_note: &str,
    mut pose: impl FnMut(&Rig) -> Result<[f64; 4], Error>,
) -> Result<Timed, Error> {
    let (mut t_frames, mut t_deform, mut t_pose) = (Vec::new(), Vec::new(), Vec::new());
    let (mut t_detect, mut t_normals, mut t_frame, mut t_frame_detect) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for f in 0..frames {
        let [a, b, d, n] = pose(&rig(f + 1))?;
        t_frames.push(a);
        t_deform.push(b);
        t_detect.push(d);
        t_normals.push(n);
        t_pose.push(a + b + d);
        // No draw on the host: its frame is the pose and the normals.
        t_frame.push(a + b + n);
        t_frame_detect.push(a + b + n + d);
    }
    let (bandwidth, ceiling_source) = host_bandwidth_gbs();
    Ok(Timed {
        t_frames,
        t_deform,
        t_detect,
        t_pose,
        t_readback: Vec::new(),
        t_normals,
        t_draw: Vec::new(),
        t_frame,
        t_frame_detect,
        upload_ms,
        backend: host.to_owned(),
        adapter: None,
        bandwidth,
        ceiling_source,
        bytes_per_vertex,
        detect_note: detect_note.to_owned(),
    })
}

fn ms_since(clock: Instant) -> f64 {
    clock.elapsed().as_secs_f64() * 1e3
}

fn bench_cpu(scene: &BoundScene, triangles: &[[u32; 3]], detector: &Detector, frames: usize) -> Result<Timed, Error> {
    let note = "detect = the whole of detection on the CPU (rayon)";
    bench_host(frames, "cpu", None, DEFORM_BYTES_PER_VERTEX, note, |posed_rig| {
        let clock = Instant::now();
        let (_, tables) = scene.pose(posed_rig)?;
        let a = ms_since(clock);
        let clock = Instant::now();
        // With detection on, as on the GPU: the fold measure from the same LCF.
        let (out, measures) = crate::deform::cpu::deform_measuring(
            &scene.bindings,
            &scene.rest_positions,
            &tables,
            detector.settings.local_criterion,
        );
        let b = ms_since(clock);
        let clock = Instant::now();
        std::hint::black_box(detector.detect_cpu_measured(&scene.bindings, &tables, &out, Some(&measures)));
        let d = ms_since(clock);
        let clock = Instant::now();
        std::hint::black_box(crate::mesh::Mesh { positions: out, triangles: triangles.to_vec() }.vertex_normals());
        Ok([a, b, d, ms_since(clock)])
    })
}

/// Bytes each vertex moves in the fast CPU backend's deform stage: its span (4) and s, u, v, w
/// (16) read, its position (12) and, with detection on, its fold measure (4) written.
pub const FAST_BYTES_PER_VERTEX: u64 = 4 + 16 + 12 + 4;

fn bench_fast(scene: &BoundScene, triangles: &[[u32; 3]], detector: &Detector, frames: usize) -> Result<Timed, Error> {
    let clock = Instant::now();
    let fast = crate::fast::FastDeformer::new(scene, triangles)?;
    let upload_ms = ms_since(clock);
    let criterion = Some(detector.settings.local_criterion);
    // Warm-up: the output's pages faulted in once, rayon's threads started; every pose after
    // writes the same buffers, as the Deformer and the Python module do.
    let mut pose = fast.pose(scene, &scene.rest_tables, criterion);
    let note = "detect = the reference's detection (CPU, rayon, f64) on the fast pose and its fold measures; upload = laying the scene out for the fast kernel";
    bench_host(frames, "cpu-fast", Some(upload_ms), FAST_BYTES_PER_VERTEX, note, |posed_rig| {
        let clock = Instant::now();
        let (_, tables) = scene.pose(posed_rig)?;
        let a = ms_since(clock);
        let clock = Instant::now();
        // With detection on, as on the GPU: the fold measure from the same LCF.
        fast.pose_into(scene, &tables, criterion, &mut pose);
        let b = ms_since(clock);
        // Detection's whole-mesh passes are the reference's (rayon, f64), fed the fast pose
        // and its fold measures.
        let clock = Instant::now();
        let positions: Vec<DVec3> = pose.positions.iter().map(|p| glam::Vec3::from_array(*p).as_dvec3()).collect();
        let measures: Option<Vec<f64>> = pose.measures.as_ref().map(|m| m.iter().map(|&v| f64::from(v)).collect());
        std::hint::black_box(detector.detect_cpu_measured(&scene.bindings, &tables, &positions, measures.as_deref()));
        let d = ms_since(clock);
        let clock = Instant::now();
        std::hint::black_box(fast.normals(&pose.positions));
        Ok([a, b, d, ms_since(clock)])
    })
}

/// The human-readable table.
#[must_use]
pub fn table(r: &BenchReport) -> String {
    let mut t = format!(
        "backend {} ({}), {} vertices, {} frames\n{:<10} {:>10} {:>14} {:>12}\n",
        r.backend,
        r.adapter.as_deref().unwrap_or(if r.backend == "cpu-fast" {
            "fast CPU backend, f32"
        } else {
            "CPU reference, f64"
        }),
        r.vertices,
        r.frames,
        "stage",
        "ms",
        "vertices/s",
        "of ceiling"
    );
    for (name, s) in &r.stages {
        let share = if name == "deform" {
            format!("{:.1}%", 100.0 * s.vertices_per_s / r.ceiling_vertices_per_s)
        } else {
            String::new()
        };
        t += &format!("{name:<10} {:>10.2} {:>14.3e} {share:>12}\n", s.ms, s.vertices_per_s);
    }
    t += &format!(
        "pose (frames + deform + detect) {:.2} ms; frame (pose + normals + draw, no read-back) {:.2} ms, with detection {:.2} ms\nbandwidth {:.1} GB/s ({}); {} bytes/vertex → ceiling {:.3e} vertices/s\n",
        r.pose_ms,
        r.frame_ms,
        r.frame_ms_with_detection,
        r.bandwidth_gbs,
        r.ceiling_source,
        r.bytes_per_vertex,
        r.ceiling_vertices_per_s
    );
    for n in &r.notes {
        t += &format!("note: {n}\n");
    }
    t
}
