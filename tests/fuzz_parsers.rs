//! Bounded, seeded fuzzing of the input parsers (rig JSON, OBJ, and PLY in ascii and both binary
//! byte orders): random mutations of valid documents must give `Ok` or one clean error line
//! naming the file — never a panic, never an allocation the input cannot back.
//! The cargo-fuzz targets in `fuzz/` drive the same entry points without a bound.

use std::path::Path;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

const RIG: &str = r#"{"version":1,"samples_per_curve":64,"curves":[
 {"name":"a","degree":3,"closed":false,"control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
  "pose":{"control_points":[[0,0,0],[1,1,0],[2,1,0],[3,0,0]]},
  "frames":{"method":"frenet","up":[0,1,0],"fallback":[-1,0,0]},
  "twist":{"interpolation":"cubic","keys":[{"t":0,"degrees":0},{"t":1,"degrees":90}]},
  "scale":{"keys":[{"t":0.5,"value":2}]},"influence":{"r_min":0.1,"r_max":0.4},
  "handles":[{"t":0.4,"position":[1.2,0.6,0],"tangent":[1,0.2,0],"x":[0,0,1]},{"t":0.8,"twist_degrees":30,"scale":1.5}]},
 {"name":"b","through_points":[[0,1,0],[1,1,0],[2,1,0],[3,1,0]],"parent":{"curve":"a","t":0.5}}],
 "detect":{"local":true,"global":false},
 "animation":{"fps":24,"keyframes":[{"time":0,"curves":{"a":{"twist":{"keys":[{"t":0,"degrees":5},{"t":1,"degrees":45}]}}}}]}}"#;

const OBJ: &str = "# cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
f 1 2 3 4\nf 5 6 7 8\nf 1/1 2/2 6/3\nf -1 -2 -3\nvt 0 0\nvn 0 0 1\no x\ng y\ns off\n";

/// A document with a few bytes replaced, inserted or deleted.
fn mutated(base: &'static str) -> impl Strategy<Value = Vec<u8>> {
    mutated_bytes(base.as_bytes())
}

/// Bytes with a few bytes replaced, inserted or deleted.
fn mutated_bytes(base: &'static [u8]) -> impl Strategy<Value = Vec<u8>> {
    let edits = prop::collection::vec((0usize..base.len(), any::<u8>(), 0u8..3), 1..8);
    edits.prop_map(move |edits| {
        let mut b = base.to_vec();
        for (at, byte, kind) in edits {
            let at = at.min(b.len().saturating_sub(1));
            match kind {
                0 => b[at] = byte,
                1 => b.insert(at, byte),
                _ => {
                    b.remove(at);
                }
            }
        }
        b
    })
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config { cases, failure_persistence: None, ..Config::default() },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    )
}

fn one_clean_line(e: &axdeform::Error, file: &str) {
    let s = e.to_string();
    assert!(s.starts_with(&format!("{file}: ")), "names the file: {s}");
    assert!(!s.contains('\n'), "one line: {s}");
    assert_eq!(e.exit_code(), 2);
}

#[test]
fn mutated_rigs_never_panic() {
    // The seed itself parses: mutations start from a valid rig, so they reach every stage.
    axdeform::pose::parse_rig(Path::new("seed.json"), RIG).unwrap_or_else(|e| panic!("the seed rig: {e}"));
    runner(3000)
        .run(&mutated(RIG), |bytes| {
            let text = String::from_utf8_lossy(&bytes);
            match axdeform::pose::parse_rig(Path::new("fuzz.json"), &text) {
                Ok(rig) => {
                    // A rig that parses must pose without panicking or producing NaN.
                    let scene = axdeform::BoundScene::bind(rig.clone(), vec![glam::DVec3::new(1.0, 0.1, 0.0)]).unwrap();
                    let (_, tables) = scene.pose(&rig).unwrap();
                    prop_assert!(scene.deform_cpu(&tables).iter().all(|p| p.is_finite()));
                }
                Err(e) => one_clean_line(&e, "fuzz.json"),
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn mutated_objs_never_panic() {
    runner(5000)
        .run(&mutated(OBJ), |bytes| {
            match axdeform::mesh::obj::read_obj_from(Path::new("fuzz.obj"), &bytes[..]) {
                Ok(m) => {
                    prop_assert!(m.positions.iter().all(|p| p.is_finite()));
                    prop_assert!(m.triangles.iter().flatten().all(|&i| (i as usize) < m.positions.len()));
                }
                Err(e) => one_clean_line(&e, "fuzz.obj"),
            }
            Ok(())
        })
        .unwrap();
}

/// The PLY seeds of `fuzz/corpus/ply` (a triangle in each format) and the two inputs that once
/// crashed the reader: a list count of 1e20 (ascii) and of 0xFFFFFFFF (binary).
const PLY_SEEDS: [(&str, &[u8]); 5] = [
    ("ascii", include_bytes!("../fuzz/corpus/ply/ascii.ply")),
    ("binary_le", include_bytes!("../fuzz/corpus/ply/binary_le.ply")),
    ("binary_be", include_bytes!("../fuzz/corpus/ply/binary_be.ply")),
    ("crash_ascii_list_1e20", include_bytes!("../fuzz/corpus/ply/crash_ascii_list_1e20.ply")),
    ("crash_binary_list_ffffffff", include_bytes!("../fuzz/corpus/ply/crash_binary_list_ffffffff.ply")),
];

#[test]
fn mutated_plys_never_panic() {
    for (name, seed) in PLY_SEEDS {
        let parsed = axdeform::mesh::ply::parse_ply(Path::new("fuzz.ply"), seed);
        if name.starts_with("crash") {
            one_clean_line(&parsed.unwrap_err(), "fuzz.ply");
        } else {
            assert_eq!(parsed.unwrap_or_else(|e| panic!("{name}: {e}")).triangles, vec![[0, 1, 2]], "{name}");
        }
        runner(2000)
            .run(&mutated_bytes(seed), |bytes| {
                match axdeform::mesh::ply::parse_ply(Path::new("fuzz.ply"), &bytes) {
                    Ok(m) => {
                        prop_assert!(m.positions.iter().all(|p| p.is_finite()));
                        prop_assert!(m.triangles.iter().flatten().all(|&i| (i as usize) < m.positions.len()));
                    }
                    Err(e) => one_clean_line(&e, "fuzz.ply"),
                }
                Ok(())
            })
            .unwrap();
    }
}

#[test]
fn mutated_glbs_never_panic() {
    // A small tube as axdeform writes it (positions, normals, colours, indices).
    let tube = axdeform::shapes::tube(0.0, 1.0, 0.3, 3, 5);
    let colors = vec![[0.5f32, 0.5, 0.5]; tube.positions.len()];
    let mut glb = Vec::new();
    axdeform::mesh::gltf::write_glb(&mut glb, &tube, &tube.vertex_normals(), Some(&colors)).unwrap();
    let seed: &'static [u8] = Box::leak(glb.into_boxed_slice());
    assert_eq!(axdeform::mesh::gltf::parse_gltf(Path::new("fuzz.glb"), seed).unwrap().triangles, tube.triangles);
    runner(2000)
        .run(&mutated_bytes(seed), |bytes| {
            match axdeform::mesh::gltf::parse_gltf(Path::new("fuzz.glb"), &bytes) {
                Ok(m) => {
                    prop_assert!(m.positions.iter().all(|p| p.is_finite()));
                    prop_assert!(m.triangles.iter().flatten().all(|&i| (i as usize) < m.positions.len()));
                }
                Err(e) => one_clean_line(&e, "fuzz.glb"),
            }
            Ok(())
        })
        .unwrap();
}

/// Every test RELIABILITY.md names exists in the suite.
#[test]
fn reliability_rows_name_real_tests() {
    let root = env!("CARGO_MANIFEST_DIR");
    let table = std::fs::read_to_string(format!("{root}/RELIABILITY.md")).unwrap();
    let mut sources = String::new();
    // Rust tests (`fn name(`) and the Python module's (`def name(`, spelt `fn name(` here).
    for dir in ["tests", "src/bind", "src/frames", "src/curve", "src/view", "src/rig", "src/pose", "python/tests"] {
        for entry in std::fs::read_dir(format!("{root}/{dir}")).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "rs") {
                sources += &std::fs::read_to_string(path).unwrap();
            } else if path.extension().is_some_and(|e| e == "py") {
                sources += &std::fs::read_to_string(path).unwrap().replace("def test_", "fn test_");
            }
        }
    }
    let mut named = 0;
    for line in table.lines().filter(|l| l.starts_with('|') && !l.starts_with("|---") && !l.contains("| test |")) {
        let last = line.trim_end_matches('|').rsplit('|').next().unwrap();
        for name in last.split(',').map(|n| n.trim().trim_matches('`')).filter(|n| !n.is_empty()) {
            assert!(sources.contains(&format!("fn {name}(")), "RELIABILITY.md names `{name}`, which is not a test");
            named += 1;
        }
    }
    assert!(named >= 40, "the table names {named} tests");
}
