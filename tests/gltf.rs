//! glTF 2.0 in and `.glb` out (DESIGN.md §4): round trips keep positions and faces, nodes'
//! transforms are applied, strips and fans become triangles, bad files are one-line errors, and
//! what axdeform writes passes the Khronos validator.

use std::path::Path;

use axdeform::mesh::{self, Mesh};
use axdeform::shapes;
use base64::Engine as _;
use glam::DVec3;

use crate::cli::run;
use crate::common::scratch;

fn close(a: &[DVec3], b: &[DVec3], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: vertex count");
    for (i, (p, q)) in a.iter().zip(b).enumerate() {
        assert!((*p - *q).length() < 1e-6 * (1.0 + q.length()), "{what}: vertex {i}: {p} vs {q}");
    }
}

#[test]
fn round_trips_keep_positions_and_faces() {
    let dir = scratch("gltf_round_trip");
    let tube = shapes::tube(0.0, 2.0, 0.5, 7, 9);
    let colors: Vec<[f32; 3]> = (0..tube.positions.len()).map(|i| [(i % 3) as f32 / 2.0, 0.5, 0.25]).collect();
    mesh::write_mesh(&dir.join("a.obj"), &tube, None).unwrap();
    let from_obj = mesh::read_mesh(&dir.join("a.obj")).unwrap();
    mesh::write_mesh(&dir.join("b.glb"), &from_obj, Some(&colors)).unwrap();
    let glb = mesh::read_mesh(&dir.join("b.glb")).unwrap();
    assert_eq!(glb.triangles, tube.triangles, "OBJ → GLB: faces and order kept");
    close(&glb.positions, &tube.positions, "OBJ → GLB");
    mesh::write_mesh(&dir.join("c.glb"), &glb, None).unwrap();
    let again = mesh::read_mesh(&dir.join("c.glb")).unwrap();
    assert_eq!(again, glb, "GLB → GLB is exact");
    mesh::write_mesh(&dir.join("d.ply"), &again, None).unwrap();
    let ply = mesh::read_mesh(&dir.join("d.ply")).unwrap();
    assert_eq!(ply.triangles, tube.triangles, "GLB → PLY");
    close(&ply.positions, &tube.positions, "GLB → PLY");
}

/// A `.gltf` document with one embedded buffer holding `floats` then `indices`, and `rest` (the
/// JSON after the buffers: meshes, nodes, accessors, views) spliced in.
fn gltf_json(floats: &[f32], indices: &[u32], rest: &str) -> String {
    let mut bytes: Vec<u8> = floats.iter().flat_map(|f| f.to_le_bytes()).collect();
    bytes.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    let uri = base64::engine::general_purpose::STANDARD.encode(&bytes);
    format!(
        r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{uri}"}}],{rest}}}"#,
        bytes.len()
    )
}

/// One triangle's accessors and views over `gltf_json`'s buffer (3 positions, 3 u32 indices).
const TRIANGLE: &str = r#""bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":12}],
  "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
               {"bufferView":1,"componentType":5125,"count":3,"type":"SCALAR"}],
  "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1MODE}]}]"#;

const TRI_FLOATS: [f32; 9] = [0., 0., 0., 1., 0., 0., 0., 1., 0.];

fn parse(json: &str) -> Result<Mesh, axdeform::Error> {
    mesh::gltf::parse_gltf(Path::new("in.gltf"), json.as_bytes())
}

#[test]
fn nodes_are_merged_in_world_space_with_their_transforms() {
    // A parent (translated, scaled) whose child holds the triangle (translated again), and a
    // second root holding the same triangle untransformed.
    let nodes = r#","nodes":[{"translation":[1,0,0],"scale":[2,2,2],"children":[1]},{"mesh":0,"translation":[0,1,0]},{"mesh":0}],
        "scenes":[{"nodes":[0,2]}],"scene":0"#;
    let json = gltf_json(&TRI_FLOATS, &[0, 1, 2], &(TRIANGLE.replace("MODE", "") + nodes));
    let m = parse(&json).unwrap();
    let world = |p: DVec3| DVec3::new(1.0, 0.0, 0.0) + (p + DVec3::Y) * 2.0;
    let corners = [DVec3::ZERO, DVec3::X, DVec3::Y];
    let mut want: Vec<DVec3> = corners.iter().map(|&p| world(p)).collect();
    want.extend(corners);
    close(&m.positions, &want, "two nodes");
    assert_eq!(m.triangles, vec![[0, 1, 2], [3, 4, 5]], "each primitive's vertices in order, one after the other");
}

#[test]
fn strips_and_fans_become_triangles() {
    let quad: [f32; 12] = [0., 0., 0., 1., 0., 0., 0., 1., 0., 1., 1., 0.];
    let views = r#""bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":16}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                   {"bufferView":1,"componentType":5125,"count":4,"type":"SCALAR"}],
      "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"mode":MODE}]}],"nodes":[{"mesh":0}]"#;
    let strip = parse(&gltf_json(&quad, &[0, 1, 2, 3], &views.replace("MODE", "5"))).unwrap();
    assert_eq!(strip.triangles, vec![[0, 1, 2], [2, 1, 3]], "strip: alternate triangles keep the winding");
    let fan = parse(&gltf_json(&quad, &[0, 1, 3, 2], &views.replace("MODE", "6"))).unwrap();
    assert_eq!(fan.triangles, vec![[0, 1, 3], [0, 3, 2]]);
}

#[test]
fn bad_gltf_is_one_line_naming_the_place_and_nothing_is_written() {
    let dir = scratch("gltf_bad");
    std::fs::write(
        dir.join("rig.json"),
        r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]}"#,
    )
    .unwrap();
    let good = gltf_json(&TRI_FLOATS, &[0, 1, 2], &(TRIANGLE.replace("MODE", "") + r#","nodes":[{"mesh":0}]"#));
    let mut glb = Vec::new();
    mesh::gltf::write_glb(&mut glb, &parse(&good).unwrap(), &[DVec3::Z; 3], None).unwrap();
    let nan = {
        let mut f = TRI_FLOATS;
        f[4] = f32::NAN;
        gltf_json(&f, &[0, 1, 2], &(TRIANGLE.replace("MODE", "") + r#","nodes":[{"mesh":0}]"#))
    };
    let cases: Vec<(&str, &str, Vec<u8>, &str)> = vec![
        ("wrong magic", "bad.glb", [b"glTX".as_slice(), &glb[4..]].concat(), "JSON document"),
        ("truncated GLB", "bad.glb", glb[..glb.len() - 10].to_vec(), "GLB container"),
        (
            "accessor past its view",
            "bad.gltf",
            good.replace(r#""count":3,"type":"VEC3""#, r#""count":9,"type":"VEC3""#).into_bytes(),
            "meshes[0].primitives[0].attributes.POSITION: 9 elements run to byte 108 of a 36-byte buffer view",
        ),
        (
            "index out of range",
            "bad.gltf",
            gltf_json(&TRI_FLOATS, &[0, 1, 7], &(TRIANGLE.replace("MODE", "") + r#","nodes":[{"mesh":0}]"#))
                .into_bytes(),
            "meshes[0].primitives[0].indices: index 7 is past the primitive's 3 vertices",
        ),
        (
            "points",
            "bad.gltf",
            good.replace(r#""indices":1}"#, r#""indices":1,"mode":0}"#).into_bytes(),
            "meshes[0].primitives[0].mode: Points are not a surface: triangles only",
        ),
        (
            "missing external buffer",
            "bad.gltf",
            good.replace(r#""uri":"data:application/octet-stream;base64,"#, r#""uri":"missing.bin","x":""#)
                .into_bytes(),
            "buffers[0].uri: external buffer",
        ),
        (
            "non-finite position",
            "bad.gltf",
            nan.into_bytes(),
            "meshes[0].primitives[0].attributes.POSITION: vertex 1 is not finite",
        ),
        (
            "positions not float",
            "bad.gltf",
            good.replace(
                r#""componentType":5126,"count":3,"type":"VEC3""#,
                r#""componentType":5121,"count":3,"type":"VEC3""#,
            )
            .into_bytes(),
            "meshes[0].primitives[0].attributes.POSITION: positions must be float VEC3",
        ),
    ];
    for (case, name, bytes, want) in cases {
        let path = dir.join(name);
        std::fs::write(&path, &bytes).unwrap();
        let out = dir.join("out.glb");
        let (code, err) = crate::cli::deform_cpu(&path, &dir.join("rig.json"), &out, &[]);
        assert_eq!(code, 2, "{case}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{case}: one line: {err}");
        assert!(err.contains(&format!("{}: ", path.display())) && err.contains(want), "{case}: {err}");
        assert!(!out.exists(), "{case}: nothing written");
    }
}

/// The Khronos glTF validator on what `deform` writes (with colours): zero errors and zero
/// warnings. It runs where `AXDEFORM_GLTF_VALIDATOR` names a folder with the npm package
/// `gltf-validator` installed (`.ci/run` installs it and sets `AXDEFORM_REQUIRE_VALIDATOR=1`, which
/// makes its absence a failure); elsewhere it says it is skipped.
#[test]
fn written_glb_passes_the_khronos_validator() {
    let Some(folder) = std::env::var_os("AXDEFORM_GLTF_VALIDATOR") else {
        use std::io::Write;
        let required = std::env::var("AXDEFORM_REQUIRE_VALIDATOR").is_ok_and(|v| v == "1");
        assert!(!required, "AXDEFORM_REQUIRE_VALIDATOR=1 but AXDEFORM_GLTF_VALIDATOR is not set");
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED written_glb_passes_the_khronos_validator: set AXDEFORM_GLTF_VALIDATOR to a folder with the npm package gltf-validator"
        );
        return;
    };
    let dir = scratch("gltf_validator");
    let fish = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/fish");
    let out = dir.join("fish.glb");
    let (code, err) = crate::cli::deform_cpu(&fish.join("fish.obj"), &fish.join("swim.json"), &out, &["--detect"]);
    assert_eq!(code, 0, "{err}");
    let script = dir.join("validate.js");
    std::fs::write(
        &script,
        "const v = require('gltf-validator'); const fs = require('fs');\n\
         v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[2]))).then(r => {\n\
           console.log(JSON.stringify({errors: r.issues.numErrors, warnings: r.issues.numWarnings,\n\
             messages: r.issues.messages.map(m => m.code + ' ' + m.pointer)}));\n\
         }).catch(e => { console.error(e); process.exit(1); });\n",
    )
    .unwrap();
    let o = std::process::Command::new("node")
        .arg(&script)
        .arg(&out)
        .env("NODE_PATH", Path::new(&folder).join("node_modules"))
        .output()
        .expect("node runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((report["errors"].as_u64(), report["warnings"].as_u64()), (Some(0), Some(0)), "{report}");
}

/// The JSON chunk of a GLB.
fn glb_json(bytes: &[u8]) -> serde_json::Value {
    assert_eq!(&bytes[..4], b"glTF");
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&bytes[20..20 + len]).unwrap()
}

/// Validates a file with the Khronos validator when it is installed (see
/// `written_glb_passes_the_khronos_validator`): Some((errors, warnings)), or None when skipped.
fn validate(path: &Path) -> Option<(u64, u64)> {
    let folder = std::env::var_os("AXDEFORM_GLTF_VALIDATOR")?;
    let script = path.with_extension("validate.js");
    std::fs::write(
        &script,
        "const v = require('gltf-validator'); const fs = require('fs');\n\
         v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[2]))).then(r => {\n\
           console.log(JSON.stringify({errors: r.issues.numErrors, warnings: r.issues.numWarnings}));\n\
         }).catch(e => { console.error(e); process.exit(1); });\n",
    )
    .unwrap();
    let o = std::process::Command::new("node")
        .arg(&script)
        .arg(path)
        .env("NODE_PATH", Path::new(&folder).join("node_modules"))
        .output()
        .expect("node runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    Some((r["errors"].as_u64().unwrap(), r["warnings"].as_u64().unwrap()))
}

#[test]
fn animate_glb_bakes_one_morph_target_per_kept_frame() {
    let dir = scratch("gltf_animate");
    let fish = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/fish");
    let out = dir.join("swim");
    let (code, err) = run(&[
        "animate",
        "--mesh",
        &fish.join("fish.obj").display().to_string(),
        "--rig",
        &fish.join("swim.json").display().to_string(),
        "--out-dir",
        &out.display().to_string(),
        "--backend",
        "cpu",
        "--glb",
        "--glb-every",
        "2",
    ]);
    assert_eq!(code, 0, "{err}");
    let path = out.join("animation.glb");
    let bytes = std::fs::read(&path).unwrap();
    let json = glb_json(&bytes);
    // 25 frames at 24 fps, every 2nd kept: frames 0, 2, …, 24 — 13 targets, times 0 … 1 s.
    let primitive = &json["meshes"][0]["primitives"][0];
    assert_eq!(primitive["targets"].as_array().unwrap().len(), 13);
    assert_eq!(json["meshes"][0]["weights"].as_array().unwrap().len(), 13);
    let sampler = &json["animations"][0]["samplers"][0];
    assert_eq!(sampler["interpolation"], "STEP");
    let input = &json["accessors"][sampler["input"].as_u64().unwrap() as usize];
    assert_eq!(input["count"], 13);
    assert!((input["max"][0].as_f64().unwrap() - 1.0).abs() < 1e-6, "{input}");
    // The base mesh is the rest mesh, and base + target k is frame 2k as `animate` wrote it.
    let rest = mesh::read_mesh(&fish.join("fish.obj")).unwrap();
    let base = mesh::read_mesh(&path).unwrap();
    close(&base.positions, &rest.positions, "base = rest");
    let floats = |accessor: usize| -> Vec<DVec3> {
        let a = &json["accessors"][accessor];
        let view = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        let bin = 20 + u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize + 8;
        let at = bin + view["byteOffset"].as_u64().unwrap() as usize;
        (0..a["count"].as_u64().unwrap() as usize)
            .map(|i| {
                let f = |c: usize| {
                    f32::from_le_bytes(bytes[at + 12 * i + 4 * c..at + 12 * i + 4 * c + 4].try_into().unwrap())
                };
                DVec3::new(f(0).into(), f(1).into(), f(2).into())
            })
            .collect()
    };
    for k in [0usize, 5, 12] {
        let delta = floats(primitive["targets"][k]["POSITION"].as_u64().unwrap() as usize);
        let frame = mesh::read_mesh(&out.join(format!("frame_{:04}.ply", 2 * k))).unwrap();
        let posed: Vec<DVec3> = base.positions.iter().zip(&delta).map(|(b, d)| *b + *d).collect();
        close(&posed, &frame.positions, &format!("target {k} = frame {}", 2 * k));
    }
    if let Some(result) = validate(&path) {
        assert_eq!(result, (0, 0), "the validator's errors and warnings on animation.glb");
    }
}
