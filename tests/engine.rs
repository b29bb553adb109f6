//! The engine as a library (docs/design.md §8): one engine on a device, posed with whatever the rig
//! can change, output buffers in mesh order, normals on the GPU, read-backs blocking and not.

use axdeform::BoundScene;
use axdeform::gpu::GpuEngine;
use axdeform::mesh::bbox_diagonal;
use axdeform::pose::hierarchy;
use axdeform::shapes;

use crate::common::{assert_close, gpu, rig};

#[test]
fn one_engine_follows_poses_that_change_anything_the_rig_can() {
    let Some(ctx) = gpu("one_engine_follows_poses_that_change_anything_the_rig_can") else { return };
    let mesh = shapes::tube(-0.1, 3.1, 0.25, 60, 12);
    let base = rig(
        r#"{"version":1,"samples_per_curve":512,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]}"#,
    );
    let scene = BoundScene::bind(base.clone(), mesh.positions.clone()).unwrap();
    let mut engine = GpuEngine::from_parts(ctx, &base, &scene.bindings, &scene.rest_positions).unwrap();
    // Each pose is a rig value of the same curve with something else changed: more control
    // points and another degree, another frame method, keys added, moved and removed, handles.
    let poses = [
        r#""control_points":[[0,0,0],[1,0.5,0],[2,0.5,0],[3,0,0]]"#.to_owned(),
        r#""degree":5,"control_points":[[0,0,0],[0.4,0.3,0.1],[0.9,0.5,0],[1.3,0.2,-0.3],[1.8,-0.2,-0.2],[2.2,0,0.3],[2.6,0.4,0.1],[3,0.2,0]],
           "frames":{"method":"rotation_minimizing"},"twist":{"interpolation":"cubic","keys":[{"t":0.1,"degrees":0},{"t":0.6,"degrees":240}]}"#
            .to_owned(),
        r#""degree":2,"control_points":[[0,0,0],[1,-0.4,0.2],[2,0.3,0.5],[3,0,0.1],[3.5,0.2,0]],
           "frames":{"method":"frenet"},"twist":{"keys":[{"t":0.3,"degrees":-90},{"t":0.9,"degrees":30}]},"scale":{"keys":[{"t":0,"value":1},{"t":1,"value":0.5}]}"#
            .to_owned(),
        r#""control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],"handles":[{"t":0.5,"position":[1.5,0.6,0.2],"twist_degrees":120}]"#
            .to_owned(),
    ];
    for (i, curve) in poses.iter().enumerate() {
        let pose = rig(&format!(r#"{{"version":1,"samples_per_curve":512,"curves":[{{"name":"rod",{curve}}}]}}"#));
        let (_, tables) = scene.pose(&pose).unwrap();
        let cpu = scene.deform_cpu(&tables);
        engine
            .pose(&hierarchy::resolve(&pose, &scene.rest_tables).unwrap())
            .unwrap_or_else(|e| panic!("pose {i}: {e}"));
        let got = engine.read_positions().unwrap();
        assert_close(&format!("pose {i}: {curve}"), &cpu, &got, 1e-5 * bbox_diagonal(&cpu));
    }
}

/// Angle in radians between two directions (π/2 where either is zero).
fn angle(a: glam::DVec3, b: glam::DVec3) -> f64 {
    if a.length() == 0.0 || b.length() == 0.0 {
        return std::f64::consts::FRAC_PI_2;
    }
    a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos()
}

fn v3(p: [f32; 3]) -> glam::DVec3 {
    glam::DVec3::new(p[0].into(), p[1].into(), p[2].into())
}

#[test]
fn gpu_normals_equal_the_cpus_on_smooth_surfaces() {
    let Some(ctx) = gpu("gpu_normals_equal_the_cpus_on_smooth_surfaces") else { return };
    let tube = shapes::tube(0.0, 4.0, 0.3, 120, 24);
    let torus = shapes::torus(2.0, 0.4, 96, 16);
    let rods = r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]],
        "pose":{"control_points":[[0,0,0],[1,0.8,0],[2,0,0.8],[3,-0.6,0],[4,0,0]]},
        "twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":200}]},"scale":{"keys":[{"t":0,"value":1},{"t":1,"value":0.6}]}}]}"#;
    let ring = format!(
        r#"{{"version":1,"curves":[{{"name":"ring","closed":true,"through_points":{},"pose":{{"through_points":{}}},
        "twist":{{"interpolation":"cubic","keys":[{{"t":0,"degrees":0}},{{"t":0.5,"degrees":180}}]}}}}]}}"#,
        crate::common::points_json(&crate::common::circle_points(12, 2.0)),
        crate::common::points_json(
            &crate::common::circle_points(12, 2.0)
                .iter()
                .enumerate()
                .map(|(i, p)| *p + glam::DVec3::Y * (0.3 * (i as f64).sin()))
                .collect::<Vec<_>>()
        ),
    );
    // Ragged: the tube with a band of faces cut out (boundary vertices: open fans) and one face
    // given twice (a non-manifold edge: a fan that does not chain).
    let mut ragged = shapes::tube(0.0, 4.0, 0.3, 120, 24);
    ragged.triangles.drain(600..900);
    let twice = ragged.triangles[1000];
    ragged.triangles.push(twice);
    for (name, mesh, json) in
        [("tube", tube, rods.to_owned()), ("torus", torus, ring), ("ragged tube", ragged, rods.to_owned())]
    {
        let scene = BoundScene::bind(rig(&json), mesh.positions.clone()).unwrap();
        let mut engine = GpuEngine::new(ctx, &scene).unwrap();
        engine.set_faces(&mesh.triangles).unwrap();
        engine.pose(&hierarchy::resolve(&scene.rig, &scene.rest_tables).unwrap()).unwrap();
        let gpu_normals = engine.read_normals().unwrap();
        let gpu_positions: Vec<glam::DVec3> = engine.read_positions().unwrap().into_iter().map(v3).collect();
        // The pass itself: the CPU's normals of the very positions the GPU posed.
        let same_input = axdeform::mesh::Mesh { positions: gpu_positions, triangles: mesh.triangles.clone() };
        // The contract: the CPU reference's normals of its own (f64) pose.
        let (_, tables) = scene.pose(&scene.rig).unwrap();
        let reference =
            axdeform::mesh::Mesh { positions: scene.deform_cpu(&tables), triangles: mesh.triangles.clone() };
        // Vertices with faces (those without have none, on both sides).
        let mut on_faces = vec![false; mesh.positions.len()];
        mesh.triangles.iter().flatten().for_each(|&v| on_faces[v as usize] = true);
        for (what, cpu) in [("same positions", same_input.vertex_normals()), ("CPU pose", reference.vertex_normals())] {
            let worst =
                (0..cpu.len()).filter(|&i| on_faces[i]).map(|i| angle(cpu[i], v3(gpu_normals[i]))).fold(0.0, f64::max);
            assert!(worst < 1e-4, "{name}, {what}: normals differ by up to {worst:e} rad");
        }
        assert!(
            gpu_normals.iter().zip(&on_faces).all(|(n, f)| *f || v3(*n).length() == 0.0),
            "{name}: no faces, no normal"
        );
        // Unit length where a vertex has faces (the faces' winding).
        let unit =
            gpu_normals.iter().zip(&on_faces).filter(|(_, f)| **f).all(|(n, _)| (v3(*n).length() - 1.0).abs() < 1e-5);
        assert!(unit, "{name}: unit normals");
    }
    // A triangle naming a vertex past the mesh is refused.
    let scene = BoundScene::bind(rig(rods), shapes::tube(0.0, 4.0, 0.3, 4, 4).positions).unwrap();
    let mut engine = GpuEngine::new(ctx, &scene).unwrap();
    let e = engine.set_faces(&[[0, 1, 999]]).unwrap_err().to_string();
    assert!(e.contains("GpuEngine::set_faces: triangle [0, 1, 999] names a vertex past the engine's 18"), "{e}");
    assert!(engine.read_normals().is_err(), "no normals before faces");
}

#[test]
fn an_app_owns_its_engine_on_its_own_device_and_poses_without_waiting() {
    if gpu("an_app_owns_its_engine_on_its_own_device_and_poses_without_waiting").is_none() {
        return;
    }
    // The app opens the device itself (as a window would) and hands axdeform clones of it.
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).unwrap();
    let (device, queue) = pollster::block_on(
        adapter.request_device(&wgpu::DeviceDescriptor { required_limits: adapter.limits(), ..Default::default() }),
    )
    .unwrap();
    struct App {
        engine: GpuEngine,
        device: wgpu::Device,
        queue: wgpu::Queue,
        scene: BoundScene,
    }
    let ctx = axdeform::gpu::GpuContext::from_device(device.clone(), queue.clone(), adapter.get_info());
    let mesh = shapes::tube(0.0, 3.0, 0.25, 40, 12);
    let scene = BoundScene::bind(
        rig(r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]}"#),
        mesh.positions.clone(),
    )
    .unwrap();
    let mut engine = GpuEngine::new(&ctx, &scene).unwrap();
    engine.set_faces(&mesh.triangles).unwrap();
    drop(ctx); // the engine keeps its own handle
    let mut app = App { engine, device, queue, scene };
    for frame in 0..4 {
        // Move a handle, record the pose into the app's own encoder, submit, read back later.
        let lift = 0.2 * frame as f64;
        app.scene.rig.curves[0].handles =
            vec![axdeform::rig::Handle::at(0.5).position(glam::DVec3::new(1.5, lift, 0.0))];
        let posed = hierarchy::resolve(&app.scene.rig, &app.scene.rest_tables).unwrap();
        let mut encoder = app.device.create_command_encoder(&Default::default());
        app.engine.encode_pose(&mut encoder, &posed).unwrap();
        app.queue.submit([encoder.finish()]);
        let pending = app.engine.read_positions_async();
        let got = loop {
            if let Some(r) = pending.poll() {
                break r.unwrap();
            }
            std::thread::yield_now();
        };
        let (_, tables) = app.scene.pose(&app.scene.rig).unwrap();
        let cpu = app.scene.deform_cpu(&tables);
        assert_close(&format!("frame {frame}"), &cpu, &got, 1e-5 * bbox_diagonal(&cpu));
        // The flags read the same way: one a vertex, nothing set with detection off.
        let pending = app.engine.read_flags_async();
        let flags = loop {
            if let Some(r) = pending.poll() {
                break r.unwrap();
            }
            std::thread::yield_now();
        };
        assert_eq!(flags.len(), cpu.len());
        assert!(flags.iter().all(|&f| f == 0), "no detection, no flags");
    }
}

/// `examples/embed.rs` as a user runs it: its own device, poses drawn from the engine's buffers
/// into an offscreen texture, the last frame written as a PNG (headless, on lavapipe in CI).
#[test]
fn the_embed_example_draws_from_the_engines_buffers() {
    if gpu("the_embed_example_draws_from_the_engines_buffers").is_none() {
        return;
    }
    // `cargo test` builds the examples beside the test binaries (target/<profile>/examples).
    let exe = std::env::current_exe().unwrap();
    let example = exe.parent().and_then(|d| d.parent()).unwrap().join("examples").join("embed");
    assert!(example.exists(), "{} was not built (cargo test builds examples)", example.display());
    let out = crate::common::scratch("embed_example").join("embed.png");
    let o =
        std::process::Command::new(&example).arg(&out).env("XDG_RUNTIME_DIR", std::env::temp_dir()).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&out).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let pixels = &buf[..info.buffer_size()];
    // The shaded tube is blue on white: count it, and check it is lit (not one flat colour).
    let blue: Vec<&[u8]> = pixels.chunks(4).filter(|p| p[2] > 120 && p[2] as u32 > p[0] as u32 + 40).collect();
    let share = blue.len() as f64 / (pixels.len() / 4) as f64;
    assert!((0.03..0.6).contains(&share), "the tube covers {:.1}% of the picture", share * 100.0);
    let (lo, hi) = blue.iter().fold((255, 0), |(lo, hi), p| (lo.min(p[2]), hi.max(p[2])));
    assert!(hi - lo > 40, "shaded by its normals: blue from {lo} to {hi}");
}

/// Detection's library calls in the wrong order or with a detector of another rig are `Err`s
/// with the place and what to do, never panics; the overlap pass is prepared even where the face
/// passes cannot be.
#[test]
fn detection_calls_out_of_order_are_errors_that_say_what_to_do() {
    use axdeform::detect::Detector;
    use axdeform::error::Error;
    let Some(ctx) = gpu("detection_calls_out_of_order_are_errors_that_say_what_to_do") else { return };
    let mesh = shapes::tube(0.0, 3.0, 0.25, 40, 12);
    let json = r#"{"version":1,"samples_per_curve":64,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]}"#;
    let scene = BoundScene::bind(rig(json), mesh.positions.clone()).unwrap();
    let detector = Detector::of_scene(&scene, &mesh.triangles).unwrap();
    let mut engine = GpuEngine::new(ctx, &scene).unwrap();
    let usage = |r: Result<(), Error>, place: &str, says: &str| match r {
        Err(Error::Usage { place: p, message }) => {
            assert_eq!(p, place);
            assert!(message.contains(says), "{message}");
        }
        other => panic!("{place}: {other:?}"),
    };
    usage(engine.read_detection().map(drop), "GpuEngine::read_detection", "call prepare_detection first");
    usage(engine.read_crossing_pairs().map(drop), "GpuEngine::read_crossing_pairs", "prepare_detection");
    usage(engine.read_detection_async().map(drop), "GpuEngine::read_detection_async", "prepare_detection");
    // Before set_faces: the overlap pass is prepared, the face passes are not (said).
    usage(engine.prepare_detection(&detector), "GpuEngine::prepare_detection", "set_faces");
    assert!(!engine.detection_prepared());
    // A detector of another rig's sampling.
    let other = rig(&json.replace("64", "128"));
    let other_scene = BoundScene::bind(other, mesh.positions.clone()).unwrap();
    let wrong = Detector::of_scene(&other_scene, &mesh.triangles).unwrap();
    engine.set_faces(&mesh.triangles).unwrap();
    usage(engine.prepare_detection(&wrong), "GpuEngine::prepare_detection", "curve segments");
    engine.prepare_detection(&detector).unwrap();
    assert!(engine.detection_prepared() && !engine.rest_zone_ready());
    // New faces make the prepared detection stale: it must be prepared again.
    engine.set_faces(&mesh.triangles).unwrap();
    assert!(!engine.detection_prepared());
}

#[test]
fn the_engine_and_its_context_are_send_and_sync() {
    // An app keeps them in shared state (an ECS resource) without a wrapper.
    fn shared<T: Send + Sync>() {}
    shared::<GpuEngine>();
    shared::<axdeform::gpu::GpuContext>();
    shared::<BoundScene>();
}

#[test]
fn async_read_backs_see_what_was_submitted_before_them() {
    let Some(ctx) = gpu("async_read_backs_see_what_was_submitted_before_them") else { return };
    let mesh = shapes::tube(0.0, 3.0, 0.2, 30, 8);
    let straight = rig(r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]}"#);
    let bent = rig(
        r#"{"version":1,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],"pose":{"control_points":[[0,0,0],[1,1,0],[2,1,0],[3,0,0]]}}]}"#,
    );
    let scene = BoundScene::bind(straight.clone(), mesh.positions.clone()).unwrap();
    let mut engine = GpuEngine::new(ctx, &scene).unwrap();
    engine.pose(&hierarchy::resolve(&straight, &scene.rest_tables).unwrap()).unwrap();
    let first = engine.read_positions().unwrap();
    // The bent pose recorded into the app's encoder, not submitted: the read-back started now
    // sees the pose submitted before it.
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    engine.encode_pose(&mut encoder, &hierarchy::resolve(&bent, &scene.rest_tables).unwrap()).unwrap();
    let pending = engine.read_positions_async();
    let seen = loop {
        if let Some(v) = pending.poll() {
            break v.unwrap();
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    };
    assert_eq!(seen, first, "an unsubmitted pose is not seen");
    // Submitted, the next read-back sees it.
    ctx.queue.submit([encoder.finish()]);
    let pending = engine.read_positions_async();
    let after = loop {
        if let Some(v) = pending.poll() {
            break v.unwrap();
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    };
    let (_, tables) = scene.pose(&bent).unwrap();
    let cpu = scene.deform_cpu(&tables);
    assert_close("submitted pose", &cpu, &after, 1e-5 * bbox_diagonal(&cpu));
}

/// The awaited twins the web page uses (`PendingRead::values`, `PendingDetection::arrived` with
/// `GpuEngine::detection_from`) give what the blocking reads give, here awaited on native.
#[test]
fn awaited_read_backs_give_what_the_blocking_ones_give() {
    let Some(ctx) = gpu("awaited_read_backs_give_what_the_blocking_ones_give") else { return };
    let s = axdeform::scenes::detection_scenes().into_iter().find(|s| s.name == "u_rod_tight").unwrap();
    let scene = BoundScene::bind(rig(&s.rig_json), s.mesh.positions.clone()).unwrap();
    let detector = axdeform::detect::Detector::of_scene(&scene, &s.mesh.triangles).unwrap();
    let mut engine = GpuEngine::new(ctx, &scene).unwrap();
    engine.set_faces(&s.mesh.triangles).unwrap();
    engine.set_detection(true, &scene.rig);
    engine.prepare_detection(&detector).unwrap();
    engine.set_rest_contacts(detector.rest_contacts()).unwrap();
    let (posed, tables) = scene.pose(&scene.rig).unwrap();
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    engine.encode_pose(&mut encoder, &posed).unwrap();
    engine.upload_detection(&detector.sections, &detector.broad_phase(&tables)).unwrap();
    engine.encode_detect(&mut encoder);
    ctx.queue.submit([encoder.finish()]);
    let positions = pollster::block_on(engine.read_positions_async().values()).unwrap();
    assert_eq!(positions, engine.read_positions().unwrap());
    let arrived = pollster::block_on(engine.read_detection_async().unwrap().arrived()).unwrap();
    let awaited = engine.detection_from(&arrived).unwrap();
    let blocking = engine.read_detection().unwrap();
    assert!(!awaited.flagged.is_empty(), "the tight U is flagged");
    assert_eq!(awaited.flagged, blocking.flagged);
    assert_eq!(awaited.folds, blocking.folds);
}

#[test]
fn only_what_does_not_fit_the_adapter_falls_back_a_misuse_is_an_error() {
    use axdeform::Error;
    use axdeform::posing::{Backend, run_with_fallback};
    let Some(ctx) = gpu("only_what_does_not_fit_the_adapter_falls_back_a_misuse_is_an_error") else { return };
    let unsupported = || Error::Unsupported { place: "GpuEngine::set_faces".into(), message: "too large".into() };
    let usage = || Error::Usage { place: "GpuEngine::prepare_detection".into(), message: "no faces given".into() };
    let mut notes = Vec::new();
    let r = run_with_fallback(
        Backend::Auto,
        Some(ctx),
        &mut notes,
        Backend::CpuFast,
        |_| Err::<u32, _>(unsupported()),
        || Ok(7),
    );
    assert_eq!(r.unwrap(), 7);
    assert!(notes[0].contains("does not fit the GPU") && notes[0].contains("using the fast CPU backend"), "{notes:?}");
    let r =
        run_with_fallback(Backend::Auto, Some(ctx), &mut notes, Backend::CpuFast, |_| Err::<u32, _>(usage()), || Ok(7));
    assert!(matches!(r, Err(Error::Usage { .. })), "a misuse is the answer, not a fallback: {r:?}");
    let r = run_with_fallback(
        Backend::Gpu,
        Some(ctx),
        &mut notes,
        Backend::Cpu,
        |_| Err::<u32, _>(unsupported()),
        || Ok(7),
    );
    assert!(matches!(r, Err(Error::Unsupported { .. })), "--backend gpu gets the answer: {r:?}");
    assert_eq!(unsupported().exit_code(), 3);
}
