//! `axdeform demo` runs on embedded scenes and writes every mesh and report.

use crate::cli::run;
use crate::common::scratch;

#[test]
fn demo_writes_every_scene() {
    let dir = scratch("demo");
    let (code, err) = run(&["demo", "--out", &dir.display().to_string(), "--backend", "cpu"]);
    assert_eq!(code, 0, "{err}");
    for s in axdeform::commands::demo::scenes() {
        let mesh = axdeform::mesh::read_mesh(&dir.join(format!("{}.ply", s.name))).unwrap();
        assert_eq!(mesh.positions.len(), s.mesh.positions.len(), "{}", s.name);
        assert_eq!(mesh.triangles, s.mesh.triangles, "{}", s.name);
        // The pose moved the mesh (every scene deforms something) and kept it finite.
        let moved = crate::common::max_distance(&mesh.positions, &s.mesh.positions);
        assert!(moved > 0.05 && mesh.positions.iter().all(|p| p.is_finite()), "{}: moved {moved}", s.name);
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(format!("{}.json", s.name))).unwrap()).unwrap();
        assert_eq!(report["vertices"], s.mesh.positions.len());
    }
}
