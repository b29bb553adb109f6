//! OBJ and PLY reading and writing.

use std::path::Path;

use axdeform::mesh::obj::read_obj_from;
use axdeform::mesh::{self, Mesh};
use axdeform::shapes;

use crate::common::scratch;

fn obj_err(text: &str) -> String {
    let e = read_obj_from(Path::new("in.obj"), text.as_bytes()).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    let s = e.to_string();
    assert!(s.starts_with("in.obj: ") && !s.contains('\n'), "{s}");
    s
}

/// (case, OBJ text, expected message) — listed in RELIABILITY.md.
pub const OBJ_CASES: &[(&str, &str, &str)] = &[
    ("empty file", "", "in.obj: whole file: no vertices"),
    ("only comments", "# nothing\n\n", "whole file: no vertices"),
    ("truncated vertex", "v 0 0 0\nv 1 0", "line 2: vertex has 2 coordinates, needs 3"),
    ("non-numeric coordinate", "v 0 zero 0\n", "line 1: `zero` is not a number"),
    ("NaN coordinate", "v 0 NaN 0\n", "line 1: coordinate `NaN` is not finite"),
    ("infinite coordinate", "v 0 0 inf\n", "line 1: coordinate `inf` is not finite"),
    ("overflowing coordinate", "v 0 0 1e999\n", "line 1: coordinate `1e999` is not finite"),
    (
        "face with missing vertex",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
        "line 4: face refers to vertex 4, but the file has 3 vertices",
    ),
    ("negative index out of range", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", "line 4: face refers to vertex -4"),
    ("index zero", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line 4: vertex index 0"),
    ("two-vertex face", "v 0 0 0\nv 1 0 0\nf 1 2\n", "line 3: face has 2 vertices, needs at least 3"),
    ("garbage index", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "line 4: `x` is not a vertex index"),
    ("binary junk", "v 0 0 0\n\u{0}\u{1}\u{2}\nf \u{7f}\n", "is not a vertex index"),
];

#[test]
fn malformed_obj_files_name_the_line() {
    for (case, text, want) in OBJ_CASES {
        let e = obj_err(text);
        assert!(e.contains(want), "{case}: got `{e}`, want `{want}`");
    }
    let invalid_utf8 = read_obj_from(Path::new("in.obj"), &b"v 0 0 0\nv \xff 0 0\n"[..]).unwrap_err().to_string();
    assert!(invalid_utf8.contains("line 2: not UTF-8"), "{invalid_utf8}");
}

#[test]
fn obj_keeps_vertex_order_unreferenced_vertices_and_fans_polygons() {
    let text = "o a\nv 0 0 0\nv 9 9 9\nv 1 0 0 0.5 0.5 0.5\nv 1 1 0\nvt 0 0\nvn 0 0 1\nv 0 1 0\nf 5/1/1 4/1/1 3/1/1 1/1/1\no b\nf -1 -2 -4\n";
    let m = read_obj_from(Path::new("x.obj"), text.as_bytes()).unwrap();
    assert_eq!(m.positions.len(), 5);
    assert_eq!(m.positions[1].x, 9.0, "unreferenced vertex kept in place");
    assert_eq!(m.triangles, vec![[4, 3, 2], [4, 2, 0], [4, 3, 1]]);
}

#[test]
fn obj_triangles_agree_with_tobj() {
    // tobj renumbers vertices (first use per object); map its triangles back through positions.
    let dir = scratch("obj_tobj");
    let tube = shapes::tube(0.0, 2.0, 0.5, 6, 7);
    let path = dir.join("tube.obj");
    mesh::write_mesh(&path, &tube, None).unwrap();
    let ours = mesh::read_mesh(&path).unwrap();
    assert_eq!(ours.triangles, tube.triangles);
    let (models, _) = tobj::load_obj(&path, &tobj::LoadOptions { triangulate: true, ..Default::default() }).unwrap();
    let theirs: usize = models.iter().map(|m| m.mesh.indices.len() / 3).sum();
    assert_eq!(theirs, ours.triangles.len());
    let m = &models[0].mesh;
    for (k, tri) in ours.triangles.iter().enumerate() {
        for c in 0..3 {
            let i = m.indices[3 * k + c] as usize;
            let p = glam::DVec3::new(
                m.positions[3 * i] as f64,
                m.positions[3 * i + 1] as f64,
                m.positions[3 * i + 2] as f64,
            );
            assert!((p - ours.positions[tri[c] as usize]).length() < 1e-5);
        }
    }
}

#[test]
fn ply_and_obj_round_trip_with_colours() {
    let dir = scratch("ply_round_trip");
    let tube = shapes::tube(0.0, 2.0, 0.5, 5, 6);
    let colors: Vec<[f32; 3]> =
        (0..tube.positions.len()).map(|i| if i % 2 == 0 { [1.0, 0.0, 0.0] } else { [0.8, 0.8, 0.8] }).collect();
    for ext in ["ply", "obj"] {
        let path = dir.join(format!("t.{ext}"));
        mesh::write_mesh(&path, &tube, Some(&colors)).unwrap();
        let back: Mesh = mesh::read_mesh(&path).unwrap();
        assert_eq!(back.triangles, tube.triangles, "{ext}");
        for (a, b) in back.positions.iter().zip(&tube.positions) {
            assert!((*a - *b).length() < 1e-6, "{ext}");
        }
    }
    // No temporary files left behind.
    let names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

#[test]
fn truncated_ply_is_refused() {
    let dir = scratch("ply_truncated");
    let path = dir.join("t.ply");
    mesh::write_mesh(&path, &shapes::tube(0.0, 1.0, 0.5, 3, 4), None).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 7]).unwrap();
    let e = mesh::read_mesh(&path).unwrap_err().to_string();
    assert!(e.contains(": face 23: file ends inside this element"), "{e}");
    std::fs::write(&path, b"plx\n").unwrap();
    assert!(mesh::read_mesh(&path).unwrap_err().to_string().contains("line 1: not a PLY file"));
}

/// A PLY header for 3 vertices and `faces` faces whose lists count with `count`.
fn ply_header(format: &str, faces: &str, count: &str) -> Vec<u8> {
    format!(
        "ply\nformat {format} 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
         element face {faces}\nproperty list {count} uint vertex_indices\nend_header\n"
    )
    .into_bytes()
}

fn floats(big_endian: bool) -> Vec<u8> {
    [0f32, 0., 0., 1., 0., 0., 0., 1., 0.]
        .iter()
        .flat_map(|v| if big_endian { v.to_be_bytes() } else { v.to_le_bytes() })
        .collect()
}

/// (case, file bytes, expected place and message) — listed in RELIABILITY.md.
fn ply_cases() -> Vec<(&'static str, Vec<u8>, &'static str)> {
    let le_face = |count: u32| {
        let mut b = ply_header("binary_little_endian", "1", "uint");
        b.extend(floats(false));
        b.extend(count.to_le_bytes());
        b.extend([0u32, 1, 2].iter().flat_map(|v| v.to_le_bytes()));
        b
    };
    let mut ascii_1e20 = ply_header("ascii", "1", "uchar");
    ascii_1e20.extend(b"0 0 0\n1 0 0\n0 1 0\n1e20 0 1 2\n");
    let mut ascii_fraction = ply_header("ascii", "1", "uchar");
    ascii_fraction.extend(b"0 0 0\n1 0 0\n0 1 0\n2.5 0 1 2\n");
    let mut many_faces = ply_header("binary_little_endian", "4000000000", "uchar");
    many_faces.extend(floats(false));
    vec![
        ("ascii list count 1e20", ascii_1e20, "face 0: list `vertex_indices` claims 100000000000000000000 entries"),
        ("ascii list count not whole", ascii_fraction, "face 0: list `vertex_indices` claims 2.5 entries"),
        ("binary list count 0xFFFFFFFF", le_face(u32::MAX), "face 0: list `vertex_indices` claims 4294967295 entries"),
        (
            "element count past the body",
            many_faces,
            "element `face` (header element 1): declares 4000000000 items but the 36 bytes after the header cannot hold them",
        ),
        ("header not text", b"ply\nformat ascii 1.0\n\xff\xfe\n".to_vec(), "line 3: the header is not text"),
    ]
}

#[test]
fn hostile_ply_counts_are_refused_before_anything_is_reserved() {
    for (case, bytes, want) in ply_cases() {
        let e = axdeform::mesh::ply::parse_ply(Path::new("in.ply"), &bytes).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{case}");
        let s = e.to_string();
        assert!(s.starts_with("in.ply: ") && !s.contains('\n') && s.contains(want), "{case}: got `{s}`, want `{want}`");
    }
    // Through the CLI: exit 2, one line, nothing written.
    let dir = scratch("ply_hostile");
    let (_, bytes, _) = &ply_cases()[2];
    std::fs::write(dir.join("bad.ply"), bytes).unwrap();
    std::fs::write(
        dir.join("rig.json"),
        r#"{"version":1,"curves":[{"name":"c","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]}"#,
    )
    .unwrap();
    let out = dir.join("out.ply");
    let (code, err) = crate::cli::deform_cpu(&dir.join("bad.ply"), &dir.join("rig.json"), &out, &[]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.exists());
}

#[test]
fn big_endian_ply_reads_like_little_endian() {
    let mut files = Vec::new();
    for (format, big) in [("binary_little_endian", false), ("binary_big_endian", true)] {
        let mut b = ply_header(format, "1", "uchar");
        b.extend(floats(big));
        b.push(3);
        b.extend([0u32, 1, 2].iter().flat_map(|v| if big { v.to_be_bytes() } else { v.to_le_bytes() }));
        files.push(axdeform::mesh::ply::parse_ply(Path::new("t.ply"), &b).unwrap());
    }
    assert_eq!(files[0], files[1]);
    assert_eq!(files[1].triangles, vec![[0, 1, 2]]);
    assert_eq!(files[1].positions[1], glam::DVec3::X);
}
