//! glTF 2.0 in and `.glb` out (docs/design.md §4): round trips keep positions and faces, nodes'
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
            "points alone",
            "bad.gltf",
            good.replace(r#""indices":1}"#, r#""indices":1,"mode":0}"#).into_bytes(),
            "whole file: no triangle mesh in the scene (points and lines alone are no surface)",
        ),
        (
            "skinned",
            "bad.gltf",
            gltf_json(&TRI_FLOATS, &[0, 1, 2], &(TRIANGLE.replace("MODE", "") + r#","nodes":[{"mesh":0,"skin":0},{"name":"joint"}],"skins":[{"joints":[1]}],"scenes":[{"nodes":[0,1]}],"scene":0"#))
                .into_bytes(),
            "nodes[0].skin: mesh 0 is skinned: axdeform deforms unskinned meshes",
        ),
        (
            "singular transform",
            "bad.gltf",
            gltf_json(&TRI_FLOATS, &[0, 1, 2], &(TRIANGLE.replace("MODE", "") + r#","nodes":[{"mesh":0,"scale":[1,0,1]}]"#))
                .into_bytes(),
            "nodes[0]: its world transform is singular (determinant 0e0): mesh 0 would collapse",
        ),
        (
            "missing external buffer",
            "bad.gltf",
            good.replace(r#""uri":"data:application/octet-stream;base64,"#, r#""uri":"missing.bin","x":""#)
                .into_bytes(),
            "buffers[0].uri: \"missing.bin\": external buffer",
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
                r#""componentType":5125,"count":3,"type":"VEC3""#,
            )
            .into_bytes(),
            "meshes[0].primitives[0].attributes.POSITION: positions must be VEC3 of floats or (KHR_mesh_quantization) 8/16-bit integers",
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

/// The folder rule (RELIABILITY.md, *glTF URIs*): a hostile file whose buffer or image URI points
/// at a file outside its folder — a secret the test writes beside the folder — is refused naming
/// the file, the JSON path and the URI, with exit 2 and nothing written, so no output can carry
/// the secret; a URI inside the folder with `%20` in its name reads.
#[test]
fn gltf_uris_outside_the_files_folder_are_refused_and_nothing_is_written() {
    let dir = scratch("gltf_hostile");
    let asset = dir.join("asset");
    std::fs::create_dir_all(&asset).unwrap();
    std::fs::write(
        dir.join("rig.json"),
        r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]}"#,
    )
    .unwrap();
    let mut bytes: Vec<u8> = TRI_FLOATS.iter().flat_map(|f| f.to_le_bytes()).collect();
    bytes.extend([0u32, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    // The secret outside the asset's folder: a real buffer, so a reader that followed the URI
    // would succeed and embed it.
    std::fs::write(dir.join("secret.bin"), &bytes).unwrap();
    std::fs::write(asset.join("my mesh.bin"), &bytes).unwrap();
    let secret = dir.join("secret.bin").display().to_string();
    let with_buffer = |uri: &str| {
        format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":48,"uri":"{uri}"}}],{},"nodes":[{{"mesh":0}}]}}"#,
            TRIANGLE.replace("MODE", "")
        )
    };
    let png = "data:image/png;base64,".to_owned()
        + &base64::engine::general_purpose::STANDARD.encode({
            let mut png = Vec::new();
            axdeform::render::encode_png(&mut png, 1, 1, &[1, 2, 3, 255]).unwrap();
            png
        });
    let with_image = |uri: &str| {
        with_buffer("my%20mesh.bin")
            .replace(r#","nodes""#, &format!(r#","images":[{{"uri":"{png}"}},{{"uri":"{uri}"}}],"nodes""#))
    };
    let cases = [
        ("buffers[0].uri", with_buffer("../secret.bin"), "../secret.bin", "climbs out of the file's folder"),
        ("buffers[0].uri", with_buffer("%2E%2E/secret.bin"), "%2E%2E/secret.bin", "climbs out"),
        ("buffers[0].uri", with_buffer(&secret), secret.as_str(), "an absolute path is not allowed"),
        ("buffers[0].uri", with_buffer(&format!("file://{secret}")), "file://", "the scheme \"file\" is not allowed"),
        ("images[1].uri", with_image("../secret.bin"), "../secret.bin", "climbs out of the file's folder"),
        ("images[1].uri", with_image(&secret), secret.as_str(), "an absolute path is not allowed"),
    ];
    for (place, json, uri, why) in cases {
        let path = asset.join("hostile.gltf");
        std::fs::write(&path, json).unwrap();
        for out in ["out.glb", "out.obj"] {
            let out = dir.join(out);
            let (code, err) = crate::cli::deform_cpu(&path, &dir.join("rig.json"), &out, &[]);
            assert_eq!(code, 2, "{place} {uri}: {err}");
            assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
            for part in [path.display().to_string().as_str(), place, uri, why] {
                assert!(err.contains(part), "{place} {uri}: {part:?} missing from {err}");
            }
            assert!(!out.exists(), "{place} {uri}: nothing written");
        }
    }
    // Inside the folder, percent-decoded: it reads, and the GLB written back embeds that buffer.
    let path = asset.join("fine.gltf");
    std::fs::write(&path, with_image("my%20mesh.bin")).unwrap();
    assert_eq!(parse_at(&path).positions.len(), 3);
}

fn parse_at(path: &Path) -> Mesh {
    mesh::read_mesh(path).unwrap_or_else(|e| panic!("{e}"))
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

/// A float VEC3 accessor of a GLB (tightly packed, in its binary chunk).
fn glb_vec3s(bytes: &[u8], json: &serde_json::Value, accessor: usize) -> Vec<DVec3> {
    let a = &json["accessors"][accessor];
    assert_eq!((a["componentType"].as_u64(), a["type"].as_str()), (Some(5126), Some("VEC3")));
    let view = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
    let bin = 20 + u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize + 8;
    let at = bin + view["byteOffset"].as_u64().unwrap() as usize;
    let f = |k: usize| f64::from(f32::from_le_bytes(bytes[at + 4 * k..at + 4 * k + 4].try_into().unwrap()));
    (0..a["count"].as_u64().unwrap() as usize).map(|i| DVec3::new(f(3 * i), f(3 * i + 1), f(3 * i + 2))).collect()
}

/// Validates a file with the Khronos validator when it is installed (see
/// `written_glb_passes_the_khronos_validator`): Some((errors, warnings)), or None when skipped.
fn validate(path: &Path) -> Option<(u64, u64)> {
    let folder = std::env::var_os("AXDEFORM_GLTF_VALIDATOR")?;
    let script = path.with_extension("validate.js");
    std::fs::write(
        &script,
        "const v = require('gltf-validator'); const fs = require('fs'); const path = require('path');\n\
         const file = process.argv[2];\n\
         const external = (uri) => Promise.resolve(new Uint8Array(fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(uri)))));\n\
         v.validateBytes(new Uint8Array(fs.readFileSync(file)), {uri: path.basename(file), externalResourceFunction: external}).then(r => {\n\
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
    let floats = |accessor: usize| glb_vec3s(&bytes, &json, accessor);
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

/// A textured, mirrored, quantized model the tests build themselves: two cubes drawn from one
/// mesh of 24 vertices (4 a face: the vertices split at the UV seams, as glTF exporters write
/// them) with `KHR_mesh_quantization` positions (normalized i16, required), `TEXCOORD_0`, a
/// material with an embedded PNG texture; node `left` at x = −1.5, node `right (mirrored)` at
/// x = +1.5 with scale (−0.5, 0.5, 0.5), both children of node `pair`.
fn textured_pair() -> String {
    // Faces as (axis, sign): corners counter-clockwise seen from outside.
    let mut positions: Vec<[i16; 3]> = Vec::new();
    let mut uvs: Vec<[f32; 2]> = Vec::new();
    let mut indices: Vec<u16> = Vec::new();
    for axis in 0..3 {
        for sign in [1i16, -1] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = positions.len() as u16;
            let corners = [(-1i16, -1i16), (1, -1), (1, 1), (-1, 1)];
            for (cu, cv) in corners {
                let mut p = [0i16; 3];
                p[axis] = sign * 32767;
                p[u] = cu * 32767;
                p[v] = cv * sign * 32767;
                positions.push(p);
                uvs.push([(cu + 1) as f32 / 2.0, (cv + 1) as f32 / 2.0]);
            }
            indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    let mut bytes: Vec<u8> = positions.iter().flat_map(|p| [p[0], p[1], p[2], 0]).flat_map(i16::to_le_bytes).collect();
    let uv_at = bytes.len();
    bytes.extend(uvs.iter().flatten().flat_map(|f| f.to_le_bytes()));
    let index_at = bytes.len();
    bytes.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    while !bytes.len().is_multiple_of(4) {
        bytes.push(0);
    }
    let mut png = Vec::new();
    axdeform::render::encode_png(&mut png, 2, 2, &[200, 40, 40, 255].repeat(4)).unwrap();
    let b64 = |b: &[u8]| base64::engine::general_purpose::STANDARD.encode(b);
    format!(
        r#"{{"asset":{{"version":"2.0","generator":"axdeform tests"}},
  "extensionsUsed":["KHR_mesh_quantization"],"extensionsRequired":["KHR_mesh_quantization"],
  "buffers":[{{"byteLength":{len},"uri":"data:application/octet-stream;base64,{data}"}}],
  "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{uv_at},"byteStride":8,"target":34962}},
                 {{"buffer":0,"byteOffset":{uv_at},"byteLength":{uv_len},"target":34962}},
                 {{"buffer":0,"byteOffset":{index_at},"byteLength":{index_len},"target":34963}}],
  "accessors":[{{"bufferView":0,"componentType":5122,"normalized":true,"count":24,"type":"VEC3","min":[-32767,-32767,-32767],"max":[32767,32767,32767]}},
               {{"bufferView":1,"componentType":5126,"count":24,"type":"VEC2"}},
               {{"bufferView":2,"componentType":5123,"count":36,"type":"SCALAR"}}],
  "images":[{{"uri":"data:image/png;base64,{png}"}}],
  "samplers":[{{}}],"textures":[{{"source":0,"sampler":0}}],
  "materials":[{{"name":"painted","pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}}}}],
  "meshes":[{{"name":"cube","primitives":[{{"attributes":{{"POSITION":0,"TEXCOORD_0":1}},"indices":2,"material":0}}]}}],
  "nodes":[{{"name":"pair","children":[1,2]}},
           {{"name":"left","mesh":0,"translation":[-1.5,0,0],"scale":[0.5,0.5,0.5]}},
           {{"name":"right (mirrored)","mesh":0,"translation":[1.5,0,0],"scale":[-0.5,0.5,0.5]}}],
  "scenes":[{{"nodes":[0]}}],"scene":0}}"#,
        len = bytes.len(),
        data = b64(&bytes),
        uv_len = index_at - uv_at,
        index_len = indices.len() * 2,
        png = b64(&png),
    )
}

/// Signed volume enclosed by `triangles` (positive: faces wound counter-clockwise seen from
/// outside).
fn signed_volume(m: &Mesh, triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

#[test]
fn quantized_mirrored_and_sparse_gltf_reads_right_and_its_seams_weld_closed() {
    let m = parse(&textured_pair()).unwrap();
    assert_eq!(m.positions.len(), 48);
    // Dequantized (±1 · 0.5) and placed: the left cube spans x ∈ [−2, −1], the right [1, 2].
    for (i, p) in m.positions.iter().enumerate() {
        let centre = if i < 24 { -1.5 } else { 1.5 };
        assert!(((p.x - centre).abs() - 0.5).abs() < 1e-4 || ((p.y.abs() - 0.5).abs() < 1e-4), "{i}: {p}");
        assert!(p.y.abs() <= 0.5 + 1e-4 && p.z.abs() <= 0.5 + 1e-4 && (p.x - centre).abs() <= 0.5 + 1e-4);
    }
    // The mirrored cube's faces still face out: its winding was flipped with its transform.
    let (left, right) = m.triangles.split_at(12);
    assert!((signed_volume(&m, left) - 1.0).abs() < 1e-3, "{}", signed_volume(&m, left));
    assert!((signed_volume(&m, right) - 1.0).abs() < 1e-3, "{}", signed_volume(&m, right));
    // Split at every seam, the mesh is not closed as given; welded by position for topology, it is.
    assert!(!axdeform::detect::oracle::is_closed(&m.triangles));
    let first = mesh::weld_by_position(&m.positions);
    let welded: Vec<[u32; 3]> = m.triangles.iter().map(|t| t.map(|v| first[v as usize])).collect();
    assert!(axdeform::detect::oracle::is_closed(&welded));
    // ...and detection welds it itself, so its inside test runs on glTF models.
    let r = crate::common::rig(
        r#"{"version":1,"curves":[{"name":"c","control_points":[[-2.5,0,0],[-1,0,0],[1,0,0],[2.5,0,0]]}]}"#,
    );
    let scene = axdeform::BoundScene::bind(r, m.positions.clone()).unwrap();
    assert!(axdeform::detect::Detector::of_scene(&scene, &m.triangles).unwrap().is_closed());
    // A sparse accessor: the triangle's third vertex substituted to (0, 2, 0).
    let sparse = gltf_json(
        &[TRI_FLOATS.as_slice(), &[0.0, 2.0, 0.0]].concat(),
        &[0, 1, 2, 2],
        r#""bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":48,"byteLength":12},
            {"buffer":0,"byteOffset":36,"byteLength":12},{"buffer":0,"byteOffset":60,"byteLength":4}],
          "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,2,0],
              "sparse":{"count":1,"indices":{"bufferView":3,"componentType":5125},"values":{"bufferView":2}}},
            {"bufferView":1,"componentType":5125,"count":3,"type":"SCALAR"}],
          "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],"nodes":[{"mesh":0}]"#,
    );
    let t = parse(&sparse).unwrap();
    close(&t.positions, &[DVec3::ZERO, DVec3::X, DVec3::new(0.0, 2.0, 0.0)], "sparse substitution");
}

#[test]
fn a_gltf_deformed_to_glb_keeps_its_document_and_passes_the_validator() {
    let dir = scratch("gltf_keeps");
    std::fs::write(dir.join("pair.gltf"), textured_pair()).unwrap();
    std::fs::write(
        dir.join("rig.json"),
        r#"{"version":1,"curves":[{"name":"c","control_points":[[-2.5,0,0],[-1,0,0],[1,0,0],[2.5,0,0]],
            "pose":{"control_points":[[-2.5,0,0],[-1,0.6,0],[1,0.6,0],[2.5,0,0]]},"twist":{"keys":[{"t":0,"degrees":0},{"t":1,"degrees":40}]}}]}"#,
    )
    .unwrap();
    let (code, err) =
        crate::cli::deform_cpu(&dir.join("pair.gltf"), &dir.join("rig.json"), &dir.join("out.glb"), &["--detect"]);
    assert_eq!(code, 0, "{err}");
    let (code, err) = crate::cli::deform_cpu(&dir.join("pair.gltf"), &dir.join("rig.json"), &dir.join("out.ply"), &[]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(dir.join("out.glb")).unwrap();
    let doc = glb_json(&bytes);
    let input: serde_json::Value = serde_json::from_str(&textured_pair()).unwrap();
    // Names, hierarchy, materials, textures, samplers, extensions: as given.
    for key in ["materials", "textures", "samplers", "scenes", "scene", "extensionsUsed", "extensionsRequired", "asset"]
    {
        assert_eq!(doc[key], input[key], "{key}");
    }
    let names =
        |d: &serde_json::Value| d["nodes"].as_array().unwrap().iter().map(|n| n["name"].clone()).collect::<Vec<_>>();
    assert_eq!(names(&doc), names(&input));
    assert_eq!(doc["nodes"][0]["children"], input["nodes"][0]["children"]);
    // The mesh drawn twice is written once per node, each primitive keeping its UVs, indices
    // and material, with posed float positions (bounded), normals and colours.
    let meshes = doc["meshes"].as_array().unwrap();
    assert_eq!(meshes.len(), 2);
    assert_ne!(doc["nodes"][1]["mesh"], doc["nodes"][2]["mesh"]);
    for mesh in meshes {
        assert_eq!(mesh["name"], "cube");
        let p = &mesh["primitives"][0];
        assert_eq!(
            (&p["attributes"]["TEXCOORD_0"], &p["indices"], &p["material"]),
            (&serde_json::json!(1), &serde_json::json!(2), &serde_json::json!(0))
        );
        let position = &doc["accessors"][p["attributes"]["POSITION"].as_u64().unwrap() as usize];
        assert_eq!((position["componentType"].as_u64(), position["min"].is_array()), (Some(5126), true));
        assert!(p["attributes"]["NORMAL"].is_u64() && p["attributes"]["COLOR_0"].is_u64());
    }
    assert!(doc["images"][0]["bufferView"].is_u64() || doc["images"][0]["uri"].is_string());
    // Read back, it is the posed mesh (world space), the same as the PLY written beside it.
    let back = mesh::read_mesh(&dir.join("out.glb")).unwrap();
    let ply = mesh::read_mesh(&dir.join("out.ply")).unwrap();
    close(&back.positions, &ply.positions, "the glb's world positions");
    assert_eq!(back.triangles, ply.triangles, "faces and winding as read from the input");
    if let Some((errors, warnings)) = validate(&dir.join("out.glb")) {
        assert_eq!((errors, warnings), (0, 0), "the written document passes the validator");
    }
}

#[test]
fn an_animated_gltf_keeps_its_document_with_a_morph_target_per_frame_on_each_node() {
    let dir = scratch("gltf_animate_like");
    std::fs::write(dir.join("pair.gltf"), textured_pair()).unwrap();
    std::fs::write(
        dir.join("rig.json"),
        r#"{"version":1,"curves":[{"name":"c","control_points":[[-2.5,0,0],[-1,0,0],[1,0,0],[2.5,0,0]]}],
            "animation":{"fps":8,"keyframes":[
              {"time":0,"curves":{"c":{"pose":{"control_points":[[-2.5,0,0],[-1,0,0],[1,0,0],[2.5,0,0]]}}}},
              {"time":0.25,"curves":{"c":{"pose":{"control_points":[[-2.5,0,0],[-1,0.6,0],[1,0.6,0],[2.5,0,0]]}}}}]}}"#,
    )
    .unwrap();
    let out = dir.join("anim");
    let (code, err) = run(&[
        "animate",
        "--mesh",
        &dir.join("pair.gltf").display().to_string(),
        "--rig",
        &dir.join("rig.json").display().to_string(),
        "--out-dir",
        &out.display().to_string(),
        "--backend",
        "cpu",
        "--glb",
    ]);
    assert_eq!(code, 0, "{err}");
    let path = out.join("animation.glb");
    let bytes = std::fs::read(&path).unwrap();
    let doc = glb_json(&bytes);
    let input: serde_json::Value = serde_json::from_str(&textured_pair()).unwrap();
    for key in ["materials", "textures", "samplers", "scenes", "extensionsRequired"] {
        assert_eq!(doc[key], input[key], "{key}");
    }
    // 0.25 s at 8 fps: frames 0, 1, 2. Each node's own copy of the cube has 3 targets and one
    // weights channel; the rest is the base.
    let frames = 3;
    assert_eq!(doc["meshes"].as_array().unwrap().len(), 2);
    let channels = doc["animations"][0]["channels"].as_array().unwrap();
    let animated: Vec<u64> = channels.iter().map(|c| c["target"]["node"].as_u64().unwrap()).collect();
    assert_eq!(animated, [1, 2]);
    let rest = mesh::read_mesh(&dir.join("pair.gltf")).unwrap();
    let base = mesh::read_mesh(&path).unwrap();
    close(&base.positions, &rest.positions, "base = rest");
    assert_eq!(base.triangles, rest.triangles);
    // Base + target k, carried to world space by each node's scale, is frame k.
    for (node, first, scale) in [(1usize, 0usize, DVec3::splat(0.5)), (2, 24, DVec3::new(-0.5, 0.5, 0.5))] {
        let m = doc["nodes"][node]["mesh"].as_u64().unwrap() as usize;
        let p = &doc["meshes"][m]["primitives"][0];
        assert_eq!(p["targets"].as_array().unwrap().len(), frames);
        assert_eq!(doc["meshes"][m]["weights"].as_array().unwrap().len(), frames);
        assert_eq!(p["attributes"]["TEXCOORD_0"], 1);
        for k in 0..frames {
            let delta = glb_vec3s(&bytes, &doc, p["targets"][k]["POSITION"].as_u64().unwrap() as usize);
            let frame = mesh::read_mesh(&out.join(format!("frame_{k:04}.ply"))).unwrap();
            let posed: Vec<DVec3> =
                base.positions[first..first + 24].iter().zip(&delta).map(|(b, d)| *b + *d * scale).collect();
            close(&posed, &frame.positions[first..first + 24], &format!("node {node}, frame {k}"));
        }
    }
    if let Some(result) = validate(&path) {
        assert_eq!(result, (0, 0), "the validator's errors and warnings on animation.glb");
    }
}

/// A mesh of a triangle primitive and a line primitive: the triangles deform, the lines are
/// carried through untouched (the same accessors, the same mode), in `deform`'s `.glb` and in
/// `animate --glb`'s (where they get as many zero targets as the frames, as glTF wants), and
/// both pass the Khronos validator.
#[test]
fn lines_beside_triangles_are_carried_through_untouched() {
    let dir = scratch("gltf_lines");
    // Views: the triangle's positions, its indices, the line's two positions.
    let floats: Vec<f32> = TRI_FLOATS.iter().copied().chain([0.0, 0.0, 1.0, 1.0, 0.0, 1.0]).collect();
    let mut bytes: Vec<u8> = floats[..9].iter().flat_map(|f| f.to_le_bytes()).collect();
    bytes.extend([0u32, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    bytes.extend(floats[9..].iter().flat_map(|f| f.to_le_bytes()));
    let uri = base64::engine::general_purpose::STANDARD.encode(&bytes);
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{uri}"}}],
  "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":12}},{{"buffer":0,"byteOffset":48,"byteLength":24}}],
  "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
               {{"bufferView":1,"componentType":5125,"count":3,"type":"SCALAR"}},
               {{"bufferView":2,"componentType":5126,"count":2,"type":"VEC3","min":[0,0,1],"max":[1,0,1]}}],
  "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}},{{"attributes":{{"POSITION":2}},"mode":1}}]}}],
  "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#,
        bytes.len()
    );
    std::fs::write(dir.join("mixed.gltf"), &json).unwrap();
    let read = mesh::read_mesh(&dir.join("mixed.gltf")).unwrap();
    assert_eq!((read.positions.len(), read.triangles.len()), (3, 1), "the line is no part of the mesh");
    std::fs::write(
        dir.join("rig.json"),
        r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[0.4,0,0],[0.7,0,0],[1,0,0]],
            "pose":{"control_points":[[0,0,0],[0.4,0.2,0],[0.7,0.3,0],[1,0.3,0]]}}],
            "animation":{"fps":4,"keyframes":[
              {"time":0,"curves":{"c":{"pose":{"control_points":[[0,0,0],[0.4,0,0],[0.7,0,0],[1,0,0]]}}}},
              {"time":0.5,"curves":{"c":{"pose":{"control_points":[[0,0,0],[0.4,0.2,0],[0.7,0.3,0],[1,0.3,0]]}}}}]}}"#,
    )
    .unwrap();
    let out = dir.join("posed.glb");
    let (code, err) = crate::cli::deform_cpu(&dir.join("mixed.gltf"), &dir.join("rig.json"), &out, &[]);
    assert_eq!(code, 0, "{err}");
    let posed = std::fs::read(&out).unwrap();
    let doc = glb_json(&posed);
    let line = &doc["meshes"][0]["primitives"][1];
    assert_eq!((line["mode"].as_u64(), line["attributes"]["POSITION"].as_u64()), (Some(1), Some(2)), "{line}");
    assert_eq!(glb_vec3s(&posed, &doc, 2), vec![DVec3::new(0.0, 0.0, 1.0), DVec3::new(1.0, 0.0, 1.0)], "untouched");
    let triangle = doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"].as_u64().unwrap() as usize;
    assert_ne!(glb_vec3s(&posed, &doc, triangle)[1], DVec3::X, "the triangle deformed");
    let frames = dir.join("anim");
    let (code, err) = run(&[
        "animate",
        "--mesh",
        &dir.join("mixed.gltf").display().to_string(),
        "--rig",
        &dir.join("rig.json").display().to_string(),
        "--out-dir",
        &frames.display().to_string(),
        "--backend",
        "cpu",
        "--glb",
    ]);
    assert_eq!(code, 0, "{err}");
    let baked = frames.join("animation.glb");
    let doc = glb_json(&std::fs::read(&baked).unwrap());
    let targets = |p: usize| doc["meshes"][0]["primitives"][p]["targets"].as_array().map_or(0, Vec::len);
    assert_eq!(targets(0), 3, "three frames: 0, 0.25, 0.5 s");
    assert_eq!(targets(1), targets(0), "the line holds as many (zero) targets");
    for path in [&out, &baked] {
        if let Some((errors, warnings)) = validate(path) {
            assert_eq!((errors, warnings), (0, 0), "{}", path.display());
        }
    }
}

/// A glTF's `TANGENT`s turn with the mesh: on a straight tube whose tangents all run along the
/// axis (half of them left-handed, w = −1), every written tangent is the posed curve's tangent
/// lz at its vertex (the rest frame's lz turned to the posed one), w kept, and the file passes
/// the Khronos validator.
#[test]
fn tangents_turn_with_the_mesh() {
    let dir = scratch("gltf_tangents");
    let tube = shapes::tube(0.0, 3.0, 0.2, 30, 12);
    let n = tube.positions.len();
    let normals = tube.vertex_normals();
    let tangents: Vec<[f32; 4]> = (0..n).map(|i| [1.0, 0.0, 0.0, if i % 2 == 0 { 1.0 } else { -1.0 }]).collect();
    let mut bytes: Vec<u8> = Vec::new();
    for p in &tube.positions {
        bytes.extend([p.x as f32, p.y as f32, p.z as f32].iter().flat_map(|f| f.to_le_bytes()));
    }
    for v in &normals {
        bytes.extend([v.x as f32, v.y as f32, v.z as f32].iter().flat_map(|f| f.to_le_bytes()));
    }
    bytes.extend(tangents.iter().flatten().flat_map(|f| f.to_le_bytes()));
    bytes.extend(tube.triangles.iter().flatten().flat_map(|i| i.to_le_bytes()));
    let (p, t) = (12 * n, 16 * n);
    let (lo, hi) = mesh::bbox(&tube.positions).unwrap();
    let uri = base64::engine::general_purpose::STANDARD.encode(&bytes);
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{len},"uri":"data:application/octet-stream;base64,{uri}"}}],
  "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{p},"target":34962}},{{"buffer":0,"byteOffset":{p},"byteLength":{p},"target":34962}},
                 {{"buffer":0,"byteOffset":{o2},"byteLength":{t},"target":34962}},{{"buffer":0,"byteOffset":{o3},"byteLength":{ib},"target":34963}}],
  "accessors":[{{"bufferView":0,"componentType":5126,"count":{n},"type":"VEC3","min":[{lx},{ly},{lz}],"max":[{hx},{hy},{hz}]}},
               {{"bufferView":1,"componentType":5126,"count":{n},"type":"VEC3"}},
               {{"bufferView":2,"componentType":5126,"count":{n},"type":"VEC4"}},
               {{"bufferView":3,"componentType":5125,"count":{m},"type":"SCALAR"}}],
  "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TANGENT":2}},"indices":3}}]}}],
  "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#,
        len = bytes.len(),
        o2 = 2 * p,
        o3 = 2 * p + t,
        ib = 12 * tube.triangles.len(),
        m = 3 * tube.triangles.len(),
        lx = lo.x as f32,
        ly = lo.y as f32,
        lz = lo.z as f32,
        hx = hi.x as f32,
        hy = hi.y as f32,
        hz = hi.z as f32,
    );
    std::fs::write(dir.join("tube.gltf"), &json).unwrap();
    let rig_json = r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],
        "pose":{"control_points":[[0,0,0],[1,0,0],[1.8,0.4,0],[2,1.4,0]]}}]}"#;
    std::fs::write(dir.join("rig.json"), rig_json).unwrap();
    let out = dir.join("posed.glb");
    let (code, err) = crate::cli::deform_cpu(&dir.join("tube.gltf"), &dir.join("rig.json"), &out, &[]);
    assert_eq!(code, 0, "{err}");
    let written = std::fs::read(&out).unwrap();
    let doc = glb_json(&written);
    let accessor = doc["meshes"][0]["primitives"][0]["attributes"]["TANGENT"].as_u64().unwrap() as usize;
    assert_ne!(accessor, 2, "a new TANGENT accessor");
    let a = &doc["accessors"][accessor];
    assert_eq!((a["type"].as_str(), a["count"].as_u64()), (Some("VEC4"), Some(n as u64)));
    let view = &doc["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
    let len = u32::from_le_bytes(written[12..16].try_into().unwrap()) as usize;
    let bin = &written[20 + len + 8..];
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize;
    let f = |i: usize| f64::from(f32::from_le_bytes(bin[start + 4 * i..start + 4 * i + 4].try_into().unwrap()));
    // The reference: each vertex's posed lz.
    let scene = axdeform::BoundScene::bind(crate::common::rig(rig_json), tube.positions.clone()).unwrap();
    let (_, tables) = scene.pose(&scene.rig).unwrap();
    let mut turned = 0;
    for (i, b) in scene.bindings.iter().enumerate() {
        let want = tables[b.curve as usize].lcf_at(b.t).frame.z;
        let got = DVec3::new(f(4 * i), f(4 * i + 1), f(4 * i + 2));
        assert!((got - want).length() < 1e-5, "vertex {i}: {got} vs {want}");
        assert_eq!(f(4 * i + 3), if i % 2 == 0 { 1.0 } else { -1.0 }, "vertex {i}: handedness kept");
        turned += usize::from(want.x < 0.9);
    }
    assert!(turned > n / 4, "the bend turns a good part of the tangents ({turned} of {n})");
    if let Some((errors, warnings)) = validate(&out) {
        assert_eq!((errors, warnings), (0, 0), "{}", out.display());
    }
}

/// `--out x.gltf` writes the document as JSON beside its buffer, `x.bin` (a name with a space
/// percent-encoded in the URI): it reads back as the `.glb` of the same run does, both pass the
/// validator, and a failed run leaves neither file.
#[test]
fn gltf_out_is_json_beside_its_buffer() {
    let dir = scratch("gltf_out");
    std::fs::write(dir.join("pair.gltf"), textured_pair()).unwrap();
    std::fs::write(
        dir.join("rig.json"),
        r#"{"version":1,"curves":[{"name":"c","control_points":[[-2.5,0,0],[-1,0,0],[1,0,0],[2.5,0,0]],
            "pose":{"control_points":[[-2.5,0,0],[-1,0.6,0],[1,0.6,0],[2.5,0,0]]}}]}"#,
    )
    .unwrap();
    let (glb, gltf) = (dir.join("posed.glb"), dir.join("posed pair.gltf"));
    for out in [&glb, &gltf] {
        let (code, err) = crate::cli::deform_cpu(&dir.join("pair.gltf"), &dir.join("rig.json"), out, &["--detect"]);
        assert_eq!(code, 0, "{err}");
    }
    let bin = dir.join("posed pair.bin");
    assert!(bin.exists(), "the buffer beside the document");
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&gltf).unwrap()).unwrap();
    assert_eq!(doc["buffers"][0]["uri"], "posed%20pair.bin");
    assert_eq!(doc["buffers"][0]["byteLength"].as_u64(), Some(std::fs::metadata(&bin).unwrap().len()));
    let (a, b) = (mesh::read_mesh(&glb).unwrap(), mesh::read_mesh(&gltf).unwrap());
    assert_eq!(a, b, "the .gltf holds what the .glb holds");
    assert_eq!(doc["materials"], glb_json(&std::fs::read(&glb).unwrap())["materials"]);
    for path in [&glb, &gltf] {
        if let Some((errors, warnings)) = validate(path) {
            assert_eq!((errors, warnings), (0, 0), "{}", path.display());
        }
    }
    // A run that fails (its report cannot be written) leaves neither file.
    let (again, again_bin) = (dir.join("again.gltf"), dir.join("again.bin"));
    let bad_report = dir.join("no/such/dir/r.json").display().to_string();
    let (code, _) =
        crate::cli::deform_cpu(&dir.join("pair.gltf"), &dir.join("rig.json"), &again, &["--report", &bad_report]);
    assert_eq!(code, 2);
    assert!(!again.exists() && !again_bin.exists(), "all or nothing");
}
