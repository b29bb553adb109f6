//! The GPU path against the CPU reference, element-wise, on lavapipe in CI.

use axdeform::BoundScene;
use axdeform::bind::Binding;
use axdeform::gpu::GpuEngine;
use axdeform::mesh::bbox_diagonal;
use axdeform::pose::hierarchy;
use axdeform::shapes;
use glam::DVec3;

use crate::common::{Judged, Rng, assert_close, gpu, judged, points_json, random_rig, rig};

/// GPU positions must match the f64 CPU reference within this fraction of the posed bounding-box
/// diagonal (issue: GPU engine). f32 rounding of t, offsets and the table, plus the f32 walk of
/// the RMF propagation over 512–1024 samples, stays around 1e-6 of the diagonal.
const POSITION_TOLERANCE: f64 = 1e-5;

/// The scene posed by its own rig on `backend` against the f64 reference, element-wise.
fn check_scene(what: &str, backend: Judged, scene: &BoundScene, max_chunk: Option<usize>) {
    let rig = &scene.rig;
    let (_, tables) = scene.pose(rig).unwrap();
    let cpu = scene.deform_cpu(&tables);
    let out = backend.pose(scene, rig, max_chunk);
    assert_close(&format!("{} {what}", backend.name()), &cpu, &out, POSITION_TOLERANCE * bbox_diagonal(&cpu));
}

#[test]
fn gpu_matches_cpu_on_random_rigs() {
    let backends = judged("gpu_matches_cpu_on_random_rigs");
    let mut rng = Rng(31337);
    let mesh = shapes::tube(-0.2, 4.2, 0.3, 48, 12);
    for case in 0..36 {
        let mut json = random_rig(&mut rng, 4.0);
        if case % 3 == 2 {
            json = json.replace("\"degree\":", "\"closed\":true,\"degree\":");
        }
        let r = rig(&json);
        let scene = BoundScene::bind(r, mesh.positions.clone()).unwrap();
        for &b in &backends {
            check_scene(&format!("case {case}: {json}"), b, &scene, None);
        }
    }
}

/// 1–3 random handles for a curve along +X of `length`, as a `"handles"` member.
fn random_handles(rng: &mut Rng, length: f64) -> String {
    let count = 1 + rng.next_u64() % 3;
    let mut items = Vec::new();
    for i in 0..count {
        // Spaced t, so two handles never share one (that is an error of its own).
        let t = (i as f64 + rng.range(0.15, 0.85)) / count as f64;
        let mut parts = vec![format!("\"t\":{t}")];
        let noise = |rng: &mut Rng| rng.range(-0.5, 0.5);
        if rng.unit() < 0.7 {
            parts.push(format!("\"position\":[{},{},{}]", length * t + noise(rng) * 0.4, noise(rng), noise(rng)));
        }
        if rng.unit() < 0.5 {
            parts.push(format!("\"tangent\":[1,{},{}]", noise(rng), noise(rng)));
        }
        match rng.next_u64() % 3 {
            0 => parts.push(format!("\"x\":[{},1,{}]", noise(rng), noise(rng))),
            1 => parts.push(format!("\"twist_degrees\":{}", rng.range(-500.0, 500.0))),
            _ => {}
        }
        if rng.unit() < 0.4 {
            parts.push(format!("\"scale\":{}", rng.range(0.5, 1.5)));
        }
        items.push(format!("{{{}}}", parts.join(",")));
    }
    format!("\"handles\":[{}],", items.join(","))
}

/// Handles are solved once per pose on the CPU; the GPU consumes the solved curve and keys like
/// any pose, and must place every vertex as the CPU reference does.
#[test]
fn gpu_matches_cpu_on_random_rigs_with_handles() {
    let backends = judged("gpu_matches_cpu_on_random_rigs_with_handles");
    let mut rng = Rng(4242);
    let mesh = shapes::tube(-0.2, 4.2, 0.3, 48, 12);
    let (mut checked, mut refused) = (0, 0);
    for case in 0..90 {
        let mut json = random_rig(&mut rng, 4.0);
        if case % 3 == 2 {
            json = json.replace("\"degree\":", "\"closed\":true,\"degree\":");
        }
        json = json.replace("\"frames\":", &format!("{}\"frames\":", random_handles(&mut rng, 4.0)));
        // More constraints than a low-degree curve's points can take is refused at load (its own
        // test); such draws are skipped, and most must run.
        let Ok(r) = axdeform::pose::parse_rig(std::path::Path::new("random.json"), &json) else {
            refused += 1;
            continue;
        };
        assert!(!r.curves[0].handles.is_empty());
        // A handle's twist key a hair from one of the curve's own makes θ arbitrarily steep by
        // arc length, which f32 arc lengths cannot follow (the random rigs keep their own keys
        // 0.05 apart for the same reason): such draws are skipped too.
        let c = &r.curves[0];
        let own = c.twist.keys.iter().chain(&c.scale.keys).map(|k| k.0);
        if own.into_iter().any(|t| c.handles.iter().any(|h| (h.t - t).abs() < 0.05)) {
            refused += 1;
            continue;
        }
        let scene = BoundScene::bind(r, mesh.positions.clone()).unwrap();
        for &b in &backends {
            check_scene(&format!("case {case}: {json}"), b, &scene, None);
        }
        checked += 1;
    }
    assert!(checked >= 30, "{checked} checked, {refused} skipped");
}

#[test]
fn gpu_matches_cpu_on_hierarchies_and_influence() {
    let backends = judged("gpu_matches_cpu_on_hierarchies_and_influence");
    let mut rng = Rng(99);
    for case in 0..8 {
        let body: Vec<DVec3> = (0..6).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        let body_pose: Vec<DVec3> =
            body.iter().map(|p| *p + DVec3::new(0.0, rng.range(-0.6, 0.6), rng.range(-0.6, 0.6))).collect();
        let arm: Vec<DVec3> = (0..4).map(|i| DVec3::new(2.5, 0.5 + 0.6 * i as f64, 0.0)).collect();
        let arm_pose: Vec<DVec3> =
            arm.iter().map(|p| *p + DVec3::new(rng.range(-0.3, 0.3), 0.0, rng.range(-0.3, 0.3))).collect();
        let finger: Vec<DVec3> = (0..4).map(|i| DVec3::new(2.5 + 0.3 * i as f64, 2.6, 0.0)).collect();
        let method = ["normal_projection", "frenet", "rotation_minimizing"][case % 3];
        let json = format!(
            r#"{{"version":1,"samples_per_curve":1024,"curves":[
            {{"name":"body","control_points":{},"pose":{{"control_points":{}}},"frames":{{"method":"{method}"}},
              "twist":{{"interpolation":"cubic","keys":[{{"t":0,"degrees":0}},{{"t":0.5,"degrees":{}}},{{"t":1,"degrees":30}}]}}}},
            {{"name":"arm","control_points":{},"pose":{{"control_points":{}}},"parent":{{"curve":"body"}},"frames":{{"up":[0,0,1]}},
              "influence":{{"r_min":0.15,"r_max":0.35}},"scale":{{"keys":[{{"t":0,"value":1}},{{"t":1,"value":0.5}}]}}}},
            {{"name":"finger","control_points":{},"parent":{{"curve":"arm","t":1}},"twist":{{"interpolation":"linear","keys":[{{"t":0,"degrees":0}},{{"t":1,"degrees":90}}]}}}}]}}"#,
            points_json(&body),
            points_json(&body_pose),
            rng.range(-180.0, 180.0),
            points_json(&arm),
            points_json(&arm_pose),
            points_json(&finger)
        );
        // The arm runs along +Y, so its `up` is +Z: normal projection is ill-conditioned where the
        // tangent nears `up` (eq 9's singularity), and f32 cannot follow it there.
        let r = rig(&json);
        let mut pts = shapes::tube(0.0, 5.0, 0.3, 60, 12).positions;
        pts.extend(shapes::tube(0.5, 2.3, 0.25, 20, 10).positions.iter().map(|p| DVec3::new(2.5 + p.z, p.x, p.y)));
        pts.extend(shapes::tube(0.0, 1.0, 0.1, 10, 8).positions.iter().map(|p| DVec3::new(2.5 + p.x, 2.6 + p.y, p.z)));
        let scene = BoundScene::bind(r, pts).unwrap();
        for &b in &backends {
            check_scene(&format!("hierarchy case {case}"), b, &scene, None);
        }
    }
}

/// The GPU's frame at a sample against the CPU's: f32 rounding of the tangent, amplified where a
/// normal-projection frame turns fast near `up` (1/sin of the angle to it), and the f32 walk of
/// carried frames over 512 samples. Measured on these rigs (printed with --nocapture): 1e-7 to
/// 6e-6, and 1.6e-5 on a normal-projection rig whose tangent passes near `up`; bounded at 2e-4.
const FRAME_X_TOLERANCE: f64 = 2e-4;

#[test]
fn gpu_frames_table_matches_cpu_table() {
    let Some(ctx) = gpu("gpu_frames_table_matches_cpu_table") else { return };
    let mut rng = Rng(5);
    for case in 0..12 {
        let mut json = random_rig(&mut rng, 4.0);
        if case % 2 == 1 {
            json = json.replace("\"degree\":", "\"closed\":true,\"degree\":");
        }
        let r = rig(&json);
        let scene = BoundScene::bind(r.clone(), vec![DVec3::ZERO]).unwrap();
        let (_, tables) = scene.pose(&r).unwrap();
        let mut engine = GpuEngine::from_parts(ctx, &r, &scene.bindings, &scene.rest_positions).unwrap();
        engine.pose(&hierarchy::resolve(&r, &scene.rest_tables).unwrap()).unwrap();
        let samples = engine.read_samples().unwrap();
        let states = engine.read_states().unwrap();
        let table = &tables[0];
        assert!((states[0].length as f64 - table.length).abs() < 1e-5 * table.length, "case {case}: length");
        assert!(
            (states[0].closing as f64 - table.closing).abs() < 1e-3,
            "case {case}: closing {} vs {}",
            states[0].closing,
            table.closing
        );
        let scale = table.length;
        let mut worst_x: f64 = 0.0;
        for (k, (g, c)) in samples.iter().zip(&table.samples).enumerate() {
            let gp = DVec3::from_array(g.position.map(f64::from));
            assert!((gp - c.position).length() < 1e-5 * scale, "case {case} sample {k}: position");
            assert!((g.arc_length as f64 - c.arc_length).abs() < 1e-5 * scale, "case {case} sample {k}: arc length");
            // The segment's chord is the Gauss points' derivatives summed (the stage's own
            // derivative-alone evaluation, `curve_derivative`, against the CPU's full one).
            let chord = DVec3::from_array(g.chord.map(f64::from));
            assert!((chord - c.chord).length() < 1e-5 * scale, "case {case} sample {k}: chord {chord} vs {}", c.chord);
            let gx = DVec3::from_array(g.frame_x.map(f64::from));
            worst_x = worst_x.max((gx - c.frame.x).length());
            assert!(
                (gx - c.frame.x).length() < FRAME_X_TOLERANCE,
                "case {case} sample {k}: frame x {gx:?} vs {:?}\n{json}",
                c.frame.x
            );
            let cl = table.lcf_at(c.t);
            assert!(
                (g.theta as f64 - cl.theta).abs() < 1e-4 * (1.0 + cl.theta.abs()),
                "case {case} sample {k}: θ {} vs {}",
                g.theta,
                cl.theta
            );
            assert!((g.scale as f64 - cl.scale).abs() < 1e-4, "case {case} sample {k}: scale");
        }
        eprintln!("case {case} ({}): frame x off by at most {worst_x:.1e}", r.curves[0].frames.method.name());
    }
}

#[test]
fn chunked_dispatch_matches_cpu() {
    let Some(ctx) = gpu("chunked_dispatch_matches_cpu") else { return };
    let json = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
        "pose":{"control_points":[[0,0,0],[1,0.8,0],[2,0,0.8],[3,-0.8,0],[4,0,0]]},
        "twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":300}]}}]}"#;
    let scene = BoundScene::bind(rig(json), shapes::tube(0.0, 4.0, 0.3, 400, 64).positions).unwrap();
    let engine = GpuEngine::with_chunk_limit(ctx, &scene.rig, &scene.bindings, &scene.rest_positions, 1000).unwrap();
    // 25,602 vertices in chunks of at most 1000, rounded down to whole 64-vertex workgroups
    // (so each chunk's part of the output buffers is 256-byte aligned): 26 of 960 and one of 642.
    assert_eq!(scene.bindings.len(), 25_602);
    assert_eq!(engine.chunk_count(), 27, "chunks of 960 vertices, the last one partial");
    check_scene("chunks of 1000", Judged::Gpu(ctx), &scene, Some(1000));
}

/// Ten million vertices: beyond lavapipe's 128 MiB storage binding (5.6 M vertices of 24 bytes),
/// so the engine must split. Bindings are generated directly (binding 10 M vertices is the CPU
/// binder's job, measured in benches).
#[test]
fn ten_million_vertices_in_chunks_match_cpu() {
    let Some(ctx) = gpu("ten_million_vertices_in_chunks_match_cpu") else { return };
    let json = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
        "pose":{"control_points":[[0,0,0],[1,1,0],[2,0,1],[3,-1,0],[4,0,0]]},
        "frames":{"method":"rotation_minimizing"},
        "twist":{"interpolation":"cubic","keys":[{"t":0,"degrees":0},{"t":0.5,"degrees":200},{"t":1,"degrees":90}]}}]}"#;
    let r = rig(json);
    let scene = BoundScene::bind(r.clone(), Vec::new()).unwrap();
    let n = 10_000_000;
    let mut rng = Rng(10);
    let bindings: Vec<Binding> = (0..n)
        .map(|_| {
            let a = rng.range(0.0, std::f64::consts::TAU);
            let rad = rng.range(0.0, 0.3);
            Binding { curve: 0, t: rng.unit(), u: rad * a.cos(), v: rad * a.sin(), w: 0.0, weight: 1.0 }
        })
        .collect();
    let mut engine = GpuEngine::from_parts(ctx, &r, &bindings, &[]).unwrap();
    assert!(engine.chunk_count() >= 2, "10 M vertices must not fit one binding on this adapter");
    engine.pose(&hierarchy::resolve(&r, &scene.rest_tables).unwrap()).unwrap();
    let gpu_out = engine.read_positions().unwrap();
    let (_, tables) = scene.pose(&r).unwrap();
    // The CPU reference on the f32-rounded bindings the GPU was given: the comparison is of the
    // deformation, not of the upload's rounding.
    let rest = vec![DVec3::ZERO; n];
    let rounded: Vec<Binding> = bindings
        .iter()
        .map(|b| Binding { t: b.t as f32 as f64, u: b.u as f32 as f64, v: b.v as f32 as f64, ..*b })
        .collect();
    let cpu = axdeform::deform::deform(&rounded, &rest, &tables);
    assert_close("10M vertices", &cpu, &gpu_out, POSITION_TOLERANCE * bbox_diagonal(&cpu));
}

/// Any wgpu validation error inside a checked scope becomes an error, even with no assertion
/// watching: a buffer mapped at creation must have a size that is a multiple of 4.
#[test]
fn validation_errors_are_caught_by_error_scopes() {
    let Some(ctx) = gpu("validation_errors_are_caught_by_error_scopes") else { return };
    let r = ctx.checked("a bad buffer", || {
        let _ = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("bad"),
            size: 3,
            usage: wgpu::BufferUsages::MAP_WRITE,
            mapped_at_creation: true,
        });
        Ok(())
    });
    let e = r.unwrap_err();
    assert!(matches!(e, axdeform::Error::GpuValidation(_)), "the validation variant: {e:?}");
    assert!(e.is_gpu_failure() && e.exit_code() == 1);
    let e = e.to_string();
    assert!(e.starts_with("GPU error: validation: a bad buffer: "), "{e}");
    // And the device still works afterwards.
    assert!(ctx.checked("nothing", || Ok(())).is_ok());
}

/// A device lost mid-run is a clear error, not a hang or a panic.
#[test]
fn lost_device_is_an_error_not_a_hang() {
    if gpu("lost_device_is_an_error_not_a_hang").is_none() {
        return;
    }
    // Its own context: the shared one must survive for the other tests.
    let ctx = axdeform::gpu::GpuContext::new().unwrap();
    let scene = BoundScene::bind(
        rig(r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]}"#),
        shapes::tube(0.0, 3.0, 0.2, 10, 8).positions,
    )
    .unwrap();
    let mut engine = GpuEngine::new(&ctx, &scene).unwrap();
    ctx.device.destroy();
    let clock = std::time::Instant::now();
    let r =
        engine.pose(&hierarchy::resolve(&scene.rig, &scene.rest_tables).unwrap()).and_then(|_| engine.read_positions());
    let e = r.expect_err("a destroyed device cannot pose");
    assert!(matches!(e, axdeform::Error::GpuLost(_)), "the lost-device variant: {e:?}");
    assert!(e.is_gpu_failure());
    let e = e.to_string();
    assert!(e.starts_with("GPU error: device lost: "), "{e}");
    assert!(clock.elapsed().as_secs() < 60, "no hang");
}

/// Every frame method × every interpolation × open and closed, explicitly (the random rigs
/// above sample the same space; this makes sure no combination is left out).
#[test]
fn gpu_matches_cpu_on_every_method_interpolation_and_closure() {
    let backends = judged("gpu_matches_cpu_on_every_method_interpolation_and_closure");
    let mesh = shapes::tube(-0.2, 4.2, 0.3, 40, 10);
    for method in ["normal_projection", "frenet", "rotation_minimizing"] {
        for interp in ["linear", "cosine", "cubic"] {
            for closed in [false, true] {
                let json = format!(
                    r#"{{"version":1,"samples_per_curve":512,"curves":[{{"name":"c","closed":{closed},
                    "control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0],[4,1,0]],
                    "pose":{{"control_points":[[0,0,0],[1,0.7,0.2],[2,0,0.9],[3,-0.6,0.1],[4,0,-0.4],[4.2,1,0]]}},
                    "frames":{{"method":"{method}"}},
                    "twist":{{"interpolation":"{interp}","keys":[{{"t":0.1,"degrees":-30}},{{"t":0.45,"degrees":200}},{{"t":0.8,"degrees":60}}]}},
                    "scale":{{"interpolation":"{interp}","keys":[{{"t":0.2,"value":1.2}},{{"t":0.7,"value":0.6}}]}}}}]}}"#
                );
                let scene = BoundScene::bind(rig(&json), mesh.positions.clone()).unwrap();
                for &b in &backends {
                    check_scene(&format!("{method} {interp} closed={closed}"), b, &scene, None);
                }
            }
        }
    }
}

/// The spans pass against its CPU twin: `Span::between` over the GPU's own posed samples, so
/// only the spans pass's f32 arithmetic is under test.
#[test]
fn gpu_spans_match_their_cpu_twin() {
    use axdeform::frames::spans::Span;
    use axdeform::frames::table::{KeyedSample, Sample};
    let Some(ctx) = gpu("gpu_spans_match_their_cpu_twin") else { return };
    let mut rng = Rng(77);
    for case in 0..6 {
        let mut json = random_rig(&mut rng, 4.0);
        if case % 2 == 1 {
            json = json.replace("\"degree\":", "\"closed\":true,\"degree\":");
        }
        let r = rig(&json);
        let scene = BoundScene::bind(r.clone(), vec![DVec3::ZERO]).unwrap();
        let mut engine = GpuEngine::from_parts(ctx, &r, &scene.bindings, &scene.rest_positions).unwrap();
        engine.pose(&hierarchy::resolve(&r, &scene.rest_tables).unwrap()).unwrap();
        let samples = engine.read_samples().unwrap();
        let spans = engine.read_spans().unwrap();
        let v = |a: [f32; 3]| DVec3::from_array(a.map(f64::from));
        let to_cpu = |g: &axdeform::gpu::types::GpuSample| {
            let sample = Sample {
                t: 0.0,
                position: v(g.position),
                d1: v(g.d1),
                chord: v(g.chord),
                arc_length: g.arc_length.into(),
                frame: axdeform::frames::Frame::from_zx(v(g.frame_z), v(g.frame_x)),
                curvature: g.curvature.into(),
                normal: v(g.normal),
            };
            let keyed = KeyedSample {
                theta: g.theta.into(),
                dtheta: g.dtheta.into(),
                scale: g.scale.into(),
                dscale: g.dscale.into(),
                exact: g.exact == 1,
            };
            (sample, keyed)
        };
        let n = samples.len();
        let h = 1.0 / (n - 1) as f64;
        let size = f64::from(engine.read_states().unwrap()[0].length);
        for k in 0..n - 1 {
            let (a, ka) = to_cpu(&samples[k]);
            let (b, kb) = to_cpu(&samples[k + 1]);
            let want = Span::between(&a, &ka, &b, &kb, h);
            let got = &spans[k];
            let xyz = |c: [f32; 4]| DVec3::new(c[0].into(), c[1].into(), c[2].into());
            let close = |what: &str, g: DVec3, w: DVec3, scale: f64| {
                assert!((g - w).length() <= 1e-5 * scale, "case {case} span {k} {what}: {g} vs {w}\n{json}");
            };
            close("c0", xyz(got.c0), want.origin[0], size);
            // The other coefficients are of the order of the segment (c1 = c′·h) or smaller
            // (c2, c3 and the tangent's are differences of such terms): f32 keeps them to a few
            // ulps of the segment's size, so they are compared at 1e-5 of it, not of the curve.
            let step = (a.d1.length() + b.d1.length()) * h + a.chord.length();
            for (i, c) in [got.c1, got.c2, got.c3].into_iter().enumerate() {
                close(&format!("origin coefficient c{}", i + 1), xyz(c), want.origin[i + 1], step);
            }
            // tangent[0] = c′(t_k)·h is the origin's c1: the GPU stores it once.
            close("tangent d0 (= c1)", xyz(got.c1), want.tangent[0], step);
            close("tangent d1", xyz(got.d1), want.tangent[1], step);
            close("tangent d2", xyz(got.d2), want.tangent[2], step);
            let theta = [got.c0[3], got.c1[3], got.c2[3], got.c3[3]].map(f64::from);
            let scale = [got.d1[3], got.d2[3], got.more[0], got.more[1]].map(f64::from);
            for i in 0..4 {
                let tol = 1e-5 * (1.0 + want.theta[0].abs());
                assert!((theta[i] - want.theta[i]).abs() <= tol, "case {case} span {k}: θ coefficient {i}");
                assert!((scale[i] - want.scale[i]).abs() <= 1e-5 * 2.0, "case {case} span {k}: scale coefficient {i}");
            }
            let turn = (f64::from(got.more[2]), f64::from(got.more[3]));
            assert!((turn.0 - ka.theta.cos()).abs() < 1e-5 && (turn.1 - ka.theta.sin()).abs() < 1e-5);
        }
    }
}

/// A linear twist kinks at its middle key: Hermite across that interval would be off by
/// ~r·h·Δθ'/8 (≈ 1e-3 here, 25× the tolerance), so the GPU matches the CPU there only through
/// the keyed pass. The key then moves between poses of the same engine, and the keyed vertices
/// must follow it.
#[test]
fn keyed_intervals_follow_the_keys_across_poses() {
    let Some(ctx) = gpu("keyed_intervals_follow_the_keys_across_poses") else { return };
    let axis: Vec<DVec3> = (0..6).map(|i| DVec3::new(f64::from(i) * 0.8, 0.0, 0.0)).collect();
    let bent: Vec<DVec3> = axis.iter().map(|p| *p + DVec3::new(0.0, 0.1 * p.x * p.x, 0.0)).collect();
    let json = |at: f64| {
        format!(
            r#"{{"version":1,"samples_per_curve":1024,"curves":[{{"name":"rod","control_points":{},
            "pose":{{"control_points":{}}},
            "twist":{{"interpolation":"linear","keys":[{{"t":0,"degrees":0}},{{"t":{at},"degrees":360}},{{"t":1,"degrees":0}}]}}}}]}}"#,
            points_json(&axis),
            points_json(&bent)
        )
    };
    // Rings ~0.002 apart: several in every table interval (0.004 long).
    let mesh = shapes::tube(0.0, 4.0, 0.3, 2000, 8);
    let first = BoundScene::bind(rig(&json(0.5)), mesh.positions.clone()).unwrap();
    let mut engine = GpuEngine::new(ctx, &first).unwrap();
    for at in [0.5, 0.31, 0.5] {
        let r = rig(&json(at));
        let scene = BoundScene { rig: r.clone(), ..first.clone_rest() };
        let (_, tables) = scene.pose(&r).unwrap();
        let cpu = scene.deform_cpu(&tables);
        engine.pose(&hierarchy::resolve(&r, &scene.rest_tables).unwrap()).unwrap();
        let gpu_out = engine.read_positions().unwrap();
        assert_close(&format!("key at t = {at}"), &cpu, &gpu_out, POSITION_TOLERANCE * bbox_diagonal(&cpu));
        let fast = Judged::Fast.pose(&scene, &r, None);
        assert_close(&format!("cpu-fast: key at t = {at}"), &cpu, &fast, POSITION_TOLERANCE * bbox_diagonal(&cpu));
    }
}

/// Every demo and detection scene on each judged backend against the f64 reference (issue:
/// the fast CPU backend is checked as the GPU is, on every scene).
#[test]
fn every_demo_and_detection_scene_matches_the_reference_on_each_backend() {
    let backends = judged("every_demo_and_detection_scene_matches_the_reference_on_each_backend");
    let mut scenes = axdeform::scenes::demo_scenes();
    scenes.extend(axdeform::scenes::detection_scenes());
    for s in scenes {
        let scene = BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone()).unwrap();
        for &b in &backends {
            check_scene(s.name, b, &scene, None);
        }
    }
}

/// The benchmarks' memory-floor pass reads every binding field through `load_quad` and writes
/// through `store_quad` (the deform pass's reader and writer) into each vertex's own slot, on a
/// chunk of 150 vertices (not whole quads).
#[test]
fn memory_floor_pass_reads_every_binding_field() {
    let Some(ctx) = gpu("memory_floor_pass_reads_every_binding_field") else { return };
    let mut rng = Rng(4);
    let r = rig(&random_rig(&mut rng, 4.0));
    let scene = BoundScene::bind(r.clone(), shapes::tube(-0.2, 4.2, 0.3, 40, 10).positions).unwrap();
    let engine = GpuEngine::with_chunk_limit(ctx, &r, &scene.bindings, &scene.rest_positions, 150).unwrap();
    engine.run(|e| engine.encode_memory_floor(e)).unwrap();
    let out = engine.read_positions().unwrap();
    for (i, (b, p)) in scene.bindings.iter().zip(&out).enumerate() {
        let g = axdeform::gpu::types::GpuBinding::new(b, false);
        let want = [g.u + g.t, g.v + f32::from_bits(g.curve), g.w * g.weight];
        assert_eq!(p.map(f32::to_bits), want.map(f32::to_bits), "vertex {i}");
    }
}

/// Quads whose vertices lie in more than one span (across two curves, across a tube's caps,
/// across the span boundaries of a tube whose rings are out of step with the quads) are placed
/// by the listed pass in a chunk built with one span a quad: without it the two vertices of the
/// quad that straddles the curves would be placed from the other curve's span, 3 away, and with
/// no keys in the rig the list must still be built at the first pose. A shuffled mesh, whose
/// quads straddle spans everywhere, takes the span-sharing build. Both match the CPU.
#[test]
fn quads_straddling_spans_are_placed_from_their_own_spans() {
    let Some(ctx) = gpu("quads_straddling_spans_are_placed_from_their_own_spans") else { return };
    let rod = |y: f64| -> Vec<DVec3> { (0..5).map(|i| DVec3::new(f64::from(i), y, 0.0)).collect() };
    let bent = |p: &[DVec3], s: f64| -> Vec<DVec3> {
        p.iter().map(|q| *q + DVec3::new(0.0, s * 0.1 * q.x * q.x, 0.05 * q.x)).collect()
    };
    let (a, b) = (rod(0.0), rod(3.0));
    let json = format!(
        r#"{{"version":1,"samples_per_curve":16,"curves":[
        {{"name":"a","control_points":{},"pose":{{"control_points":{}}}}},
        {{"name":"b","control_points":{},"pose":{{"control_points":{}}}}}]}}"#,
        points_json(&a),
        points_json(&bent(&a, 1.0)),
        points_json(&b),
        points_json(&bent(&b, -1.0))
    );
    let r = rig(&json);
    // Rings of 8 (two quads), 300 rings in 15 spans, and two cap centres: 2402 vertices.
    let tube = shapes::tube(0.0, 4.0, 0.3, 300, 8).positions;
    assert_eq!(tube.len() % 4, 2, "the second tube's quads are out of step with its rings");
    let mut positions = tube.clone();
    positions.extend(tube.iter().map(|p| *p + DVec3::new(0.0, 3.0, 0.0)));

    let ordered = BoundScene::bind(r.clone(), positions.clone()).unwrap();
    let engine = GpuEngine::from_parts(ctx, &r, &ordered.bindings, &ordered.rest_positions).unwrap();
    let (one_span, stragglers) = engine.quad_layout()[0];
    assert!(one_span && stragglers >= 4, "one span a quad, with the straddling quads listed: {stragglers}");
    for b in [Judged::Gpu(ctx), Judged::Fast] {
        check_scene("ordered", b, &ordered, None);
    }

    let mut rng = Rng(8);
    for i in (1..positions.len()).rev() {
        positions.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
    }
    let shuffled = BoundScene::bind(r.clone(), positions).unwrap();
    let engine = GpuEngine::from_parts(ctx, &r, &shuffled.bindings, &shuffled.rest_positions).unwrap();
    assert_eq!(engine.quad_layout(), vec![(false, 0)], "shuffled: the span-sharing build");
    for b in [Judged::Gpu(ctx), Judged::Fast] {
        check_scene("shuffled", b, &shuffled, None);
    }
}

/// Compact bindings (t, u, v only) on one-curve chunks: the vertices past the curve's ends and in
/// its influence zone are the listed pass's, placed from their full bindings. A tube that starts
/// just before its curve (one ring past the end: w ≠ 0) and, in a second rig, an influence zone
/// that reaches only the last rings; both must take the compact build and match the CPU. A
/// two-curve mesh keeps the full bindings.
#[test]
fn compact_bindings_place_every_vertex_as_the_cpu_does() {
    let Some(ctx) = gpu("compact_bindings_place_every_vertex_as_the_cpu_does") else { return };
    let axis = r#""control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
        "pose":{"control_points":[[0,0,0],[1,0.7,0],[2,0,0.7],[3,-0.5,0],[4,0.3,0.4]]},
        "twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":120}]}"#;
    let mut past_end = shapes::tube(0.01, 4.0, 0.3, 400, 12);
    past_end.positions[0].x = -0.05; // the start cap's centre lies before t = 0: w ≠ 0
    for p in past_end.positions.iter_mut().skip(1).take(12) {
        p.x = -0.03; // so does the first ring
    }
    // One ring pushed out to radius 0.42, into the influence zone of the second rig.
    let mut bumped = shapes::tube(0.0, 4.0, 0.3, 400, 12).positions;
    for p in bumped.iter_mut().skip(1 + 12 * 200).take(12) {
        p.y *= 1.4;
        p.z *= 1.4;
    }
    let cases = [
        // No keys here: nothing near t = 0 is listed for a key, only for lying past the end.
        (
            "past the start",
            past_end.positions.clone(),
            format!(
                r#"{{"version":1,"curves":[{{"name":"rod",{}}}]}}"#,
                axis.split(",\n        \"twist\"").next().unwrap()
            ),
        ),
        (
            "influence zone",
            bumped,
            // The tube (radius 0.3) lies inside r_min; only the bumped ring reaches into the zone.
            format!(r#"{{"version":1,"curves":[{{"name":"rod",{axis},"influence":{{"r_min":0.35,"r_max":0.5}}}}]}}"#),
        ),
    ];
    for (what, positions, json) in cases {
        let scene = BoundScene::bind(rig(&json), positions).unwrap();
        let engine = GpuEngine::new(ctx, &scene).unwrap();
        let layout = engine.compact_layout();
        assert!(layout.iter().all(|&(compact, _)| compact), "{what}: {layout:?}");
        let specials: usize = layout.iter().map(|l| l.1).sum();
        assert!(specials > 0, "{what}: some vertices are the listed pass's");
        for b in [Judged::Gpu(ctx), Judged::Fast] {
            check_scene(what, b, &scene, None);
        }
    }
    // Two curves in one chunk: full bindings.
    let mut two = shapes::tube(0.0, 4.0, 0.3, 40, 12);
    two.append(&shapes::tube(0.0, 4.0, 0.3, 40, 12), |p| p + DVec3::new(0.0, 3.0, 0.0));
    let json = r#"{"version":1,"curves":[{"name":"a","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]]},
        {"name":"b","control_points":[[0,3,0],[1,3,0],[2,3,0],[3,3,0],[4,3,0]],"pose":{"control_points":[[0,3,0],[1,3.5,0],[2,3,0.5],[3,3,0],[4,3,0]]}}]}"#;
    let scene = BoundScene::bind(rig(json), two.positions).unwrap();
    let engine = GpuEngine::new(ctx, &scene).unwrap();
    assert_eq!(engine.compact_layout(), vec![(false, 0)]);
    for b in [Judged::Gpu(ctx), Judged::Fast] {
        check_scene("two curves", b, &scene, None);
    }
}

/// `cos_sin` (`wgsl/shared/frame_math.wgsl`), the stages' own cosine and sine, run on the GPU
/// over ±2000 radians against f64: within 3e-7 absolute everywhere (an implementation's builtin
/// may be off by 2^-11 ≈ 4.9e-4 and still conform to WGSL).
#[test]
fn the_stages_cos_sin_is_within_f32_rounding_of_f64_everywhere() {
    let Some(ctx) = gpu("the_stages_cos_sin_is_within_f32_rounding_of_f64_everywhere") else { return };
    let read = |f: &str| std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/wgsl/").to_owned() + f).unwrap();
    let source = format!(
        "{}{}{}\n@group(0) @binding(0) var<storage, read> xs: array<f32>;\n\
         @group(0) @binding(1) var<storage, read_write> out: array<vec2<f32>>;\n\
         @compute @workgroup_size(64) fn main(@builtin(global_invocation_id) id: vec3<u32>) {{\n\
         if id.x < arrayLength(&xs) {{ out[id.x] = cos_sin(xs[id.x]); }} }}\n",
        axdeform::gpu::shaders::PRELUDE,
        read("shared/types.wgsl"),
        read("shared/frame_math.wgsl"),
    );
    // Every quadrant's edges, π/4 multiples, tiny values, and a dense sweep.
    let mut xs: Vec<f32> = (-40_000..=40_000).map(|i| i as f32 * 0.05).collect();
    for k in -2000..=2000 {
        let q = k as f64 * std::f64::consts::FRAC_PI_4;
        xs.extend([q as f32, (q + 1e-6) as f32, (q - 1e-6) as f32]);
    }
    xs.extend([0.0, 1e-30, -1e-30, 1e-8, -1e-8]);
    let input = ctx.buffer_with("xs", bytemuck::cast_slice(&xs), wgpu::BufferUsages::STORAGE);
    let size = (xs.len() * 8) as u64;
    let output = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("out"),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("staging"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("cos_sin probe"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pipeline = ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("cos_sin probe"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: input.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: output.as_entire_binding() },
        ],
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(xs.len().div_ceil(64) as u32, 1, 1);
    }
    encoder.copy_buffer_to_buffer(&output, 0, &staging, 0, size);
    ctx.queue.submit([encoder.finish()]);
    staging.map_async(wgpu::MapMode::Read, .., |r| r.unwrap());
    ctx.wait().unwrap();
    let got: Vec<[f32; 2]> = bytemuck::pod_collect_to_vec(&staging.get_mapped_range(..).unwrap());
    let mut worst = (0.0f64, 0.0f32);
    for (x, cs) in xs.iter().zip(&got) {
        let x64 = f64::from(*x);
        let e = (f64::from(cs[0]) - x64.cos()).abs().max((f64::from(cs[1]) - x64.sin()).abs());
        if e > worst.0 {
            worst = (e, *x);
        }
    }
    eprintln!("cos_sin on {}: largest error {:.2e} at x = {}", ctx.adapter_name(), worst.0, worst.1);
    assert!(worst.0 <= 3e-7, "cos_sin is {:.2e} off at x = {}", worst.0, worst.1);
}

/// A device opened below what the stages need (WebGPU's downlevel limits: 4 storage buffers a
/// stage) is refused when an engine is made, by an `Unsupported` error naming the limit — not a
/// validation error or a lost device later.
#[test]
fn a_device_below_the_stages_limits_is_refused_naming_the_limit() {
    let Some(ctx) = gpu("a_device_below_the_stages_limits_is_refused_naming_the_limit") else { return };
    let adapter = ctx.adapter.as_ref().expect("the tests' context opened its adapter");
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("small"),
        required_limits: wgpu::Limits::downlevel_defaults(),
        ..Default::default()
    }))
    .unwrap();
    let small = axdeform::gpu::GpuContext::from_device(device, queue, adapter.get_info());
    let mesh = shapes::tube(0.0, 3.0, 0.2, 10, 8);
    let scene = BoundScene::bind(
        rig(r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]}"#),
        mesh.positions,
    )
    .unwrap();
    match GpuEngine::new(&small, &scene) {
        Err(axdeform::Error::Unsupported { message, .. }) => {
            assert!(message.contains("max_storage_buffers_per_shader_stage is 4"), "{message}");
            assert!(message.contains("need 8"), "{message}");
        }
        Err(e) => panic!("another error: {e}"),
        Ok(_) => panic!("an engine was made on a device with 4 storage buffers a stage"),
    }
    assert!(small.check_limits().is_err());
    assert!(ctx.check_limits().is_ok(), "the adapter's own limits meet the stages'");
}

/// The viewer's 3D draw (`axdeform::view::draw::Renderer`) of the posed fish, with the engine's
/// normals (lit per vertex) and without (each face lit from its screen derivatives): the same
/// pixels covered, every one of them the plain surface colour times a shade in [0.3, 1], and the
/// two lights alike on average.
#[test]
fn the_viewers_draw_lights_a_mesh_with_or_without_normals_alike() {
    use axdeform::view::camera::{Camera, Rect, framing_box};
    use axdeform::view::draw::{Colours, copyable_target, engine_and_renderer};
    let Some(ctx) = gpu("the_viewers_draw_lights_a_mesh_with_or_without_normals_alike") else { return };
    let s = axdeform::scenes::demo_scenes().into_iter().find(|s| s.name == "fish").expect("the fish");
    let rig = rig(&s.rig_json);
    let scene = BoundScene::bind(rig.clone(), s.mesh.positions.clone()).unwrap();
    let format = wgpu::TextureFormat::Rgba8Unorm;
    let (mut engine, mut renderer) = engine_and_renderer(ctx, format, &scene, &s.mesh.triangles).unwrap();
    let (posed, tables) = scene.pose(&rig).unwrap();
    engine.pose(&posed).unwrap();
    let (width, height) = (320u32, 200u32);
    let (lo, hi) = framing_box(&scene.rest_positions, &tables);
    let camera = Camera::framing(lo, hi, Rect { x: 0.0, y: 0.0, width: f64::from(width), height: f64::from(height) });
    renderer.prepare(&camera, &[]);
    let mut draw = |normals: Option<&wgpu::Buffer>| {
        let texture = copyable_target(ctx, "test.view_draw", format, (width, height));
        let target = texture.create_view(&Default::default());
        engine
            .run(|e| {
                drop(renderer.encode(
                    e,
                    &target,
                    (width, height),
                    &camera,
                    engine.positions(),
                    normals,
                    engine.flags(),
                    Colours::Plain,
                ))
            })
            .unwrap();
        axdeform::render::read_texture(ctx, &texture).unwrap()
    };
    let lit = draw(Some(engine.normals().expect("the fish has faces")));
    let faceted = draw(None);
    // The clear is 0.98 grey; a mesh pixel is (0.72, 0.76, 0.82) × shade.
    let covered = |px: &[u8]| px[0] < 240;
    let shade = |px: &[u8]| f64::from(px[2]) / (0.82 * 255.0);
    let mut shades = [0.0f64; 2];
    let mut count = 0usize;
    for (a, b) in lit.chunks_exact(4).zip(faceted.chunks_exact(4)) {
        assert_eq!(covered(a), covered(b), "the two lights cover different pixels");
        if !covered(a) {
            continue;
        }
        count += 1;
        for (k, px) in [a, b].into_iter().enumerate() {
            let s = shade(px);
            assert!((0.29..=1.01).contains(&s), "a shade of {s} ({px:?})");
            // The plain colour's proportions (8-bit rounding of a dark shade allowed for).
            let r = f64::from(px[0]) / 255.0 / 0.72;
            assert!((r - s).abs() < 0.03, "pixel {px:?}: not the plain surface colour times one shade");
            shades[k] += s;
        }
    }
    assert!(count as f64 > 0.05 * f64::from(width * height), "the fish covers only {count} pixels");
    let (mean_lit, mean_faceted) = (shades[0] / count as f64, shades[1] / count as f64);
    assert!(
        (mean_lit - mean_faceted).abs() < 0.03,
        "mean shade {mean_lit:.3} lit per vertex, {mean_faceted:.3} per face"
    );
}
