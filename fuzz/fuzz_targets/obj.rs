//! Fuzz the OBJ reader: every input gives a mesh with in-range indices or a clean error.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = axdeform::mesh::obj::read_obj_from(std::path::Path::new("fuzz.obj"), data) {
        assert!(mesh.triangles.iter().flatten().all(|&i| (i as usize) < mesh.positions.len()));
        assert!(mesh.positions.iter().all(|p| p.is_finite()));
    }
});
