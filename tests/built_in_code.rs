//! Values an application builds in code, not read from a file: every entry that indexes by
//! them checks them first, so a bad one is an `Err` naming the problem, never a panic.

use std::path::Path;

use axdeform::curve::bspline::{BSpline, CurveDefectKind};
use axdeform::detect::Detector;
use axdeform::error::Error;
use axdeform::mesh::{self, Mesh, gltf};
use axdeform::{BoundScene, shapes};
use glam::DVec3;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

const ROD: &str = r#"{"version":1,"samples_per_curve":32,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
  "pose":{"control_points":[[0,0,0],[1,0.5,0],[2,0.5,0],[3,0,0]]}}]}"#;

fn invalid(r: Result<impl std::fmt::Debug, Error>, place: &str, says: &str) {
    match r {
        Err(Error::Invalid { place: p, message }) => {
            assert_eq!(p, place, "{message}");
            assert!(message.contains(says), "{place}: {message}");
        }
        other => panic!("{place}: expected Error::Invalid, got {other:?}"),
    }
}

fn tube() -> Mesh {
    shapes::tube(0.0, 3.0, 0.2, 12, 8)
}

#[test]
fn a_mesh_built_in_code_is_checked() {
    let good = tube();
    assert_eq!(Mesh::new(good.positions.clone(), good.triangles.clone()).unwrap(), good);
    let mut far = good.triangles.clone();
    far[5][2] = 999_999;
    invalid(Mesh::new(good.positions.clone(), far), "mesh.triangles[5]", "names a vertex past the mesh's");
    let mut nan = good.positions.clone();
    nan[3].y = f64::NAN;
    invalid(Mesh::new(nan, good.triangles.clone()), "mesh.positions[3]", "is not finite");
    // A mesh whose public fields were changed after it was checked: the entries check again.
    let mut broken = good.clone();
    broken.triangles.push([0, 1, 10_000]);
    let face = "mesh.triangles[".to_owned() + &good.triangles.len().to_string() + "]";
    invalid(broken.check(), &face, "past the mesh's");
    assert_eq!(broken.vertex_normals().len(), good.positions.len(), "normals skip the bad face");
    let dir = crate::common::scratch("built_mesh");
    for ext in ["obj", "ply", "glb"] {
        let out = dir.join(format!("m.{ext}"));
        invalid(mesh::write_mesh(&out, &broken, None), &face, "past the mesh's");
        assert!(!out.exists(), "nothing written for .{ext}");
        // Colours, one a vertex, or none.
        let e = mesh::write_mesh(&out, &good, Some(&[[1.0, 0.0, 0.0]; 4])).unwrap_err().to_string();
        assert!(e.contains("4 colours for a mesh of"), "{e}");
        assert!(!out.exists());
    }
    // The writers themselves, called with arrays of other lengths.
    let mut sink = Vec::new();
    let e = mesh::obj::write_obj(&mut sink, &good, &good.positions[..3], None).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
    assert!(e.to_string().contains("3 normals for a mesh of"), "{e}");
    let e = gltf::write_glb(&mut sink, &broken, &broken.vertex_normals(), None).unwrap_err();
    assert!(e.to_string().contains("past the mesh's"), "{e}");
}

#[test]
fn writing_a_gltf_like_its_source_checks_the_lengths() {
    let dir = crate::common::scratch("built_glb_like");
    let m = tube();
    let path = dir.join("in.glb");
    mesh::write_mesh(&path, &m, None).unwrap();
    let (read, source) = mesh::read_mesh_with_source(&path).unwrap();
    let source = source.expect("a glTF keeps its document");
    assert_eq!(source.vertex_count(), read.positions.len());
    let normals = read.vertex_normals();
    let mut sink = Vec::new();
    gltf::write_glb_like(&mut sink, &source, &read.positions, &normals, None).unwrap();
    let short = &read.positions[..read.positions.len() - 1];
    let e = gltf::write_glb_like(&mut sink, &source, short, &normals, None).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
    assert!(
        e.to_string().contains(&format!("{} positions for a mesh of {}", short.len(), read.positions.len())),
        "{e}"
    );
    let e = gltf::write_glb_like(&mut sink, &source, &read.positions, &normals[..7], None).unwrap_err();
    assert!(e.to_string().contains("7 normals"), "{e}");
    let e = gltf::write_glb_like(&mut sink, &source, &read.positions, &normals, Some(&[[0.0; 3]; 2])).unwrap_err();
    assert!(e.to_string().contains("2 colours"), "{e}");
    let frames = [gltf::BakedFrame { time: 0.0, positions: read.positions.clone(), normals: normals[..5].to_vec() }];
    let e = gltf::write_animation_glb_like(&mut sink, &source, &read, &normals, &frames).unwrap_err();
    assert!(e.to_string().contains("5 normals in frame 0"), "{e}");
    let e = gltf::write_animation_glb(&mut sink, &read, &normals, &frames).unwrap_err();
    assert!(e.to_string().contains("5 normals in frame 0"), "{e}");
}

#[test]
fn detection_and_the_engines_check_the_faces_they_are_given() {
    let m = tube();
    let rig = axdeform::rig::parse_rig(Path::new("rod.json"), ROD).unwrap();
    let scene = BoundScene::bind(rig.clone(), m.positions.clone()).unwrap();
    let mut far = m.triangles.clone();
    far[2] = [0, 1, m.positions.len() as u32];
    invalid(Detector::of_scene(&scene, &far).map(drop), "mesh.triangles[2]", "past the mesh's");
    invalid(axdeform::prevent::Preventer::cpu(&scene, &far).map(drop), "mesh.triangles[2]", "past the mesh's");
    invalid(axdeform::fast::FastDeformer::new(&scene, &far).map(drop), "mesh.triangles[2]", "past the mesh's");
    let bindings = &scene.bindings[..10];
    invalid(
        Detector::new(rig.detect, bindings, &scene.rest_positions, &scene.rest_tables, &m.triangles).map(drop),
        "bindings",
        "10 bindings for",
    );
    let mut off = scene.bindings.clone();
    off[4].curve = 3;
    invalid(
        Detector::new(rig.detect, &off, &scene.rest_positions, &scene.rest_tables, &m.triangles).map(drop),
        "bindings[4]",
        "curve 3",
    );
    let mut nan = scene.rest_positions.clone();
    nan[1].x = f64::INFINITY;
    invalid(
        Detector::new(rig.detect, &scene.bindings, &nan, &scene.rest_tables, &m.triangles).map(drop),
        "rest_positions[1]",
        "is not finite",
    );
    invalid(BoundScene::bind(rig, nan).map(drop), "rest_positions[1]", "is not finite");
}

#[test]
fn a_curve_is_changed_only_through_what_rebuilds_it() {
    let points: Vec<DVec3> = (0..5).map(|i| DVec3::new(f64::from(i), 0.0, 0.0)).collect();
    let c = BSpline::from_control_points(&points, 3, false).unwrap();
    assert_eq!((c.degree(), c.closed(), c.control_points().len(), c.knots().len()), (3, false, 5, 9));
    // New points: the evaluation follows them (the cache is rebuilt, never stale).
    let lifted: Vec<DVec3> = points.iter().map(|p| *p + DVec3::Y).collect();
    let d = c.with_distinct_points(&lifted).unwrap();
    assert!((d.position(0.37) - (c.position(0.37) + DVec3::Y)).length() < 1e-12);
    assert!(d.is_consistent());
    assert_eq!(
        c.with_distinct_points(&lifted[..4]).unwrap_err(),
        CurveDefectKind::WrongPointCount { expected: 5, given: 4 }
    );
    let mut bad = lifted.clone();
    bad[2].z = f64::NAN;
    assert_eq!(c.with_distinct_points(&bad).unwrap_err(), CurveDefectKind::NotFinite(2));
    assert_eq!(BSpline::from_control_points(&bad, 3, false).unwrap_err(), CurveDefectKind::NotFinite(2));
}

/// Random meshes, good and broken: `Mesh::new` accepts exactly the good ones, and every entry
/// that takes a mesh answers a broken one with an error, not a panic.
#[test]
fn random_meshes_are_accepted_exactly_when_they_are_good() {
    let mut runner = TestRunner::new_with_rng(
        Config { cases: 300, failure_persistence: None, ..Config::default() },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    let rig = axdeform::rig::parse_rig(Path::new("rod.json"), ROD).unwrap();
    // A good mesh of 1–40 vertices, then one defect or none: a coordinate made NaN or
    // infinite, or a corner pointed past the vertices.
    let meshes = (1usize..40).prop_flat_map(|n| {
        (
            prop::collection::vec((-1.0f64..4.0, -1.0f64..1.0, -1.0f64..1.0), n),
            prop::collection::vec((0..n as u32, 0..n as u32, 0..n as u32), 0..30),
            (0u8..4, any::<prop::sample::Index>(), 0u32..3),
        )
    });
    let (good, bad) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    runner
        .run(&meshes, |(points, faces, (defect, at, past))| {
            let mut positions: Vec<DVec3> = points.iter().map(|&(x, y, z)| DVec3::new(x, y, z)).collect();
            let mut triangles: Vec<[u32; 3]> = faces.iter().map(|&(a, b, c)| [a, b, c]).collect();
            let n = positions.len();
            match defect {
                1 => positions[at.index(n)].y = f64::NAN,
                2 => positions[at.index(n)].z = f64::NEG_INFINITY,
                3 if !triangles.is_empty() => {
                    let f = at.index(triangles.len());
                    triangles[f][past as usize] = (n as u32).saturating_add(past * 1000);
                }
                _ => {}
            }
            let finite = positions.iter().all(|p| p.is_finite());
            let in_range = triangles.iter().flatten().all(|&v| (v as usize) < n);
            let checked = Mesh::new(positions.clone(), triangles.clone());
            prop_assert_eq!(checked.is_ok(), finite && in_range, "{:?}", checked.err());
            let mesh = Mesh { positions: positions.clone(), triangles: triangles.clone() };
            let _ = mesh.vertex_normals();
            let mut sink = Vec::new();
            let normals = vec![DVec3::Z; n];
            prop_assert_eq!(mesh::ply::write_ply(&mut sink, &mesh, &normals, None).is_ok(), finite && in_range);
            match BoundScene::bind(rig.clone(), positions) {
                Ok(scene) => {
                    prop_assert!(finite);
                    let detector = Detector::of_scene(&scene, &triangles);
                    prop_assert_eq!(detector.is_ok(), in_range);
                    prop_assert_eq!(axdeform::fast::FastDeformer::new(&scene, &triangles).is_ok(), in_range);
                }
                Err(e) => prop_assert!(!finite, "{e}"),
            }
            if finite && in_range {
                good.set(good.get() + 1)
            } else {
                bad.set(bad.get() + 1)
            }
            Ok(())
        })
        .unwrap();
    assert!(good.get() > 30 && bad.get() > 30, "both kinds drawn: {} good, {} bad", good.get(), bad.get());
}

/// Posing takes the engine alone (`&mut self`: the signature below does not compile otherwise),
/// so threads that share one hold it behind a lock from the upload to the read-back, and each
/// reads its own pose: two threads posing two rigs a hundred times each through one engine
/// always read back what that rig gives alone.
#[test]
fn threads_sharing_an_engine_each_read_their_own_pose() {
    use axdeform::gpu::GpuEngine;
    use axdeform::pose::hierarchy::{self, PosedCurve};
    let _: fn(&mut GpuEngine, &[PosedCurve]) -> Result<(), Error> = GpuEngine::pose;
    let _: fn(&mut GpuEngine, &[PosedCurve]) -> Result<(), Error> = GpuEngine::upload_pose;
    let Some(ctx) = crate::common::gpu("threads_sharing_an_engine_each_read_their_own_pose") else { return };
    let m = tube();
    let rig = axdeform::rig::parse_rig(Path::new("rod.json"), ROD).unwrap();
    let scene = BoundScene::bind(rig.clone(), m.positions.clone()).unwrap();
    let mut engine = GpuEngine::new(ctx, &scene).unwrap();
    let poses: Vec<Vec<PosedCurve>> = [0.5, -0.8]
        .iter()
        .map(|&y| {
            let mut r = rig.clone();
            r.curves[0].handles = vec![
                axdeform::rig::Handle::at(0.0).position(DVec3::ZERO),
                axdeform::rig::Handle::at(0.5).position(DVec3::new(1.5, y, 0.0)),
                axdeform::rig::Handle::at(1.0).position(DVec3::new(3.0, 0.0, 0.0)),
            ];
            hierarchy::resolve(&r, &scene.rest_tables).unwrap()
        })
        .collect();
    let alone: Vec<Vec<[f32; 3]>> = poses
        .iter()
        .map(|p| {
            engine.pose(p).unwrap();
            engine.read_positions().unwrap()
        })
        .collect();
    assert_ne!(alone[0], alone[1], "the two poses differ");
    let shared = std::sync::Mutex::new(engine);
    std::thread::scope(|s| {
        for (posed, want) in poses.iter().zip(&alone) {
            let shared = &shared;
            s.spawn(move || {
                for _ in 0..100 {
                    let mut engine = shared.lock().unwrap();
                    engine.pose(posed).unwrap();
                    assert_eq!(&engine.read_positions().unwrap(), want, "a thread read another's pose");
                }
            });
        }
    });
}

/// A rig's pose has one source: `CurveRig::set_pose` changes the points and the spline
/// together (posing then follows it), and a rig whose spline was changed alone is refused
/// wherever a rig enters, naming the curve.
#[test]
fn a_rigs_pose_is_changed_through_its_points() {
    use axdeform::rig::{CurvePoints, PointKind};
    let rig = axdeform::rig::parse_rig(Path::new("rod.json"), ROD).unwrap();
    let scene = BoundScene::bind(rig.clone(), tube().positions).unwrap();
    let mut lifted = rig.clone();
    let points: Vec<DVec3> = rig.curves[0].pose_points.points.iter().map(|p| *p + DVec3::Z).collect();
    lifted.curves[0].set_pose(CurvePoints { kind: PointKind::Control, points }).unwrap();
    lifted.validate().unwrap();
    let (before, after) = (scene.deform(&rig).unwrap(), scene.deform(&lifted).unwrap());
    assert!(before.iter().zip(&after).all(|(a, b)| (*b - *a - DVec3::Z).length() < 1e-9), "the pose moved by +Z");
    let mut stale = rig.clone();
    stale.curves[0].pose = stale.curves[0].pose.map_points(|p| p + DVec3::Z);
    invalid(scene.deform(&stale).map(drop), "curves[0].pose", "the pose spline is not the one its points make");
    let few = CurvePoints { kind: PointKind::Control, points: vec![DVec3::ZERO; 2] };
    assert!(lifted.curves[0].set_pose(few).is_err(), "two points make no cubic");
}
